//! A [`Model`] as the numerical solver's [`Chain`]: the flange in the base frame (MDH frame 0),
//! the frame [`crate::ik::IkSolver::solve_into`] is given (the tool pose in the world becomes
//! it by `base^-1 T tool^-1`, so one FK of the bare chain per step).

use super::Chain;
use crate::kinematics::chain_poses_into;
use crate::model::{Frame, JointKind, Model, MAX_DOF};
use nalgebra::{Vector3, Vector6};

impl Chain for Model {
    fn dof(&self) -> usize {
        self.joints.len()
    }

    fn limits(&self, j: usize) -> (f64, f64) {
        let l = &self.joints[j].limits;
        (l.q_min, l.q_max)
    }

    fn periodic(&self, j: usize) -> bool {
        self.joints[j].kind == JointKind::Revolute
    }

    /// The flange pose in the base frame and its geometric Jacobian in base axes, from one pass
    /// over the link frames (the core's const-generic FK kernel).
    fn pose_jacobian(&self, q: &[f64], jac: &mut [Vector6<f64>]) -> Frame {
        let n = self.dof();
        let mut poses = [Frame::identity(); MAX_DOF];
        chain_poses_into(self, q, &mut poses);
        let flange = poses[n - 1];
        for (i, f) in poses[..n].iter().enumerate() {
            let z: Vector3<f64> = f.r.column(2).into_owned();
            jac[i] = match self.joints[i].kind {
                JointKind::Revolute => {
                    let v = z.cross(&(flange.p - f.p));
                    Vector6::new(v.x, v.y, v.z, z.x, z.y, z.z)
                }
                JointKind::Prismatic => Vector6::new(z.x, z.y, z.z, 0.0, 0.0, 0.0),
            };
        }
        flange
    }

    /// Frame 1's origin (fixed: joint 1 turns or slides about its own axis through it) and the
    /// sum of the later links' lengths `|(a_i, d_i)|`, a prismatic joint's `d` at the farther
    /// end of its range.
    fn reach(&self) -> Option<(Vector3<f64>, f64)> {
        let r0 = &self.joints[0].mdh;
        let d0 = match self.joints[0].kind {
            JointKind::Revolute => r0.d,
            // a prismatic joint 1 moves frame 1's origin: measure from frame 0's instead
            JointKind::Prismatic => 0.0,
        };
        let o1 = Vector3::new(r0.a, -r0.sin_alpha * d0, r0.cos_alpha * d0);
        let mut sum = if self.joints[0].kind == JointKind::Prismatic {
            let l = &self.joints[0].limits;
            r0.a.hypot((r0.d + l.q_min).abs().max((r0.d + l.q_max).abs()))
        } else {
            0.0
        };
        for j in &self.joints[1..] {
            let d = match j.kind {
                JointKind::Revolute => j.mdh.d.abs(),
                JointKind::Prismatic => (j.mdh.d + j.limits.q_min)
                    .abs()
                    .max((j.mdh.d + j.limits.q_max).abs()),
            };
            sum += j.mdh.a.hypot(d);
        }
        sum.is_finite().then_some((o1, sum))
    }

    fn label(&self, j: usize) -> String {
        format!("{} ({})", j + 1, self.joints[j].name)
    }
}
