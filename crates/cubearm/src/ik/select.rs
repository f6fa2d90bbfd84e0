//! Joint limits, angle representations and the nearest solution.

use super::solve::{solve_branches, Unreachable};
use crate::error::{Error, Result};
use crate::kinematics::Frame;
use crate::model::{Robot, DOF};
use std::f64::consts::{PI, TAU};
use std::fmt;

/// The outcome of an IK call: how many solutions, or why there are none.
#[derive(Debug, Clone, PartialEq)]
pub enum IkStatus {
    /// This many solutions within the joint limits.
    Solved(usize),
    /// No joint angles reach the pose; the text says how far off it is.
    OutOfReach(String),
    /// Solutions exist, but every one is outside the joint limits; the text names the joints.
    OutsideLimits(String),
}

impl fmt::Display for IkStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IkStatus::Solved(n) => write!(f, "{n} solutions within the joint limits"),
            IkStatus::OutOfReach(s) => write!(f, "out of reach: {s}"),
            IkStatus::OutsideLimits(s) => write!(f, "outside joint limits: {s}"),
        }
    }
}

/// Tolerance on the joint limits, rad: a solution this close outside is clamped onto the limit.
const LIMIT_TOL: f64 = 1e-10;
/// Two solutions closer than this (max abs difference, rad) are the same.
const SAME: f64 = 1e-9;

/// Every solution within the joint limits for the flange pose `target`, written into `out`
/// (cleared first). Every angle representation `q + 2 pi k` that fits the limits is listed, so an
/// arm whose joint ranges exceed 2 pi can have more than 8.
///
/// # Arguments
/// * `target` - the flange pose in the base frame.
/// * `q_ref` - reference joint angles (rad): the free angle at singular poses.
/// * `out` - receives the solutions (rad).
///
/// # Returns
/// The [`IkStatus`]: the count, or why there is no solution.
pub fn ik_into(
    robot: &Robot,
    target: &Frame,
    q_ref: &[f64; DOF],
    out: &mut Vec<[f64; DOF]>,
) -> IkStatus {
    out.clear();
    let b = solve_branches(robot, target, q_ref);
    if b.len == 0 {
        return IkStatus::OutOfReach(match b.unreachable {
            Some(Unreachable::InsideShoulderOffset { distance, offset }) => format!(
                "the wrist centre is {distance:.4} m from the joint 1 axis, inside the shoulder offset of {offset:.4} m"
            ),
            Some(Unreachable::OutOfReach { distance, min, max }) => format!(
                "the wrist centre is {distance:.4} m from the shoulder, the arm reaches {min:.4} to {max:.4} m"
            ),
            None => "no branch reaches the pose".to_string(),
        });
    }
    let (lo, hi) = (robot.q_min(), robot.q_max());
    // worst limit excess per branch, to explain an empty result
    let mut worst: Option<(f64, usize, f64)> = None;
    for raw in &b.q[..b.len] {
        let before = out.len();
        representations(raw, &lo, &hi, out);
        if out.len() == before {
            for j in 0..DOF {
                let excess = distance_to_range(raw[j], lo[j], hi[j]);
                if excess > LIMIT_TOL && worst.is_none_or(|(e, _, _)| excess < e) {
                    worst = Some((excess, j, raw[j]));
                }
            }
        }
    }
    dedupe(out);
    if out.is_empty() {
        let (excess, j, v) = worst.unwrap_or((0.0, 0, 0.0));
        return IkStatus::OutsideLimits(format!(
            "{} solutions, none within the limits; the closest misses joint {} ({}) at {:.3} deg by {:.3} deg (limits {:.1} to {:.1} deg)",
            b.len,
            j + 1,
            robot.joints[j].name,
            v.to_degrees(),
            excess.to_degrees(),
            lo[j].to_degrees(),
            hi[j].to_degrees()
        ));
    }
    IkStatus::Solved(out.len())
}

/// How far an angle (any representation) is outside `[lo, hi]`, rad.
fn distance_to_range(v: f64, lo: f64, hi: f64) -> f64 {
    let mut best = f64::INFINITY;
    for k in -3..=3 {
        let x = v + 2.0 * PI * k as f64;
        let d = if x < lo {
            lo - x
        } else if x > hi {
            x - hi
        } else {
            0.0
        };
        best = best.min(d);
    }
    best
}

/// Pushes every combination of 2 pi shifts of `raw` that lies within the limits.
fn representations(raw: &[f64; DOF], lo: &[f64; DOF], hi: &[f64; DOF], out: &mut Vec<[f64; DOF]>) {
    // Common case first: one shift per joint (every range of the paper's arm is at most 2 pi
    // wide), without the option table; this runs for each of the up to 8 branches per call.
    let mut first = [0.0; DOF];
    let mut several = false;
    for j in 0..DOF {
        let (a, b) = (lo[j] - LIMIT_TOL, hi[j] + LIMIT_TOL);
        let x = raw[j] + TAU * first_shift(a, raw[j]) as f64;
        if x > b {
            return;
        }
        first[j] = clamp(x, lo[j], hi[j]);
        several |= x + TAU <= b;
    }
    if !several {
        out.push(first);
        return;
    }
    let mut options: [[f64; 4]; DOF] = [[0.0; 4]; DOF];
    let mut counts = [0usize; DOF];
    for j in 0..DOF {
        let b = hi[j] + LIMIT_TOL;
        let mut x = raw[j] + TAU * first_shift(lo[j] - LIMIT_TOL, raw[j]) as f64;
        while x <= b && counts[j] < 4 {
            options[j][counts[j]] = clamp(x, lo[j], hi[j]);
            counts[j] += 1;
            x += TAU;
        }
    }
    let mut idx = [0usize; DOF];
    loop {
        out.push(std::array::from_fn(|j| options[j][idx[j]]));
        let mut j = 0;
        while j < DOF {
            idx[j] += 1;
            if idx[j] < counts[j] {
                break;
            }
            idx[j] = 0;
            j += 1;
        }
        if j == DOF {
            return;
        }
    }
}

/// The smallest k with `v + 2 pi k >= a`: ceil by truncation (ceil and floor are library calls
/// on baseline x86-64).
#[inline]
fn first_shift(a: f64, v: f64) -> i64 {
    let t = (a - v) / TAU;
    let k = t as i64;
    if (k as f64) < t {
        k + 1
    } else {
        k
    }
}

/// `x` clamped onto `[lo, hi]` (finite inputs: no NaN handling needed).
#[inline]
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// Whether two solutions are the same; distinct branches differ already in q1 (shoulder), q3
/// (elbow) or q4 (wrist), so the early exit usually comes at the first or second joint.
#[inline]
fn same(a: &[f64; DOF], b: &[f64; DOF]) -> bool {
    for j in 0..DOF {
        if (a[j] - b[j]).abs() >= SAME {
            return false;
        }
    }
    true
}

fn dedupe(out: &mut Vec<[f64; DOF]>) {
    let mut i = 1;
    while i < out.len() {
        if out[..i].iter().any(|k| same(k, &out[i])) {
            out.swap_remove(i);
        } else {
            i += 1;
        }
    }
}

/// Every solution within the joint limits (see [`ik_into`]), with `q_ref = 0`.
///
/// # Example
/// ```
/// use cubearm::{kinematics::fk, ik::ik, Robot};
/// let r = Robot::powercube6();
/// let q = [0.3, -0.8, -1.1, 0.4, 0.9, -0.2];
/// let (sols, _) = ik(&r, &fk(&r, &q));
/// assert!(sols.iter().any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9)));
/// ```
pub fn ik(robot: &Robot, target: &Frame) -> (Vec<[f64; DOF]>, IkStatus) {
    let mut out = Vec::with_capacity(8);
    let status = ik_into(robot, target, &[0.0; DOF], &mut out);
    (out, status)
}

/// The valid solution closest to `q_ref` (the paper's rule), in the weighted distance
/// `sum_j w_j (q_j - q_ref_j)^2` (`weights = None`: all 1).
///
/// # Errors
/// [`Error::Ik`] with the reason when there is no valid solution; [`Error::Input`] for a
/// non-finite reference or negative weights.
pub fn ik_nearest(
    robot: &Robot,
    target: &Frame,
    q_ref: &[f64; DOF],
    weights: Option<&[f64; DOF]>,
) -> Result<[f64; DOF]> {
    crate::error::check_finite("q_ref", q_ref)?;
    let w = weights.copied().unwrap_or([1.0; DOF]);
    if let Some(j) = w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
        return Err(Error::Input(format!(
            "weights[{j}] must be finite and >= 0, got {}",
            w[j]
        )));
    }
    let mut sols = Vec::with_capacity(8);
    let status = ik_into(robot, target, q_ref, &mut sols);
    let cost = |s: &[f64; DOF]| {
        (0..DOF)
            .map(|j| w[j] * (s[j] - q_ref[j]).powi(2))
            .sum::<f64>()
    };
    sols.iter()
        .min_by(|a, b| cost(a).total_cmp(&cost(b)))
        .copied()
        .ok_or(Error::Ik(status))
}
