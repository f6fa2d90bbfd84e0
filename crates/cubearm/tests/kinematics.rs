//! FK against the paper-notes' check pose, and the Jacobian against finite differences of FK.
use cubearm::{kinematics, Robot};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

#[test]
fn flange_at_zero_matches_paper_notes() {
    let r = Robot::powercube6();
    let t = kinematics::fk(&r, &[0.0; 6]);
    assert!(
        (t.p - Vector3::new(0.29, 0.0, 0.987)).norm() < 1e-15,
        "{}",
        t.p
    );
    assert!((t.r - Matrix3::identity()).norm() < 1e-15, "{}", t.r);
}

/// Rotation vector of a small rotation from its skew part (sin(angle) axis), accurate where the
/// acos of the trace is not.
fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    let s = 0.5 * (r - r.transpose());
    let v = Vector3::new(s[(2, 1)], s[(0, 2)], s[(1, 0)]);
    let n = v.norm();
    if n < 1e-300 {
        v
    } else {
        v * n.asin() / n
    }
}

proptest! {
    #[test]
    fn jacobian_matches_finite_differences(q in prop::array::uniform6(-3.0f64..3.0)) {
        let r = Robot::powercube6();
        let j = kinematics::jacobian(&r, &q);
        let t0 = kinematics::fk(&r, &q);
        let h = 1e-6;
        for k in 0..6 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let (tp, tm) = (kinematics::fk(&r, &qp), kinematics::fk(&r, &qm));
            let v = (tp.p - tm.p) / (2.0 * h);
            let w = (log_so3(&(tp.r * t0.r.transpose())) - log_so3(&(tm.r * t0.r.transpose()))) / (2.0 * h);
            for i in 0..3 {
                prop_assert!((j[(i, k)] - v[i]).abs() < 1e-7);
                prop_assert!((j[(i + 3, k)] - w[i]).abs() < 1e-7, "k={} i={} j={} w={}", k, i, j[(i+3,k)], w[i]);
            }
        }
    }

    #[test]
    fn link_poses_are_rigid(q in prop::array::uniform6(-6.0f64..6.0)) {
        let r = Robot::puma560();
        for f in kinematics::link_poses(&r, &q) {
            prop_assert!((f.r.transpose() * f.r - Matrix3::identity()).amax() < 1e-14);
            prop_assert!((f.r.determinant() - 1.0).abs() < 1e-14);
        }
    }
}
