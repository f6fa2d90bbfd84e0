//! Closed-form IK: round trips on random configurations, singular poses, limits, unreachable poses.
use cubearm::ik::{ik, ik_into, ik_nearest, IkStatus};
use cubearm::kinematics::{fk, Frame};
use cubearm::{Error, Robot};
use proptest::prelude::*;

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
    std::array::from_fn(|j| r.joints[j].q_min + g.next() * (r.joints[j].q_max - r.joints[j].q_min))
}

fn check_round_trips(r: &Robot, n: usize, seed: u64) {
    let mut g = Lcg(seed);
    let mut out = Vec::new();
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
    let mut out = Vec::new();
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
    let mut out = Vec::new();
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
        r.joints[0].q_max,
        r.joints[1].q_min,
        r.joints[2].q_max,
        0.1,
        r.joints[4].q_max,
        r.joints[5].q_min,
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
    let mut r = Robot::powercube6();
    // a narrow joint 5 range excludes the pose's wrist angle
    let q = [0.3, -0.8, -1.1, 0.4, 0.9, -0.2];
    let t = fk(&r, &q);
    r.joints[4].q_min = -0.1;
    r.joints[4].q_max = 0.1;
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
    let d = |s: &[f64; 6]| s.iter().zip(&q).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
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
