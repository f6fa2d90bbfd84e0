//! Strictly convex dense QP by the dual active-set method of Goldfarb and Idnani (1983).
//!
//! `min 1/2 d^T B d + c^T d  s.t.  a_r^T d >= b_r` for every row `r`, `B` symmetric positive
//! definite (the SQP keeps its damped-BFGS matrix so). The dual method starts from the
//! unconstrained minimum and adds the most violated row at each step, so it needs no feasible
//! start, never cycles, and detects infeasibility (a violated row that no step can satisfy).
//!
//! Why written here rather than calling Clarabel or OSQP: the planner's subproblems are dense
//! (every row of the reduced problem depends on every interval length), small (10-200
//! variables), mostly inactive (a few tens of the hundreds of rows bind) and a sequence of
//! similar problems: the dual active-set method takes the previous active set as a warm start
//! ([`QpSolver::prefer`]) and skips rows the trust box rules out ([`QpSolver::skip_rows`]),
//! which interior-point solvers cannot exploit. NOT yet measured against Clarabel on the
//! planner's own QPs (an open item in the planner notes); measured here (thread CPU, perf, 4
//! sets of 5-7 via-points, ~100-130 variables): 0.5-1.0 ms per SQP iteration at kT=10, kJ=1.
#![allow(clippy::needless_range_loop)] // index loops mirror the linear algebra

/// Why the QP has no solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpError {
    /// `B` is not positive definite (Cholesky failed).
    NotConvex,
    /// No `d` satisfies every row (row index of the row that could not be added).
    Infeasible(usize),
    /// The iteration limit was reached.
    IterationLimit,
}

/// Reusable buffers of the solver for `n` variables.
#[derive(Debug, Clone, Default)]
pub struct QpSolver {
    n: usize,
    /// `J = L^{-T} Q`, column-major `n x n`.
    j: Vec<f64>,
    /// Upper-triangular `R`, column-major `n x n` (first `q` columns used).
    r: Vec<f64>,
    /// Cholesky factor of `B`, lower, column-major.
    l: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rr: Vec<f64>,
    /// Active rows (indices) and their multipliers.
    active: Vec<usize>,
    u: Vec<f64>,
    /// Row values `a_r^T d - b_r`, kept up to date.
    s: Vec<f64>,
    is_active: Vec<bool>,
    /// Rows to add first while violated (the previous QP's active set), empty for none.
    preferred: Vec<bool>,
    /// Rows known to hold at the solution, never looked at (empty for none).
    skip: Vec<bool>,
}

/// The solution: the step, the multipliers of every row (0 for inactive rows) and the number
/// of active-set changes.
#[derive(Debug, Clone, Default)]
pub struct QpSolution {
    /// The minimiser `d`.
    pub d: Vec<f64>,
    /// One multiplier per row, `>= 0`.
    pub lambda: Vec<f64>,
    /// Active-set changes (adds plus drops).
    pub steps: usize,
}

impl QpSolver {
    /// Marks the rows that [`QpSolver::solve`] adds first while they are violated: the active
    /// set of the previous, similar QP (a warm start of the dual method; any violated row may
    /// be added, so the solution is the same). Measured on the planner's refinement at
    /// kJ = 1e-6 (6 x 6 via-points, ~130 variables): see the notes for the step counts.
    pub fn prefer(&mut self, rows: impl IntoIterator<Item = usize>, total: usize) {
        self.preferred.clear();
        self.preferred.resize(total, false);
        for r in rows {
            self.preferred[r] = true;
        }
    }

    /// Rows that the caller knows hold at the solution (e.g. rows that no step within a box
    /// the QP's own rows enforce can violate): [`QpSolver::solve`] never evaluates them, which
    /// saves its `O(rows n)` update per active-set change. `mask` empty: every row is used.
    /// Their multipliers are 0.
    pub fn skip_rows(&mut self, mask: &[bool]) {
        self.skip.clear();
        self.skip.extend_from_slice(mask);
    }

    /// The rows active at the last solution.
    pub fn active(&self) -> &[usize] {
        &self.active
    }

    fn resize(&mut self, n: usize) {
        if self.n != n {
            *self = Self {
                n,
                j: vec![0.0; n * n],
                r: vec![0.0; n * n],
                l: vec![0.0; n * n],
                d: vec![0.0; n],
                z: vec![0.0; n],
                rr: vec![0.0; n],
                ..Default::default()
            };
        }
    }

    /// Solves the QP. `b_mat` is `B`, column-major `n x n` (only the lower triangle is read);
    /// `a` holds the rows, row-major `rows x n`; `rhs` their right-hand sides `b_r`.
    ///
    /// # Errors
    /// [`QpError`] when `B` is not positive definite, the rows are infeasible, or after
    /// `max_steps` active-set changes.
    pub fn solve(
        &mut self,
        b_mat: &[f64],
        c: &[f64],
        a: &[f64],
        rhs: &[f64],
        max_steps: usize,
        out: &mut QpSolution,
    ) -> Result<(), QpError> {
        let n = c.len();
        let rows = rhs.len();
        debug_assert_eq!(a.len(), rows * n);
        self.resize(n);
        cholesky(b_mat, n, &mut self.l).map_err(|_| QpError::NotConvex)?;
        // J = L^{-T}: solve L^T J = I column by column (upper triangular solves); column `col`
        // of the upper-triangular inverse is zero below row `col` (n^3/6 instead of n^3/2:
        // this was ~40% of the planner's QP time at kT=10, kJ=1, measured with perf)
        self.j.fill(0.0);
        for col in 0..n {
            let jc = &mut self.j[col * n..(col + 1) * n];
            jc[col] = 1.0 / self.l[col * n + col];
            for i in (0..col).rev() {
                let v = -dot(&self.l[i * n + i + 1..i * n + col + 1], &jc[i + 1..col + 1]);
                jc[i] = v / self.l[i * n + i];
            }
        }
        // unconstrained minimum d = -B^{-1} c = -J J^T c
        out.d.clear();
        out.d.resize(n, 0.0);
        let jt_c: Vec<f64> = (0..n)
            .map(|k| dot(&self.j[k * n..(k + 1) * n], c))
            .collect();
        for k in 0..n {
            let jk = &self.j[k * n..(k + 1) * n];
            for i in 0..n {
                out.d[i] -= jk[i] * jt_c[k];
            }
        }
        self.active.clear();
        self.u.clear();
        self.is_active.clear();
        self.is_active.resize(rows, false);
        // the rows looked at (all, or those not skipped)
        let used: Vec<usize> = if self.skip.len() == rows {
            (0..rows).filter(|&r| !self.skip[r]).collect()
        } else {
            (0..rows).collect()
        };
        self.s.clear();
        self.s.resize(rows, 0.0);
        for &r in &used {
            self.s[r] = dot(&a[r * n..(r + 1) * n], &out.d) - rhs[r];
        }
        out.steps = 0;
        let mut scale = vec![0.0; rows];
        for &r in &used {
            let row = &a[r * n..(r + 1) * n];
            scale[r] = 1.0 / dot(row, row).sqrt().max(1e-300);
        }
        loop {
            // most violated row, scaled by the row norm; a violated preferred row first
            let (mut p, mut worst) = (usize::MAX, 0.0);
            let (mut pp, mut pworst) = (usize::MAX, -1e-12);
            let warm = self.preferred.len() == rows;
            for &r in &used {
                if self.is_active[r] {
                    continue;
                }
                let v = self.s[r] * scale[r];
                if v < worst {
                    worst = v;
                    p = r;
                }
                if warm && self.preferred[r] && v < pworst {
                    pworst = v;
                    pp = r;
                }
            }
            if p == usize::MAX || worst > -1e-12 {
                break;
            }
            if pp != usize::MAX {
                p = pp;
            }
            self.u.push(0.0);
            // add p: the primal direction z and the dual direction r
            loop {
                if out.steps >= max_steps {
                    return Err(QpError::IterationLimit);
                }
                out.steps += 1;
                let q = self.active.len();
                let np = &a[p * n..(p + 1) * n];
                for k in 0..n {
                    self.d[k] = dot(&self.j[k * n..(k + 1) * n], np);
                }
                // z = J2 d2
                self.z.fill(0.0);
                for k in q..n {
                    let jk = &self.j[k * n..(k + 1) * n];
                    let dk = self.d[k];
                    for i in 0..n {
                        self.z[i] += jk[i] * dk;
                    }
                }
                // r = R^{-1} d1
                for i in (0..q).rev() {
                    let mut v = self.d[i];
                    for k in i + 1..q {
                        v -= self.r[k * n + i] * self.rr[k];
                    }
                    self.rr[i] = v / self.r[i * n + i];
                }
                let zz = dot(&self.z, np);
                let t2 = if zz > 1e-14 * dot(np, np) {
                    -self.s[p] / zz
                } else {
                    f64::INFINITY
                };
                // partial step: largest t keeping every active multiplier >= 0
                let (mut t1, mut drop) = (f64::INFINITY, usize::MAX);
                for i in 0..q {
                    if self.rr[i] > 1e-14 {
                        let t = self.u[i] / self.rr[i];
                        if t < t1 {
                            t1 = t;
                            drop = i;
                        }
                    }
                }
                let t = t1.min(t2);
                if t.is_infinite() {
                    return Err(QpError::Infeasible(p));
                }
                // take the step in the duals (and in the primal when z != 0)
                for i in 0..q {
                    self.u[i] -= t * self.rr[i];
                }
                self.u[q] += t;
                if t2.is_finite() {
                    for i in 0..n {
                        out.d[i] += t * self.z[i];
                    }
                    for &r in &used {
                        self.s[r] += t * dot(&a[r * n..(r + 1) * n], &self.z);
                    }
                }
                if t2 <= t1 {
                    // full step: p becomes active
                    self.add(p);
                    break;
                }
                // partial step: the blocking constraint leaves
                self.drop_at(drop);
            }
        }
        out.lambda.clear();
        out.lambda.resize(rows, 0.0);
        for (k, &r) in self.active.iter().enumerate() {
            out.lambda[r] = self.u[k].max(0.0);
        }
        Ok(())
    }

    /// Appends row `p` (its `d = J^T a_p` is in `self.d`) to the active set: Givens rotations
    /// zero `d[q+1..]` and rotate `J`'s columns alike; `d[..=q]` becomes `R`'s new column.
    fn add(&mut self, p: usize) {
        let n = self.n;
        let q = self.active.len();
        for k in (q + 1..n).rev() {
            let (a, b) = (self.d[k - 1], self.d[k]);
            if b == 0.0 {
                continue;
            }
            let h = a.hypot(b);
            let (c, s) = (a / h, b / h);
            self.d[k - 1] = h;
            self.d[k] = 0.0;
            let (left, right) = self.j.split_at_mut(k * n);
            let (jl, jr) = (&mut left[(k - 1) * n..], &mut right[..n]);
            for i in 0..n {
                let (x, y) = (jl[i], jr[i]);
                jl[i] = c * x + s * y;
                jr[i] = -s * x + c * y;
            }
        }
        for i in 0..=q {
            self.r[q * n + i] = self.d[i];
        }
        self.active.push(p);
        self.is_active[p] = true;
    }

    /// Removes the active row at position `k`: shift `R`'s columns left and restore the
    /// triangle with Givens rotations on its rows (and `J`'s columns).
    fn drop_at(&mut self, k: usize) {
        let n = self.n;
        let q = self.active.len();
        let row = self.active.remove(k);
        self.is_active[row] = false;
        self.u.remove(k);
        for c in k..q - 1 {
            for i in 0..n {
                self.r[c * n + i] = self.r[(c + 1) * n + i];
            }
        }
        for c in k..q - 1 {
            // R[c][c], R[c+1][c]: rotate rows c, c+1 of R and columns c, c+1 of J
            let (a, b) = (self.r[c * n + c], self.r[c * n + c + 1]);
            if b == 0.0 {
                continue;
            }
            let h = a.hypot(b);
            let (cs, sn) = (a / h, b / h);
            for cc in c..q - 1 {
                let (x, y) = (self.r[cc * n + c], self.r[cc * n + c + 1]);
                self.r[cc * n + c] = cs * x + sn * y;
                self.r[cc * n + c + 1] = -sn * x + cs * y;
            }
            let (left, right) = self.j.split_at_mut((c + 1) * n);
            let (jl, jr) = (&mut left[c * n..], &mut right[..n]);
            for i in 0..n {
                let (x, y) = (jl[i], jr[i]);
                jl[i] = cs * x + sn * y;
                jr[i] = -sn * x + cs * y;
            }
        }
    }
}

/// Dot product with four independent sums: the compiler keeps a plain `sum()` as one serial
/// chain of additions (float addition does not reassociate), latency-bound; four chains run
/// ~3x faster on the QP's 100-200 long rows.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Cholesky `B = L L^T` of the column-major `n x n` matrix (lower triangle read); `l` gets `L`
/// stored so that `l[i * n + k] = L[k][i]` (row `k` of `L^T` contiguous... i.e. column `i` of
/// `L` at `l[i * n..]`, entries `k >= i`).
pub(crate) fn cholesky(b: &[f64], n: usize, l: &mut [f64]) -> Result<(), ()> {
    // l[i * n + k] = L[k][i] for k >= i (column i of L)
    l.fill(0.0);
    for i in 0..n {
        let mut diag = b[i * n + i];
        for p in 0..i {
            let x = l[p * n + i];
            diag -= x * x;
        }
        if diag.is_nan() || diag <= 0.0 || !diag.is_finite() {
            return Err(());
        }
        let d = diag.sqrt();
        l[i * n + i] = d;
        for k in i + 1..n {
            let mut v = b[i * n + k];
            for p in 0..i {
                v -= l[p * n + i] * l[p * n + k];
            }
            l[i * n + k] = v / d;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min (d0 - 1)^2 + (d1 - 2.5)^2 s.t. five rows (the textbook example of Nocedal & Wright
    /// 16.3): solution (1.4, 1.7), active row 0.
    #[test]
    fn nocedal_wright_example() {
        let b = [2.0, 0.0, 0.0, 2.0];
        let c = [-2.0, -5.0];
        let a = [1.0, -2.0, -1.0, -2.0, -1.0, 2.0, 1.0, 0.0, 0.0, 1.0];
        let rhs = [-2.0, -6.0, -2.0, 0.0, 0.0];
        let mut s = QpSolver::default();
        let mut out = QpSolution::default();
        s.solve(&b, &c, &a, &rhs, 50, &mut out).unwrap();
        assert!((out.d[0] - 1.4).abs() < 1e-12 && (out.d[1] - 1.7).abs() < 1e-12);
        assert!(out.lambda[0] > 0.0 && out.lambda[1..].iter().all(|&l| l == 0.0));
        // KKT: B d + c = A^T lambda
        for i in 0..2 {
            let grad = b[i * 2 + i] * out.d[i] + c[i];
            let at: f64 = (0..5).map(|r| a[r * 2 + i] * out.lambda[r]).sum();
            assert!((grad - at).abs() < 1e-12);
        }
    }

    #[test]
    fn infeasible_rows_are_reported() {
        // d >= 1 and -d >= 0
        let mut s = QpSolver::default();
        let mut out = QpSolution::default();
        let e = s
            .solve(&[1.0], &[0.0], &[1.0, -1.0], &[1.0, 0.0], 50, &mut out)
            .unwrap_err();
        assert!(matches!(e, QpError::Infeasible(_)));
    }

    #[test]
    fn duplicate_and_dependent_rows() {
        // min |d|^2 / 2 - d . (1, 1, 1) s.t. d0 + d1 <= 1 twice, d0 <= 0.2, and d0 + d1 + 0 d2
        // <= 1 scaled: solution d = (0.2, 0.8, 1)
        let b = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let c = [-1.0, -1.0, -1.0];
        let a = [
            -1.0, -1.0, 0.0, -1.0, -1.0, 0.0, -1.0, 0.0, 0.0, -2.0, -2.0, 0.0,
        ];
        let rhs = [-1.0, -1.0, -0.2, -2.0];
        let mut s = QpSolver::default();
        let mut out = QpSolution::default();
        s.solve(&b, &c, &a, &rhs, 50, &mut out).unwrap();
        let want = [0.2, 0.8, 1.0];
        for i in 0..3 {
            assert!((out.d[i] - want[i]).abs() < 1e-12, "{:?}", out.d);
        }
    }
}
