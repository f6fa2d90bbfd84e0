use super::{tridiag::Tridiag, KnotKind, KnotLayout, Spline, SplineError};
use nalgebra::DMatrix;

impl Spline {
    /// Builds the spline of the paper's class through the real via-points `via` (rows = points,
    /// cols = joints, rad) with interval lengths `h` (s, length `via.nrows() + 1`: the two
    /// virtual knots add two intervals and `m + 1` points have `m` gaps).
    ///
    /// # Errors
    /// [`SplineError`] naming the field: fewer than 2 points, no joints, wrong length of `h`,
    /// an `h` not finite or `<= 0`, a non-finite via-point.
    ///
    /// # Example
    /// ```
    /// use cubearm::spline::{Spline, SplineError};
    /// use nalgebra::DMatrix;
    /// let via = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]); // m = 1: three intervals
    /// let s = Spline::new(&via, &[0.3, 1.0, 0.3]).unwrap();
    /// assert_eq!(s.knot_count(), 4);
    /// let err = Spline::new(&via, &[0.3, -1.0, 0.3]).unwrap_err();
    /// assert_eq!(err, SplineError::BadInterval { index: 1, value: -1.0 });
    /// ```
    pub fn new(via: &DMatrix<f64>, h: &[f64]) -> Result<Self, SplineError> {
        if via.nrows() < 2 {
            return Err(SplineError::TooFewPoints { got: via.nrows() });
        }
        Self::with_layout(via, KnotLayout::paper(via.nrows() - 1), h, &[])
    }

    /// Builds the spline through `via` (rad) with the knots of `layout`, interval lengths `h`
    /// (s, one per gap between consecutive knots: `layout.knot_count() - 1`) and the positions
    /// of the free knots `free` (rad, joint-major: `free[j * layout.free_count() + p]`).
    ///
    /// # Errors
    /// As [`Spline::new`], and [`SplineError::LayoutSegments`], [`SplineError::WrongFreeCount`],
    /// [`SplineError::NonFiniteFree`].
    ///
    /// # Example
    /// ```
    /// use cubearm::spline::{KnotLayout, Spline};
    /// use nalgebra::DMatrix;
    /// let via = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    /// let layout = KnotLayout::uniform(1, 3).unwrap(); // P0, virtual, free, virtual, P1
    /// let s = Spline::with_layout(&via, layout, &[0.3, 0.7, 0.7, 0.3], &[0.6]).unwrap();
    /// let mut q = [0.0];
    /// s.position_at(1.0, &mut q); // the free knot, at t = 0.3 + 0.7
    /// assert!((q[0] - 0.6).abs() < 1e-12);
    /// ```
    pub fn with_layout(
        via: &DMatrix<f64>,
        layout: KnotLayout,
        h: &[f64],
        free: &[f64],
    ) -> Result<Self, SplineError> {
        if via.nrows() < 2 {
            return Err(SplineError::TooFewPoints { got: via.nrows() });
        }
        if via.ncols() == 0 {
            return Err(SplineError::NoJoints);
        }
        for j in 0..via.ncols() {
            for p in 0..via.nrows() {
                let value = via[(p, j)];
                if !value.is_finite() {
                    return Err(SplineError::NonFiniteVia {
                        point: p,
                        joint: j + 1,
                        value,
                    });
                }
            }
        }
        let (m, joints) = (via.nrows() - 1, via.ncols());
        if layout.segments() != m {
            return Err(SplineError::LayoutSegments {
                expected: m,
                got: layout.segments(),
            });
        }
        let kinds = layout.kinds();
        let n = kinds.len();
        let mut via_knots = vec![0; m + 1];
        let mut free_knots = Vec::with_capacity(layout.free_count());
        for (k, kind) in kinds.iter().enumerate() {
            match *kind {
                KnotKind::Via(p) => via_knots[p] = k,
                KnotKind::Free(_) => free_knots.push(k),
                KnotKind::Virtual => {}
            }
        }
        let mut s = Spline {
            via: via.clone(),
            layout,
            kinds,
            via_knots,
            free_knots,
            h: vec![1.0; n - 1],
            t: vec![0.0; n],
            q: DMatrix::zeros(n, joints),
            alpha: DMatrix::zeros(n, joints),
            sys: Tridiag::default(),
        };
        s.sys.resize(n - 2);
        for j in 0..joints {
            for p in 0..=m {
                let k = s.via_knots[p];
                s.q[(k, j)] = via[(p, j)];
            }
        }
        s.set_free(free)?;
        s.rebuild(h)?;
        Ok(s)
    }

    /// Sets the free knot positions (rad, joint-major) without rebuilding; call
    /// [`Spline::rebuild`] next. On an error the spline is left unchanged.
    fn set_free(&mut self, free: &[f64]) -> Result<(), SplineError> {
        let nf = self.free_count();
        if free.len() != nf * self.joints() {
            return Err(SplineError::WrongFreeCount {
                expected: nf * self.joints(),
                got: free.len(),
            });
        }
        if let Some((index, &value)) = free.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SplineError::NonFiniteFree { index, value });
        }
        for j in 0..self.joints() {
            for (p, &k) in self.free_knots.iter().enumerate() {
                self.q[(k, j)] = free[j * nf + p];
            }
        }
        Ok(())
    }

    /// Rebuilds with new interval lengths `h` (s) and free knot positions `free` (rad,
    /// joint-major), reusing every buffer. On a validation error the spline is left unchanged.
    ///
    /// # Errors
    /// As [`Spline::rebuild`] and [`Spline::with_layout`].
    pub fn rebuild_with(&mut self, h: &[f64], free: &[f64]) -> Result<(), SplineError> {
        self.check_h(h)?;
        self.set_free(free)?;
        self.rebuild(h)
    }

    fn check_h(&self, h: &[f64]) -> Result<(), SplineError> {
        if h.len() != self.h.len() {
            return Err(SplineError::WrongIntervalCount {
                expected: self.h.len(),
                got: h.len(),
            });
        }
        if let Some((index, &value)) = h
            .iter()
            .enumerate()
            .find(|(_, &v)| !(v.is_finite() && v > 0.0))
        {
            return Err(SplineError::BadInterval { index, value });
        }
        Ok(())
    }

    /// Re-times the spline with new interval lengths `h` (s), reusing every buffer (no
    /// allocation). On a validation error the spline is left unchanged.
    ///
    /// # Errors
    /// [`SplineError::WrongIntervalCount`], [`SplineError::BadInterval`];
    /// [`SplineError::Singular`] only after floating-point overflow (then the contents are
    /// unspecified).
    pub fn rebuild(&mut self, h: &[f64]) -> Result<(), SplineError> {
        self.check_h(h)?;
        self.h.copy_from_slice(h);
        for (k, &hk) in h.iter().enumerate() {
            self.t[k + 1] = self.t[k] + hk;
        }
        self.assemble();
        self.sys.factor().map_err(|_| SplineError::Singular)?;
        let n = self.t.len();
        for j in 0..self.joints() {
            self.fill_rhs(j);
            let mut col = self.alpha.column_mut(j);
            let x = &mut col.as_mut_slice()[1..n - 1];
            self.sys.solve_in_place(x);
            let (h0, hl) = (self.h[0], self.h[n - 2]);
            self.q[(1, j)] = self.q[(0, j)] + h0 * h0 * self.alpha[(1, j)] / 6.0;
            self.q[(n - 2, j)] = self.q[(n - 1, j)] + hl * hl * self.alpha[(n - 2, j)] / 6.0;
        }
        Ok(())
    }

    /// Fills the tridiagonal matrix for the current `h` (rows `r = k - 1`, knots `k = 1..n-2`).
    fn assemble(&mut self) {
        let n = self.t.len();
        let h = &self.h;
        let sys = &mut self.sys;
        for k in 1..=n - 2 {
            let r = k - 1;
            sys.diag[r] = 2.0 * (h[k - 1] + h[k]);
            sys.sub[r] = if k >= 2 { h[k - 1] } else { 0.0 };
            sys.sup[r] = if k + 3 <= n { h[k] } else { 0.0 };
        }
        // q_1 = q_0 + h_0^2 a_1 / 6: q_1 enters rows k = 1 (as q_k) and k = 2 (as q_{k-1}).
        let c = h[0] * h[0] / 6.0;
        sys.diag[0] += c * (6.0 / h[1] + 6.0 / h[0]);
        sys.sub[1] += c * (-6.0 / h[1]);
        // q_{n-2} = q_{n-1} + h_{n-2}^2 a_{n-2} / 6: rows k = n-2 (as q_k), k = n-3 (as q_{k+1}).
        let c = h[n - 2] * h[n - 2] / 6.0;
        sys.diag[n - 3] += c * (6.0 / h[n - 2] + 6.0 / h[n - 3]);
        sys.sup[n - 4] += c * (-6.0 / h[n - 3]);
    }

    /// Writes the right-hand side of joint `j` into rows `1..n-2` of `alpha`'s column
    /// (virtual positions replaced by the end points, i.e. their value at `a = 0`).
    fn fill_rhs(&mut self, j: usize) {
        let n = self.t.len();
        let q = self.q.column(j);
        let anchor = |k: usize| {
            if k == 1 {
                q[0]
            } else if k == n - 2 {
                q[n - 1]
            } else {
                q[k]
            }
        };
        for k in 1..=n - 2 {
            let (hp, hk) = (self.h[k - 1], self.h[k]);
            let b = 6.0 * (anchor(k + 1) - anchor(k)) / hk - 6.0 * (anchor(k) - anchor(k - 1)) / hp;
            self.alpha[(k, j)] = b;
        }
        self.alpha[(0, j)] = 0.0;
        self.alpha[(n - 1, j)] = 0.0;
    }

    /// Adds `dR/dx` (partials at fixed knot accelerations; the virtual positions move with
    /// `h_0` and `h_{n-2}`) of joint `j` into `out`, row-major `(n - 2) x (n - 1 + free)`: row
    /// `r` is knot `r + 1`'s residual, column `l < n - 1` the derivative w.r.t. `h_l`, column
    /// `n - 1 + p` w.r.t. free knot `p`'s position (of joint `j`).
    pub(crate) fn residual_dx(&self, j: usize, out: &mut [f64]) {
        let n = self.t.len();
        let nh = n - 1 + self.free_count();
        let (h, a, q) = (&self.h, self.alpha.column(j), self.q.column(j));
        let mut add = |k: usize, l: usize, v: f64| out[(k - 1) * nh + l] += v;
        for (l, &hl) in h.iter().enumerate() {
            // Row k = l + 1 contains h_l as its h_{k-1}.
            let k = l + 1;
            if k <= n - 2 {
                add(
                    k,
                    l,
                    a[k - 1] + 2.0 * a[k] - 6.0 * (q[k] - q[k - 1]) / (hl * hl),
                );
            }
            // Row k = l contains h_l as its h_k.
            let k = l;
            if (1..=n - 2).contains(&k) {
                add(
                    k,
                    l,
                    2.0 * a[k] + a[k + 1] + 6.0 * (q[k + 1] - q[k]) / (hl * hl),
                );
            }
        }
        let dq = h[0] * a[1] / 3.0; // d q_1 / d h_0; q_1 is in rows 1 (as q_k) and 2 (as q_{k-1})
        add(1, 0, (6.0 / h[1] + 6.0 / h[0]) * dq);
        add(2, 0, (-6.0 / h[1]) * dq);
        let l = n - 2;
        let dq = h[l] * a[l] / 3.0; // d q_{n-2} / d h_{n-2}; rows n-2 (as q_k), n-3 (as q_{k+1})
        add(n - 2, l, (6.0 / h[l] + 6.0 / h[n - 3]) * dq);
        add(n - 3, l, (-6.0 / h[n - 3]) * dq);
        // R_k = ... - 6 (q_{k+1} - q_k)/h_k + 6 (q_k - q_{k-1})/h_{k-1}: a free q_p enters rows
        // kp - 1, kp, kp + 1 (never rows 0 or n - 1: free knots are not next to the ends)
        for (p, &kp) in self.free_knots.iter().enumerate() {
            let c = n - 1 + p;
            add(kp - 1, c, -6.0 / h[kp - 1]);
            add(kp, c, 6.0 / h[kp] + 6.0 / h[kp - 1]);
            add(kp + 1, c, -6.0 / h[kp]);
        }
    }

    /// Solves the factored system in place for `width` right-hand sides stored row-major in
    /// `x` (`(m + 1) x width`).
    pub(crate) fn solve_rows_in_place(&self, x: &mut [f64], width: usize) {
        self.sys.solve_rows_in_place(x, width);
    }
}
