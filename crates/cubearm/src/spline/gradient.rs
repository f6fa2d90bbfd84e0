//! Analytic derivatives of the spline w.r.t. its variables: the interval lengths `h` and the
//! free knot positions.

use super::{
    basis::{basis, basis_dh, combine},
    KnotKind, Spline,
};

/// Derivatives of a [`Spline`] w.r.t. its interval lengths `h` (s), by implicit
/// differentiation of the spline system `R(a(h), h) = 0`:
/// `da/dh_l = -A^{-1} dR/dh_l`, reusing the spline's factorisation (one tridiagonal solve per
/// joint and `l`). The virtual positions follow from `q_1 = q_0 + h_0^2 a_1/6` and
/// `q_{n-2} = q_{n-1} + h_{n-2}^2 a_{n-2}/6`.
///
/// **Variables.** The spline's variables are `x = [h, q_free]`: the `n - 1` interval lengths,
/// then the free knot positions joint-major (`n - 1 + j * free + p`), [`SplineGradient::n_vars`]
/// in all (`m + 2` in the paper's class). A quantity of joint `j` depends on `h` and on joint
/// `j`'s free positions only, so the per-joint rows below ([`SplineGradient::d_acceleration`],
/// [`SplineGradient::d_position`], [`SplineGradient::d_squared_jerk`]) are *local*: length
/// [`SplineGradient::width`] `= n - 1 + free`, the `h` columns then joint `j`'s free columns;
/// [`SplineGradient::add_partial`] writes into a full row over `x`. The free positions enter
/// the system's right-hand side only: `da/dq_free = -A^{-1} dR/dq_free` from the same
/// factorisation.
///
/// ```
/// use cubearm::spline::{Spline, SplineGradient};
/// use nalgebra::DMatrix;
/// let via = DMatrix::from_row_slice(3, 1, &[0.0, 1.0, 0.5]);
/// let h = [0.4, 1.0, 1.2, 0.4];
/// let s = Spline::new(&via, &h).unwrap();
/// let g = SplineGradient::new(&s);
/// // check d a_2 / d h_1 against a central difference
/// let e = 1e-6;
/// let a = |d: f64| {
///     let mut hh = h;
///     hh[1] += d;
///     Spline::new(&via, &hh).unwrap().knot_accelerations()[(2, 0)]
/// };
/// let fd = (a(e) - a(-e)) / (2.0 * e);
/// assert!((g.d_acceleration(2, 0)[1] - fd).abs() < 1e-6 * fd.abs().max(1.0));
/// ```
#[derive(Debug, Clone, Default)]
pub struct SplineGradient {
    n: usize,
    nh: usize,
    nf: usize,
    joints: usize,
    /// `d a_k / d x_l` (local columns) at `[(j * n + k) * width + l]`.
    d_alpha: Vec<f64>,
    /// `d q_k / d x_l`, same layout (non-zero for the virtual knots only).
    d_q: Vec<f64>,
    /// `d (squared jerk of joint j) / d x_l` at `[j * width + l]`.
    d_sq_jerk: Vec<f64>,
}

impl SplineGradient {
    /// Computes the derivatives of `spline` (allocates; use [`SplineGradient::update`] to reuse).
    pub fn new(spline: &Spline) -> Self {
        let mut g = Self::default();
        g.update(spline);
        g
    }

    /// Recomputes the derivatives for `spline`, reusing the buffers (no allocation while the
    /// shape stays the same).
    pub fn update(&mut self, spline: &Spline) {
        let (n, nh, nf, nj) = (
            spline.knot_count(),
            spline.interval_count(),
            spline.free_count(),
            spline.joints(),
        );
        let w = nh + nf;
        if (n, nh, nf, nj) != (self.n, self.nh, self.nf, self.joints) {
            *self = Self {
                n,
                nh,
                nf,
                joints: nj,
                d_alpha: vec![0.0; nj * n * w],
                d_q: vec![0.0; nj * n * w],
                d_sq_jerk: vec![0.0; nj * w],
            };
        }
        let (h, a) = (spline.h(), spline.knot_accelerations());
        for j in 0..nj {
            // rows 1..n-2 of joint j's block form the (n - 2) x width right-hand side -dR/dx
            let block = &mut self.d_alpha[(j * n + 1) * w..(j * n + n - 1) * w];
            block.fill(0.0);
            spline.residual_dx(j, block);
            block.iter_mut().for_each(|x| *x = -*x);
            spline.solve_rows_in_place(block, w);
            for (k, hk, lk) in [(1, h[0], 0), (n - 2, h[n - 2], n - 2)] {
                let base = (j * n + k) * w;
                for l in 0..w {
                    let mut d = hk * hk * self.d_alpha[base + l];
                    if l == lk {
                        d += 2.0 * hk * a[(k, j)];
                    }
                    self.d_q[base + l] = d / 6.0;
                }
            }
            let out = &mut self.d_sq_jerk[j * w..(j + 1) * w];
            out.fill(0.0);
            for (i, &hi) in h.iter().enumerate() {
                let da = a[(i + 1, j)] - a[(i, j)];
                let (r0, r1) = ((j * n + i) * w, (j * n + i + 1) * w);
                let (d0, d1) = (&self.d_alpha[r0..r0 + w], &self.d_alpha[r1..r1 + w]);
                for ((o, x1), x0) in out.iter_mut().zip(d1).zip(d0) {
                    *o += 2.0 * da * (x1 - x0) / hi;
                }
                out[i] -= da * da / (hi * hi);
            }
        }
    }

    /// Number of variables `n - 1 + joints * free` (length of a full row over `x`; `m + 2` in
    /// the paper's class).
    pub fn n_vars(&self) -> usize {
        self.nh + self.joints * self.nf
    }

    /// Length of the local per-joint rows: `n - 1 + free`.
    pub fn width(&self) -> usize {
        self.nh + self.nf
    }

    /// Same as [`SplineGradient::width`] (kept for callers of the paper's class, where it is
    /// also the variable count `m + 2`).
    pub fn len(&self) -> usize {
        self.width()
    }

    /// Always false for a computed gradient (a spline has at least 3 intervals).
    pub fn is_empty(&self) -> bool {
        self.nh == 0
    }

    /// Full-row column of free knot `p`'s position of joint `j`.
    pub fn free_column(&self, j: usize, p: usize) -> usize {
        self.nh + j * self.nf + p
    }

    /// `d a_k / d x` of knot `k`, joint `j` (local row), rad/s^3 per s or 1/s^2 per rad (zero
    /// for the end knots).
    pub fn d_acceleration(&self, k: usize, j: usize) -> &[f64] {
        let w = self.width();
        let b = (j * self.n + k) * w;
        &self.d_alpha[b..b + w]
    }

    /// `d q_k / d x` of knot `k`, joint `j` (local row; non-zero only for the virtual knots).
    pub fn d_position(&self, k: usize, j: usize) -> &[f64] {
        let w = self.width();
        let b = (j * self.n + k) * w;
        &self.d_q[b..b + w]
    }

    /// Gradient of [`Spline::squared_jerk`] of joint `j` (local row).
    pub fn d_squared_jerk(&self, j: usize) -> &[f64] {
        let w = self.width();
        &self.d_sq_jerk[j * w..(j + 1) * w]
    }

    /// Adds `scale * local` (a local row of joint `j`) into the full row `out`.
    pub fn add_local(&self, j: usize, scale: f64, local: &[f64], out: &mut [f64]) {
        if scale == 0.0 {
            return;
        }
        let (nh, nf) = (self.nh, self.nf);
        for (o, r) in out[..nh].iter_mut().zip(&local[..nh]) {
            *o += scale * r;
        }
        let q = &mut out[nh + j * nf..nh + (j + 1) * nf];
        for (o, r) in q.iter_mut().zip(&local[nh..]) {
            *o += scale * r;
        }
    }

    /// Adds to the full row `out` (length [`SplineGradient::n_vars`]) the gradient w.r.t. `x`,
    /// **at fixed local offset** `s` (s) on interval `i`, of
    /// `sum_o c[o] * d^o Q_j / dt^o` (position, velocity, acceleration, jerk).
    ///
    /// For a point that moves with `h` (an interval end, a stationary point) add the chain-rule
    /// term `d^(o+1) Q_j/dt^(o+1) * ds/dh` yourself; at a stationary point of the same quantity
    /// it vanishes (envelope rule), and the end of interval `i` has `ds/dh = e_i`.
    pub fn add_partial(
        &self,
        spline: &Spline,
        i: usize,
        j: usize,
        s: f64,
        c: [f64; 4],
        out: &mut [f64],
    ) {
        debug_assert_eq!(out.len(), self.n_vars());
        let h = spline.h()[i];
        let b = combine(basis, c, s, h);
        let (a, q) = (spline.knot_accelerations(), spline.knot_positions());
        if i > 0 {
            self.add_local(j, b[0], self.d_acceleration(i, j), out);
        }
        if i + 2 < self.n {
            self.add_local(j, b[1], self.d_acceleration(i + 1, j), out);
        }
        for (k, bk) in [(i + 1, b[2]), (i, b[3])] {
            match spline.knot_kind(k) {
                KnotKind::Virtual => self.add_local(j, bk, self.d_position(k, j), out),
                KnotKind::Free(p) => out[self.free_column(j, p)] += bk,
                KnotKind::Via(_) => {}
            }
        }
        let bh = combine(basis_dh, c, s, h);
        out[i] +=
            bh[0] * a[(i, j)] + bh[1] * a[(i + 1, j)] + bh[2] * q[(i + 1, j)] + bh[3] * q[(i, j)];
    }
}
