//! Analytic derivatives of the spline w.r.t. the interval lengths `h`.

use super::{
    basis::{basis, basis_dh, combine},
    Spline,
};

/// Derivatives of a [`Spline`] w.r.t. its interval lengths `h` (s), by implicit
/// differentiation of the spline system `R(a(h), h) = 0`:
/// `da/dh_l = -A^{-1} dR/dh_l`, reusing the spline's factorisation (one tridiagonal solve per
/// joint and `l`). The virtual positions follow from `q_1 = q_0 + h_0^2 a_1/6` and
/// `q_{n-2} = q_{n-1} + h_{n-2}^2 a_{n-2}/6`.
///
/// Every row below is a gradient over `h` (length `m + 2`).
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
    joints: usize,
    /// `d a_k / d h_l` at `[(j * n + k) * nh + l]`, rad/s^3.
    d_alpha: Vec<f64>,
    /// `d q_k / d h_l`, same layout (zero for real knots), rad/s.
    d_q: Vec<f64>,
    /// `d (squared jerk of joint j) / d h_l` at `[j * nh + l]`.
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
        let (n, nh, nj) = (
            spline.knot_count(),
            spline.interval_count(),
            spline.joints(),
        );
        if (n, nh, nj) != (self.n, self.nh, self.joints) {
            *self = Self {
                n,
                nh,
                joints: nj,
                d_alpha: vec![0.0; nj * n * nh],
                d_q: vec![0.0; nj * n * nh],
                d_sq_jerk: vec![0.0; nj * nh],
            };
        }
        let (h, a) = (spline.h(), spline.knot_accelerations());
        for j in 0..nj {
            // rows 1..n-2 of joint j's block form the (m + 1) x (m + 2) right-hand side -dR/dh
            let block = &mut self.d_alpha[(j * n + 1) * nh..(j * n + n - 1) * nh];
            block.fill(0.0);
            spline.residual_dh(j, block);
            block.iter_mut().for_each(|x| *x = -*x);
            spline.solve_rows_in_place(block, nh);
            for (k, hk, lk) in [(1, h[0], 0), (n - 2, h[n - 2], n - 2)] {
                let base = (j * n + k) * nh;
                for l in 0..nh {
                    let mut d = hk * hk * self.d_alpha[base + l];
                    if l == lk {
                        d += 2.0 * hk * a[(k, j)];
                    }
                    self.d_q[base + l] = d / 6.0;
                }
            }
            let out = &mut self.d_sq_jerk[j * nh..(j + 1) * nh];
            out.fill(0.0);
            for (i, &hi) in h.iter().enumerate() {
                let da = a[(i + 1, j)] - a[(i, j)];
                let (r0, r1) = ((j * n + i) * nh, (j * n + i + 1) * nh);
                let (d0, d1) = (&self.d_alpha[r0..r0 + nh], &self.d_alpha[r1..r1 + nh]);
                for ((o, x1), x0) in out.iter_mut().zip(d1).zip(d0) {
                    *o += 2.0 * da * (x1 - x0) / hi;
                }
                out[i] -= da * da / (hi * hi);
            }
        }
    }

    /// Number of variables `m + 2` (length of every gradient row).
    pub fn len(&self) -> usize {
        self.nh
    }

    /// Always false for a computed gradient (a spline has at least 3 intervals).
    pub fn is_empty(&self) -> bool {
        self.nh == 0
    }

    /// `d a_k / d h` of knot `k`, joint `j`, rad/s^3 (zero for the end knots).
    pub fn d_acceleration(&self, k: usize, j: usize) -> &[f64] {
        let b = (j * self.n + k) * self.nh;
        &self.d_alpha[b..b + self.nh]
    }

    /// `d q_k / d h` of knot `k`, joint `j`, rad/s (non-zero only for the virtual knots).
    pub fn d_position(&self, k: usize, j: usize) -> &[f64] {
        let b = (j * self.n + k) * self.nh;
        &self.d_q[b..b + self.nh]
    }

    /// Gradient of [`Spline::squared_jerk`] of joint `j`, rad^2/s^6.
    pub fn d_squared_jerk(&self, j: usize) -> &[f64] {
        &self.d_sq_jerk[j * self.nh..(j + 1) * self.nh]
    }

    /// Adds to `out` the gradient w.r.t. `h`, **at fixed local offset** `s` (s) on interval
    /// `i`, of `sum_o c[o] * d^o Q_j / dt^o` (position, velocity, acceleration, jerk).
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
        let nh = self.nh;
        let h = spline.h()[i];
        let b = combine(basis, c, s, h);
        let (a, q) = (spline.knot_accelerations(), spline.knot_positions());
        let axpy = |out: &mut [f64], w: f64, row: &[f64]| {
            if w != 0.0 {
                for (o, r) in out.iter_mut().zip(row) {
                    *o += w * r;
                }
            }
        };
        if i > 0 {
            axpy(out, b[0], self.d_acceleration(i, j));
        }
        if i + 2 < self.n {
            axpy(out, b[1], self.d_acceleration(i + 1, j));
        }
        if spline.is_virtual(i + 1) {
            axpy(out, b[2], self.d_position(i + 1, j));
        }
        if spline.is_virtual(i) {
            axpy(out, b[3], self.d_position(i, j));
        }
        debug_assert_eq!(out.len(), nh);
        let bh = combine(basis_dh, c, s, h);
        out[i] +=
            bh[0] * a[(i, j)] + bh[1] * a[(i + 1, j)] + bh[2] * q[(i + 1, j)] + bh[3] * q[(i, j)];
    }
}
