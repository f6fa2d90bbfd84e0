//! The dense check of a spline, as the planner reports it: per joint the largest ratios.
//!
//! The check itself is [`crate::trajectory::dense_check`] (with where every peak occurs); this
//! adapter keeps the planner's spline-based form for its callers.

use super::{dynamics::InverseDynamics, Limits, PlanError};
use crate::spline::Spline;
use crate::trajectory::{self, Trajectory};

/// Largest ratios to the limits found by [`dense_check`]; `<= 1` means within the limit.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseReport {
    /// Per joint `max |qd| / VC`.
    pub velocity: Vec<f64>,
    /// Per joint `max |qdd| / WC`.
    pub acceleration: Vec<f64>,
    /// Per joint `max |qddd| / JC`.
    pub jerk: Vec<f64>,
    /// Per joint `max |q - c| / r` with `c`, `r` the centre and half-width of
    /// `[PCmin, PCmax]` (<= 1 inside the range).
    pub position: Vec<f64>,
    /// `max I(t) / Ilim` with the full current, `|tau|` torque term.
    pub current: f64,
    /// The largest current, A.
    pub max_current: f64,
    /// When it occurs, s.
    pub max_current_time: f64,
    /// Number of samples taken.
    pub samples: usize,
}

/// [`trajectory::dense_check`] of the spline's trajectory at `rate_hz`, as ratios per joint.
///
/// # Errors
/// [`PlanError::Trajectory`] for a rate outside `[1, 100 000]` Hz or too many samples,
/// or joint counts of the limits or the dynamics that differ from the spline's.
pub fn dense_check<D: InverseDynamics + Sync + ?Sized>(
    spline: &Spline,
    limits: &Limits,
    rate_hz: f64,
    dynamics: &D,
) -> Result<DenseReport, PlanError> {
    let r = trajectory::dense_check(&Trajectory::from(spline), limits, dynamics, rate_hz)?;
    let ratios = |p: &[trajectory::Peak]| p.iter().map(|p| p.ratio).collect();
    Ok(DenseReport {
        velocity: ratios(&r.velocity),
        acceleration: ratios(&r.acceleration),
        jerk: ratios(&r.jerk),
        position: ratios(&r.position),
        current: r.current.ratio,
        max_current: r.current.value,
        max_current_time: r.current.time,
        samples: r.samples,
    })
}
