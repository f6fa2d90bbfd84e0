//! The closed loop (paper IV): cycle after cycle, each module in bus order is read, its reference is
//! evaluated at the reading's time stamp, and its acceleration command is sent at once.

use super::{mean_period, Controller, Gains, JointReference, Saturation};
use crate::dynamics::rnea;
use crate::error::{Error, Result};
use crate::model::{Motor, MAX_DOF};
use crate::plant::{module_current, Plant};
use crate::Robot;

/// A joint-space reference: at time `t` (s) it writes the positions (rad or m), velocities and
/// accelerations of every joint into its three slices (the plant's dof each).
pub type Reference<'a> = &'a dyn Fn(f64, &mut [f64], &mut [f64], &mut [f64]);

/// How [`run`] starts and what it adds to the bare loop.
#[derive(Debug, Clone)]
pub struct RunOptions<'a> {
    /// Put the plant at rest at the reference's start plus `initial_offset` first (true), or start
    /// from wherever it is (false, e.g. a real arm).
    pub place: bool,
    /// Added to the reference's start position when placing, rad (Fig. 3: -90 deg on joint 2);
    /// empty for none, else one value per joint.
    pub initial_offset: Vec<f64>,
    /// Limits on `u`, if any.
    pub saturation: Option<Saturation>,
    /// The robot whose motor model predicts the current from the reference; `None`: no
    /// prediction. Its joints must all have a motor model.
    pub robot: Option<&'a Robot>,
    /// Redesign the gains every cycle for the mean period measured so far (joint 1's stamps).
    pub adapt_to_measured_period: bool,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        RunOptions {
            place: true,
            initial_offset: Vec::new(),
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
    pub joints: Vec<JointSamples>,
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
    pub fn max_errors_after(&self, t0: f64) -> (Vec<f64>, Vec<f64>) {
        let max_after = |j: usize, e: Vec<f64>| {
            e.iter()
                .zip(&self.joints[j].t)
                .filter(|(_, &t)| t >= t0)
                .fold(0.0f64, |m, (e, _)| m.max(e.abs()))
        };
        let n = self.joints.len();
        (
            (0..n)
                .map(|j| max_after(j, self.position_error(j)))
                .collect(),
            (0..n)
                .map(|j| max_after(j, self.velocity_error(j)))
                .collect(),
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
/// commands joints 1 to n in turn with `u = -Kd e + qdd_ref`, the reference taken at the
/// reading's own time stamp; after each cycle it samples the supply current.
///
/// # Errors
/// [`Error::Input`] for a bad `t_end`, an `initial_offset` or saturation of another length than
/// the plant's joints, a robot of another dof, or a reference that is not finite;
/// [`Error::Model`] when the prediction's robot lacks a motor model; whatever the plant returns.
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
    let n = plant.dof();
    let wrong = |what: &str, got: usize| {
        Err(Error::Input(format!(
            "{what}: expected {n} joint values (the plant's joints), got {got}"
        )))
    };
    if !options.initial_offset.is_empty() && options.initial_offset.len() != n {
        return wrong("initial_offset", options.initial_offset.len());
    }
    if let Some(s) = &options.saturation {
        if s.max_acceleration.len() != n || s.max_velocity.len() != n {
            return wrong(
                "saturation",
                s.max_acceleration.len().min(s.max_velocity.len()),
            );
        }
    }
    let motors: Option<(&Robot, Vec<&Motor>)> = match options.robot {
        None => None,
        Some(r) if r.dof() != n => return wrong("robot", r.dof()),
        Some(r) => Some((r, r.motors()?)),
    };
    let mut controller = Controller {
        gains,
        saturation: options.saturation.clone(),
    };
    let (mut q, mut qd, mut qdd) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
    if options.place {
        checked(reference, 0.0, &mut q[..n], &mut qd[..n], &mut qdd[..n])?;
        let mut start = q;
        for (s, o) in start.iter_mut().zip(&options.initial_offset) {
            *s += o;
        }
        plant.place(&start[..n])?;
    }
    let mut out = Run {
        joints: vec![JointSamples::default(); n],
        current_t: Vec::new(),
        current_measured: Vec::new(),
        current_predicted: Vec::new(),
        gains,
    };
    'cycles: loop {
        let mut last_t = 0.0;
        for j in 0..n {
            let m = plant.measure(j)?;
            if m.t > t_end {
                break 'cycles;
            }
            checked(reference, m.t, &mut q[..n], &mut qd[..n], &mut qdd[..n])?;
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
            last_t = m.t;
        }
        let measured = plant.supply_current();
        if measured.is_some() || motors.is_some() {
            // q, qd, qdd still hold the reference at the cycle's last reading
            out.current_t.push(last_t);
            out.current_measured.extend(measured);
            if let Some((robot, motors)) = &motors {
                let tau = rnea(robot, &q[..n], &qd[..n], &qdd[..n]);
                let i: f64 = (0..n)
                    .map(|j| module_current(motors[j], qd[j], tau[j]))
                    .sum();
                out.current_predicted.push(i);
            }
        }
        if options.adapt_to_measured_period && out.joints[0].t.len() >= 2 {
            controller.gains = controller.gains.redesign(mean_period(&out.joints[0].t)?)?;
        }
    }
    out.gains = controller.gains;
    Ok(out)
}

/// The reference at `t` into `q`, `qd`, `qdd`, or [`Error::Input`] if any value is not finite.
fn checked(
    reference: Reference<'_>,
    t: f64,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) -> Result<()> {
    reference(t, q, qd, qdd);
    if q.iter()
        .chain(qd.iter())
        .chain(qdd.iter())
        .all(|v| v.is_finite())
    {
        Ok(())
    } else {
        Err(Error::Input(format!(
            "the reference is not finite at t = {t} s: q {q:?}, qd {qd:?}, qdd {qdd:?}"
        )))
    }
}
