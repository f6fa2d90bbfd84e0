//! Everything that shapes a simulated PowerCube arm besides the robot itself.

use super::encoder::ENCODER_STEP;
use super::ramp::{MIN_ACCELERATION, MIN_VELOCITY};
use super::{joint_inertia_range, BusTiming, Integrator, ServoGains, BENCH_TIME_CONSTANT};
use crate::error::{Error, Result};
use crate::Robot;

/// Integration step, s, which is also the period of the modules' ramp generators. Chosen: 1 ms, 16
/// steps per command cycle; the implicit servo needs no smaller one for stability, and halving it
/// changes a tracking run by less than the encoder step (see the tests).
pub const STEP: f64 = 1e-3;

/// Steps between two evaluations of the arm's mass matrix and bias torques. Chosen: 2 (every 2 ms):
/// at the arm's speeds they change by well under 1 % in that time, the dynamics is the costly part
/// of a step (1.2 us against 0.1 us for the rest), and a 10 s run then changes by less than
/// 1e-4 rad against evaluating them every step (see the tests).
pub const DYNAMICS_REFRESH: u32 = 2;

/// Mean of the simulated error of the measured supply current, A: a simulation parameter chosen so
/// that the error spans the paper's observation (V-D: "a variating shift between measured and
/// computed currents", the largest positive difference "in the range of 5 A"), not a finding.
pub const PAPER_CURRENT_ERROR_MEAN: f64 = 2.0;

/// Amplitude of the simulated current error around its mean, A (so -1 A .. +5 A with the mean).
pub const PAPER_CURRENT_ERROR_AMPLITUDE: f64 = 3.0;

/// The settings of a [`super::PowerCubePlant`].
#[derive(Debug, Clone, PartialEq)]
pub struct PowerCubeConfig {
    /// Bus slots, jitter and command latency.
    pub bus: BusTiming,
    /// Integration step and ramp generator period, s.
    pub step: f64,
    /// How the rigid-body dynamics is integrated over a servo period.
    pub integrator: Integrator,
    /// With [`Integrator::ImplicitEuler`], steps between two evaluations of the dynamics (1 = every
    /// step; [`Integrator::Rk4`] evaluates it in every stage).
    pub dynamics_refresh: u32,
    /// Each module's PID, one per joint.
    pub servo: Vec<ServoGains>,
    /// Position resolution of a reading, rad.
    pub encoder_step: f64,
    /// Velocity resolution of a reading, rad/s.
    pub velocity_step: f64,
    /// Set-point speeds below this are zero, rad/s.
    pub min_velocity: f64,
    /// Commanded accelerations below this are zero, rad/s^2.
    pub min_acceleration: f64,
    /// Mean of the current model's error, A.
    pub current_error_mean: f64,
    /// Largest deviation of the current model's error from its mean, A.
    pub current_error_amplitude: f64,
    /// Time constant of an unloaded module's velocity in current mode, s
    /// ([`super::BENCH_TIME_CONSTANT`]).
    pub bench_time_constant: f64,
    /// Seeds the bus jitter and the current model's error.
    pub seed: u64,
}

impl PowerCubeConfig {
    /// The paper's arm: its bus ([`BusTiming::paper`]), servos tuned for each joint's inertia range
    /// ([`ServoGains::for_inertia_range`]), 0.02 deg encoder steps, velocity readings as precise as
    /// position differences over one cycle (paper II-A: "their numerical computation from the
    /// position data gave the same degree of precision"), the smallest velocity and acceleration
    /// (paper V-D), and a current model error between -1 A and +5 A (paper V-D).
    pub fn paper(robot: &Robot, seed: u64) -> Self {
        let bus = BusTiming::paper();
        let range = joint_inertia_range(robot);
        PowerCubeConfig {
            bus,
            step: STEP,
            integrator: Integrator::ImplicitEuler,
            dynamics_refresh: DYNAMICS_REFRESH,
            servo: range
                .iter()
                .map(|&(lo, hi)| ServoGains::for_inertia_range(lo, hi))
                .collect(),
            encoder_step: ENCODER_STEP,
            velocity_step: ENCODER_STEP / bus.period(robot.dof()),
            min_velocity: MIN_VELOCITY,
            min_acceleration: MIN_ACCELERATION,
            current_error_mean: PAPER_CURRENT_ERROR_MEAN,
            current_error_amplitude: PAPER_CURRENT_ERROR_AMPLITUDE,
            bench_time_constant: BENCH_TIME_CONSTANT,
            seed,
        }
    }

    /// The same without the effects that hide the dynamics: exact readings, no thresholds, no
    /// jitter, no current model error. For tests that isolate one effect.
    pub fn clean(robot: &Robot) -> Self {
        let mut c = Self::paper(robot, 0);
        c.bus.jitter = 0.0;
        c.encoder_step = 0.0;
        c.velocity_step = 0.0;
        c.min_velocity = 0.0;
        c.min_acceleration = 0.0;
        c.current_error_mean = 0.0;
        c.current_error_amplitude = 0.0;
        c
    }

    /// # Errors
    /// [`Error::Input`] naming the first setting that is not finite or out of range.
    pub fn check(&self) -> Result<()> {
        self.bus.check()?;
        let bad = |what: &str, v: f64| Error::Input(format!("{what} = {v} is out of range"));
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(bad("step", self.step));
        }
        if self.dynamics_refresh == 0 {
            return Err(Error::Input("dynamics_refresh must be >= 1".into()));
        }
        for (what, v) in [
            ("encoder_step", self.encoder_step),
            ("velocity_step", self.velocity_step),
            ("min_velocity", self.min_velocity),
            ("min_acceleration", self.min_acceleration),
            ("current_error_amplitude", self.current_error_amplitude),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(what, v));
            }
        }
        if !(self.bench_time_constant.is_finite() && self.bench_time_constant > 0.0) {
            return Err(bad("bench_time_constant", self.bench_time_constant));
        }
        if !self.current_error_mean.is_finite() {
            return Err(bad("current_error_mean", self.current_error_mean));
        }
        for g in &self.servo {
            for v in [g.kp, g.kd, g.ki] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(bad("servo gain", v));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_settings() {
        let r = Robot::powercube6();
        let c = PowerCubeConfig::paper(&r, 1);
        c.check().unwrap();
        // 0.02 deg in 16.4 ms: 0.0213 rad/s.
        assert!((c.velocity_step - 0.000349066 / 0.0164).abs() < 1e-6);
        assert_eq!((c.min_velocity, c.min_acceleration), (1.7e-5, 0.04));
        PowerCubeConfig::clean(&r).check().unwrap();
    }

    #[test]
    fn rejects_bad_settings() {
        let r = Robot::powercube6();
        let mut c = PowerCubeConfig::paper(&r, 1);
        c.step = 0.0;
        assert!(c.check().is_err());
        let mut c = PowerCubeConfig::paper(&r, 1);
        c.encoder_step = f64::NAN;
        assert!(c.check().is_err());
        let mut c = PowerCubeConfig::paper(&r, 1);
        c.servo[2].kp = -1.0;
        assert!(c.check().is_err());
    }
}
