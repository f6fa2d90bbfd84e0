//! The arm's rigid-body dynamics as the planner's inverse dynamics.

use super::{InverseDynamics, TorquePartials};
use crate::dynamics::{mass_matrix_into, rnea, rnea_batch, rnea_vjp};
use crate::model::MAX_DOF;
use crate::Robot;

impl InverseDynamics for Robot {
    fn joints(&self) -> usize {
        self.dof()
    }

    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        tau.copy_from_slice(&rnea(self, q, qd, qdd));
    }

    /// The four-lane [`rnea_batch`] (about twice as fast per state as single calls, the same
    /// torques bit for bit).
    fn rnea_batch(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        rnea_batch(self, q, qd, qdd, tau);
    }

    /// `d tau / d qdd` is the mass matrix (CRBA), exactly; `d tau / d qd` by central differences,
    /// exact up to rounding because tau is quadratic in qd (without Coulomb friction, whose
    /// sign step has no derivative); `d tau / d q` by central differences (truncation ~1e-11
    /// relative). 4 n + 1 RNEA calls and one CRBA instead of 6 n + 1 RNEA calls.
    fn rnea_partials(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut TorquePartials) {
        let n = self.dof();
        out.tau.copy_from_slice(&rnea(self, q, qd, qdd));
        let mut m = [0.0; MAX_DOF * MAX_DOF];
        mass_matrix_into(self, q, &mut m);
        out.d_qdd.copy_from_slice(&m[..n * n]);
        let step = f64::EPSILON.cbrt();
        for which in 0..2 {
            for c in 0..n {
                let (mut qp, mut qdp) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
                qp[..n].copy_from_slice(q);
                qdp[..n].copy_from_slice(qd);
                let (mut qm, mut qdm) = (qp, qdp);
                let base = if which == 0 { q[c] } else { qd[c] };
                let e = step * base.abs().max(1.0);
                if which == 0 {
                    qp[c] += e;
                    qm[c] -= e;
                } else {
                    qdp[c] += e;
                    qdm[c] -= e;
                }
                let tp = rnea(self, &qp[..n], &qdp[..n], qdd);
                let tm = rnea(self, &qm[..n], &qdm[..n], qdd);
                let d = if which == 0 {
                    &mut out.d_q
                } else {
                    &mut out.d_qd
                };
                for r in 0..n {
                    d[r * n + c] = (tp[r] - tm[r]) / (2.0 * e);
                }
            }
        }
    }

    /// Exact, by the adjoint of the RNEA ([`rnea_vjp`]).
    fn weighted_partials(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        c: &[f64],
        _scratch: &mut TorquePartials,
        beta: &mut [[f64; 3]],
    ) {
        let g = rnea_vjp(self, q, qd, qdd, c, true, true);
        for (k, b) in beta.iter_mut().enumerate() {
            *b = [g.d_q[k], g.d_qd[k], g.d_qdd[k]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::central_differences;

    #[test]
    fn partials_match_plain_central_differences() {
        let r = Robot::powercube6();
        let (q, qd, qdd) = (
            [0.3, -0.8, -1.1, 0.4, 0.9, -0.2],
            [0.5, -0.3, 0.2, 1.0, -0.7, 0.4],
            [1.0, 2.0, -1.5, 0.5, 3.0, -2.0],
        );
        let (mut a, mut b) = (TorquePartials::new(6), TorquePartials::new(6));
        r.rnea_partials(&q, &qd, &qdd, &mut a);
        central_differences(&r, &q, &qd, &qdd, &mut b);
        for (x, y) in [(&a.d_q, &b.d_q), (&a.d_qd, &b.d_qd), (&a.d_qdd, &b.d_qdd)] {
            for (u, v) in x.iter().zip(y.iter()) {
                assert!((u - v).abs() < 1e-7 * (1.0 + v.abs()), "{u} vs {v}");
            }
        }
    }
}
