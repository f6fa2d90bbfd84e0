//! The per-configuration hot paths allocate nothing, for any number of joints (a counting global
//! allocator): FK, link poses, the Jacobian, RNEA single and batch, the mass matrix, forward
//! dynamics, the RNEA's adjoint and IK into a warm buffer (of a pose it solves: the status of a
//! pose without a solution carries a message, which is allocated).

use cubearm::dynamics::{forward_dynamics, gravity, mass_matrix_into, rnea, rnea_batch, rnea_vjp};
use cubearm::ik::{ik_into, IkSolutions};
use cubearm::kinematics::{fk, jacobian_into, link_poses_into};
use cubearm::{Frame, Robot, MAX_DOF};

mod arms;

mod alloc_count;
use alloc_count::allocations;

/// Every hot path once on `r` at `q`; returns a number that depends on all results.
fn hot_paths(r: &Robot, q: &[f64], out: &mut IkSolutions, batch: &mut [f64]) -> f64 {
    let n = r.dof();
    let z = [0.0; MAX_DOF];
    let (mut poses, mut jac, mut m) = (
        [Frame::identity(); MAX_DOF],
        [0.0; 6 * MAX_DOF],
        [0.0; MAX_DOF * MAX_DOF],
    );
    let t = fk(r, q);
    link_poses_into(r, q, &mut poses);
    jacobian_into(r, q, &mut jac);
    let tau = rnea(r, q, &z[..n], &z[..n]);
    let g = gravity(r, q);
    mass_matrix_into(r, q, &mut m);
    let a = forward_dynamics(r, q, &z[..n], &tau).unwrap();
    let v = rnea_vjp(r, q, &z[..n], &z[..n], &z[..n], true, true);
    let qs = [q, q, q, q, q].concat_into_stack();
    rnea_batch(
        r,
        &qs[..5 * n],
        &qs[..5 * n],
        &qs[..5 * n],
        &mut batch[..5 * n],
    );
    // (a failed call's status carries a message, which allocates: only solvable poses here)
    if r.ik_solver().name() == "opw" {
        assert!(ik_into(r, &t, q, out).count() > 0);
    }
    t.p.x
        + poses[0].p.x
        + jac[0]
        + tau[0]
        + g[0]
        + m[0]
        + a[0]
        + v.tau[0]
        + batch[0]
        + out.len() as f64
}

/// Five configurations side by side on the stack (no `Vec`).
trait Stack {
    fn concat_into_stack(self) -> [f64; 5 * MAX_DOF];
}

impl Stack for [&[f64]; 5] {
    fn concat_into_stack(self) -> [f64; 5 * MAX_DOF] {
        let mut s = [0.0; 5 * MAX_DOF];
        let n = self[0].len();
        for (k, q) in self.iter().enumerate() {
            s[k * n..(k + 1) * n].copy_from_slice(q);
        }
        s
    }
}

#[test]
fn hot_paths_do_not_allocate() {
    // the counter works
    let a0 = allocations();
    std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > a0);
    let robots = [
        Robot::powercube6(),
        arms::test_arm("panda"),
        arms::test_arm("snake10"),
        arms::test_arm("puma_ceiling"),
    ];
    for r in &robots {
        let q = arms::random_q(r, &mut arms::Lcg(5));
        let mut out = IkSolutions::with_capacity(r.dof(), 32);
        let mut batch = [0.0; 5 * MAX_DOF];
        // warm: the IK buffer grows to its size once
        let mut acc = hot_paths(r, &q, &mut out, &mut batch);
        let before = allocations();
        for _ in 0..10 {
            acc += hot_paths(r, &q, &mut out, &mut batch);
        }
        let after = allocations();
        assert_eq!(
            after - before,
            0,
            "{}: {} allocations",
            r.name,
            after - before
        );
        assert!(acc.is_finite());
    }
}
