//! Joint limits, angle representations and the nearest solution; the IK entry points for a tool
//! pose in the world frame.

use super::{IkSolutions, IkStatus};
use crate::error::{Error, Result};
use crate::model::{check_len, Frame, JointKind, JointVec, Model, MAX_DOF};
use crate::robot::Robot;
use std::f64::consts::{PI, TAU};

/// Tolerance on the joint limits, rad: a solution this close outside is clamped onto the limit.
const LIMIT_TOL: f64 = 1e-10;
/// Two solutions closer than this (max abs difference, rad) are the same.
const SAME: f64 = 1e-9;

/// The raw solutions of a solver (any joint values of revolute joints, before the limits)
/// filtered into `out`: every representation `q + 2 pi k` of each revolute joint that fits its
/// limits (so an arm whose ranges exceed 2 pi can have more solutions than branches; a
/// continuous joint keeps its raw angle), duplicates dropped. The shared last step of every IK
/// class.
///
/// # Returns
/// [`IkStatus::Solved`] with the count, or [`IkStatus::OutsideLimits`] naming the joint that
/// the closest raw solution misses.
pub(crate) fn filter_into<'a>(
    model: &Model,
    raw: impl Iterator<Item = &'a [f64]>,
    out: &mut IkSolutions,
) -> IkStatus {
    let n = model.dof();
    let mut lo = [0.0; MAX_DOF];
    let mut hi = [0.0; MAX_DOF];
    let mut shifts = [false; MAX_DOF];
    for (j, joint) in model.joints.iter().enumerate() {
        (lo[j], hi[j]) = (joint.limits.q_min, joint.limits.q_max);
        shifts[j] = joint.kind == JointKind::Revolute && !joint.limits.is_continuous();
    }
    let (lo, hi, shifts) = (&lo[..n], &hi[..n], &shifts[..n]);
    // worst limit excess per branch, to explain an empty result
    let mut worst: Option<(f64, usize, f64)> = None;
    let mut count = 0;
    for q in raw {
        count += 1;
        let before = out.len();
        representations(q, lo, hi, shifts, out);
        if out.len() == before {
            for j in 0..n {
                let excess = distance_to_range(q[j], lo[j], hi[j], shifts[j]);
                if excess > LIMIT_TOL && worst.is_none_or(|(e, _, _)| excess < e) {
                    worst = Some((excess, j, q[j]));
                }
            }
        }
    }
    dedupe(out);
    if out.is_empty() {
        let (excess, j, v) = worst.unwrap_or((0.0, 0, 0.0));
        let joint = &model.joints[j];
        let (k, unit) = match joint.kind {
            JointKind::Revolute => (180.0 / PI, "deg"),
            JointKind::Prismatic => (1.0, "m"),
        };
        return IkStatus::OutsideLimits(format!(
            "{count} solutions, none within the limits; the closest misses joint {} ({}) at {:.3} {unit} by {:.3} {unit} (limits {:.1} to {:.1} {unit})",
            j + 1,
            joint.name,
            v * k,
            excess * k,
            lo[j] * k,
            hi[j] * k
        ));
    }
    IkStatus::Solved(out.len())
}

/// How far a joint value (any representation of a revolute one when `shift`) is outside
/// `[lo, hi]`.
fn distance_to_range(v: f64, lo: f64, hi: f64, shift: bool) -> f64 {
    let mut best = f64::INFINITY;
    let ks = if shift { -3..=3 } else { 0..=0 };
    for k in ks {
        let x = v + TAU * k as f64;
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

/// Pushes every combination of 2 pi shifts of `raw` that lies within the limits (joints with
/// `shift` false are kept as they are if within their limits).
fn representations(raw: &[f64], lo: &[f64], hi: &[f64], shift: &[bool], out: &mut IkSolutions) {
    let n = raw.len();
    // Common case first: one shift per joint (every range of the paper's arm is at most 2 pi
    // wide), without the option table; this runs for each of the up to 8 branches per call.
    let mut first = [0.0; MAX_DOF];
    let mut several = false;
    for j in 0..n {
        let (a, b) = (lo[j] - LIMIT_TOL, hi[j] + LIMIT_TOL);
        let x = if shift[j] {
            raw[j] + TAU * first_shift(a, raw[j]) as f64
        } else {
            raw[j]
        };
        if !(x >= a && x <= b) {
            return;
        }
        first[j] = clamp(x, lo[j], hi[j]);
        several |= shift[j] && x + TAU <= b;
    }
    if !several {
        out.push(&first[..n]);
        return;
    }
    let mut options = [[0.0; 4]; MAX_DOF];
    let mut counts = [1usize; MAX_DOF];
    for j in 0..n {
        options[j][0] = first[j];
        if !shift[j] {
            continue;
        }
        let b = hi[j] + LIMIT_TOL;
        let mut x = raw[j] + TAU * (first_shift(lo[j] - LIMIT_TOL, raw[j]) + 1) as f64;
        while x <= b && counts[j] < 4 {
            options[j][counts[j]] = clamp(x, lo[j], hi[j]);
            counts[j] += 1;
            x += TAU;
        }
    }
    let mut idx = [0usize; MAX_DOF];
    let mut q = [0.0; MAX_DOF];
    loop {
        for j in 0..n {
            q[j] = options[j][idx[j]];
        }
        out.push(&q[..n]);
        let mut j = 0;
        while j < n {
            idx[j] += 1;
            if idx[j] < counts[j] {
                break;
            }
            idx[j] = 0;
            j += 1;
        }
        if j == n {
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
fn same(a: &[f64], b: &[f64]) -> bool {
    for j in 0..a.len() {
        if (a[j] - b[j]).abs() >= SAME {
            return false;
        }
    }
    true
}

fn dedupe(out: &mut IkSolutions) {
    let mut i = 1;
    while i < out.len() {
        if (0..i).any(|k| same(out.get(k), out.get(i))) {
            out.swap_remove(i);
        } else {
            i += 1;
        }
    }
}

/// The flange pose in the base frame for the tool pose `target` in the world:
/// `base^-1 * target * tool^-1`.
pub fn flange_target(model: &Model, target: &Frame) -> Frame {
    let mut f = *target;
    if !model.base.is_identity() {
        f = model.base.inverse().compose(&f);
    }
    if !model.tool.is_identity() {
        f = f.compose(&model.tool.inverse());
    }
    f
}

/// Every solution within the joint limits for the tool pose `target` in the world frame,
/// written into `out` (reset first). Every angle representation `q + 2 pi k` that fits the
/// limits is listed, so an arm whose joint ranges exceed 2 pi can have more than 8.
///
/// # Arguments
/// * `robot` - the arm; its [`crate::ik::IkSolver`] does the work.
/// * `target` - the tool pose in the world frame.
/// * `q_ref` - reference joint values (rad, the robot's dof): the free angle at singular poses.
/// * `out` - receives the solutions (rad).
///
/// # Returns
/// The [`IkStatus`]: the count, or why there is no solution.
///
/// # Panics
/// If `q_ref` does not have the robot's dof.
pub fn ik_into(robot: &Robot, target: &Frame, q_ref: &[f64], out: &mut IkSolutions) -> IkStatus {
    check_len("ik: q_ref", robot.dof(), q_ref.len());
    let flange = flange_target(robot, target);
    robot.ik_solver().solve_into(robot, &flange, q_ref, out)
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
pub fn ik(robot: &Robot, target: &Frame) -> (IkSolutions, IkStatus) {
    let mut out = IkSolutions::with_capacity(robot.dof(), 8);
    let status = ik_into(robot, target, &[0.0; MAX_DOF][..robot.dof()], &mut out);
    (out, status)
}

/// The valid solution closest to `q_ref` (the paper's rule), in the weighted distance
/// `sum_j w_j (q_j - q_ref_j)^2` (`weights = None`: all 1). A continuous joint's angle is
/// returned in the representation nearest its reference.
///
/// # Errors
/// [`Error::Ik`] with the reason when there is no valid solution; [`Error::Input`] for a
/// non-finite reference, negative weights, or a `q_ref` or `weights` of the wrong length.
pub fn ik_nearest(
    robot: &Robot,
    target: &Frame,
    q_ref: &[f64],
    weights: Option<&[f64]>,
) -> Result<JointVec> {
    let n = robot.dof();
    if q_ref.len() != n {
        return Err(Error::Input(format!(
            "q_ref: expected {n} joint values, got {}",
            q_ref.len()
        )));
    }
    crate::error::check_finite("q_ref", q_ref)?;
    let mut w = [1.0; MAX_DOF];
    if let Some(given) = weights {
        if given.len() != n {
            return Err(Error::Input(format!(
                "weights: expected {n} values, got {}",
                given.len()
            )));
        }
        if let Some(j) = given.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(Error::Input(format!(
                "weights[{j}] must be finite and >= 0, got {}",
                given[j]
            )));
        }
        w[..n].copy_from_slice(given);
    }
    let mut sols = IkSolutions::with_capacity(n, 8);
    let status = ik_into(robot, target, q_ref, &mut sols);
    let continuous: JointVec = robot
        .joints
        .iter()
        .map(|j| if j.limits.is_continuous() { 1.0 } else { 0.0 })
        .collect();
    let near = |s: &[f64]| -> JointVec {
        (0..n)
            .map(|j| {
                if continuous[j] == 1.0 {
                    // the representation nearest the reference
                    s[j] + TAU * ((q_ref[j] - s[j]) / TAU).round()
                } else {
                    s[j]
                }
            })
            .collect()
    };
    let cost = |s: &[f64]| {
        (0..n)
            .map(|j| w[j] * (s[j] - q_ref[j]).powi(2))
            .sum::<f64>()
    };
    sols.iter()
        .map(near)
        .min_by(|a, b| cost(a).total_cmp(&cost(b)))
        .ok_or(Error::Ik(status))
}
