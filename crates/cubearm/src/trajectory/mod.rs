//! The planned joint trajectory as a product object: a C2 piecewise-cubic trajectory given by
//! its knots, with evaluation, the dense check of every limit, the motor current and a JSON
//! file format.
//!
//! # The trajectory class
//! `n >= 2` knots at times `0 = t_0 < t_1 < ... < t_{n-1} = T` (s), per knot and joint a
//! position `q_k` (rad) and an acceleration `a_k` (rad/s^2). On interval `i` (`h_i = t_{i+1} -
//! t_i`, local offset `s = t - t_i`, `u = h_i - s`) every joint follows the cubic
//!
//! ```text
//! Q(s) = a_i (u^3/(6h) - h u/6) + a_{i+1} (s^3/(6h) - h s/6) + q_{i+1} s/h + q_i u/h,
//! ```
//!
//! which interpolates the positions and has the knot accelerations; the velocity is continuous
//! at every interior knot and zero at both ends, and the acceleration is zero at both ends
//! (checked by [`Trajectory::new`] to [`CONTINUITY_TOL`]), so the trajectory is C2 and at rest
//! outside `[0, T]`. Some knots are the real via-points ([`Trajectory::via_knots`]); the others
//! are inserted: the paper's class has exactly two, the *virtual* knots second and
//! second-to-last (`From<&Spline>`), the planner's richer class any number.
//!
//! # Contents
//! * construction and validation: [`Knots`], [`Trajectory::new`], [`Trajectory::scaled`];
//! * evaluation at times, batch sampling (one interval search per time), exact per-interval
//!   extremes; integrated squared jerk;
//! * [`dense_check()`]: every limit (velocity, acceleration, jerk, position, total motor
//!   current) sampled at a bounded rate, with where the worst ratio happens ([`CheckReport`]);
//! * [`currents`]: the predicted total motor current at times;
//! * [`Trajectory::to_json`] / [`Trajectory::from_json`]: the `cubearm-trajectory-2` format
//!   (and reading `cubearm-trajectory-1`), every field validated.
//!
//! # File format
//! ## `cubearm-trajectory-2`
//! One JSON object, SI units, complete enough to rebuild the exact trajectory (numbers are
//! written in the shortest form that reads back to the same `f64`, so a round trip is exact
//! bit for bit):
//!
//! ```text
//! {
//!   "format": "cubearm-trajectory-2",
//!   "robot": "powercube6",              robot name ("" when unknown)
//!   "dof": 6,                           joints J
//!   "duration": 7.25,                   s, equal to the last knot time (a check for readers)
//!   "knots": {
//!     "times": [0.0, 0.41, ...],        s, n >= 2, from 0, strictly increasing
//!     "positions": [[...J], ...],       rad, n rows of J
//!     "accelerations": [[...J], ...],   rad/s^2, n rows of J; zero in the first and last row
//!     "via": [0, 2, 3, ..., n-1]        knot indices of the real via-points
//!   },
//!   "limits": {                         the limits it was planned under, or null
//!     "velocity": [...J],               rad/s
//!     "acceleration": [...J],           rad/s^2
//!     "jerk": [...J],                   rad/s^3
//!     "position": [[min, max], ...J],   rad
//!     "current": 25.0                   A, or null when the current was not limited
//!   },
//!   "objective": 107.3,                 the planner's objective, or null
//!   "settings": { ... },                planner settings (kT, kJ, abs_torque, method, ...)
//!   "stats": { ... },                   planner statistics (iterations, timings, ...)
//!   "environment": { ... }              optional: the cell it was checked in (boxes, margin)
//! }
//! ```
//!
//! On read every field is checked and an error names it (`knots.positions[3][1]: expected a
//! number, got null`): wrong JSON types, missing or unknown keys, wrong lengths, non-finite
//! numbers, times that do not increase, knots that are not a rest-to-rest C2 trajectory
//! ([`Trajectory::new`]). `settings`, `stats` and `environment` hold any JSON values.
//!
//! ## `cubearm-trajectory-1` (read only)
//! The paper class as the Python package wrote it before: `via_points` ((m + 1) x J, rad) and
//! `h` (m + 2 interval lengths, s), rebuilt with [`Spline::new`](crate::spline::Spline::new);
//! `settings.current_limit` moves to `limits.current`. Its writer put `NaN` for an unknown
//! objective, which is not JSON; such tokens are read as null in these files only.
//!
//! # Example
//! ```
//! use cubearm::spline::Spline;
//! use cubearm::trajectory::Trajectory;
//! use nalgebra::DMatrix;
//! let via = DMatrix::from_row_slice(3, 2, &[0.0, 1.0, 0.5, -0.2, 1.0, 0.3]);
//! let spline = Spline::new(&via, &[0.5, 1.0, 1.0, 0.5]).unwrap();
//! let traj = Trajectory::from(&spline);
//! assert_eq!(traj.duration(), 3.0);
//! assert_eq!(traj.via_knots(), &[0, 2, 4]);
//! let mut q = [0.0; 2];
//! traj.position_at(traj.knot_times()[2], &mut q); // the via-point P_1
//! assert!((q[0] - 0.5).abs() < 1e-12 && (q[1] + 0.2).abs() < 1e-12);
//! let back = Trajectory::from_json(&traj.to_json()).unwrap();
//! assert_eq!(back.knot_positions(), traj.knot_positions()); // bit for bit
//! ```

mod build;
mod check;
mod current;
mod error;
mod eval;
mod extremes;
mod json;
mod metadata;
mod rate;

pub use build::{Knots, CONTINUITY_TOL};
pub use check::{dense_check, dense_check_threads, CheckReport, Family, Peak, Violation};
pub use current::{currents, Currents};
pub use error::TrajectoryError;
pub use json::{FORMAT, FORMAT_V1};
pub use metadata::{Metadata, PlannedLimits};
pub use rate::{sample_count, sample_times, MAX_JOINT_SAMPLES, MAX_RATE_HZ, MIN_RATE_HZ};

/// A C2 piecewise-cubic joint trajectory through via-points, at rest at both ends (see the
/// [module docs](self)), plus how it was made ([`Metadata`]). Build with [`Trajectory::new`],
/// from a [`Spline`](crate::spline::Spline) with `From`, or from JSON.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Number of joints `J`.
    joints: usize,
    /// Knot times, `n`, s.
    t: Vec<f64>,
    /// Interval lengths `t_{k+1} - t_k`, `n - 1`, s.
    h: Vec<f64>,
    /// Knot positions, row-major `n x J`, rad.
    q: Vec<f64>,
    /// Knot accelerations, row-major `n x J`, rad/s^2.
    a: Vec<f64>,
    /// Knot indices of the real via-points, strictly increasing, first 0 and last `n - 1`.
    via: Vec<usize>,
    meta: Metadata,
}

impl crate::spline::cubic::PiecewiseCubic for Trajectory {
    fn times(&self) -> &[f64] {
        &self.t
    }

    #[inline(always)]
    fn length(&self, i: usize) -> f64 {
        self.h[i]
    }

    #[inline(always)]
    fn q(&self, k: usize, j: usize) -> f64 {
        self.pos(k, j)
    }

    #[inline(always)]
    fn a(&self, k: usize, j: usize) -> f64 {
        self.acc(k, j)
    }
}

impl Trajectory {
    /// Number of joints `J`.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// Number of knots `n` (via-points and inserted knots).
    pub fn knot_count(&self) -> usize {
        self.t.len()
    }

    /// Number of intervals `n - 1`.
    pub fn interval_count(&self) -> usize {
        self.h.len()
    }

    /// Knot times `t_0 = 0, ..., t_{n-1} = T`, s.
    pub fn knot_times(&self) -> &[f64] {
        &self.t
    }

    /// Interval lengths `h_i = t_{i+1} - t_i`, s (`n - 1`).
    pub fn intervals(&self) -> &[f64] {
        &self.h
    }

    /// Total duration `T`, s.
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// Knot positions, row-major `n x J` (`[k * J + j]`), rad.
    pub fn knot_positions(&self) -> &[f64] {
        &self.q
    }

    /// Knot accelerations, row-major `n x J` (`[k * J + j]`), rad/s^2; zero (to
    /// [`CONTINUITY_TOL`]) at the first and last knot.
    pub fn knot_accelerations(&self) -> &[f64] {
        &self.a
    }

    /// Positions of knot `k` (one per joint), rad.
    ///
    /// # Panics
    /// If `k >= n`.
    pub fn knot_position(&self, k: usize) -> &[f64] {
        &self.q[k * self.joints..(k + 1) * self.joints]
    }

    /// Knot indices of the real via-points: strictly increasing, `0` first, `n - 1` last.
    pub fn via_knots(&self) -> &[usize] {
        &self.via
    }

    /// Times of the real via-points, s.
    pub fn via_times(&self) -> Vec<f64> {
        self.via.iter().map(|&k| self.t[k]).collect()
    }

    /// Whether knot `k` is a real via-point (else an inserted knot).
    pub fn is_via(&self, k: usize) -> bool {
        self.via.binary_search(&k).is_ok()
    }

    /// Whether this is the paper's class: exactly two inserted knots, second and
    /// second-to-last (`n = m + 3` knots for `m + 1` via-points).
    pub fn is_paper_class(&self) -> bool {
        let n = self.t.len();
        n >= 4
            && self.via.len() + 2 == n
            && self.via[0] == 0
            && self.via[1..self.via.len() - 1]
                .iter()
                .enumerate()
                .all(|(p, &k)| k == p + 2)
    }

    /// How the trajectory was made: robot, limits, settings, statistics.
    pub fn metadata(&self) -> &Metadata {
        &self.meta
    }

    /// Mutable access to the [`Metadata`] (the knots cannot change).
    pub fn metadata_mut(&mut self) -> &mut Metadata {
        &mut self.meta
    }

    /// The same trajectory with metadata `meta`.
    pub fn with_metadata(mut self, meta: Metadata) -> Self {
        self.meta = meta;
        self
    }

    /// Integrated squared jerk of joint `j`, `sum_i (a_{i+1} - a_i)^2 / h_i`, rad^2/s^5.
    ///
    /// # Panics
    /// If `j >= J`.
    pub fn squared_jerk(&self, j: usize) -> f64 {
        assert!(j < self.joints, "joint index {j} out of range");
        self.h
            .iter()
            .enumerate()
            .map(|(i, &h)| {
                let d = self.acc(i + 1, j) - self.acc(i, j);
                d * d / h
            })
            .sum()
    }

    #[inline(always)]
    fn pos(&self, k: usize, j: usize) -> f64 {
        self.q[k * self.joints + j]
    }

    #[inline(always)]
    fn acc(&self, k: usize, j: usize) -> f64 {
        self.a[k * self.joints + j]
    }
}
