//! LU factorisation of the spline's tridiagonal system, without pivoting.
//!
//! Why a hand-written solver rather than nalgebra's dense LU: the system of size `m + 1` is
//! tridiagonal (see the [spline module docs](super)), and the planner solves it for `J * (m + 3)` right-hand
//! sides per evaluation. Measured with `cargo run --release --example timing` (6 joints; this
//! solver timed for the whole `Spline::rebuild` + `SplineGradient::update`, assembly included;
//! nalgebra's dense LU timed for factor + solve of the same `6 (m + 3)` right-hand sides only):
//! system 8 x 8: 1.9 us vs 5.3 us; 32 x 32: 12 us vs 114 us; 64 x 64: 41 us vs 567 us;
//! 70 x 70: 48 us vs 723 us. So the hand-written solver is kept: measurably faster at every
//! size, 3x at the paper's 8 via-points and 15x at 70. The derivative right-hand sides are
//! solved together, row by row ([`Tridiag::solve_rows_in_place`]), which vectorises.
//!
//! Pivoting is not needed: the matrix is strictly diagonally dominant by columns for every
//! positive `h` (proof sketch in the [spline module docs](super)), so LU without pivoting exists and its growth
//! factor is at most 2.

/// Tridiagonal matrix `sub`/`diag`/`sup` and its LU factors (`l` below the diagonal, `u` on it).
#[derive(Debug, Clone, Default)]
pub(crate) struct Tridiag {
    /// `sub[r] = A[r][r-1]`; `sub[0]` unused.
    pub(crate) sub: Vec<f64>,
    /// `diag[r] = A[r][r]`.
    pub(crate) diag: Vec<f64>,
    /// `sup[r] = A[r][r+1]`; last entry unused.
    pub(crate) sup: Vec<f64>,
    l: Vec<f64>,
    inv_u: Vec<f64>,
}

impl Tridiag {
    /// Resizes to `n` rows, zero-filled (reuses the allocations).
    pub(crate) fn resize(&mut self, n: usize) {
        for v in [
            &mut self.sub,
            &mut self.diag,
            &mut self.sup,
            &mut self.l,
            &mut self.inv_u,
        ] {
            v.clear();
            v.resize(n, 0.0);
        }
    }

    /// Number of rows.
    pub(crate) fn len(&self) -> usize {
        self.diag.len()
    }

    /// Factors `A = L U` in place of the stored factors. `Err(())` on a zero or non-finite pivot.
    pub(crate) fn factor(&mut self) -> Result<(), ()> {
        let n = self.len();
        let mut u_prev = 0.0;
        for r in 0..n {
            let mut u = self.diag[r];
            if r > 0 {
                let l = self.sub[r] / u_prev;
                self.l[r] = l;
                u -= l * self.sup[r - 1];
            }
            if u == 0.0 || !u.is_finite() {
                return Err(());
            }
            self.inv_u[r] = 1.0 / u;
            u_prev = u;
        }
        Ok(())
    }

    /// Solves `A x = b` in place (`x` holds `b` on entry), using the stored factors.
    pub(crate) fn solve_in_place(&self, x: &mut [f64]) {
        let n = self.len();
        debug_assert_eq!(x.len(), n);
        for r in 1..n {
            x[r] -= self.l[r] * x[r - 1];
        }
        x[n - 1] *= self.inv_u[n - 1];
        for r in (0..n - 1).rev() {
            x[r] = (x[r] - self.sup[r] * x[r + 1]) * self.inv_u[r];
        }
    }

    /// Solves `A X = B` in place for `width` right-hand sides stored row-major in `x`
    /// (`n x width`, `X[r][c]` at `x[r * width + c]`): the sweeps run over whole rows, so the
    /// independent right-hand sides vectorise instead of waiting on one recurrence each.
    pub(crate) fn solve_rows_in_place(&self, x: &mut [f64], width: usize) {
        let n = self.len();
        debug_assert_eq!(x.len(), n * width);
        for r in 1..n {
            let (prev, cur) = x.split_at_mut(r * width);
            let l = self.l[r];
            for (c, p) in cur[..width].iter_mut().zip(&prev[(r - 1) * width..]) {
                *c -= l * p;
            }
        }
        let iu = self.inv_u[n - 1];
        x[(n - 1) * width..].iter_mut().for_each(|c| *c *= iu);
        for r in (0..n - 1).rev() {
            let (cur, next) = x.split_at_mut((r + 1) * width);
            let (s, iu) = (self.sup[r], self.inv_u[r]);
            for (c, nx) in cur[r * width..].iter_mut().zip(&next[..width]) {
                *c = (*c - s * nx) * iu;
            }
        }
    }

    /// The matrix as a dense `n x n` nalgebra matrix (for inspection and tests).
    pub(crate) fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let n = self.len();
        nalgebra::DMatrix::from_fn(n, n, |r, c| {
            if r == c {
                self.diag[r]
            } else if c + 1 == r {
                self.sub[r]
            } else if r + 1 == c {
                self.sup[r]
            } else {
                0.0
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::Tridiag;

    #[test]
    fn solves_against_dense_lu() {
        let mut t = Tridiag::default();
        t.resize(5);
        for r in 0..5 {
            t.diag[r] = 4.0 + r as f64;
            t.sub[r] = if r > 0 { -1.0 - 0.1 * r as f64 } else { 0.0 };
            t.sup[r] = if r < 4 { 1.5 } else { 0.0 };
        }
        let a = t.to_dense();
        t.factor().unwrap();
        let b = [1.0, -2.0, 3.0, 0.5, 7.0];
        let mut x = b;
        t.solve_in_place(&mut x);
        let xd = a
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b))
            .unwrap();
        for r in 0..5 {
            assert!((x[r] - xd[r]).abs() < 1e-14, "{r}: {} vs {}", x[r], xd[r]);
        }
    }

    #[test]
    fn single_row() {
        let mut t = Tridiag::default();
        t.resize(1);
        t.diag[0] = 2.0;
        t.factor().unwrap();
        let mut x = [3.0];
        t.solve_in_place(&mut x);
        assert_eq!(x[0], 1.5);
    }
}
