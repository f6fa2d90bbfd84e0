//! Joint limits, angle representations and the nearest solution; the IK entry points for a tool
//! pose in the world frame.

use super::{IkSolutions, IkStatus};
use crate::error::{Error, Result};
use crate::model::{check_len, with_dof, Frame, JointKind, JointVec, Model, MAX_DOF};
use crate::robot::Robot;
use arrayvec::ArrayVec;
use std::f64::consts::{PI, TAU};

/// Tolerance on the joint limits, rad: a solution this close outside is clamped onto the limit.
pub(crate) const LIMIT_TOL: f64 = 1e-10;
/// Two solutions closer than this (max abs difference, rad) are the same.
const SAME: f64 = 1e-9;

/// Position ranges of the joints as the limit filter reads them, built once per solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ranges<const N: usize> {
    /// Lower and upper limits (rad or m).
    lo: [f64; N],
    hi: [f64; N],
    /// Whether `2 pi` shifts apply (revolute joints with limits).
    shift: [bool; N],
    /// Whether some shifting joint's range is wider than a turn, so that one raw solution can
    /// have many representations (see [`Filter`]).
    wide: bool,
}

impl<const N: usize> Ranges<N> {
    /// No range at all (every value outside): a placeholder until [`Ranges::of`] fills it.
    pub(crate) fn empty() -> Self {
        Ranges {
            lo: [f64::INFINITY; N],
            hi: [f64::NEG_INFINITY; N],
            shift: [false; N],
            wide: false,
        }
    }

    /// The ranges of `model`'s first `N` joints (all of them for an `N`-joint arm).
    pub(crate) fn of(model: &Model) -> Self {
        let mut r = Ranges {
            lo: [0.0; N],
            hi: [0.0; N],
            shift: [false; N],
            wide: false,
        };
        for (j, joint) in model.joints[..N].iter().enumerate() {
            (r.lo[j], r.hi[j]) = (joint.limits.q_min, joint.limits.q_max);
            r.shift[j] = joint.kind == JointKind::Revolute && !joint.limits.is_continuous();
            r.wide |= r.shift[j] && r.hi[j] - r.lo[j] > TAU + 4.0 * LIMIT_TOL;
        }
        r
    }
}

/// The limit filter over one call's raw solutions: every representation `q + 2 pi k` of each
/// revolute joint that fits its limits (so an arm whose ranges exceed 2 pi can have more
/// solutions than branches; a continuous joint keeps its raw angle), duplicates dropped, and for
/// an empty result the joint that the closest raw solution misses. The shared last step of every
/// IK class; const-generic over the joint count (6 for the closed forms: a runtime-bound loop
/// here was a fifth of an OPW call).
///
/// Duplicates: with every range at most a turn wide a raw solution has one representation (two
/// at a limit of a [-pi, pi] range), and the few listed solutions are compared pairwise at the
/// end. Where a range is wider, raw solutions of a batch equal modulo 2 pi (a singular pose's
/// coinciding branches) count once before the listing instead, and the representations of
/// distinct ones are distinct, so the listed solutions need no pairwise comparison (a UR5 with
/// +-2 pi limits lists ~226 solutions per pose: comparing those pairwise took 68 us, merging the
/// 8 raw ones first 1.8 us; on the paper's arm the merge would cost 7% of an OPW call).
pub(crate) struct Filter<'r, const N: usize> {
    ranges: &'r Ranges<N>,
    /// Distinct raw solutions seen (the message counts them).
    count: usize,
    /// Calls of [`Filter::add_all`]: raw solutions are merged within one call only, so after
    /// several the results are compared pairwise.
    batches: usize,
    /// The first raw solutions without a representation, to name the limit they miss should
    /// none fit (measured only then: the distances cost a sixth of an OPW call).
    failed: ArrayVec<[f64; N], 16>,
}

/// Raw solutions [`filter_into`] merges in one batch (the numerical solver gives at most 32).
const MAX_RAW: usize = 32;

impl<'r, const N: usize> Filter<'r, N> {
    /// A filter over `ranges` whose results go to `out` (emptied first).
    pub(crate) fn new(ranges: &'r Ranges<N>, out: &mut IkSolutions) -> Self {
        out.clear();
        Filter {
            ranges,
            count: 0,
            batches: 0,
            failed: ArrayVec::new(),
        }
    }

    /// Adds the representations within the limits of each raw solution to `out`, but of none
    /// equal (modulo 2 pi) to one before it in `raw`. Revolute joints with limits are expected
    /// within a turn or so of (-pi, pi] (what the solvers return); farther ones are still
    /// compared modulo 2 pi, only slower.
    #[inline(always)]
    pub(crate) fn add_all(&mut self, raw: &[[f64; N]], out: &mut IkSolutions) {
        self.batches += 1;
        let wide = self.ranges.wide;
        for (i, q) in raw.iter().enumerate() {
            if wide && raw[..i].iter().any(|p| same_turn(p, q, &self.ranges.shift)) {
                continue;
            }
            self.count += 1;
            let before = out.len();
            representations(q, self.ranges, out);
            if out.len() == before {
                let _ = self.failed.try_push(*q);
            }
        }
    }

    /// Drops duplicates and says how many solutions are left, or why there is none.
    ///
    /// # Returns
    /// [`IkStatus::Solved`] with the count, or [`IkStatus::OutsideLimits`] naming the joint that
    /// the closest raw solution misses.
    pub(crate) fn finish(self, model: &Model, out: &mut IkSolutions) -> IkStatus {
        if !self.ranges.wide || self.batches > 1 {
            dedupe::<N>(out);
        }
        if !out.is_empty() {
            return IkStatus::Solved(out.len());
        }
        let r = self.ranges;
        // the smallest limit excess of a raw solution: (excess, joint, value)
        let mut worst: Option<(f64, usize, f64)> = None;
        for q in &self.failed {
            for (j, &v) in q.iter().enumerate() {
                let excess = distance_to_range(v, r.lo[j], r.hi[j], r.shift[j]);
                if excess > LIMIT_TOL && worst.is_none_or(|(e, _, _)| excess < e) {
                    worst = Some((excess, j, v));
                }
            }
        }
        let (excess, j, v) = worst.unwrap_or((0.0, 0, 0.0));
        let joint = &model.joints[j];
        let (k, unit) = match joint.kind {
            JointKind::Revolute => (180.0 / PI, "deg"),
            JointKind::Prismatic => (1.0, "m"),
        };
        IkStatus::OutsideLimits(format!(
            "{} solutions, none within the limits; the closest misses joint {} ({}) at {:.3} {unit} by {:.3} {unit} (limits {:.1} to {:.1} {unit})",
            self.count,
            j + 1,
            joint.name,
            v * k,
            excess * k,
            r.lo[j] * k,
            r.hi[j] * k
        ))
    }
}

/// [`Filter`] for raw solutions of any arm given as slices of its dof (for solvers whose joint
/// count is not known at compile time): the ranges are built for the call.
///
/// # Panics
/// If a raw solution does not have the model's dof.
pub(crate) fn filter_into<'a>(
    model: &Model,
    raw: impl Iterator<Item = &'a [f64]>,
    out: &mut IkSolutions,
) -> IkStatus {
    with_dof!(model.dof(), N => {
        let ranges = Ranges::<N>::of(model);
        let mut f = Filter::new(&ranges, out);
        let mut batch = [[0.0; N]; MAX_RAW];
        let mut n = 0;
        for q in raw {
            batch[n] = q.try_into().expect("a raw solution of the model's dof");
            n += 1;
            if n == MAX_RAW {
                f.add_all(&batch, out);
                n = 0;
            }
        }
        if n > 0 || f.batches == 0 {
            f.add_all(&batch[..n], out);
        }
        f.finish(model, out)
    })
}

/// How far a joint value (any representation of a revolute one when `shift`) is outside
/// `[lo, hi]`.
pub(crate) fn distance_to_range(v: f64, lo: f64, hi: f64, shift: bool) -> f64 {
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

/// Pushes every combination of 2 pi shifts of `raw` that lies within the limits (joints without
/// `shift` are kept as they are if within their limits).
#[inline(always)]
fn representations<const N: usize>(raw: &[f64; N], r: &Ranges<N>, out: &mut IkSolutions) {
    let (lo, hi, shift) = (&r.lo, &r.hi, &r.shift);
    // Common case first: one shift per joint (every range of the paper's arm is at most 2 pi
    // wide), without the option table; this runs for each of the up to 8 branches per call.
    let mut first = [0.0; N];
    let mut several = false;
    for j in 0..N {
        let (a, b) = (lo[j] - LIMIT_TOL, hi[j] + LIMIT_TOL);
        let x = if shift[j] {
            lowest_at_or_above(a, raw[j])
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
        out.push_fixed(&first);
        return;
    }
    let mut options = [[0.0; 4]; N];
    let mut counts = [1usize; N];
    for j in 0..N {
        options[j][0] = first[j];
        if !shift[j] {
            continue;
        }
        let b = hi[j] + LIMIT_TOL;
        let mut x = lowest_at_or_above(lo[j] - LIMIT_TOL, raw[j]) + TAU;
        while x <= b && counts[j] < 4 {
            options[j][counts[j]] = clamp(x, lo[j], hi[j]);
            counts[j] += 1;
            x += TAU;
        }
    }
    let mut idx = [0usize; N];
    let mut q = [0.0; N];
    loop {
        for j in 0..N {
            q[j] = options[j][idx[j]];
        }
        out.push_fixed(&q);
        let mut j = 0;
        while j < N {
            idx[j] += 1;
            if idx[j] < counts[j] {
                break;
            }
            idx[j] = 0;
            j += 1;
        }
        if j == N {
            return;
        }
    }
}

/// The smallest `v + 2 pi k >= a` (k an integer). Solvers return angles in (-pi, pi] and limits
/// are within 4 pi, so one or two steps of 2 pi find it without the division (and ceil) of the
/// closed form, which had been a fifth of the filter's time; far values take the closed form.
#[inline]
fn lowest_at_or_above(a: f64, v: f64) -> f64 {
    if (v - a).abs() > 4.0 * TAU {
        let t = ((a - v) / TAU).ceil();
        return v + TAU * t;
    }
    let mut x = v;
    while x < a {
        x += TAU;
    }
    while x - TAU >= a {
        x -= TAU;
    }
    x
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
fn same<const N: usize>(a: &[f64], b: &[f64]) -> bool {
    let (a, b) = (&a[..N], &b[..N]);
    for j in 0..N {
        if (a[j] - b[j]).abs() >= SAME {
            return false;
        }
    }
    true
}

/// Whether two raw solutions are the same, modulo 2 pi in the joints that `shift` (a difference
/// near 0 or near 2 pi for values within (-pi, pi]); distinct branches differ already in q1
/// (shoulder), q3 (elbow) or q4 (wrist), so the early exit usually comes at the first or
/// second joint.
#[inline(always)]
fn same_turn<const N: usize>(a: &[f64; N], b: &[f64; N], shift: &[bool; N]) -> bool {
    for j in 0..N {
        let d = (a[j] - b[j]).abs();
        if d < SAME {
            continue;
        }
        if shift[j] && d > PI {
            // the distance to the nearest whole turn (one step for values within (-pi, pi])
            let mut e = d;
            while e > PI {
                e -= TAU;
            }
            if e.abs() < SAME {
                continue;
            }
        }
        return false;
    }
    true
}

fn dedupe<const N: usize>(out: &mut IkSolutions) {
    let mut i = 1;
    while i < out.len() {
        let rows = out.as_flat();
        let qi = &rows[i * N..(i + 1) * N];
        if (0..i).any(|k| same::<N>(&rows[k * N..(k + 1) * N], qi)) {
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
/// For an arm of the numerical class it is the solution the search reaches from `q_ref` (in
/// practice the nearest when `q_ref` is near, e.g. the previous point of a path; the weights
/// are then not used), else the one from the first start that converges (see
/// [`super::numerical::nearest_into`]).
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
    if let super::IkSolver::Numerical(opts) = robot.ik_solver() {
        // the solution reached from q_ref (the previous point of a path: the nearest), else
        // from the first start that converges; a redundant arm has a continuum of solutions,
        // so listing a few and picking among them would cost 8 searches for no better answer
        let flange = flange_target(robot, target);
        let mut q: JointVec = q_ref.iter().copied().collect();
        super::numerical::nearest_into(robot.model(), &flange, q_ref, opts, &mut q)?;
        return Ok(q);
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
