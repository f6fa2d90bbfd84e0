//! Numerical IK: success rate on random reachable poses (counted, never timed), round trips,
//! agreement with the closed forms, redundant and prismatic chains, statuses, input errors.
mod ik_common;

use cubearm::ik::{ik_into, ik_nearest, numerical, Chain, IkSolutions, IkStatus, NumericalOptions};
use cubearm::kinematics::{fk, jacobian};
use cubearm::{Error, Robot};
use ik_common::{middle, of_robot, panda, pose_error, ur5, xarm7, z1, Lcg, MdhChain};
use nalgebra::Vector6;
use proptest::prelude::*;
use std::f64::consts::PI;

/// Solves `n` poses of uniform random configurations from the middle of the joint box (a
/// start that knows nothing of the target); every solution must reproduce its pose to 1e-9
/// and lie within the limits. Returns the number solved.
fn success_count(c: &MdhChain, n: usize, seed: u64) -> usize {
    let mut g = Lcg(seed);
    let q_ref = middle(c);
    let opts = NumericalOptions::default();
    let mut q = vec![0.0; c.rows.len()];
    let mut solved = 0;
    for _ in 0..n {
        let q_true = g.q(c);
        let target = c.fk(&q_true);
        match numerical::nearest_into(c, &target, &q_ref, &opts, &mut q) {
            Ok(()) => {
                assert!(c.within_limits(&q), "{}: {q:?} outside the limits", c.name);
                let e = pose_error(&c.fk(&q), &target);
                assert!(e < 1e-9, "{}: pose error {e:e}", c.name);
                solved += 1;
            }
            Err(e) => eprintln!("{}: {e} (pose of q = {q_true:?})", c.name),
        }
    }
    solved
}

#[test]
fn success_rate_on_random_reachable_poses() {
    // the 7-joint Panda and xArm7, the UR5 and the Z1 without their closed form
    for (c, seed) in [(panda(), 1), (xarm7(), 2), (ur5(), 3), (z1(), 4)] {
        let n = 3000;
        let solved = success_count(&c, n, seed);
        eprintln!("{}: {solved} of {n} solved", c.name);
        assert!(
            solved as f64 >= 0.995 * n as f64,
            "{}: {solved} of {n} solved",
            c.name
        );
    }
}

#[test]
fn success_rate_through_the_robot() {
    // the same targets through the public API: the robot's dispatch picks the numerical
    // solver for the Panda and the xArm7 (no closed form), ik_nearest from the middle of the
    // joint box; the solutions checked with the test's own FK
    for (c, seed) in [(panda(), 1), (xarm7(), 2)] {
        let r = c.robot();
        assert_eq!(r.ik_solver().name(), "numerical");
        let mut g = Lcg(seed);
        let q_ref = middle(&c);
        let n = 2000;
        let mut solved = 0;
        for _ in 0..n {
            let target = c.fk(&g.q(&c));
            match ik_nearest(&r, &target, &q_ref, None) {
                Ok(q) => {
                    assert!(c.within_limits(&q), "{}: {q:?}", c.name);
                    assert!(pose_error(&c.fk(&q), &target) < 1e-9, "{}: {q:?}", c.name);
                    solved += 1;
                }
                Err(e) => eprintln!("{}: {e}", c.name),
            }
        }
        eprintln!("{} through Robot: {solved} of {n} solved", c.name);
        assert!(
            solved as f64 >= 0.995 * n as f64,
            "{}: {solved} of {n}",
            c.name
        );
    }
}

#[test]
fn the_model_chain_is_the_core_kinematics() {
    // the Chain impl of Model (flange in the base frame, one FK pass) against the core's
    // flange pose and Jacobian (world = base here) on every test arm of ik_common
    for c in [panda(), xarm7(), ur5(), z1()] {
        let r = c.robot();
        let m = r.model();
        let mut g = Lcg(31);
        let n = c.rows.len();
        let mut jac = [Vector6::zeros(); 16];
        for _ in 0..200 {
            let q = g.q(&c);
            let f = Chain::pose_jacobian(m, &q, &mut jac[..n]);
            assert!(pose_error(&f, &cubearm::kinematics::flange_pose(m, &q)) < 1e-15);
            // the core Jacobian is of the tool origin: shift by the tool offset
            let j = jacobian(m, &q);
            let arm = f.r * m.tool.p;
            for (i, col) in jac[..n].iter().enumerate() {
                let w = col.fixed_rows::<3>(3).into_owned();
                let v = col.fixed_rows::<3>(0) + w.cross(&arm);
                assert!((v - j.column(i).fixed_rows::<3>(0)).amax() < 1e-14);
                assert!((w - j.column(i).fixed_rows::<3>(3)).amax() < 1e-15);
            }
        }
        let (o, reach) = Chain::reach(m).unwrap();
        for _ in 0..2000 {
            let f = cubearm::kinematics::flange_pose(m, &g.q(&c));
            assert!((f.p - o).norm() <= reach, "{}", c.name);
        }
        assert_eq!(Chain::label(m, 2), "3 (joint3)");
    }
}

#[test]
fn test_chain_matches_the_core_kinematics() {
    // the tests' MDH chain against cubearm's 6-joint FK and Jacobian
    for r in [Robot::powercube6(), Robot::puma560()] {
        let c = of_robot(&r);
        let mut g = Lcg(5);
        let mut jac = [Vector6::zeros(); 6];
        for _ in 0..1000 {
            let q = g.q(&c);
            let qa: [f64; 6] = q.clone().try_into().unwrap();
            let t = c.pose_jacobian(&q, &mut jac);
            assert!(pose_error(&t, &fk(&r, &qa)) < 1e-14);
            let j = jacobian(&r, &qa);
            for (i, col) in jac.iter().enumerate() {
                assert!((col - j.column(i)).amax() < 1e-14);
            }
        }
    }
}

/// Every listed solution lies within the limits, reproduces the pose, and comes no nearer to
/// `q_ref` than the one before it.
fn check_all(c: &MdhChain, sols: &IkSolutions, target: &cubearm::Frame, q_ref: &[f64]) {
    let d = |s: &[f64]| {
        s.iter()
            .zip(q_ref)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
    };
    let mut last = 0.0;
    for s in sols.iter() {
        assert!(c.within_limits(s), "{}: {s:?} outside the limits", c.name);
        assert!(pose_error(&c.fk(s), target) < 1e-9, "{}: {s:?}", c.name);
        assert!(d(s) >= last - 1e-15, "{}: not ordered by distance", c.name);
        last = d(s);
    }
}

#[test]
fn several_distinct_solutions_nearest_first() {
    let opts = NumericalOptions::default();
    let mut sols = IkSolutions::new(7);
    for (c, seed) in [(panda(), 6), (xarm7(), 7), (ur5(), 8)] {
        let mut g = Lcg(seed);
        let mut counts = 0;
        for _ in 0..100 {
            let q = g.q(&c);
            let target = c.fk(&q);
            let q_ref = g.q(&c);
            let st = numerical::solve_into(&c, &target, &q_ref, &opts, &mut sols).unwrap();
            assert_eq!(st, IkStatus::Solved(sols.len()), "{}", c.name);
            assert_eq!(sols.dof(), c.rows.len());
            check_all(&c, &sols, &target, &q_ref);
            counts += sols.len();
        }
        // a redundant arm has a continuum, the UR5 up to 8 branches in up to 32 turns each
        eprintln!("{}: {} solutions per pose", c.name, counts as f64 / 100.0);
        assert!(counts >= 100 * 4, "{}: {counts}", c.name);
    }
}

#[test]
fn every_closed_form_solution_is_found_from_a_nearby_start() {
    // OPW arms (the paper's and the PUMA) through cubearm's closed form, the UR5 and the Z1
    // through the three-parallel one: a start 0.05 rad off each closed-form solution
    // converges to it, and the numerical solutions are among the closed form's
    let opts = NumericalOptions::default();
    let mut sols = IkSolutions::new(6);
    let mut q = [0.0; 6];
    for r in [Robot::powercube6(), Robot::puma560()] {
        let c = of_robot(&r);
        let mut g = Lcg(9);
        let mut closed = IkSolutions::new(6);
        for _ in 0..200 {
            let t = fk(&r, &g.q(&c));
            ik_into(&r, &t, &[0.0; 6], &mut closed);
            compare(&c, &closed, &t, &opts, &mut sols, &mut q, &mut g);
        }
    }
    for c in [ur5(), z1()] {
        let r = c.robot();
        assert_eq!(r.ik_solver().name(), "three_parallel");
        let mut g = Lcg(10);
        let mut closed = IkSolutions::new(6);
        for _ in 0..200 {
            let t = c.fk(&g.q(&c));
            ik_into(&r, &t, &[0.0; 6], &mut closed);
            compare(&c, &closed, &t, &opts, &mut sols, &mut q, &mut g);
        }
    }
}

fn compare(
    c: &MdhChain,
    closed: &IkSolutions,
    t: &cubearm::Frame,
    opts: &NumericalOptions,
    sols: &mut IkSolutions,
    q: &mut [f64; 6],
    g: &mut Lcg,
) {
    let near = |a: &[f64], b: &[f64], tol: f64| a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol);
    // both reproduce the pose to 1e-10; near a singular pose that leaves ~1e-5 rad in joints
    let same = |a: &[f64], b: &[f64]| near(a, b, 1e-4);
    assert!(!closed.is_empty());
    for s in closed.iter() {
        let start: Vec<f64> = (0..6)
            .map(|j| (s[j] + 0.05 * (2.0 * g.next() - 1.0)).clamp(c.lo[j], c.hi[j]))
            .collect();
        let one = NumericalOptions { seeds: 1, ..*opts };
        if let Err(e) = numerical::nearest_into(c, t, &start, &one, q) {
            panic!("{}: {e}: from {start:?} to {s:?}", c.name);
        }
        // near a singular pose two branches can be closer than the start's offset: then the
        // start may reach the other one
        let isolated = closed.iter().filter(|k| near(k, s, 0.3)).count() == 1;
        if isolated {
            assert!(
                same(&q[..], s),
                "{}: from {start:?} reached {q:?}, not {s:?}",
                c.name
            );
        } else {
            assert!(
                closed.iter().any(|k| same(k, &q[..])),
                "{}: {q:?} not among {closed:?}",
                c.name
            );
        }
    }
    numerical::solve_into(c, t, &[0.0; 6], opts, sols).unwrap();
    for s in sols.iter() {
        assert!(
            closed.iter().any(|k| same(k, s)),
            "{}: {s:?} not among the closed form's {closed:?}",
            c.name
        );
    }
}

#[test]
fn statuses_say_why() {
    let c = panda();
    let opts = NumericalOptions::default();
    let mut sols = IkSolutions::new(7);
    // beyond the reach bound: no descent at all
    let mut far = c.fk(&middle(&c));
    far.p.x = 2.0;
    let st = numerical::solve_into(&c, &far, &middle(&c), &opts, &mut sols).unwrap();
    assert!(
        matches!(&st, IkStatus::OutOfReach(s) if s.contains("reaches at most")),
        "{st}"
    );
    assert!(sols.is_empty());
    // the UR5 with a narrow joint 5: every solution (the closed form's 8) is outside it
    let mut narrow = ur5();
    narrow.lo[4] = -0.1;
    narrow.hi[4] = 0.1;
    let t = narrow.fk(&[0.3, -0.8, 1.1, 0.4, 0.9, -0.2]);
    let st = numerical::solve_into(&narrow, &t, &[0.0; 6], &opts, &mut sols).unwrap();
    assert!(
        matches!(&st, IkStatus::OutsideLimits(s) if s.contains("outside (limits")),
        "{st}"
    );
    let mut q = [0.0; 6];
    let e = numerical::nearest_into(&narrow, &t, &[0.0; 6], &opts, &mut q).unwrap_err();
    assert!(matches!(e, Error::Ik(IkStatus::OutsideLimits(_))), "{e}");
    // one step per start cannot converge: the residual is reported
    let short = NumericalOptions {
        steps: 1,
        seeds: 3,
        ..opts
    };
    let t = c.fk(&[0.5, 0.3, -0.4, -1.5, 0.6, 1.8, 0.2]);
    let st = numerical::solve_into(&c, &t, &middle(&c), &short, &mut sols).unwrap();
    assert!(
        matches!(&st, IkStatus::NotConverged(s) if s.contains("closest came to")),
        "{st}"
    );
}

#[test]
fn bad_input_is_an_error_naming_it() {
    let c = panda();
    let t = c.fk(&middle(&c));
    let mut sols = IkSolutions::new(7);
    let opts = NumericalOptions::default();
    let msg = |e: Error| e.to_string();
    let e = numerical::solve_into(&c, &t, &[0.0; 6], &opts, &mut sols).unwrap_err();
    assert!(
        msg(e.clone()).contains("q_ref: expected 7 joint values, got 6"),
        "{e}"
    );
    let mut bad = middle(&c);
    bad[2] = f64::NAN;
    let e = numerical::solve_into(&c, &t, &bad, &opts, &mut sols).unwrap_err();
    assert!(msg(e).contains("q_ref[2]"));
    let mut t_bad = t;
    t_bad.p.y = f64::INFINITY;
    assert!(numerical::solve_into(&c, &t_bad, &middle(&c), &opts, &mut sols).is_err());
    let zero = NumericalOptions { seeds: 0, ..opts };
    assert!(
        msg(numerical::solve_into(&c, &t, &middle(&c), &zero, &mut sols).unwrap_err())
            .contains("seeds")
    );
    let neg = NumericalOptions {
        position_tolerance: -1.0,
        ..opts
    };
    assert!(
        msg(numerical::solve_into(&c, &t, &middle(&c), &neg, &mut sols).unwrap_err())
            .contains("position_tolerance")
    );
    let mut q = [0.0; 6];
    let e = numerical::nearest_into(&c, &t, &middle(&c), &opts, &mut q).unwrap_err();
    assert!(msg(e).contains("expected 7, got 6"));
}

#[test]
fn continuous_joints_take_the_turn_nearest_the_reference() {
    // the xArm7 with joints 1, 3, 5, 7 unlimited
    let mut c = xarm7();
    for j in [0, 2, 4, 6] {
        c.lo[j] = f64::NEG_INFINITY;
        c.hi[j] = f64::INFINITY;
    }
    let q_true = [0.4, 0.3, -1.0, 1.2, 0.5, 0.8, -2.0];
    let t = c.fk(&q_true);
    let mut q_ref = q_true.to_vec();
    q_ref[0] += 4.0 * PI + 0.01;
    let mut q = [0.0; 7];
    numerical::nearest_into(&c, &t, &q_ref, &NumericalOptions::default(), &mut q).unwrap();
    // (a redundant arm: the start moves along the self-motion a little)
    assert!((q[0] - (0.4 + 4.0 * PI)).abs() < 0.05, "{q:?}");
    assert!(pose_error(&c.fk(&q), &t) < 1e-9);
    let mut sols = IkSolutions::new(7);
    numerical::solve_into(&c, &t, &q_ref, &NumericalOptions::default(), &mut sols).unwrap();
    for s in sols.iter() {
        assert!(s.iter().all(|v| v.is_finite()));
        for j in [0, 2, 4, 6] {
            assert!((s[j] - q_ref[j]).abs() <= PI + 1e-9, "{s:?}");
        }
    }
}

#[test]
fn a_prismatic_joint_is_never_turned() {
    // a SCARA-like R R P R arm (4 joints: positions and a heading are reachable, the other
    // two rotations are fixed); the prismatic joint in metres
    let mut c = MdhChain::new(
        "scara",
        &[
            (0.0, 0.0, 0.4, 0.0),
            (0.0, 0.35, 0.0, 0.0),
            (0.0, 0.3, -0.1, 0.0),
            (0.0, 0.0, 0.0, 0.0),
        ],
        &[(-2.5, 2.5), (-2.5, 2.5), (-0.2, 0.1), (-3.0, 3.0)],
    );
    c.prismatic[2] = true;
    let mut g = Lcg(11);
    let mut sols = IkSolutions::new(4);
    for _ in 0..200 {
        let q = g.q(&c);
        let t = c.fk(&q);
        let q_ref = middle(&c);
        let st =
            numerical::solve_into(&c, &t, &q_ref, &NumericalOptions::default(), &mut sols).unwrap();
        assert!(matches!(st, IkStatus::Solved(_)), "{st}");
        check_all(&c, &sols, &t, &q_ref);
        assert!(sols.iter().all(|s| (s[2] - q[2]).abs() < 1e-9), "{q:?}");
    }
}

/// A random chain of 1 to 10 revolute joints: random twists, lengths and offsets.
fn chain() -> impl Strategy<Value = MdhChain> {
    prop::collection::vec((-PI..PI, -0.4f64..0.4, -0.4f64..0.4, -PI..PI), 1..=10).prop_map(|rows| {
        let limits = vec![(-PI, PI); rows.len()];
        MdhChain::new("random", &rows, &limits)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]
    /// From a start near a configuration, every chain converges to a solution of its pose
    /// (any dof: fewer than 6 joints reach their own poses, more have a continuum).
    #[test]
    fn any_chain_converges_from_a_nearby_start(
        c in chain(),
        u in prop::collection::vec(0.0f64..1.0, 10),
        v in prop::collection::vec(-1.0f64..1.0, 10),
    ) {
        let n = c.rows.len();
        let q_true: Vec<f64> = (0..n).map(|j| -3.0 + 6.0 * u[j]).collect();
        let t = c.fk(&q_true);
        let start: Vec<f64> = (0..n).map(|j| q_true[j] + 0.05 * v[j]).collect();
        let mut q = vec![0.0; n];
        let r = numerical::nearest_into(&c, &t, &start, &NumericalOptions::default(), &mut q);
        prop_assert!(r.is_ok(), "{:?}", r);
        prop_assert!(c.within_limits(&q));
        prop_assert!(pose_error(&c.fk(&q), &t) < 1e-9);
    }
}
