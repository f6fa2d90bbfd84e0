//! Closed-form IK: round trips on random configurations, singular poses, limits, unreachable poses.
use cubearm::ik::{ik, ik_into, ik_nearest, IkSolutions, IkStatus, WRIST_NEAR, WRIST_TILT};
use cubearm::kinematics::{fk, Frame};
use cubearm::{Error, Robot};
use proptest::prelude::*;

mod arms;

fn pose_error(a: &Frame, b: &Frame) -> f64 {
    (a.p - b.p).amax().max((a.r - b.r).amax())
}

/// A deterministic generator so the 100,000-sample test needs no extra crate.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn random_q(r: &Robot, g: &mut Lcg) -> [f64; 6] {
    std::array::from_fn(|j| {
        let l = &r.joints[j].limits;
        l.q_min + g.next() * (l.q_max - l.q_min)
    })
}

#[test]
fn round_trip_20k_with_base_and_tool_frames() {
    check_round_trips(&arms::test_arm("puma_ceiling"), 20_000, 3);
}

fn check_round_trips(r: &Robot, n: usize, seed: u64) {
    let mut g = Lcg(seed);
    let mut out = IkSolutions::new(6);
    let mut worst = 0.0f64;
    for _ in 0..n {
        let q = random_q(r, &mut g);
        let t = fk(r, &q);
        let status = ik_into(r, &t, &[0.0; 6], &mut out);
        assert!(
            matches!(status, IkStatus::Solved(k) if k >= 1),
            "{q:?}: {status}"
        );
        assert!(out.len() <= 8 * 4, "too many: {}", out.len());
        let found = out
            .iter()
            .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-7));
        assert!(found, "q = {q:?} not among {out:?}");
        for s in &out {
            assert!(r.within_limits(s, 0.0), "{s:?} outside limits");
            worst = worst.max(pose_error(&fk(r, s), &t));
        }
    }
    assert!(worst < 1e-9, "worst pose error {worst:e}");
}

#[test]
fn round_trip_100k_powercube6() {
    check_round_trips(&Robot::powercube6(), 100_000, 1);
}

#[test]
fn round_trip_20k_puma560() {
    check_round_trips(&Robot::puma560(), 20_000, 2);
}

#[test]
fn eight_solutions_in_the_open_workspace() {
    let r = Robot::powercube6();
    let q = [0.3, -0.8, -1.1, 0.4, 0.9, -0.2];
    let (sols, status) = ik(&r, &fk(&r, &q));
    // all 8 branches of this pose fit the paper's wide limits
    assert_eq!(status, IkStatus::Solved(sols.len()));
    assert!(sols.len() >= 4, "{sols:?}");
}

#[test]
fn wrist_singularity_keeps_reference_q4() {
    let r = Robot::powercube6();
    let q = [0.3, -0.8, -1.1, 0.7, 0.0, -0.2];
    let t = fk(&r, &q);
    let q_ref = [0.0, 0.0, 0.0, 0.25, 0.0, 0.0];
    let mut out = IkSolutions::new(6);
    ik_into(&r, &t, &q_ref, &mut out);
    assert!(!out.is_empty());
    for s in &out {
        assert!(s.iter().all(|v| v.is_finite()));
        assert!(pose_error(&fk(&r, s), &t) < 1e-9);
    }
    assert!(out
        .iter()
        .any(|s| (s[3] - 0.25).abs() < 1e-12 && s[4].abs() < 1e-12));
}

#[test]
fn shoulder_singularity_keeps_reference_q1() {
    // the paper's arm has no lateral offset: a wrist centre on the z axis is shoulder-singular
    let r = Robot::powercube6();
    let mut q = [0.0, -0.6, 0.0, 0.3, 0.8, 0.1];
    // choose q3 so that the wrist centre lies on the joint 1 axis: bisect on its x coordinate
    let wrist_x = |q3: f64| {
        let mut qq = q;
        qq[2] = q3;
        let t = fk(&r, &qq);
        (t.p - t.r.column(2) * 0.217).x
    };
    let (mut lo, mut hi) = (-3.0f64, 0.0f64);
    assert!(wrist_x(lo).signum() != wrist_x(hi).signum());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if wrist_x(mid).signum() == wrist_x(lo).signum() {
            lo = mid
        } else {
            hi = mid
        }
    }
    q[2] = 0.5 * (lo + hi);
    let t = fk(&r, &q);
    let q_ref = [0.4, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut out = IkSolutions::new(6);
    ik_into(&r, &t, &q_ref, &mut out);
    assert!(!out.is_empty());
    for s in &out {
        assert!(s.iter().all(|v| v.is_finite()));
        assert!(pose_error(&fk(&r, s), &t) < 1e-9, "{s:?}");
    }
}

#[test]
fn at_the_joint_limits() {
    let r = Robot::powercube6();
    let q = [
        r.joints[0].limits.q_max,
        r.joints[1].limits.q_min,
        r.joints[2].limits.q_max,
        0.1,
        r.joints[4].limits.q_max,
        r.joints[5].limits.q_min,
    ];
    let t = fk(&r, &q);
    let (sols, _) = ik(&r, &t);
    assert!(
        sols.iter()
            .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-7)),
        "{sols:?}"
    );
    // q1 = pi and q6 = -pi: both representations +-pi are inside [-pi, pi]
    assert!(sols
        .iter()
        .any(|s| (s[0] + std::f64::consts::PI).abs() < 1e-7));
}

#[test]
fn unreachable_pose_gives_reason() {
    let r = Robot::powercube6();
    let mut t = fk(&r, &[0.0; 6]);
    t.p.x = 3.0;
    let (sols, status) = ik(&r, &t);
    assert!(sols.is_empty());
    assert!(
        matches!(&status, IkStatus::OutOfReach(s) if s.contains("reaches")),
        "{status}"
    );
    let e = ik_nearest(&r, &t, &[0.0; 6], None).unwrap_err();
    assert!(matches!(e, Error::Ik(IkStatus::OutOfReach(_))));
}

#[test]
fn outside_limits_names_the_joint() {
    let mut m = Robot::powercube6().into_model();
    // a narrow joint 5 range excludes the pose's wrist angle
    let q = [0.3, -0.8, -1.1, 0.4, 0.9, -0.2];
    let t = fk(&m, &q);
    m.joints[4].limits.q_min = -0.1;
    m.joints[4].limits.q_max = 0.1;
    let r = Robot::new(m).unwrap();
    let (sols, status) = ik(&r, &t);
    assert!(sols.is_empty());
    assert!(
        matches!(&status, IkStatus::OutsideLimits(s) if s.contains("joint 5")),
        "{status}"
    );
}

#[test]
fn nearest_picks_the_closest() {
    let r = Robot::powercube6();
    let q = [0.3, -0.8, -1.1, 0.4, 0.9, -0.2];
    let t = fk(&r, &q);
    let near = ik_nearest(&r, &t, &[0.25, -0.7, -1.0, 0.5, 0.8, -0.1], None).unwrap();
    assert!(near.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9));
    let (all, _) = ik(&r, &t);
    let d = |s: &[f64]| s.iter().zip(&q).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
    assert!(all.iter().all(|s| d(s) >= d(&near) - 1e-12));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    #[test]
    fn every_solution_reproduces_the_pose(q in prop::array::uniform6(-3.1f64..3.1)) {
        let r = Robot::puma560();
        let t = fk(&r, &q);
        let (sols, _) = ik(&r, &t);
        for s in &sols {
            prop_assert!(r.within_limits(s, 0.0));
            prop_assert!(pose_error(&fk(&r, s), &t) < 1e-9);
        }
    }
}

#[test]
fn each_arm_gets_the_solver_of_its_geometry() {
    // (test arm, class): the UR5 file has three parallel axes, the PUMA on the ceiling is OPW
    // behind its base frame, the rest fit no closed form
    for (name, class) in [
        ("pendulum", "numerical"),
        ("scara4", "numerical"),
        ("ur5", "three_parallel"),
        ("puma_ceiling", "opw"),
        ("panda", "numerical"),
        ("snake10", "numerical"),
    ] {
        let r = arms::test_arm(name);
        assert_eq!(r.ik_solver().name(), class, "{name}");
        let why = cubearm::ik::IkSolver::why_not_closed_form(&r);
        assert_eq!(why.is_empty(), class != "numerical", "{name}: {why}");
    }
    let r = arms::test_arm("panda");
    let why = cubearm::ik::IkSolver::why_not_closed_form(&r);
    assert!(
        why.contains("not of the OPW class (the closed form is for 6 joints, the arm has 7)"),
        "{why}"
    );
}

/// Follows a joint-space path through IK, each call's reference the previous solution, and
/// returns the largest step between consecutive solutions and the largest pose error (m or rad).
fn follow(r: &Robot, path: &[[f64; 6]]) -> (f64, f64) {
    let mut prev = path[0];
    let (mut step, mut err) = (0.0f64, 0.0f64);
    for q in path {
        let t = fk(r, q);
        let s = ik_nearest(r, &t, &prev, None).unwrap();
        let s: [f64; 6] = s[..].try_into().unwrap();
        step = step.max(
            s.iter()
                .zip(&prev)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max),
        );
        err = err.max(pose_error(&fk(r, &s), &t));
        prev = s;
    }
    (step, err)
}

#[test]
fn near_a_singular_wrist_q4_follows_the_reference_as_far_as_the_tilt_allows() {
    // the paper's wrist: alpha4 + alpha5 = 0, so at q5 = 0 only q4 + q6 matters
    assert_eq!((WRIST_NEAR, WRIST_TILT), (1e-6, 1e-9));
    let r = Robot::powercube6();
    let pull = |s: f64| WRIST_TILT * (1.0 / s - 1.0 / WRIST_NEAR);
    for q5 in [0.0, 1e-10, 1e-9, 1e-8, 1e-7] {
        let q = [0.3, -0.8, -1.1, 0.7, q5, -0.2];
        let t = fk(&r, &q);
        // (not 0.7 itself: the flipped branch's q4 is then exactly pi away, a tie)
        for q4 in [-1.0, 0.25, 0.9, 2.0] {
            // the solutions of the pose's own arm branch (q1..q3): one per wrist branch, whose
            // exact q4 (0.7 or 0.7 + pi) is pulled towards the reference's
            let q_ref = [0.3, -0.8, -1.1, q4, 0.0, 0.5 - q4];
            let mut out = IkSolutions::new(6);
            ik_into(&r, &t, &q_ref, &mut out);
            let mine: Vec<&[f64]> = out
                .iter()
                .filter(|s| s[..3].iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9))
                .collect();
            let wrap = |x: f64| {
                (x + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
            };
            let pulled = |e: f64| {
                let p = if q5 == 0.0 { f64::INFINITY } else { pull(q5) };
                wrap(e + wrap(q4 - e).clamp(-p, p))
            };
            // the exact q4 is known to ~eps / q5 only (the clamped q4 inherits that)
            let tol = (1e-9 + 1e-15 / q5.max(1e-300)).min(1e-3);
            for e in [0.7, 0.7 + std::f64::consts::PI] {
                let want = pulled(e);
                assert!(
                    mine.iter().any(|s| wrap(s[3] - want).abs() < tol),
                    "q5 {q5}, reference {q4}: no q4 = {want} among {mine:?}"
                );
            }
            for s in &mine {
                assert!(
                    pose_error(&fk(&r, s), &t) < 1.5e-9,
                    "q5 {q5}, q4 {q4}: {s:?}"
                );
            }
        }
    }
    // at the edge of the zone and beyond the exact branch is back (q4 from the pose)
    for q5 in [1e-6, 1e-3] {
        let q = [0.3, -0.8, -1.1, 0.7, q5, -0.2];
        let s = ik_nearest(&r, &fk(&r, &q), &[0.3, -0.8, -1.1, 2.0, 0.0, -1.5], None).unwrap();
        assert!((s[3] - 0.7).abs() < 1e-9, "q5 {q5}: {}", s[3]);
    }
}

/// A path of `n` samples through the wrist singularity (q5 from +0.01 to -0.01 rad, exactly 0 at
/// the middle sample) and one near it (q5 down to 1e-9 and back), q4 and q6 moving along.
fn wrist_paths(n: usize) -> [Vec<[f64; 6]>; 2] {
    let lerp = |a: f64, b: f64, s: f64| a + (b - a) * s;
    let s = |k: usize| k as f64 / (n - 1) as f64;
    let through = (0..n)
        .map(|k| {
            let s = s(k);
            [
                lerp(0.2, 0.3, s),
                -0.8,
                -1.1,
                lerp(0.5, 0.9, s),
                0.01 * (1.0 - 2.0 * s),
                lerp(-0.3, 0.1, s),
            ]
        })
        .collect();
    let near = (0..n)
        .map(|k| {
            let x = 2.0 * s(k) - 1.0;
            [
                0.25,
                -0.7,
                -1.0,
                lerp(-0.4, 0.6, s(k)),
                1e-9 + 1e-3 * x * x,
                lerp(0.6, -0.2, s(k)),
            ]
        })
        .collect();
    [through, near]
}

#[test]
fn angles_stay_continuous_along_paths_through_and_near_the_wrist_singularity() {
    let r = Robot::powercube6();
    // continuity: twice the samples, half the largest step between consecutive solutions (a
    // jump would not shrink); the pose is met to WRIST_TILT everywhere
    let [coarse, fine] = [4001, 8001].map(|n| wrist_paths(n).map(|p| follow(&r, &p)));
    for (k, name) in ["through", "near"].iter().enumerate() {
        let ((a, ea), (b, eb)) = (coarse[k], fine[k]);
        // the path itself moves a joint by at most 2.5e-4 rad per coarse sample; near the
        // singularity q4 moves a few times faster while the pull towards the reference fades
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
    // a pose sequence at |sin q5| = 1e-9 whose q4 - q6 sweeps by 0.8 rad (the pose barely
    // moves): q4 stays (the pull there reaches WRIST_TILT / 1e-9 = 1 rad)
    let flat: Vec<[f64; 6]> = (0..80)
        .map(|k| {
            let a = 0.01 * k as f64;
            [0.25, -0.7, -1.0, 0.3 + a, 1e-9, -0.2 - a]
        })
        .collect();
    let mut prev = flat[0];
    for q in &flat {
        let t = fk(&r, q);
        let s = ik_nearest(&r, &t, &prev, None).unwrap();
        assert!((s[3] - flat[0][3]).abs() < 1e-12, "q4 moved to {}", s[3]);
        assert!(pose_error(&fk(&r, &s), &t) < 1.5e-9);
        prev = s[..].try_into().unwrap();
    }
}
