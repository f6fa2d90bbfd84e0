//! What the tracking controller drives (paper IV-V): plants behind one interface, [`Plant`], so the
//! same loop runs the exact double integrator, the simulated PowerCube arm and, later, the CAN bus.
//!
//! * [`IdealPlant`]: every joint a double integrator with zero-order hold, integrated exactly;
//! * [`PowerCubePlant`]: the arm's rigid-body dynamics driven by each module's own ramp generator
//!   and servo, with bus timing, encoder quantisation, the modules' smallest accepted velocity and
//!   acceleration, and the measured supply current; a module may be switched to current mode
//!   ([`PowerCubePlant::command_current`], [`CurrentDrive`]) and the arm taken apart onto the
//!   bench ([`PowerCubePlant::set_loaded`]), as identification does;
//! * the parts of the PowerCube model, one per file: [`BusTiming`], [`RampGenerator`], [`Servo`],
//!   [`Integrator`], [`motor_current`], [`settled_velocity`], [`CurrentOffset`], [`quantise`].
//!
//! Time is the plant's: each [`Plant::measure`] is one bus transaction that happens after the
//! previous one, so the order of the calls is the bus order.

mod bus;
mod current_mode;
mod current_offset;
mod encoder;
mod ideal;
mod inertia_range;
mod integrator;
mod motor_current;
mod powercube;
mod powercube_config;
mod ramp;
pub(crate) mod rng;
mod servo;

pub use bus::{BusClock, BusTiming, PAPER_PERIOD};
pub use current_mode::{
    bench_step, settled_velocity, CurrentDrive, ModuleMode, BENCH_TIME_CONSTANT,
};
pub use current_offset::CurrentOffset;
pub use encoder::{quantise, ENCODER_STEP};
pub use ideal::IdealPlant;
pub use inertia_range::joint_inertia_range;
pub use integrator::Integrator;
pub use motor_current::{current_limited_torque, module_current, motor_current};
pub use powercube::PowerCubePlant;
pub use powercube_config::{
    PowerCubeConfig, DYNAMICS_REFRESH, PAPER_CURRENT_ERROR_AMPLITUDE, PAPER_CURRENT_ERROR_MEAN,
    STEP,
};
pub use ramp::{RampCommand, RampGenerator, RampLimits, MIN_ACCELERATION, MIN_VELOCITY, REACH};
pub use servo::{Servo, ServoGains, BANDWIDTH, DAMPING, INTEGRAL_RATIO};

use crate::error::Result;

/// One time-stamped reading of one module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// When the module was read, s (the plant's clock, 0 at [`Plant::place`]).
    pub t: f64,
    /// Joint position, rad.
    pub q: f64,
    /// Joint velocity, rad/s.
    pub qd: f64,
}

/// A set of joint modules served one after another: read one, command it, go on to the next.
pub trait Plant {
    /// Number of joints (modules).
    fn dof(&self) -> usize;

    /// Puts the arm at rest at `q` (rad or m, one per joint) and restarts the clock at 0 s. A
    /// simulated plant sets its state; a hardware plant may refuse ([`crate::Error::Input`]) if
    /// the arm is elsewhere.
    ///
    /// # Errors
    /// [`crate::Error::Input`] for non-finite positions, a `q` of another length than
    /// [`Plant::dof`], or a plant that cannot be placed.
    fn place(&mut self, q: &[f64]) -> Result<()>;

    /// Reads module `joint` (0-based) in the next bus slot and returns what it reported.
    ///
    /// # Errors
    /// [`crate::Error::Input`] for a joint index out of range; [`crate::Error::Dynamics`] when the
    /// simulation fails.
    fn measure(&mut self, joint: usize) -> Result<Measurement>;

    /// Sends module `joint` the acceleration command `u` (rad/s^2), right after its measurement.
    ///
    /// # Errors
    /// [`crate::Error::Input`] for a joint index out of range or a non-finite `u`.
    fn command(&mut self, joint: usize, u: f64) -> Result<()>;

    /// The supply current (A) at the time of the latest measurement, if the plant measures it.
    fn supply_current(&mut self) -> Option<f64> {
        None
    }
}

/// [`crate::Error::Input`] unless `joint < dof`.
pub(crate) fn check_joint(joint: usize, dof: usize) -> Result<()> {
    if joint < dof {
        Ok(())
    } else {
        Err(crate::Error::Input(format!(
            "joint index must be < {dof}, got {joint}"
        )))
    }
}

/// [`crate::Error::Input`] unless `q` has `dof` finite values.
pub(crate) fn check_place(q: &[f64], dof: usize) -> Result<()> {
    if q.len() != dof {
        return Err(crate::Error::Input(format!(
            "q: expected {dof} joint values, got {}",
            q.len()
        )));
    }
    check_finite("q", q)
}

pub(crate) use crate::error::check_finite;
