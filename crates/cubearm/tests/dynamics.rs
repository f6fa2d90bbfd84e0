//! Identities between the dynamics algorithms (the independent checks against Pinocchio are in
//! the Python tests).
use cubearm::dynamics::{
    coriolis, forward_dynamics, gravity, mass_matrix, nonlinear_effects, rnea, rnea_with,
};
use cubearm::{model::Inertial, Robot};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

fn state() -> impl Strategy<Value = ([f64; 6], [f64; 6], [f64; 6])> {
    (
        prop::array::uniform6(-3.0f64..3.0),
        prop::array::uniform6(-2.0f64..2.0),
        prop::array::uniform6(-5.0f64..5.0),
    )
}

fn robots() -> Vec<Robot> {
    let p = Robot::powercube6()
        .with_payload(Inertial {
            mass: 0.8,
            com: Vector3::new(0.01, -0.02, 0.06),
            inertia: Matrix3::from_diagonal(&Vector3::new(2e-3, 3e-3, 1.5e-3)),
        })
        .unwrap();
    vec![Robot::powercube6(), Robot::puma560(), p]
}

proptest! {
    #[test]
    fn rnea_at_rest_is_gravity((q, _, _) in state()) {
        for r in robots() {
            let a = rnea(&r, &q, &[0.0; 6], &[0.0; 6]);
            let g = gravity(&r, &q);
            for j in 0..6 { prop_assert!((a[j] - g[j]).abs() < 1e-12); }
        }
    }

    #[test]
    fn mass_matrix_columns_from_rnea((q, _, _) in state()) {
        for r in robots() {
            let m = mass_matrix(&r, &q);
            prop_assert!((m - m.transpose()).amax() < 1e-14);
            for k in 0..6 {
                let mut e = [0.0; 6];
                e[k] = 1.0;
                let col = rnea_with(&r, &q, &[0.0; 6], &e, false, false);
                for i in 0..6 { prop_assert!((m[(i, k)] - col[i]).abs() < 1e-12, "{} {} {}", i, k, m[(i, k)] - col[i]); }
            }
            prop_assert!(m.cholesky().is_some());
        }
    }

    #[test]
    fn rnea_splits_into_m_c_g((q, qd, qdd) in state()) {
        for r in robots() {
            let tau = rnea(&r, &q, &qd, &qdd);
            let m = mass_matrix(&r, &q);
            let c = coriolis(&r, &q, &qd);
            let g = gravity(&r, &q);
            for i in 0..6 {
                let mq: f64 = (0..6).map(|k| m[(i, k)] * qdd[k]).sum();
                prop_assert!((tau[i] - (mq + c[i] + g[i])).abs() < 1e-10);
            }
            let nle = nonlinear_effects(&r, &q, &qd);
            for i in 0..6 { prop_assert!((nle[i] - (c[i] + g[i])).abs() < 1e-12); }
        }
    }

    #[test]
    fn forward_dynamics_inverts_rnea((q, qd, qdd) in state()) {
        for r in robots() {
            let tau = rnea(&r, &q, &qd, &qdd);
            let back = forward_dynamics(&r, &q, &qd, &tau).unwrap();
            for i in 0..6 { prop_assert!((back[i] - qdd[i]).abs() < 1e-8, "{:?} vs {:?}", back, qdd); }
        }
    }

    #[test]
    fn kinetic_energy_from_mass_matrix_is_positive((q, qd, _) in state()) {
        let r = Robot::powercube6();
        let m = mass_matrix(&r, &q);
        let v = nalgebra::Vector6::from_row_slice(&qd);
        prop_assert!((v.transpose() * m * v)[0] > 0.0);
    }
}

#[test]
fn friction_enters_rnea_only() {
    let mut r = Robot::powercube6();
    r.joints[2].friction.viscous = 0.5;
    r.joints[2].friction.coulomb = 1.5;
    let q = [0.1; 6];
    let qd = [0.0, 0.0, 2.0, 0.0, 0.0, 0.0];
    let with = rnea(&r, &q, &qd, &[0.0; 6]);
    let without = rnea_with(&r, &q, &qd, &[0.0; 6], true, false);
    assert!((with[2] - without[2] - (0.5 * 2.0 + 1.5)).abs() < 1e-12);
}
