//! Identities between the dynamics algorithms, for the built-in arms, the test arms and random
//! arms of 1 to 10 joints with revolute and prismatic joints (the independent checks against
//! Pinocchio are in the Python tests).
use cubearm::dynamics::{
    coriolis, forward_dynamics, gravity, mass_matrix, mass_matrix_into, nonlinear_effects, rnea,
    rnea_with,
};
use cubearm::{model::Inertial, Robot};
use nalgebra::{DVector, Matrix3, Vector3};
use proptest::prelude::*;

mod arms;

fn builtins() -> Vec<Robot> {
    let p = Robot::powercube6()
        .with_payload(Inertial {
            mass: 0.8,
            com: Vector3::new(0.01, -0.02, 0.06),
            inertia: Matrix3::from_diagonal(&Vector3::new(2e-3, 3e-3, 1.5e-3)),
        })
        .unwrap();
    let mut all = vec![Robot::powercube6(), Robot::puma560(), p];
    all.extend(arms::test_arms());
    all
}

/// A random arm of 1 to 10 joints and a state of it: joint values in its limits, velocities in
/// +-2, accelerations in +-5.
fn arm_and_state() -> impl Strategy<Value = (Robot, Vec<f64>, Vec<f64>, Vec<f64>)> {
    (1usize..=10, any::<u64>()).prop_map(|(dof, seed)| {
        let r = arms::random_arm(dof, seed);
        let mut g = arms::Lcg(seed ^ 0x9e37_79b9_7f4a_7c15);
        let q = arms::random_q(&r, &mut g);
        let qd = (0..dof).map(|_| g.uniform(-2.0, 2.0)).collect();
        let qdd = (0..dof).map(|_| g.uniform(-5.0, 5.0)).collect();
        (r, q, qd, qdd)
    })
}

/// `max |a - b| <= tol * max(1, max |b|)`.
fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol * scale)
}

/// Every identity on one arm and state.
fn identities(r: &Robot, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), TestCaseError> {
    let n = r.dof();
    let zero = vec![0.0; n];
    // rnea(q, 0, 0) without friction is the gravity torque
    prop_assert!(close(&rnea(r, q, &zero, &zero), &gravity(r, q), 1e-13));
    // the mass matrix: symmetric, positive definite, its columns the RNEA of unit accelerations
    let m = mass_matrix(r, q);
    prop_assert!((&m - m.transpose()).amax() <= 1e-13 * m.amax().max(1.0));
    for k in 0..n {
        let mut e = vec![0.0; n];
        e[k] = 1.0;
        let col = rnea_with(r, q, &zero, &e, false, false);
        let mk: Vec<f64> = (0..n).map(|i| m[(i, k)]).collect();
        prop_assert!(close(&mk, &col, 1e-12), "{}: column {k}", r.name);
    }
    prop_assert!(
        m.clone().cholesky().is_some(),
        "{}: M not positive definite",
        r.name
    );
    let mut flat = vec![0.0; n * n];
    mass_matrix_into(r, q, &mut flat);
    prop_assert_eq!(DMatrixRows(&m), flat);
    // tau = M qdd + C qd + F + G
    let tau = rnea(r, q, qd, qdd);
    let mq = &m * DVector::from_column_slice(qdd);
    let nle = nonlinear_effects(r, q, qd);
    let split: Vec<f64> = (0..n).map(|i| mq[i] + nle[i]).collect();
    prop_assert!(close(&tau, &split, 1e-11), "{}", r.name);
    let c = coriolis(r, q, qd);
    let g = gravity(r, q);
    let friction = |i: usize| {
        let f = &r.joints[i].friction;
        f.viscous * qd[i] + f.coulomb * qd[i].signum() * (qd[i] != 0.0) as u8 as f64
    };
    let cg: Vec<f64> = (0..n).map(|i| c[i] + g[i] + friction(i)).collect();
    prop_assert!(close(&nle, &cg, 1e-12), "{}", r.name);
    // forward dynamics inverts the RNEA
    let back = forward_dynamics(r, q, qd, &tau).unwrap();
    prop_assert!(
        close(&back, qdd, 1e-8),
        "{}: {:?} vs {:?}",
        r.name,
        back,
        qdd
    );
    // the kinetic energy is positive
    let v = DVector::from_column_slice(qd);
    prop_assert!(v.dot(&(&m * &v)) > 0.0 || v.norm() == 0.0);
    Ok(())
}

/// A matrix's entries row by row, to compare with a row-major buffer.
#[allow(non_snake_case)]
fn DMatrixRows(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    m.transpose().iter().copied().collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    #[test]
    fn identities_hold_for_random_arms_of_1_to_10_joints((r, q, qd, qdd) in arm_and_state()) {
        identities(&r, &q, &qd, &qdd)?;
    }

    #[test]
    fn identities_hold_for_the_built_in_and_test_arms(seed in any::<u64>()) {
        for r in builtins() {
            let mut g = arms::Lcg(seed);
            let q = arms::random_q(&r, &mut g);
            let qd: Vec<f64> = (0..r.dof()).map(|_| g.uniform(-2.0, 2.0)).collect();
            let qdd: Vec<f64> = (0..r.dof()).map(|_| g.uniform(-5.0, 5.0)).collect();
            identities(&r, &q, &qd, &qdd)?;
        }
    }
}

#[test]
fn friction_enters_rnea_only() {
    let mut m = Robot::powercube6().into_model();
    m.joints[2].friction.viscous = 0.5;
    m.joints[2].friction.coulomb = 1.5;
    let r = Robot::new(m).unwrap();
    let q = [0.1; 6];
    let qd = [0.0, 0.0, 2.0, 0.0, 0.0, 0.0];
    let with = rnea(&r, &q, &qd, &[0.0; 6]);
    let without = rnea_with(&r, &q, &qd, &[0.0; 6], true, false);
    assert!((with[2] - without[2] - (0.5 * 2.0 + 1.5)).abs() < 1e-12);
}

#[test]
fn gravity_is_given_in_the_world_frame() {
    // the ceiling-mounted PUMA: turned 180 deg about x, so world -z gravity is +z in its base;
    // the same arm upright with gravity +z gives the same torques
    let hung = arms::test_arm("puma_ceiling");
    let mut upright = hung.model().clone();
    upright.base = cubearm::Frame::identity();
    upright.gravity = Vector3::new(0.0, 0.0, 9.81);
    let upright = Robot::new(upright).unwrap();
    let q = [0.3, -0.7, 0.9, 0.2, -0.4, 1.1];
    let (a, b) = (gravity(&hung, &q), gravity(&upright, &q));
    assert!(close(&a, &b, 1e-14), "{a:?} vs {b:?}");
    assert!(a.iter().any(|v| v.abs() > 1.0));
}

#[test]
#[should_panic(expected = "rnea: q: expected 7 joint values, got 6")]
fn a_state_of_the_wrong_length_is_named() {
    let r = arms::test_arm("panda");
    rnea(&r, &[0.0; 6], &[0.0; 7], &[0.0; 7]);
}

#[test]
fn huge_values_are_refused_and_what_loads_stays_finite() {
    // a file that loads gives finite dynamics; values out of the physical ranges do not load
    let pc6 = cubearm::model::builtin_toml("powercube6").unwrap();
    for (from, to, key) in [
        (
            "d = 0.5",
            "d = 1e300",
            "joint 4 (joint4) d: must be within +-100 m",
        ),
        (
            "gravity = [0.0, 0.0, -9.81]",
            "gravity = [0.0, 0.0, -1e308]",
            "robot.gravity[2]",
        ),
        (
            "mass = 1.45",
            "mass = 1e200",
            "joint 4 (joint4) link.mass: must be in [0, 1e5] kg",
        ),
        (
            "max_torque = 73.0",
            "max_torque = 1e300",
            "joint 4 (joint4) limits.max_torque",
        ),
        (
            "gear_ratio = 161.0",
            "gear_ratio = 0.0",
            "joint 1 (joint1) motor.gear_ratio",
        ),
    ] {
        let e = Robot::from_toml(&pc6.replacen(from, to, 1), "x.toml").unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
    }
    let r = Robot::powercube6();
    let t = rnea(&r, &[1e3; 6], &[1e3; 6], &[1e6; 6]);
    assert!(t.iter().all(|v| v.is_finite()));
}
