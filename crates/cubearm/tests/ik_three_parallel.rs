//! The three-parallel-axes closed form (UR family): round trips on the UR5 and the Z1, random
//! geometries of the class (proptest), the recogniser, singular and unreachable poses.
mod ik_common;

use cubearm::ik::{
    ik_into, ik_nearest, IkSolutions, IkStatus, ThreeParallel, WRIST_NEAR, WRIST_TILT,
};
use cubearm::kinematics::Frame;
use cubearm::model::MdhRow;
use cubearm::Robot;
use ik_common::{bisect, pose_error, ur5, z1, Lcg, MdhChain};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2 as H, PI};

/// The chain as a robot, whose dispatch must pick the three-parallel closed form.
fn robot(c: &MdhChain) -> Robot {
    let r = c.robot();
    assert_eq!(r.ik_solver().name(), "three_parallel", "{}", c.name);
    r
}

/// All solutions for the tool pose `t` through the public API.
fn solve(r: &Robot, t: &Frame, q_ref: &[f64; 6]) -> (Vec<[f64; 6]>, IkStatus) {
    let mut out = IkSolutions::new(6);
    let st = ik_into(r, t, q_ref, &mut out);
    (out.iter().map(|s| s.try_into().unwrap()).collect(), st)
}

/// Why the rows fail the class: (joint, message).
fn why_not(rows: &[MdhRow]) -> (Option<usize>, String) {
    let mut c = MdhChain::new("rows", &[], &[]);
    c.rows = rows.to_vec();
    c.lo = vec![-PI; rows.len()];
    c.hi = vec![PI; rows.len()];
    c.prismatic = vec![false; rows.len()];
    ThreeParallel::from_model(&c.robot()).unwrap_err()
}

/// FK -> IK on `n` uniform random configurations: the configuration is among the solutions
/// (1e-7 rad), and every solution lies within the limits and reproduces the pose to 1e-9.
fn round_trips(c: &MdhChain, n: usize, seed: u64) -> (usize, f64) {
    let r = robot(c);
    let mut g = Lcg(seed);
    let (mut total, mut worst) = (0, 0.0f64);
    for _ in 0..n {
        let q = g.q(c);
        let t = c.fk(&q);
        let (sols, st) = solve(&r, &t, &[0.0; 6]);
        assert_eq!(st, IkStatus::Solved(sols.len()), "{}: {q:?}", c.name);
        assert!(
            sols.iter()
                .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-7)),
            "{}: {q:?} not among {sols:?}",
            c.name
        );
        for s in &sols {
            assert!(c.within_limits(s), "{}: {s:?} outside the limits", c.name);
            worst = worst.max(pose_error(&c.fk(s), &t));
        }
        total += sols.len();
    }
    assert!(worst < 1e-9, "{}: worst pose error {worst:e}", c.name);
    (total, worst)
}

#[test]
fn round_trips_ur5_with_every_turn_within_its_limits() {
    // the UR5's +-2 pi ranges: each of up to 8 branches comes in up to 32 representations
    let (total, worst) = round_trips(&ur5(), 2000, 11);
    eprintln!("ur5: {total} solutions of 2000 poses, worst pose error {worst:e}");
    assert!(total > 2000 * 8, "{total}");
}

#[test]
fn round_trips_ur5_within_pi() {
    let mut c = ur5();
    c.lo = vec![-PI; 6];
    c.hi = vec![PI; 6];
    let (total, _) = round_trips(&c, 20_000, 12);
    // a generic pose of the UR5 has all 8 solutions
    assert!(total > 20_000 * 7, "{total}");
}

#[test]
fn round_trips_z1() {
    // the Z1 has a_4 = 0.07 m between its wrist axes and narrow limits
    round_trips(&z1(), 20_000, 13);
}

#[test]
fn recogniser_names_the_row() {
    let rows = ur5().rows;
    robot(&ur5());
    robot(&z1());
    let set = |i: usize, alpha: f64, a: f64| {
        let mut r = rows.clone();
        r[i] = MdhRow::new(alpha, a, r[i].d, r[i].theta_offset);
        why_not(&r)
    };
    for (i, alpha, a, words) in [
        (1, 0.0, 0.0, "joint 2 axis not parallel to joint 1"),
        (2, 0.3, -0.425, "joint 3 axis parallel to joint 2"),
        (2, 0.0, 0.0, "a must be non-zero"),
        (3, H, -0.39225, "joint 4 axis parallel to joint 3"),
        (4, 1.0, 0.0, "joint 5 axis perpendicular to joint 4"),
        (5, 0.0, 0.0, "joint 6 axis perpendicular to joint 5"),
        (5, -H, 0.02, "joint 6 axis meets joint 5's"),
    ] {
        let (row, msg) = set(i, alpha, a);
        assert_eq!(row, Some(i), "{msg}");
        assert!(msg.contains(words), "{msg}");
    }
    let (row, msg) = why_not(&rows[..5]);
    assert_eq!(row, None);
    assert!(msg.contains("the arm has 5"), "{msg}");
    // OPW arms are not of the class: joint 4 is perpendicular to joint 3
    for r in [Robot::powercube6(), Robot::puma560()] {
        assert_eq!(ThreeParallel::from_model(&r).unwrap_err().0, Some(3));
    }
}

/// The UR5 with every range [-pi, pi]: one representation per branch.
fn ur5_pi() -> MdhChain {
    let mut c = ur5();
    c.lo = vec![-PI; 6];
    c.hi = vec![PI; 6];
    c
}

#[test]
fn wrist_singularity_keeps_reference_q6() {
    let c = ur5_pi();
    let r = robot(&c);
    let q_ref = [0.0, 0.0, 0.0, 0.0, 0.0, 0.25];
    // exactly singular and deep in the zone (the pull reaches every angle below |sin q5| =
    // WRIST_TILT / pi): q6 is the reference's, q2-q4 carry the rotation about the parallel
    // axes; the other shoulder's wrist is not singular
    let deep = 1e-10;
    for q5 in [0.0, deep, -deep, PI] {
        let q = [0.3, -0.8, 1.1, 0.4, q5, -0.2];
        let t = c.fk(&q);
        let (sols, st) = solve(&r, &t, &q_ref);
        assert!(matches!(st, IkStatus::Solved(_)), "{st}");
        let singular: Vec<_> = sols.iter().filter(|s| s[4].sin().abs() < 1e-9).collect();
        // one wrist (the flipped one coincides) for each of the two elbows; q5 = pi also as -pi
        let turns = if q5 == PI { 2 } else { 1 };
        assert_eq!(singular.len(), 2 * turns, "q5 = {q5}: {sols:?}");
        for s in &sols {
            assert!(s.iter().all(|v| v.is_finite()));
            assert!(pose_error(&c.fk(s), &t) < 1e-9, "{s:?}");
        }
        for s in singular {
            assert!((s[5] - 0.25).abs() < 1e-12, "q5 = {q5}: q6 {}", s[5]);
            assert!((s[0] - 0.3).abs() < 1e-9, "{s:?}");
        }
    }
    // within the zone q6 moves towards the reference by WRIST_TILT (1/s - 1/WRIST_NEAR) at most
    let pull = |s: f64| WRIST_TILT * (1.0 / s - 1.0 / WRIST_NEAR);
    for q5 in [1e-8, 1e-7] {
        let q = [0.3, -0.8, 1.1, 0.4, q5, -0.2];
        let t = c.fk(&q);
        let (sols, _) = solve(&r, &t, &q_ref);
        // the pose's own shoulder and wrist branch (q2-q4 move with q6: the sum angle and the
        // elbow are refitted), both elbows
        let mine: Vec<_> = sols
            .iter()
            .filter(|s| (s[0] - 0.3).abs() < 1e-9 && s[4] > 0.0)
            .collect();
        assert_eq!(mine.len(), 2, "q5 {q5}: {sols:?}");
        let want = -0.2 + pull(q5);
        assert!(
            mine.iter().all(|s| (s[5] - want).abs() < 1e-6),
            "q5 {q5}: no q6 = {want} among {mine:?}"
        );
        for s in &sols {
            assert!(pose_error(&c.fk(s), &t) < 1.5e-9, "q5 {q5}: {s:?}");
        }
    }
    // at the zone's edge and beyond the exact solution is returned, q6 as the pose has it
    for q5 in [WRIST_NEAR, 1e-3] {
        let q = [0.3, -0.8, 1.1, 0.4, q5, -0.2];
        let t = c.fk(&q);
        let (sols, _) = solve(&r, &t, &q_ref);
        assert!(sols
            .iter()
            .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-7)));
        assert!(sols.iter().all(|s| pose_error(&c.fk(s), &t) < 1e-9));
    }
}

/// Follows a joint-space path through IK, each call's reference the previous solution: the
/// largest step between consecutive solutions and the largest pose error.
fn follow(c: &MdhChain, r: &Robot, path: &[[f64; 6]]) -> (f64, f64) {
    let mut prev = path[0];
    let (mut step, mut err) = (0.0f64, 0.0f64);
    for q in path {
        let t = c.fk(q);
        let s = ik_nearest(r, &t, &prev, None).unwrap();
        let s: [f64; 6] = s[..].try_into().unwrap();
        step = step.max(
            s.iter()
                .zip(&prev)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max),
        );
        err = err.max(pose_error(&c.fk(&s), &t));
        prev = s;
    }
    (step, err)
}

#[test]
fn angles_stay_continuous_through_and_near_the_wrist_singularity() {
    // q5 from +0.01 to -0.01 rad (0 at the middle sample) and down to 1e-9 and back, q4 and q6
    // moving along: twice the samples, half the largest step (a jump would not shrink); the
    // pose is met to WRIST_TILT everywhere
    let c = ur5_pi();
    let r = robot(&c);
    let lerp = |a: f64, b: f64, s: f64| a + (b - a) * s;
    let paths = |n: usize| -> [Vec<[f64; 6]>; 2] {
        let s = |k: usize| k as f64 / (n - 1) as f64;
        [
            (0..n)
                .map(|k| {
                    let s = s(k);
                    [
                        lerp(0.2, 0.3, s),
                        -0.8,
                        1.1,
                        lerp(0.5, 0.9, s),
                        0.01 * (1.0 - 2.0 * s),
                        lerp(-0.3, 0.1, s),
                    ]
                })
                .collect(),
            (0..n)
                .map(|k| {
                    let x = 2.0 * s(k) - 1.0;
                    [
                        0.25,
                        -0.7,
                        1.0,
                        lerp(-0.4, 0.6, s(k)),
                        1e-9 + 1e-3 * x * x,
                        lerp(0.6, -0.2, s(k)),
                    ]
                })
                .collect(),
        ]
    };
    let [coarse, fine] = [4001, 8001].map(|n| paths(n).map(|p| follow(&c, &r, &p)));
    eprintln!("largest steps (coarse, error), (fine, error): {coarse:?} {fine:?}");
    for (k, name) in ["through", "near"].iter().enumerate() {
        let ((a, ea), (b, eb)) = (coarse[k], fine[k]);
        assert!(
            a < 2.5e-3,
            "{name}: a step of {a} rad between consecutive solutions"
        );
        assert!(
            b < 0.6 * a,
            "{name}: {b} at twice the samples against {a}: not continuous"
        );
        assert!(ea.max(eb) < 1.5e-9, "{name}: pose error {}", ea.max(eb));
    }
}

#[test]
fn shoulder_singularity_keeps_reference_q1() {
    // the Z1 has no lateral offset: a wrist point on joint 1's axis is shoulder-singular
    let mut c = z1();
    c.lo = vec![-PI; 6];
    c.hi = vec![PI; 6];
    let r = robot(&c);
    let mut q = [0.0, 1.2, 0.0, 0.3, 0.8, 0.1];
    let wrist_x = |q3: f64| {
        let mut qq = q;
        qq[2] = q3;
        let f = c.flange_in_frame0(&c.fk(&qq));
        (f.p - f.r.column(2) * 0.0492).x
    };
    q[2] = bisect(wrist_x, -3.0, 0.0);
    let t = c.fk(&q);
    let q_ref = [0.4, 0.0, 0.0, 0.0, 0.0, 0.0];
    let (sols, st) = solve(&r, &t, &q_ref);
    assert!(matches!(st, IkStatus::Solved(_)), "{st}");
    for s in &sols {
        assert!(s.iter().all(|v| v.is_finite()));
        assert!(pose_error(&c.fk(s), &t) < 1e-9, "{s:?}");
        let d = (s[0] - 0.4).rem_euclid(PI);
        assert!(
            d < 1e-9 || PI - d < 1e-9,
            "q1 {} is not the reference's",
            s[0]
        );
    }
}

#[test]
fn unreachable_and_outside_limits_say_why() {
    let c = ur5();
    let r = robot(&c);
    let mut t = c.fk(&[0.0; 6]);
    t.p.x = 3.0;
    let (sols, st) = solve(&r, &t, &[0.0; 6]);
    assert!(sols.is_empty());
    assert!(
        matches!(&st, IkStatus::OutOfReach(s) if s.contains("reach")),
        "{st}"
    );
    // the wrist point on joint 1's axis: closer than the UR5's lateral offset allows
    let mut t = c.fk(&[0.0; 6]);
    t.r = nalgebra::Matrix3::identity();
    t.p = nalgebra::Vector3::new(0.0, 0.0, 0.5 + 0.0823);
    let (_, st) = solve(&r, &t, &[0.0; 6]);
    assert!(
        matches!(&st, IkStatus::OutOfReach(s) if s.contains("lateral offset")),
        "{st}"
    );
    // a narrow joint 5 range excludes the pose's wrist angle
    let q = [0.3, -0.8, 1.1, 0.4, 0.9, -0.2];
    let t = c.fk(&q);
    let mut narrow = c.clone();
    narrow.lo[4] = -0.1;
    narrow.hi[4] = 0.1;
    let (sols, st) = solve(&narrow.robot(), &t, &[0.0; 6]);
    assert!(sols.is_empty());
    assert!(
        matches!(&st, IkStatus::OutsideLimits(s) if s.contains("joint 5 (joint5)")),
        "{st}"
    );
}

/// A random arm of the class: any twist of joint 1 to 2, parallel joints 2-4 (0 or 180 deg),
/// +-90 deg wrist twists, random lengths and offsets.
fn arm() -> impl Strategy<Value = MdhChain> {
    let len = || -0.6f64..0.6;
    let twist = || prop_oneof![Just(0.0), Just(PI)];
    let right = || prop_oneof![Just(H), Just(-H)];
    (
        (-PI..PI, len(), len(), 0.2f64..(PI - 0.2), len(), len()),
        (
            twist(),
            twist(),
            0.1f64..0.6,
            0.1f64..0.6,
            any::<(bool, bool)>(),
        ),
        (len(), len(), right(), right(), len(), len(), len(), len()),
        prop::array::uniform6(-PI..PI),
    )
        .prop_map(
            |(
                (al0, a0, d1, al1, a1, d2),
                (al2, al3, a2, a3, (n2, n3)),
                (d3, d4, al4, al5, a4, d5, d6, _),
                off,
            )| {
                let a2 = if n2 { -a2 } else { a2 };
                let a3 = if n3 { -a3 } else { a3 };
                let al1 = if d6 > 0.0 { al1 } else { -al1 };
                MdhChain::new(
                    "random",
                    &[
                        (al0, a0, d1, off[0]),
                        (al1, a1, d2, off[1]),
                        (al2, a2, d3, off[2]),
                        (al3, a3, d4, off[3]),
                        (al4, a4, d5, off[4]),
                        (al5, 0.0, d6, off[5]),
                    ],
                    &[(-PI, PI); 6],
                )
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    #[test]
    fn every_arm_of_the_class_round_trips(c in arm(), q in prop::array::uniform6(-3.1f64..3.1)) {
        let r = robot(&c);
        let t = c.fk(&q);
        let (sols, st) = solve(&r, &t, &[0.0; 6]);
        prop_assert_eq!(&st, &IkStatus::Solved(sols.len()));
        let found = sols.iter().any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6));
        prop_assert!(found, "{:?} not among {:?}", q, sols);
        for s in &sols {
            prop_assert!(pose_error(&c.fk(s), &t) < 1e-9, "{:?}: {:e}", s, pose_error(&c.fk(s), &t));
        }
    }
}
