//! The RNEA adjoint (`rnea_vjp`) against central differences of `rnea` and the CRBA mass matrix.
#![allow(clippy::needless_range_loop)] // index loops read clearer for Jacobian entries
use cubearm::dynamics::{mass_matrix, rnea, rnea_vjp, rnea_with};
use cubearm::{model::Inertial, Robot};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

mod arms;

/// d(c . tau)/dx_k by central differences on an arm of any dof (step 1e-6).
fn fd_any(r: &Robot, x: &[Vec<f64>; 3], c: &[f64], which: usize, k: usize, grav: bool) -> f64 {
    let e = 1e-6;
    let mut s = [0.0; 2];
    for (n, d) in [e, -e].into_iter().enumerate() {
        let mut y = x.clone();
        y[which][k] += d;
        let t = rnea_with(r, &y[0], &y[1], &y[2], grav, true);
        s[n] = t.iter().zip(c).map(|(a, b)| a * b).sum();
    }
    (s[0] - s[1]) / (2.0 * e)
}

fn robots() -> Vec<Robot> {
    let mut p = Robot::powercube6()
        .with_payload(Inertial {
            mass: 0.8,
            com: Vector3::new(0.01, -0.02, 0.06),
            inertia: Matrix3::from_diagonal(&Vector3::new(2e-3, 3e-3, 1.5e-3)),
        })
        .unwrap()
        .into_model();
    for (j, joint) in p.joints.iter_mut().enumerate() {
        joint.friction.viscous = 0.1 * (j + 1) as f64;
        joint.friction.coulomb = 0.05;
    }
    vec![
        Robot::powercube6(),
        Robot::puma560(),
        Robot::new(p).unwrap(),
    ]
}

/// d(c . tau)/dx_k by central differences (step 1e-6: truncation ~1e-12 on these scales).
fn fd(r: &Robot, x: [[f64; 6]; 3], c: &[f64; 6], which: usize, k: usize, grav: bool) -> f64 {
    let e = 1e-6;
    let mut s = [0.0; 2];
    for (n, d) in [e, -e].into_iter().enumerate() {
        let mut y = x;
        y[which][k] += d;
        let t = rnea_with(r, &y[0], &y[1], &y[2], grav, true);
        s[n] = t.iter().zip(c).map(|(a, b)| a * b).sum();
    }
    (s[0] - s[1]) / (2.0 * e)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn vjp_matches_central_differences_on_arms_of_1_to_10_joints(
        dof in 1usize..=10,
        seed in any::<u64>(),
        grav in any::<bool>(),
    ) {
        // random arms: every fourth joint prismatic, base and tool frames, payload, friction
        let r = arms::random_arm(dof, seed);
        let mut g = arms::Lcg(seed ^ 0x51);
        let q = arms::random_q(&r, &mut g);
        // keep the Coulomb step away from the finite-difference stencil
        let qd: Vec<f64> = (0..dof).map(|_| {
            let v = g.uniform(-2.0, 2.0);
            if v.abs() < 1e-3 { 0.5 } else { v }
        }).collect();
        let qdd: Vec<f64> = (0..dof).map(|_| g.uniform(-5.0, 5.0)).collect();
        let c: Vec<f64> = (0..dof).map(|_| g.uniform(-2.0, 2.0)).collect();
        let v = rnea_vjp(&r, &q, &qd, &qdd, &c, grav, true);
        let t = rnea_with(&r, &q, &qd, &qdd, grav, true);
        for j in 0..dof {
            prop_assert!((v.tau[j] - t[j]).abs() < 1e-12 * (1.0 + t[j].abs()));
        }
        let x = [q, qd, qdd];
        // central differences round off by about eps |c||tau| / step: 1e-9 of it is 5x that
        let noise = 1e-9 * c.iter().zip(&t).map(|(a, b)| (a * b).abs()).sum::<f64>();
        for (which, got) in [&v.d_q, &v.d_qd, &v.d_qdd].iter().enumerate() {
            for k in 0..dof {
                let want = fd_any(&r, &x, &c, which, k, grav);
                prop_assert!((got[k] - want).abs() < 1e-7 * (1.0 + want.abs()) + noise,
                    "{} ({:?}) x{which}[{k}]: {} vs {want}", r.name,
                    r.joints.iter().map(|j| j.kind.name()).collect::<Vec<_>>(), got[k]);
            }
        }
    }
}

proptest! {
    #[test]
    fn vjp_matches_central_differences(
        q in prop::array::uniform6(-3.0f64..3.0),
        qd in prop::array::uniform6(-2.0f64..2.0),
        qdd in prop::array::uniform6(-5.0f64..5.0),
        c in prop::array::uniform6(-2.0f64..2.0),
        grav in any::<bool>(),
    ) {
        // keep the Coulomb step away from the finite-difference stencil
        let qd = qd.map(|v: f64| if v.abs() < 1e-3 { 0.5 } else { v });
        for r in robots() {
            let g = rnea_vjp(&r, &q, &qd, &qdd, &c, grav, true);
            let t = rnea_with(&r, &q, &qd, &qdd, grav, true);
            for j in 0..6 {
                prop_assert!((g.tau[j] - t[j]).abs() < 1e-12 * (1.0 + t[j].abs()));
            }
            for (which, got) in [g.d_q, g.d_qd, g.d_qdd].iter().enumerate() {
                for k in 0..6 {
                    let want = fd(&r, [q, qd, qdd], &c, which, k, grav);
                    prop_assert!((got[k] - want).abs() < 1e-7 * (1.0 + want.abs()),
                        "{} x{which}[{k}]: {} vs {want}", r.name, got[k]);
                }
            }
        }
    }

    #[test]
    fn vjp_acceleration_part_is_mass_matrix_times_c(
        q in prop::array::uniform6(-3.0f64..3.0),
        c in prop::array::uniform6(-2.0f64..2.0),
    ) {
        for r in robots() {
            let g = rnea_vjp(&r, &q, &[0.3; 6], &[0.0; 6], &c, true, true);
            let mc = mass_matrix(&r, &q) * nalgebra::Vector6::from_column_slice(&c);
            for k in 0..6 {
                prop_assert!((g.d_qdd[k] - mc[k]).abs() < 1e-12 * (1.0 + mc[k].abs()));
            }
        }
    }
}

#[test]
fn vjp_of_a_unit_weight_is_a_jacobian_row() {
    // c = e_2: the gradient is row 2 of d tau/dq; compare with rnea's own differences once more
    let r = Robot::powercube6();
    let (q, qd, qdd) = (
        [0.3, -0.8, -1.1, 0.4, 0.9, -0.2],
        [0.5, -0.3, 0.2, 1.0, -0.7, 0.4],
        [1.0, 2.0, -1.5, 0.5, 3.0, -2.0],
    );
    let c = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let g = rnea_vjp(&r, &q, &qd, &qdd, &c, true, true);
    for k in 0..6 {
        let e = 1e-6;
        let (mut a, mut b) = (q, q);
        a[k] += e;
        b[k] -= e;
        let want = (rnea(&r, &a, &qd, &qdd)[2] - rnea(&r, &b, &qd, &qdd)[2]) / (2.0 * e);
        assert!(
            (g.d_q[k] - want).abs() < 1e-7,
            "k={k}: {} vs {want}",
            g.d_q[k]
        );
    }
}
