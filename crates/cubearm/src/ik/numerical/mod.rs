//! Numerical IK for any serial chain, redundant ones included: Levenberg-Marquardt on the 6-D
//! pose error within the joint limits, restarted from deterministic quasi-random seeds.
//!
//! The solver sees the arm through [`Chain`] (FK of the tool frame with the geometric
//! Jacobian, limits, joint kinds), so it works for any number of joints up to
//! [`MAX_DOF`]. A solution reproduces the target within
//! [`NumericalOptions::position_tolerance`] (1e-10 m by default) and
//! [`NumericalOptions::orientation_tolerance`] (1e-10 rad) and lies within the limits.
//!
//! Seed 0 is `q_ref` (clamped into the limits), seeds 1, 2, ... a low-discrepancy sequence
//! over the joint box, the same for every call: results are reproducible. [`solve_into`]
//! collects distinct solutions (joint distance above [`NumericalOptions::distinct`]) until it
//! has [`NumericalOptions::solutions`] or runs out of seeds, nearest to `q_ref` first (one
//! representation each: revolute joints with limits wrapped to (-pi, pi] where that fits,
//! continuous ones in the turn nearest `q_ref`; [`crate::ik::ik_into`] then lists every 2 pi
//! representation within the limits). [`nearest_into`] returns the
//! solution reached from `q_ref` (in practice the nearest when `q_ref` is near, e.g. the
//! previous point of a path), else the one from the first seed that converges.
//!
//! Why there is no solution ([`IkStatus`]): `OutOfReach` when the target is beyond the chain's
//! reach bound ([`Chain::reach`]); `OutsideLimits` when no seed converged within the limits but
//! one did without them; `NotConverged` otherwise, with the smallest residual reached.

mod lm;
mod model_chain;
mod seeds;

use super::opw::wrap;
use super::select::{distance_to_range, LIMIT_TOL};
use super::{IkSolutions, IkStatus};
use crate::error::{Error, Result};
use crate::model::{Frame, MAX_DOF};
use lm::{Descent, Scratch};
use nalgebra::{Vector3, Vector6};
use seeds::Seeds;
use std::f64::consts::TAU;

/// What the numerical solver needs of an arm.
///
/// Joint values are rad for revolute joints, m for prismatic ones; poses are in the world
/// frame, of the tool frame (the frame the IK target is given for).
pub trait Chain {
    /// Number of joints (1 to [`MAX_DOF`]).
    fn dof(&self) -> usize;
    /// The position limits of joint `j` (0-based), rad or m: `(-inf, inf)` for a continuous
    /// joint.
    fn limits(&self, j: usize) -> (f64, f64);
    /// Whether joint `j` (0-based) is revolute: its value repeats every 2 pi.
    fn periodic(&self, j: usize) -> bool;
    /// The tool pose at `q` (`dof` values), with the geometric Jacobian written into `jac`
    /// (`dof` columns: linear velocity of the tool origin in m/s, then angular velocity in
    /// rad/s, both in world axes, per unit joint velocity).
    fn pose_jacobian(&self, q: &[f64], jac: &mut [Vector6<f64>]) -> Frame;
    /// A point fixed in the world and an upper bound (m) on the distance from it to the tool
    /// origin over every configuration, if known: targets beyond it are out of reach at once.
    fn reach(&self) -> Option<(Vector3<f64>, f64)> {
        None
    }
    /// How messages name joint `j` (0-based), e.g. `"4 (elbow)"`.
    fn label(&self, j: usize) -> String {
        (j + 1).to_string()
    }
}

/// Settings of the numerical solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NumericalOptions {
    /// Most starts per call, `q_ref` included.
    pub seeds: usize,
    /// [`solve_into`] stops after this many distinct solutions (at most 32).
    pub solutions: usize,
    /// Most Levenberg-Marquardt steps per start.
    pub steps: usize,
    /// Largest distance of the tool origin from the target at a solution, m.
    pub position_tolerance: f64,
    /// Largest rotation angle between the tool frame and the target at a solution, rad.
    pub orientation_tolerance: f64,
    /// Two solutions whose joints all differ by less than this (rad, modulo 2 pi; m for a
    /// prismatic joint) are the same. A redundant arm has a continuum of solutions: this sets
    /// how far apart the listed ones are at least.
    pub distinct: f64,
    /// Length that weighs rotation against position in the descent, m/rad (it changes the
    /// path, not the solutions). `None`: the chain's reach bound / 2, else 0.5 m.
    pub rotation_scale: Option<f64>,
}

impl Default for NumericalOptions {
    fn default() -> Self {
        NumericalOptions {
            seeds: 64,
            solutions: 8,
            steps: 100,
            position_tolerance: 1e-10,
            orientation_tolerance: 1e-10,
            distinct: 1e-3,
            rotation_scale: None,
        }
    }
}

/// Most distinct solutions one call collects.
const MAX_FOUND: usize = 32;
/// Most starts without limits once every start within them failed.
const FREE_STARTS: usize = 8;
/// The closest start is polished further if within this (m and rad) of the pose, ...
const POLISH_NEAR: f64 = 1e-3;
/// ... for this many times the steps of a start.
const POLISH_STEPS: usize = 10;

impl NumericalOptions {
    fn check(&self) -> Result<()> {
        let bad = |name: &str, v: f64| {
            Err(Error::Input(format!(
                "numerical IK option {name} must be finite and > 0, got {v}"
            )))
        };
        if self.seeds == 0 || self.steps == 0 || self.solutions == 0 {
            return Err(Error::Input(format!(
                "numerical IK options seeds, steps and solutions must be >= 1, got {}, {}, {}",
                self.seeds, self.steps, self.solutions
            )));
        }
        for (name, v) in [
            ("position_tolerance", self.position_tolerance),
            ("orientation_tolerance", self.orientation_tolerance),
            ("distinct", self.distinct),
            ("rotation_scale", self.rotation_scale.unwrap_or(1.0)),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v);
            }
        }
        Ok(())
    }
}

/// Why a call failed before any descent, or the searches' best.
struct Search<'a, C: Chain + ?Sized> {
    chain: &'a C,
    target: &'a Frame,
    q_ref: &'a [f64],
    opts: &'a NumericalOptions,
    scale: f64,
    seeds: Seeds,
    scratch: Scratch,
    /// Smallest residual of any start (m, rad), for the message, and where it ended.
    best: (f64, f64),
    best_q: [f64; MAX_DOF],
    /// Which joints are revolute.
    periodic: [bool; MAX_DOF],
    /// The joint limits (the first `dof`), rad or m.
    lo: [f64; MAX_DOF],
    hi: [f64; MAX_DOF],
}

impl<'a, C: Chain + ?Sized> Search<'a, C> {
    fn new(
        chain: &'a C,
        target: &'a Frame,
        q_ref: &'a [f64],
        opts: &'a NumericalOptions,
    ) -> Result<Self> {
        let dof = chain.dof();
        if dof == 0 || dof > MAX_DOF {
            return Err(Error::Input(format!(
                "numerical IK takes 1 to {MAX_DOF} joints, got {dof}"
            )));
        }
        check_joints("q_ref", q_ref, dof)?;
        opts.check()?;
        if target
            .r
            .iter()
            .chain(target.p.iter())
            .any(|v| !v.is_finite())
        {
            return Err(Error::Input("pose must be finite".into()));
        }
        let scale = opts
            .rotation_scale
            .unwrap_or_else(|| chain.reach().map_or(0.5, |(_, r)| 0.5 * r).max(1e-3));
        let (mut lo, mut hi) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        for j in 0..dof {
            (lo[j], hi[j]) = chain.limits(j);
        }
        Ok(Search {
            chain,
            target,
            q_ref,
            opts,
            scale,
            seeds: Seeds::new(dof),
            scratch: Scratch::new(),
            best: (f64::INFINITY, f64::INFINITY),
            best_q: [0.0; MAX_DOF],
            periodic: std::array::from_fn(|j| j < dof && chain.periodic(j)),
            lo,
            hi,
        })
    }

    /// The joint limits, `dof` values each.
    fn limits(&self) -> ([f64; MAX_DOF], [f64; MAX_DOF], usize) {
        (self.lo, self.hi, self.chain.dof())
    }

    /// The out-of-reach message, if the target is beyond the reach bound.
    fn beyond_reach(&self) -> Option<IkStatus> {
        let (centre, radius) = self.chain.reach()?;
        let d = (self.target.p - centre).norm();
        (d > radius + self.opts.position_tolerance).then(|| {
            IkStatus::OutOfReach(format!(
                "the target is {d:.4} m from the arm's base point, the arm reaches at most {radius:.4} m"
            ))
        })
    }

    /// Start `k` within `[lo, hi]`, written into `q`.
    fn start(&self, k: usize, lo: &[f64], hi: &[f64], q: &mut [f64]) {
        if k == 0 {
            for j in 0..q.len() {
                q[j] = self.q_ref[j].clamp(lo[j], hi[j]);
            }
        } else {
            self.seeds.point(k, lo, hi, self.q_ref, q);
        }
    }

    /// Descends from start `k` (placed within the chain's limits) within `[lo, hi]`; true if
    /// it converged (the solution in `q`).
    fn descend(&mut self, k: usize, lo: &[f64], hi: &[f64], q: &mut [f64]) -> bool {
        let n = q.len();
        let (clo, chi) = (self.lo, self.hi);
        self.start(k, &clo[..n], &chi[..n], q);
        self.run(lo, hi, q, self.opts.steps, true)
    }

    /// One descent from `q` within `[lo, hi]`; true if it converged (the solution in `q`).
    fn run(&mut self, lo: &[f64], hi: &[f64], q: &mut [f64], steps: usize, abandon: bool) -> bool {
        let d = Descent {
            chain: self.chain,
            target: self.target,
            lo,
            hi,
            scale: self.scale,
            max_steps: steps,
            abandon,
            position_tolerance: self.opts.position_tolerance,
            rotation_tolerance: self.opts.orientation_tolerance,
        };
        let o = d.run(q, &mut self.scratch);
        if o.position + self.scale * o.rotation < self.best.0 + self.scale * self.best.1 {
            self.best = (o.position, o.rotation);
            self.best_q[..q.len()].copy_from_slice(q);
        }
        o.converged
    }

    /// When no start converged: the one that came closest, if within `POLISH_NEAR`, is taken
    /// up again for `POLISH_STEPS` times the steps without being abandoned. Near a singular
    /// configuration the last digits come only linearly (one singular value of the Jacobian
    /// ~1e-3 or less, the steps along it cut short by the arm's curvature), and the stall rule
    /// can take that for a local minimum.
    fn polish(&mut self, q: &mut [f64]) -> bool {
        let (p, r) = self.best;
        if !(p < POLISH_NEAR && r < POLISH_NEAR) {
            return false;
        }
        let dof = q.len();
        q.copy_from_slice(&self.best_q[..dof]);
        let steps = self.opts.steps.saturating_mul(POLISH_STEPS);
        let (lo, hi, _) = self.limits();
        self.run(&lo[..dof], &hi[..dof], q, steps, false)
    }

    /// When no start converged within the limits: a few starts without them. The limits can
    /// block the way to a solution within them (then it is returned, in `q`), or every solution
    /// these starts find is outside them (the status names the joint), or the descent cannot
    /// reach the pose at all.
    fn without_limits(&mut self, q: &mut [f64]) -> std::result::Result<(), IkStatus> {
        let dof = q.len();
        let (lo, hi, _) = self.limits();
        let (free_lo, free_hi) = ([f64::NEG_INFINITY; MAX_DOF], [f64::INFINITY; MAX_DOF]);
        let mut miss: Option<(f64, usize, f64)> = None;
        for k in 0..self.opts.seeds.min(FREE_STARTS) {
            if !self.descend(k, &free_lo[..dof], &free_hi[..dof], q) {
                continue;
            }
            let mut worst = (0.0, 0, 0.0);
            for j in 0..dof {
                let p = self.periodic[j] && (hi[j] - lo[j]).is_finite();
                let v = if p { wrap(q[j]) } else { q[j] };
                let e = distance_to_range(v, lo[j], hi[j], p);
                if e > worst.0 {
                    worst = (e, j, v);
                }
            }
            if worst.0 <= LIMIT_TOL && fit_turns(q, &lo, &hi, &self.periodic, self.q_ref) {
                // within the limits after 2 pi shifts (now in q, nearest q_ref)
                return Ok(());
            }
            if miss.is_none_or(|m| worst.0 < m.0) {
                miss = Some(worst);
            }
        }
        let (best_p, best_r) = self.best;
        let Some((e, j, v)) = miss else {
            return Err(IkStatus::NotConverged(format!(
                "no start of {} reached the pose; the closest came to {best_p:.3e} m and {best_r:.3e} rad of it (tolerances {:.0e} m, {:.0e} rad)",
                self.opts.seeds, self.opts.position_tolerance, self.opts.orientation_tolerance
            )));
        };
        let (unit, f) = if self.periodic[j] {
            ("deg", 180.0 / std::f64::consts::PI)
        } else {
            ("m", 1.0)
        };
        Err(IkStatus::OutsideLimits(format!(
            "no start of {} converged within the limits; without them one does, with joint {} at {:.3} {unit}, {:.3} {unit} outside (limits {:.3} to {:.3} {unit})",
            self.opts.seeds,
            self.chain.label(j),
            v * f,
            e * f,
            lo[j] * f,
            hi[j] * f
        )))
    }
}

/// Moves each revolute joint of `q` by whole turns into its limits, to the turn nearest
/// `q_ref` (a continuous joint: the turn nearest `q_ref`), clamping onto a limit within
/// [`LIMIT_TOL`]; false if some joint has no turn within its limits.
fn fit_turns(q: &mut [f64], lo: &[f64], hi: &[f64], periodic: &[bool], q_ref: &[f64]) -> bool {
    for j in 0..q.len() {
        let (a, b) = (lo[j] - LIMIT_TOL, hi[j] + LIMIT_TOL);
        if periodic[j] {
            // the turn nearest q_ref, then the nearest one inside if that is outside
            let mut x = q[j] + TAU * ((q_ref[j] - q[j]) / TAU).round();
            while x > b {
                x -= TAU;
            }
            while x < a {
                x += TAU;
            }
            q[j] = x;
        }
        if !(q[j] >= a && q[j] <= b) {
            return false;
        }
        q[j] = q[j].max(lo[j]).min(hi[j]);
    }
    true
}

/// Checks that a caller's joint vector has the chain's length and finite values.
fn check_joints(name: &str, q: &[f64], dof: usize) -> Result<()> {
    if q.len() != dof {
        return Err(Error::Input(format!(
            "{name}: expected {dof} joint values, got {}",
            q.len()
        )));
    }
    crate::error::check_finite(name, q)
}

/// Whether two solutions are within `tol` in every joint (modulo 2 pi for revolute ones).
fn close(chain: &(impl Chain + ?Sized), a: &[f64], b: &[f64], tol: f64) -> bool {
    (0..a.len()).all(|j| {
        let d = a[j] - b[j];
        let d = if chain.periodic(j) { wrap(d) } else { d };
        d.abs() < tol
    })
}

/// Distinct solutions for the pose `target`, nearest to `q_ref` first, written into `out`
/// (emptied first).
///
/// # Arguments
/// * `chain` - the arm.
/// * `target` - the pose of the chain's end frame (the frame [`Chain::pose_jacobian`] gives).
/// * `q_ref` - reference joint values (`dof`): the first start and the order of the result.
/// * `opts` - seeds, tolerances, how many solutions.
/// * `out` - receives the solutions, one representation each (see the module documentation).
///
/// # Returns
/// The [`IkStatus`]: the count, or why there is none.
///
/// # Errors
/// [`Error::Input`] for a `q_ref` of the wrong length or non-finite, a non-finite pose, bad
/// options, or more than [`MAX_DOF`] joints.
pub fn solve_into(
    chain: &(impl Chain + ?Sized),
    target: &Frame,
    q_ref: &[f64],
    opts: &NumericalOptions,
    out: &mut IkSolutions,
) -> Result<IkStatus> {
    let dof = chain.dof();
    out.reset(dof);
    let mut found = Found::new();
    if let Err(st) = search(chain, target, q_ref, opts, &mut found)? {
        return Ok(st);
    }
    for f in found.iter(dof) {
        out.push(f);
    }
    out.sort_by_distance(q_ref);
    Ok(IkStatus::Solved(out.len()))
}

/// The distinct solutions of one search, on the stack (`MAX_FOUND` of `MAX_DOF` values).
pub(crate) struct Found {
    q: [[f64; MAX_DOF]; MAX_FOUND],
    len: usize,
}

impl Found {
    pub(crate) fn new() -> Self {
        Found {
            q: [[0.0; MAX_DOF]; MAX_FOUND],
            len: 0,
        }
    }

    /// The solutions, `dof` values each, in the order found.
    pub(crate) fn iter(&self, dof: usize) -> impl Iterator<Item = &[f64]> {
        self.q[..self.len].iter().map(move |f| &f[..dof])
    }
}

/// The search of [`solve_into`]: distinct solutions into `found` (one representation each, see
/// the module documentation), or the status saying why there is none.
pub(crate) fn search(
    chain: &(impl Chain + ?Sized),
    target: &Frame,
    q_ref: &[f64],
    opts: &NumericalOptions,
    found: &mut Found,
) -> Result<std::result::Result<(), IkStatus>> {
    let dof = chain.dof();
    found.len = 0;
    let mut s = Search::new(chain, target, q_ref, opts)?;
    if let Some(st) = s.beyond_reach() {
        return Ok(Err(st));
    }
    let (lo, hi, _) = s.limits();
    let want = opts.solutions.min(MAX_FOUND);
    let mut n = 0;
    let mut q = [0.0; MAX_DOF];
    for k in 0..opts.seeds {
        if s.descend(k, &lo[..dof], &hi[..dof], &mut q[..dof])
            && !found.q[..n]
                .iter()
                .any(|f| close(chain, &f[..dof], &q[..dof], opts.distinct))
        {
            found.q[n] = q;
            n += 1;
            if n == want {
                break;
            }
        }
    }
    if n == 0 && s.polish(&mut q[..dof]) {
        found.q[0] = q;
        n = 1;
    }
    if n == 0 {
        match s.without_limits(&mut q[..dof]) {
            Ok(()) => {
                found.q[0] = q;
                n = 1;
            }
            Err(st) => return Ok(Err(st)),
        }
    }
    // the solutions found are within the limits: one representation each, wrapped to
    // (-pi, pi] where the limits allow (the closed forms' convention, so that the limit filter
    // merges equal ones), a continuous joint in the turn nearest q_ref
    for f in &mut found.q[..n] {
        for j in 0..dof {
            if !s.periodic[j] {
                continue;
            }
            if (hi[j] - lo[j]).is_finite() {
                let w = wrap(f[j]);
                if w >= lo[j] && w <= hi[j] {
                    f[j] = w;
                }
            } else {
                f[j] += TAU * ((q_ref[j] - f[j]) / TAU).round();
            }
        }
    }
    found.len = n;
    Ok(Ok(()))
}

/// One solution for the tool pose `target`, written into `q` (`dof` values): the one reached
/// from `q_ref`, else from the first seed that converges (see the module documentation).
///
/// # Errors
/// [`Error::Ik`] with the reason when no start converges; [`Error::Input`] as
/// [`solve_into`], or for a `q` of the wrong length.
///
/// # Example
/// ```
/// use cubearm::ik::{numerical, Chain};
/// use cubearm::Frame;
/// use nalgebra::{Matrix3, Vector3, Vector6};
///
/// /// A planar arm of three unit links about z, the tool at the end: a position and a
/// /// heading in the plane leave two solutions (the elbow's sign).
/// struct Planar3;
/// impl Chain for Planar3 {
///     fn dof(&self) -> usize { 3 }
///     fn limits(&self, _: usize) -> (f64, f64) { (-3.0, 3.0) }
///     fn periodic(&self, _: usize) -> bool { true }
///     fn pose_jacobian(&self, q: &[f64], jac: &mut [Vector6<f64>]) -> Frame {
///         let (mut a, mut p) = (0.0, Vector3::zeros());
///         let mut joints = [Vector3::zeros(); 3];
///         for j in 0..3 {
///             joints[j] = p;
///             a += q[j];
///             p += Vector3::new(a.cos(), a.sin(), 0.0);
///         }
///         for j in 0..3 {
///             let v = Vector3::z().cross(&(p - joints[j]));
///             jac[j] = Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 1.0);
///         }
///         let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), a);
///         Frame { r: r.into_inner(), p }
///     }
/// }
/// let target = Planar3.pose_jacobian(&[0.4, 0.7, -0.2], &mut [Vector6::zeros(); 3]);
/// let mut q = [0.0; 3];
/// numerical::nearest_into(&Planar3, &target, &[0.3, 0.6, 0.0], &Default::default(), &mut q)
///     .unwrap();
/// assert!(q.iter().zip([0.4, 0.7, -0.2]).all(|(a, b)| (a - b).abs() < 1e-9));
/// ```
pub fn nearest_into(
    chain: &(impl Chain + ?Sized),
    target: &Frame,
    q_ref: &[f64],
    opts: &NumericalOptions,
    q: &mut [f64],
) -> Result<()> {
    let dof = chain.dof();
    let mut s = Search::new(chain, target, q_ref, opts)?;
    if q.len() != dof {
        return Err(Error::Input(format!(
            "the output must have one value per joint: expected {dof}, got {}",
            q.len()
        )));
    }
    if let Some(st) = s.beyond_reach() {
        return Err(Error::Ik(st));
    }
    let (lo, hi, _) = s.limits();
    for k in 0..opts.seeds {
        if s.descend(k, &lo[..dof], &hi[..dof], q) {
            return Ok(());
        }
    }
    if s.polish(q) {
        return Ok(());
    }
    s.without_limits(q).map_err(Error::Ik)
}
