//! The arm's rigid-body dynamics as the planner's inverse dynamics.

use super::{InverseDynamics, TorquePartials};
use crate::dynamics::{mass_matrix, rnea, rnea_vjp};
use crate::model::{Robot, DOF};

fn arr(x: &[f64]) -> [f64; DOF] {
    let mut a = [0.0; DOF];
    a.copy_from_slice(x);
    a
}

impl InverseDynamics for Robot {
    fn joints(&self) -> usize {
        DOF
    }

    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        tau.copy_from_slice(&rnea(self, &arr(q), &arr(qd), &arr(qdd)));
    }

    /// `d tau / d qdd` is the mass matrix (CRBA), exactly; `d tau / d qd` by central differences,
    /// exact up to rounding because tau is quadratic in qd (without Coulomb friction, whose
    /// sign step has no derivative); `d tau / d q` by central differences (truncation ~1e-11
    /// relative). 25 RNEA calls and one CRBA instead of 37 RNEA calls.
    fn rnea_partials(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut TorquePartials) {
        let (q0, qd0, qdd0) = (arr(q), arr(qd), arr(qdd));
        out.tau.copy_from_slice(&rnea(self, &q0, &qd0, &qdd0));
        let m = mass_matrix(self, &q0);
        for r in 0..DOF {
            for c in 0..DOF {
                out.d_qdd[r * DOF + c] = m[(r, c)];
            }
        }
        let step = f64::EPSILON.cbrt();
        for which in 0..2 {
            for c in 0..DOF {
                let (mut qp, mut qdp) = (q0, qd0);
                let (mut qm, mut qdm) = (q0, qd0);
                let base = if which == 0 { q0[c] } else { qd0[c] };
                let e = step * base.abs().max(1.0);
                if which == 0 {
                    qp[c] += e;
                    qm[c] -= e;
                } else {
                    qdp[c] += e;
                    qdm[c] -= e;
                }
                let tp = rnea(self, &qp, &qdp, &qdd0);
                let tm = rnea(self, &qm, &qdm, &qdd0);
                let d = if which == 0 {
                    &mut out.d_q
                } else {
                    &mut out.d_qd
                };
                for r in 0..DOF {
                    d[r * DOF + c] = (tp[r] - tm[r]) / (2.0 * e);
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
        let g = rnea_vjp(self, &arr(q), &arr(qd), &arr(qdd), &arr(c), true, true);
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
