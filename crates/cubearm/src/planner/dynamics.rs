//! The inverse-dynamics interface the current constraint needs, and its torque partials.

/// Joint torques from the robot state: `tau = ID(q, qd, qdd)` (N m; rad, rad/s, rad/s^2), e.g.
/// the recursive Newton-Euler algorithm of the arm model. All slices have length
/// [`InverseDynamics::joints`].
pub trait InverseDynamics {
    /// Number of joints `J`.
    fn joints(&self) -> usize;

    /// Writes the joint torques (N m) for positions `q` (rad), velocities `qd` (rad/s) and
    /// accelerations `qdd` (rad/s^2) into `tau`.
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]);

    /// Torques of many states: row `r` of the row-major `(n, J)` slices `q` (rad), `qd`
    /// (rad/s), `qdd` (rad/s^2) into row `r` of `tau` (N m). The default calls
    /// [`InverseDynamics::rnea`] row by row; override it where a batch is faster (the arm does:
    /// four states per pass, bit-for-bit the single calls). The dense check uses it.
    ///
    /// # Panics
    /// When the slices' lengths differ or are not a multiple of `J`.
    fn rnea_batch(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        let nj = self.joints();
        assert!(
            q.len() % nj == 0
                && qd.len() == q.len()
                && qdd.len() == q.len()
                && tau.len() == q.len(),
            "rnea_batch: q, qd, qdd and tau must have the same length, a multiple of {nj}"
        );
        for (((q, qd), qdd), tau) in q
            .chunks_exact(nj)
            .zip(qd.chunks_exact(nj))
            .zip(qdd.chunks_exact(nj))
            .zip(tau.chunks_exact_mut(nj))
        {
            self.rnea(q, qd, qdd, tau);
        }
    }

    /// Torques and their partial derivatives w.r.t. `q`, `qd`, `qdd` into `out`.
    ///
    /// The default uses [`central_differences`] (`6 J + 1` calls of [`InverseDynamics::rnea`]);
    /// override it with analytic RNEA derivatives where available.
    fn rnea_partials(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut TorquePartials) {
        central_differences(self, q, qd, qdd, out);
    }

    /// The gradient of the weighted torque sum `c . tau` at one state, written into
    /// `beta[k] = [d/dq_k, d/dqd_k, d/dqdd_k]`; `scratch` holds intermediate partials.
    ///
    /// The default contracts [`InverseDynamics::rnea_partials`] with `c`; override it with a
    /// reverse-mode sweep where available (the arm does: about three RNEA calls).
    fn weighted_partials(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        c: &[f64],
        scratch: &mut TorquePartials,
        beta: &mut [[f64; 3]],
    ) {
        self.rnea_partials(q, qd, qdd, scratch);
        let nj = scratch.joints();
        for (k, b) in beta.iter_mut().enumerate() {
            *b = [0.0; 3];
            for (r, cr) in c.iter().enumerate() {
                b[0] += cr * scratch.d_q[r * nj + k];
                b[1] += cr * scratch.d_qd[r * nj + k];
                b[2] += cr * scratch.d_qdd[r * nj + k];
            }
        }
    }
}

/// Torques and their Jacobians at one state; matrices row-major `J x J`,
/// `d_q[r * J + c] = d tau_r / d q_c` (N m/rad), `d_qd` (N m s/rad), `d_qdd` (N m s^2/rad).
#[derive(Debug, Clone, PartialEq)]
pub struct TorquePartials {
    /// Torques `tau`, N m.
    pub tau: Vec<f64>,
    /// `d tau / d q`, row-major.
    pub d_q: Vec<f64>,
    /// `d tau / d qd`, row-major.
    pub d_qd: Vec<f64>,
    /// `d tau / d qdd`, row-major (the joint-space inertia matrix for rigid-body dynamics).
    pub d_qdd: Vec<f64>,
    work: [Vec<f64>; 5],
}

impl TorquePartials {
    /// Zeroed buffers for `joints` joints (allocated once, reused by every call).
    pub fn new(joints: usize) -> Self {
        let z = vec![0.0; joints];
        let zz = vec![0.0; joints * joints];
        Self {
            tau: z.clone(),
            d_q: zz.clone(),
            d_qd: zz.clone(),
            d_qdd: zz,
            work: [(); 5].map(|_| z.clone()),
        }
    }

    /// Number of joints `J`.
    pub fn joints(&self) -> usize {
        self.tau.len()
    }
}

/// Fills `out` by central finite differences of `dynamics.rnea` (`6 J + 1` calls: 36 + 1
/// for six joints), step `cbrt(eps) * max(1, |x|)`.
///
/// Why finite differences are enough: the truncation error `O(step^2 * tau''')` and the
/// rounding error `O(eps * |tau| / step)` are both about `4e-11` relative for smooth
/// dynamics, six orders below what the optimizer or the gradient tests can see, and the
/// trait stays one method for any dynamics implementation.
pub fn central_differences<D: InverseDynamics + ?Sized>(
    dynamics: &D,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    out: &mut TorquePartials,
) {
    let nj = out.joints();
    assert!(
        q.len() == nj && qd.len() == nj && qdd.len() == nj && dynamics.joints() == nj,
        "state and partials must have the dynamics' joint count"
    );
    dynamics.rnea(q, qd, qdd, &mut out.tau);
    let [x0, x1, x2, tp, tm] = &mut out.work;
    x0.copy_from_slice(q);
    x1.copy_from_slice(qd);
    x2.copy_from_slice(qdd);
    let step = f64::EPSILON.cbrt();
    for which in 0..3 {
        for c in 0..nj {
            let x = [&mut *x0, &mut *x1, &mut *x2];
            let base = x[which][c];
            let e = step * base.abs().max(1.0);
            x[which][c] = base + e;
            dynamics.rnea(x0, x1, x2, tp);
            let x = [&mut *x0, &mut *x1, &mut *x2];
            x[which][c] = base - e;
            dynamics.rnea(x0, x1, x2, tm);
            let x = [&mut *x0, &mut *x1, &mut *x2];
            x[which][c] = base;
            let d = match which {
                0 => &mut out.d_q,
                1 => &mut out.d_qd,
                _ => &mut out.d_qdd,
            };
            for r in 0..nj {
                d[r * nj + c] = (tp[r] - tm[r]) / (2.0 * e);
            }
        }
    }
}

/// Dynamics with no load: zero torque for any state, so the current model reduces to
/// `Igap + KB G |qd|` (the paper's velocity-only part, the dash-dot line of Fig. 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NoLoad {
    /// Number of joints `J`.
    pub joints: usize,
}

impl InverseDynamics for NoLoad {
    fn joints(&self) -> usize {
        self.joints
    }

    fn rnea(&self, _q: &[f64], _qd: &[f64], _qdd: &[f64], tau: &mut [f64]) {
        tau.fill(0.0);
    }

    fn rnea_partials(&self, _q: &[f64], _qd: &[f64], _qdd: &[f64], out: &mut TorquePartials) {
        out.tau.fill(0.0);
        out.d_q.fill(0.0);
        out.d_qd.fill(0.0);
        out.d_qdd.fill(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// tau_0 = sin(q0) qdd1 + q1 qd0^2, tau_1 = cos(q0 q1) + 3 qdd0
    struct Toy;
    impl InverseDynamics for Toy {
        fn joints(&self) -> usize {
            2
        }
        fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
            tau[0] = q[0].sin() * qdd[1] + q[1] * qd[0] * qd[0];
            tau[1] = (q[0] * q[1]).cos() + 3.0 * qdd[0];
        }
    }

    #[test]
    fn central_differences_match_analytic() {
        let (q, qd, qdd) = ([0.3, -1.2], [2.0, 0.5], [-0.7, 1.1]);
        let mut p = TorquePartials::new(2);
        Toy.rnea_partials(&q, &qd, &qdd, &mut p);
        let s = (q[0] * q[1]).sin();
        let want_q = [q[0].cos() * qdd[1], qd[0] * qd[0], -q[1] * s, -q[0] * s];
        let want_qd = [2.0 * q[1] * qd[0], 0.0, 0.0, 0.0];
        let want_qdd = [0.0, q[0].sin(), 3.0, 0.0];
        for k in 0..4 {
            assert!((p.d_q[k] - want_q[k]).abs() < 1e-9, "dq {k}");
            assert!((p.d_qd[k] - want_qd[k]).abs() < 1e-9, "dqd {k}");
            assert!((p.d_qdd[k] - want_qdd[k]).abs() < 1e-9, "dqdd {k}");
        }
    }
}
