//! Validation by dense sampling: the largest ratio of every quantity to its limit.

use super::{current::current_of, dynamics::InverseDynamics, Limits, PlanError};
use crate::spline::Spline;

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

/// Samples `spline` at `rate_hz` (times `k / rate_hz` in `[0, T]`, plus `T`) and returns the
/// largest ratio to every limit. The current uses `|tau|` (the physical model: the supply
/// cannot take back current), whatever a problem's `abs_torque` option.
///
/// # Errors
/// [`PlanError::Option`] for a non-finite or non-positive rate, [`PlanError::JointCount`] if
/// the limits or the dynamics do not match the spline's joints.
pub fn dense_check<D: InverseDynamics + ?Sized>(
    spline: &Spline,
    limits: &Limits,
    rate_hz: f64,
    dynamics: &D,
) -> Result<DenseReport, PlanError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(PlanError::Option {
            name: "rate_hz",
            rule: "must be finite and > 0 Hz",
            value: rate_hz,
        });
    }
    let nj = spline.joints();
    for (what, got) in [("limits", limits.len()), ("dynamics", dynamics.joints())] {
        if got != nj {
            return Err(PlanError::JointCount {
                what,
                expected: nj,
                got,
            });
        }
    }
    let total = spline.duration();
    let count = (total * rate_hz).floor() as usize;
    let mut times: Vec<f64> = (0..=count).map(|k| k as f64 / rate_hz).collect();
    if times.last().is_some_and(|&t| t < total) {
        times.push(total);
    }
    let smp = spline.sample(&times);
    let mut report = DenseReport {
        velocity: vec![0.0; nj],
        acceleration: vec![0.0; nj],
        jerk: vec![0.0; nj],
        position: vec![0.0; nj],
        current: 0.0,
        max_current: f64::NEG_INFINITY,
        max_current_time: 0.0,
        samples: times.len(),
    };
    let mut state = [(); 4].map(|_| vec![0.0; nj]);
    let [q, qd, qdd, tau] = &mut state;
    for (r, &t) in times.iter().enumerate() {
        for j in 0..nj {
            let l = limits.joint(j);
            let (c, half) = (
                0.5 * (l.position_max + l.position_min),
                0.5 * (l.position_max - l.position_min),
            );
            let upd = |x: &mut f64, v: f64| *x = x.max(v);
            upd(
                &mut report.velocity[j],
                smp.velocity[(r, j)].abs() / l.velocity,
            );
            upd(
                &mut report.acceleration[j],
                smp.acceleration[(r, j)].abs() / l.acceleration,
            );
            upd(&mut report.jerk[j], smp.jerk[(r, j)].abs() / l.jerk);
            upd(
                &mut report.position[j],
                (smp.position[(r, j)] - c).abs() / half,
            );
        }
        for j in 0..nj {
            q[j] = smp.position[(r, j)];
            qd[j] = smp.velocity[(r, j)];
            qdd[j] = smp.acceleration[(r, j)];
        }
        dynamics.rnea(q, qd, qdd, tau);
        let i = current_of(limits, qd, tau, true);
        if i > report.max_current {
            report.max_current = i;
            report.max_current_time = t;
        }
    }
    report.current = report.max_current / limits.current();
    Ok(report)
}
