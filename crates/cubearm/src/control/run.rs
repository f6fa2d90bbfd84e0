//! The closed loop (paper IV): cycle after cycle, each module in bus order is read, its reference is
//! evaluated at the reading's time stamp, and its acceleration command is sent at once.

use super::{mean_period, Controller, Gains, JointReference, Saturation};
use crate::dynamics::rnea;
use crate::error::{Error, Result};
use crate::model::{Robot, DOF};
use crate::plant::{motor_current, Plant};

/// A joint-space reference: time (s) to positions (rad), velocities (rad/s), accelerations (rad/s^2).
pub type Reference<'a> = &'a dyn Fn(f64) -> ([f64; DOF], [f64; DOF], [f64; DOF]);

/// How [`run`] starts and what it adds to the bare loop.
#[derive(Debug, Clone)]
pub struct RunOptions<'a> {
    /// Put the plant at rest at the reference's start plus `initial_offset` first (true), or start
    /// from wherever it is (false, e.g. a real arm).
    pub place: bool,
    /// Added to the reference's start position when placing, rad (Fig. 3: -90 deg on joint 2).
    pub initial_offset: [f64; DOF],
    /// Limits on `u`, if any.
    pub saturation: Option<Saturation>,
    /// The robot whose motor model predicts the current from the reference; `None`: no prediction.
    pub robot: Option<&'a Robot>,
    /// Redesign the gains every cycle for the mean period measured so far (joint 1's stamps).
    pub adapt_to_measured_period: bool,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        RunOptions {
            place: true,
            initial_offset: [0.0; DOF],
            saturation: None,
            robot: None,
            adapt_to_measured_period: false,
        }
    }
}

/// The time-stamped signals of one joint, one entry per reading.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointSamples {
    /// Time stamp of the reading, s.
    pub t: Vec<f64>,
    /// Reference position at `t`, rad.
    pub q_ref: Vec<f64>,
    /// Reference velocity at `t`, rad/s.
    pub qd_ref: Vec<f64>,
    /// Reference acceleration at `t`, rad/s^2.
    pub qdd_ref: Vec<f64>,
    /// Measured position, rad.
    pub q: Vec<f64>,
    /// Measured velocity, rad/s.
    pub qd: Vec<f64>,
    /// Commanded acceleration, rad/s^2.
    pub u: Vec<f64>,
}

/// What a run recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Per joint, base to flange.
    pub joints: [JointSamples; DOF],
    /// Time of each current sample (the last reading of a cycle), s.
    pub current_t: Vec<f64>,
    /// Supply current the plant measured, A (empty if it measures none).
    pub current_measured: Vec<f64>,
    /// Current the motor model predicts from the reference at `current_t`, A (empty without
    /// [`RunOptions::robot`]).
    pub current_predicted: Vec<f64>,
    /// The gains in use at the end (changed only by [`RunOptions::adapt_to_measured_period`]).
    pub gains: Gains,
}

impl Run {
    /// Measured minus reference position of `joint`, rad, per reading.
    pub fn position_error(&self, joint: usize) -> Vec<f64> {
        let s = &self.joints[joint];
        s.q.iter().zip(&s.q_ref).map(|(q, r)| q - r).collect()
    }

    /// Measured minus reference velocity of `joint`, rad/s, per reading.
    pub fn velocity_error(&self, joint: usize) -> Vec<f64> {
        let s = &self.joints[joint];
        s.qd.iter().zip(&s.qd_ref).map(|(q, r)| q - r).collect()
    }

    /// Largest |position error| (rad) and |velocity error| (rad/s) of each joint over readings at
    /// or after `t0` (s).
    pub fn max_errors_after(&self, t0: f64) -> ([f64; DOF], [f64; DOF]) {
        let max_after = |j: usize, e: Vec<f64>| {
            e.iter()
                .zip(&self.joints[j].t)
                .filter(|(_, &t)| t >= t0)
                .fold(0.0f64, |m, (e, _)| m.max(e.abs()))
        };
        (
            std::array::from_fn(|j| max_after(j, self.position_error(j))),
            std::array::from_fn(|j| max_after(j, self.velocity_error(j))),
        )
    }

    /// Mean interval between the readings of `joint`, s.
    ///
    /// # Errors
    /// As [`mean_period`].
    pub fn mean_period(&self, joint: usize) -> Result<f64> {
        mean_period(&self.joints[joint].t)
    }
}

/// Runs the loop on `plant` until a reading's time stamp passes `t_end` (s): each cycle reads and
/// commands joints 1 to 6 in turn with `u = -Kd e + qdd_ref`, the reference taken at the reading's
/// own time stamp; after each cycle it samples the supply current.
///
/// # Errors
/// [`Error::Input`] for a bad `t_end` or a reference that is not finite; whatever the plant
/// returns.
pub fn run(
    plant: &mut dyn Plant,
    reference: Reference<'_>,
    gains: Gains,
    t_end: f64,
    options: &RunOptions<'_>,
) -> Result<Run> {
    if !(t_end.is_finite() && t_end >= 0.0) {
        return Err(Error::Input(format!(
            "t_end must be finite and >= 0 s, got {t_end}"
        )));
    }
    let mut controller = Controller {
        gains,
        saturation: options.saturation,
    };
    if options.place {
        let (q0, _, _) = checked(reference, 0.0)?;
        let start: [f64; DOF] = std::array::from_fn(|j| q0[j] + options.initial_offset[j]);
        plant.place(&start)?;
    }
    let mut out = Run {
        joints: Default::default(),
        current_t: Vec::new(),
        current_measured: Vec::new(),
        current_predicted: Vec::new(),
        gains,
    };
    'cycles: loop {
        let mut last = (0.0, [0.0; DOF], [0.0; DOF], [0.0; DOF]);
        for j in 0..DOF {
            let m = plant.measure(j)?;
            if m.t > t_end {
                break 'cycles;
            }
            let (q, qd, qdd) = checked(reference, m.t)?;
            let r = JointReference {
                q: q[j],
                qd: qd[j],
                qdd: qdd[j],
            };
            let u = controller.command(j, m.q, m.qd, &r);
            plant.command(j, u)?;
            let s = &mut out.joints[j];
            s.t.push(m.t);
            s.q_ref.push(r.q);
            s.qd_ref.push(r.qd);
            s.qdd_ref.push(r.qdd);
            s.q.push(m.q);
            s.qd.push(m.qd);
            s.u.push(u);
            last = (m.t, q, qd, qdd);
        }
        let measured = plant.supply_current();
        if measured.is_some() || options.robot.is_some() {
            let (t, q, qd, qdd) = last;
            out.current_t.push(t);
            out.current_measured.extend(measured);
            if let Some(robot) = options.robot {
                let tau = rnea(robot, &q, &qd, &qdd);
                out.current_predicted.push(motor_current(robot, &qd, &tau));
            }
        }
        if options.adapt_to_measured_period && out.joints[0].t.len() >= 2 {
            controller.gains = controller.gains.redesign(mean_period(&out.joints[0].t)?)?;
        }
    }
    out.gains = controller.gains;
    Ok(out)
}

/// The reference at `t`, or [`Error::Input`] if any value is not finite.
fn checked(reference: Reference<'_>, t: f64) -> Result<([f64; DOF], [f64; DOF], [f64; DOF])> {
    let r = reference(t);
    if r.0.iter().chain(&r.1).chain(&r.2).all(|v| v.is_finite()) {
        Ok(r)
    } else {
        Err(Error::Input(format!(
            "the reference is not finite at t = {t} s: {r:?}"
        )))
    }
}
