//! FK against the paper-notes' check pose, and the Jacobian against finite differences of FK.
use cubearm::{kinematics, Frame, Robot};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

mod arms;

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

/// The Jacobian of the tool frame in world axes against central differences of FK, on any arm.
fn jacobian_against_fk(r: &Robot, q: &[f64]) -> Result<(), TestCaseError> {
    let n = r.dof();
    let j = kinematics::jacobian(r, q);
    prop_assert_eq!(j.shape(), (6, n));
    let t0 = kinematics::fk(r, q);
    let h = 1e-6;
    for k in 0..n {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[k] += h;
        qm[k] -= h;
        let (tp, tm) = (kinematics::fk(r, &qp), kinematics::fk(r, &qm));
        let v = (tp.p - tm.p) / (2.0 * h);
        let w =
            (log_so3(&(tp.r * t0.r.transpose())) - log_so3(&(tm.r * t0.r.transpose()))) / (2.0 * h);
        for i in 0..3 {
            prop_assert!(
                (j[(i, k)] - v[i]).abs() < 1e-7,
                "{} joint {k} row {i}: {} vs {}",
                r.name,
                j[(i, k)],
                v[i]
            );
            prop_assert!(
                (j[(i + 3, k)] - w[i]).abs() < 1e-7,
                "{} joint {k} row {}: {} vs {}",
                r.name,
                i + 3,
                j[(i + 3, k)],
                w[i]
            );
        }
    }
    Ok(())
}

/// FK is the product of the base, the MDH rows and the tool, and the last link pose is the
/// flange (world frame).
fn fk_is_base_rows_tool(r: &Robot, q: &[f64]) -> Result<(), TestCaseError> {
    let mut f = r.base;
    for (joint, v) in r.joints.iter().zip(q) {
        f = f.compose(&kinematics::mdh_transform(&joint.mdh, joint.kind, *v));
    }
    let links = kinematics::link_poses(r, q);
    prop_assert_eq!(links.len(), r.dof());
    let flange = links[r.dof() - 1];
    prop_assert!((flange.p - f.p).amax() < 1e-13 && (flange.r - f.r).amax() < 1e-14);
    let tool = kinematics::fk(r, q);
    let want = f.compose(&r.tool);
    prop_assert!((tool.p - want.p).amax() < 1e-13 && (tool.r - want.r).amax() < 1e-14);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn any_arm_jacobian_and_fk(dof in 1usize..=10, seed in any::<u64>()) {
        let r = arms::random_arm(dof, seed);
        let q = arms::random_q(&r, &mut arms::Lcg(seed ^ 77));
        jacobian_against_fk(&r, &q)?;
        fk_is_base_rows_tool(&r, &q)?;
    }

    #[test]
    fn test_arms_jacobian_and_fk(seed in any::<u64>()) {
        for r in arms::test_arms() {
            let q = arms::random_q(&r, &mut arms::Lcg(seed));
            jacobian_against_fk(&r, &q)?;
            fk_is_base_rows_tool(&r, &q)?;
        }
    }
}

#[test]
fn a_prismatic_joint_slides_along_its_axis() {
    // SCARA: joint 3 slides along z3, which alpha = 180 deg turns downwards
    let r = arms::test_arm("scara4");
    let q = [0.3, -0.5, 0.0, 0.2];
    let mut q2 = q;
    q2[2] = 0.1;
    let (a, b) = (kinematics::fk(&r, &q), kinematics::fk(&r, &q2));
    assert!(
        (b.p - a.p - Vector3::new(0.0, 0.0, -0.1)).amax() < 1e-15,
        "{}",
        b.p - a.p
    );
    assert!((b.r - a.r).amax() < 1e-15);
    // its Jacobian column is the axis, with no angular part
    let j = kinematics::jacobian(&r, &q);
    for (i, want) in [0.0, 0.0, -1.0, 0.0, 0.0, 0.0].iter().enumerate() {
        assert!((j[(i, 2)] - want).abs() < 1e-15, "{}", j.column(2));
    }
}

#[test]
fn base_and_tool_frames_place_the_tool_in_the_world() {
    // the ceiling PUMA at q = 0: base at (0.5, -0.2, 1.6) turned 180 deg about x, 30 about z
    let r = arms::test_arm("puma_ceiling");
    let upright = Robot::puma560();
    let q = [0.2, -0.4, 0.5, 0.1, 0.3, -0.2];
    let flange_in_base = kinematics::fk(&upright, &q);
    let base = Frame::from_xyz_rpy(
        [0.5, -0.2, 1.6],
        [std::f64::consts::PI, 0.0, 30f64.to_radians()],
    );
    let tool = Frame::from_xyz_rpy([0.0, 0.0, 0.12], [std::f64::consts::PI, 0.0, 0.0]);
    let want = base.compose(&flange_in_base).compose(&tool);
    let got = kinematics::fk(&r, &q);
    assert!((got.p - want.p).amax() < 1e-14 && (got.r - want.r).amax() < 1e-14);
}

#[test]
#[should_panic(expected = "fk: q: expected 7 joint values, got 6")]
fn a_configuration_of_the_wrong_length_is_named() {
    kinematics::fk(&arms::test_arm("panda"), &[0.0; 6]);
}
