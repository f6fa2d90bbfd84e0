//! IK through the public API allocates nothing once the output is warm (a counting global
//! allocator): the numerical solver (every descent in fixed-size scratch) and the
//! three-parallel closed form, each through the robot's dispatch.
mod alloc_count;
mod ik_common;

use cubearm::ik::{ik_into, IkSolutions};
use ik_common::{middle, panda, ur5, Lcg};

#[test]
fn solves_do_not_allocate() {
    let c = panda();
    let panda = c.robot();
    let mut g = Lcg(31);
    let poses: Vec<_> = (0..100).map(|_| c.fk(&g.q(&c))).collect();
    let q_ref = middle(&c);
    let mut sols = IkSolutions::with_capacity(7, 64);
    let arm = ur5();
    let ur5 = arm.robot();
    let targets: Vec<_> = (0..200).map(|_| arm.fk(&g.q(&arm))).collect();
    let mut closed = IkSolutions::with_capacity(6, 8 * 64);
    // warm both outputs on the poses to come (their capacity is then enough)
    for t in &poses {
        ik_into(&panda, t, &q_ref, &mut sols);
    }
    for t in &targets {
        ik_into(&ur5, t, &[0.0; 6], &mut closed);
    }
    let before = alloc_count::allocations();
    let mut solved = 0;
    for t in &poses {
        solved += ik_into(&panda, t, &q_ref, &mut sols).count().min(1);
    }
    for t in &targets {
        solved += ik_into(&ur5, t, &[0.0; 6], &mut closed).count().min(1);
    }
    let after = alloc_count::allocations();
    assert_eq!(after - before, 0, "allocations during 300 solves");
    assert_eq!(solved, 300);
}
