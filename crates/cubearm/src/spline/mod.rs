//! Rest-to-rest C2 cubic splines through joint via-points (Gasparetto & Zanotto 2007), and the
//! richer class with free knots inserted between the via-points.
//!
//! # Knots (the paper's class)
//! `m + 1` real via-points `P_0..P_m` (m >= 1) and `m + 2` interval lengths `h_0..h_{m+1}` (s)
//! give `n = m + 3` knots: the real points with two *virtual* knots inserted second and
//! second-to-last, at times `t_0 = 0`, `t_{k+1} = t_k + h_k`:
//!
//! ```text
//! knot:      0    1    2    3   ...  n-3    n-2    n-1
//! position:  P_0  v_a  P_1  P_2 ...  P_{m-1} v_b   P_m      (m = 1: P_0 v_a v_b P_1)
//! ```
//!
//! Per joint the spline is the C2 cubic through all knots with knot accelerations `a_k`
//! (piecewise formula in [`Spline::value`]), zero velocity **and** zero acceleration at both ends.
//! The virtual positions `v_a`, `v_b` are the two extra unknowns that make this possible.
//!
//! # Inserted knots (beyond the paper)
//! A [`KnotLayout`] inserts any number of knots into each segment between two via-points; the
//! first inserted knot of the whole spline and the last are the virtual knots above, every
//! other inserted knot is *free*: its position per joint is given (a planner variable), like a
//! via-point's. The system below is unchanged (free positions only enter the right-hand side),
//! and `d a / d q_free` comes from the same factorisation. A C2 cubic spline is
//! piecewise-constant jerk: more knots with free times and positions let it approach the
//! bang-bang jerk profile of a time-optimal move, which one cubic per via-point gap cannot.
//!
//! # Linear system (see [`build`](self) for the code)
//! Velocity continuity at the interior knots `k = 1..n-2` reads
//! `R_k = h_{k-1} a_{k-1} + 2 (h_{k-1} + h_k) a_k + h_k a_{k+1}
//!        - 6 (q_{k+1} - q_k)/h_k + 6 (q_k - q_{k-1})/h_{k-1} = 0`
//! with `a_0 = a_{n-1} = 0`. Zero end velocity gives `q_1 = q_0 + h_0^2 a_1/6` and
//! `q_{n-2} = q_{n-1} + h_{n-2}^2 a_{n-2}/6`. Substituting both into `R` leaves `m + 1` equations
//! in `a_1..a_{n-2}` whose matrix is still **tridiagonal**: the standard one plus
//! `h_0 + h_0^2/h_1` on `A[1][1]`, `-h_0^2/h_1` on `A[2][1]`, and the mirrored terms
//! `h_{n-2} + h_{n-2}^2/h_{n-3}` on `A[n-2][n-2]`, `-h_{n-2}^2/h_{n-3}` on `A[n-3][n-2]`
//! (rows/columns named by knot). The right-hand side is the standard one with the virtual
//! positions replaced by their neighbouring end points. The matrix depends on `h` only: it is
//! factored once and solved for every joint (and, in [`SplineGradient`], for every derivative).
//! Every column is strictly diagonally dominant, so LU without pivoting is stable.
//!
//! # Derivatives w.r.t. h
//! `R(a(h), h) = 0` gives `da/dh_l = -A^{-1} dR/dh_l` (partial at fixed `a`, virtual positions
//! moving with `h_0`, `h_{n-2}`), see [`SplineGradient`].
//!
//! # Example
//! ```
//! use cubearm::spline::Spline;
//! use nalgebra::DMatrix;
//! // two joints, three real via-points (rad), four intervals (s)
//! let via = DMatrix::from_row_slice(3, 2, &[0.0, 1.0, 0.5, -0.2, 1.0, 0.3]);
//! let s = Spline::new(&via, &[0.5, 1.0, 1.0, 0.5]).unwrap();
//! assert_eq!(s.duration(), 3.0);
//! let mut q = [0.0; 2];
//! s.position_at(s.knot_times()[2], &mut q); // knot 2 is the real point P_1
//! assert!((q[0] - 0.5).abs() < 1e-12 && (q[1] + 0.2).abs() < 1e-12);
//! ```

mod basis;
mod build;
pub(crate) mod cubic;
mod error;
mod eval;
mod extremes;
mod gradient;
mod layout;
mod tridiag;

pub(crate) use basis::basis;
pub use error::SplineError;
pub use eval::Samples;
pub(crate) use extremes::quadratic_roots;
pub use extremes::{Extremum, Place, Range, Roots};
pub use gradient::SplineGradient;
pub use layout::{KnotKind, KnotLayout, MAX_INSERTED};

use nalgebra::DMatrix;

/// A rest-to-rest C2 cubic spline per joint through `m + 1` real via-points plus two virtual
/// knots (and any free knots of its [`KnotLayout`]); positions in rad, times in s. Build with
/// [`Spline::new`] (the paper's class) or [`Spline::with_layout`], re-time with
/// [`Spline::rebuild`] (no allocation).
#[derive(Debug, Clone)]
pub struct Spline {
    /// Real via-points, `(m + 1) x J`, rad.
    via: DMatrix<f64>,
    /// Which knots are inserted where.
    layout: KnotLayout,
    /// Kind of every knot.
    kinds: Vec<KnotKind>,
    /// Knot index of every via-point.
    via_knots: Vec<usize>,
    /// Knot index of every free knot.
    free_knots: Vec<usize>,
    /// Interval lengths, `n - 1`, s.
    h: Vec<f64>,
    /// Knot times, `n`, s.
    t: Vec<f64>,
    /// Knot positions, `n x J`, rad (virtual rows 1 and n-2 computed).
    q: DMatrix<f64>,
    /// Knot accelerations, `n x J`, rad/s^2 (rows 0 and n-1 are zero).
    alpha: DMatrix<f64>,
    /// The `(n - 2) x (n - 2)` tridiagonal system in `a_1..a_{n-2}`, factored.
    sys: tridiag::Tridiag,
}

impl cubic::PiecewiseCubic for Spline {
    fn times(&self) -> &[f64] {
        &self.t
    }

    #[inline(always)]
    fn length(&self, i: usize) -> f64 {
        self.h[i]
    }

    #[inline(always)]
    fn q(&self, k: usize, j: usize) -> f64 {
        self.q[(k, j)]
    }

    #[inline(always)]
    fn a(&self, k: usize, j: usize) -> f64 {
        self.alpha[(k, j)]
    }
}

impl Spline {
    /// Number of joints `J` (columns of the via-point matrix).
    pub fn joints(&self) -> usize {
        self.via.ncols()
    }

    /// Number of knots `n` (`m + 3` in the paper's class: real via-points plus the two virtual
    /// ones; plus the free knots of the layout).
    pub fn knot_count(&self) -> usize {
        self.t.len()
    }

    /// Number of intervals `n - 1` (= length of [`Spline::h`]).
    pub fn interval_count(&self) -> usize {
        self.h.len()
    }

    /// The knot layout.
    pub fn layout(&self) -> &KnotLayout {
        &self.layout
    }

    /// Number of free knots (0 in the paper's class).
    pub fn free_count(&self) -> usize {
        self.free_knots.len()
    }

    /// What knot `k` is.
    pub fn knot_kind(&self, k: usize) -> KnotKind {
        self.kinds[k]
    }

    /// Knot index of free knot `p`.
    pub fn free_knot(&self, p: usize) -> usize {
        self.free_knots[p]
    }

    /// The free knot positions, joint-major (`[j * free_count + p]`), rad.
    pub fn free_positions(&self) -> Vec<f64> {
        let nf = self.free_count();
        let mut out = vec![0.0; nf * self.joints()];
        for j in 0..self.joints() {
            for (p, &k) in self.free_knots.iter().enumerate() {
                out[j * nf + p] = self.q[(k, j)];
            }
        }
        out
    }

    /// The real via-points, `(m + 1) x J`, rad.
    pub fn via(&self) -> &DMatrix<f64> {
        &self.via
    }

    /// Interval lengths `h`, s.
    pub fn h(&self) -> &[f64] {
        &self.h
    }

    /// Knot times `t_0 = 0, ..., t_{n-1} = T`, s.
    pub fn knot_times(&self) -> &[f64] {
        &self.t
    }

    /// Total duration `T = sum(h)`, s.
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// Knot positions, `n x J`, rad; rows 1 and `n - 2` are the virtual knots.
    pub fn knot_positions(&self) -> &DMatrix<f64> {
        &self.q
    }

    /// Knot accelerations, `n x J`, rad/s^2; rows 0 and `n - 1` are exactly zero.
    pub fn knot_accelerations(&self) -> &DMatrix<f64> {
        &self.alpha
    }

    /// Whether knot `k` is one of the two virtual knots (`k = 1` or `k = n - 2`).
    pub fn is_virtual(&self, k: usize) -> bool {
        k == 1 || k + 2 == self.t.len()
    }

    /// Knot index of real via-point `p` (0-based row of the via matrix); in the paper's class 0,
    /// then `p + 1`, and `n - 1` for the last one.
    pub fn knot_of_point(&self, p: usize) -> usize {
        self.via_knots[p]
    }

    /// The `(n - 2) x (n - 2)` system matrix in the unknowns `a_1..a_{n-2}` (dense copy, for
    /// inspection and tests); entries in s.
    pub fn system_matrix(&self) -> DMatrix<f64> {
        self.sys.to_dense()
    }

    /// Integrated squared jerk per joint, `sum_i (a_{i+1} - a_i)^2 / h_i`, rad^2/s^5.
    pub fn squared_jerk(&self, j: usize) -> f64 {
        let a = self.alpha.column(j);
        self.h
            .iter()
            .enumerate()
            .map(|(i, &h)| {
                let d = a[i + 1] - a[i];
                d * d / h
            })
            .sum()
    }
}
