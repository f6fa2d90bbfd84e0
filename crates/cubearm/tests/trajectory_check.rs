//! The dense check against a plain computation of the same samples (the trajectory's own
//! sampling, single inverse-dynamics calls, the current formula written out): every peak, its
//! time and value exactly; the same report on any number of threads; bounded rates and sample
//! counts; the worst violation in words.
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

mod arms;
mod common;

use common::{test_limits, Rng, TestDyn};
use cubearm::planner::{InverseDynamics, JointLimits, Limits, NoLoad};
use cubearm::spline::Spline;
use cubearm::trajectory::{
    currents, dense_check, dense_check_threads, sample_times, Family, Trajectory, MAX_JOINT_SAMPLES,
};
use cubearm::Robot;
use nalgebra::DMatrix;

fn random_trajectory(rng: &mut Rng, m: usize, nj: usize, h: (f64, f64)) -> Trajectory {
    let via = DMatrix::from_fn(m + 1, nj, |_, _| rng.uniform(-2.0, 2.0));
    let h: Vec<f64> = (0..m + 2).map(|_| rng.uniform(h.0, h.1)).collect();
    Trajectory::from(&Spline::new(&via, &h).unwrap())
}

/// Per family and joint (magnitude, time, value) of the largest |x| over `times`, the earliest
/// on a tie; `q`: largest distance from the range's centre.
struct Plain {
    v: Vec<(f64, f64, f64)>,
    a: Vec<(f64, f64, f64)>,
    j: Vec<(f64, f64, f64)>,
    p: Vec<(f64, f64, f64)>,
    current: (f64, f64),
}

fn plain<D: InverseDynamics>(t: &Trajectory, lim: &Limits, d: &D, times: &[f64]) -> Plain {
    let nj = t.joints();
    let s = t.sample(times);
    let none = (-1.0, 0.0, 0.0);
    let mut out = Plain {
        v: vec![none; nj],
        a: vec![none; nj],
        j: vec![none; nj],
        p: vec![none; nj],
        current: (f64::NEG_INFINITY, 0.0),
    };
    let mut tau = vec![0.0; nj];
    for (r, &x) in times.iter().enumerate() {
        let row = |m: &DMatrix<f64>| (0..nj).map(|j| m[(r, j)]).collect::<Vec<_>>();
        let (q, qd, qdd, qddd) = (
            row(&s.position),
            row(&s.velocity),
            row(&s.acceleration),
            row(&s.jerk),
        );
        for j in 0..nj {
            let l = lim.joint(j);
            let c = 0.5 * (l.position_max + l.position_min);
            for (best, mag, val) in [
                (&mut out.v[j], qd[j].abs(), qd[j]),
                (&mut out.a[j], qdd[j].abs(), qdd[j]),
                (&mut out.j[j], qddd[j].abs(), qddd[j]),
                (&mut out.p[j], (q[j] - c).abs(), q[j]),
            ] {
                if mag > best.0 {
                    *best = (mag, x, val);
                }
            }
        }
        d.rnea(&q, &qd, &qdd, &mut tau);
        // I = sum_j Igap_j + KB_j G_j |qd_j| + KM_j / G_j |tau_j|
        let mut i = -0.0;
        for j in 0..nj {
            let l = lim.joint(j);
            i += l.i_gap + l.kb * l.gear * qd[j].abs() + l.km / l.gear * tau[j].abs();
        }
        if i > out.current.0 {
            out.current = (i, x);
        }
    }
    out
}

fn assert_matches_plain<D: InverseDynamics + Sync>(t: &Trajectory, lim: &Limits, d: &D, rate: f64) {
    let rep = dense_check(t, lim, d, rate).unwrap();
    let times = sample_times("rate_hz", rate, t.duration(), t.joints()).unwrap();
    assert_eq!(rep.samples, times.len());
    assert_eq!(times.last(), Some(&t.duration()));
    let p = plain(t, lim, d, &times);
    for j in 0..t.joints() {
        let l = lim.joint(j);
        for (fam, got, want, limit) in [
            ("velocity", rep.velocity[j], p.v[j], l.velocity),
            ("acceleration", rep.acceleration[j], p.a[j], l.acceleration),
            ("jerk", rep.jerk[j], p.j[j], l.jerk),
        ] {
            assert_eq!(
                (got.ratio, got.time, got.value),
                (want.0 / limit, want.1, want.2),
                "{fam} joint {j}"
            );
            assert_eq!(got.limit, limit);
        }
        let half = 0.5 * (l.position_max - l.position_min);
        let c = 0.5 * (l.position_max + l.position_min);
        let got = rep.position[j];
        assert_eq!(
            (got.ratio, got.time, got.value),
            (p.p[j].0 / half, p.p[j].1, p.p[j].2),
            "position joint {j}"
        );
        assert_eq!(
            got.limit,
            if got.value >= c {
                l.position_max
            } else {
                l.position_min
            }
        );
    }
    assert_eq!((rep.current.value, rep.current.time), p.current);
    assert_eq!(rep.current.ratio, p.current.0 / lim.current());
    // any split over threads gives the same report
    for threads in [1, 2, 3, 7] {
        assert_eq!(
            dense_check_threads(t, lim, d, rate, threads).unwrap(),
            rep,
            "{threads} threads"
        );
    }
}

#[test]
fn every_peak_matches_the_plain_computation() {
    let mut rng = Rng(0x5eed);
    for c in 0..24 {
        let (m, nj) = (1 + c % 6, 1 + c % 5);
        let t = random_trajectory(&mut rng, m, nj, (0.05, 1.5));
        let lim = test_limits(nj);
        for rate in [1.0, 37.5, 1000.0, 4096.0] {
            assert_matches_plain(&t, &lim, &TestDyn(nj), rate);
        }
    }
}

/// The robot file's limits with the current model `motor(k)` = (Igap, KB, KM, gear) of joint
/// `k` and the current limit 25 A.
fn limits_with(r: &Robot, motor: impl Fn(usize) -> (f64, f64, f64, f64)) -> Limits {
    let joints = (0..r.dof())
        .map(|k| {
            let l = &r.joints[k].limits;
            let (i_gap, kb, km, gear) = motor(k);
            JointLimits {
                velocity: l.velocity,
                acceleration: l.acceleration,
                jerk: l.jerk,
                position_min: l.q_min,
                position_max: l.q_max,
                i_gap,
                kb,
                km,
                gear,
            }
        })
        .collect();
    Limits::new(joints, 25.0).unwrap()
}

/// The robot's own limits and motor model, 25 A.
fn arm_limits(r: &Robot) -> Limits {
    limits_with(r, |k| {
        let m = r.motor(k).unwrap();
        (m.igap, m.kb, m.km, m.gear_ratio)
    })
}

/// The arm's batched RNEA (four lanes, several threads on a long check) gives the single calls'
/// report exactly.
#[test]
fn arm_dynamics_batch_matches_single_calls() {
    let r = Robot::powercube6();
    let mut rng = Rng(42);
    let lim = arm_limits(&r);
    for &(m, lo, hi) in &[(3, 0.3, 1.5), (12, 1.0, 3.0)] {
        let via = DMatrix::from_fn(m + 1, 6, |_, j| {
            rng.uniform(
                0.8 * r.joints[j].limits.q_min,
                0.8 * r.joints[j].limits.q_max,
            )
        });
        let h: Vec<f64> = (0..m + 2).map(|_| rng.uniform(lo, hi)).collect();
        let t = Trajectory::from(&Spline::new(&via, &h).unwrap());
        assert_matches_plain(&t, &lim, &r, 1000.0);
    }
}

/// The test arms' limits with a made-up motor model (the check takes any coefficients; the
/// Panda and the snake have none of their own), so that the current is not zero.
fn made_up_motor_limits(r: &Robot) -> Limits {
    limits_with(r, |k| {
        let k = k as f64;
        (
            0.2 + 0.05 * k,
            0.01 + 0.002 * k,
            0.5 + 0.1 * k,
            100.0 + 10.0 * k,
        )
    })
}

/// The dense check of the 7-joint Panda and the 10-joint snake (a prismatic rail, a tool frame)
/// with their own dynamics: every peak, time and value as the plain per-sample computation, on
/// any number of threads.
#[test]
fn arms_of_7_and_10_joints_match_the_plain_computation() {
    for name in ["panda", "snake10"] {
        let r = arms::test_arm(name);
        let n = r.dof();
        let lim = made_up_motor_limits(&r);
        let mut rng = Rng(n as u64);
        for &(m, lo, hi) in &[(2, 0.4, 1.2), (9, 0.5, 2.5)] {
            let via = DMatrix::from_fn(m + 1, n, |_, j| {
                let l = &r.joints[j].limits;
                rng.uniform(0.8 * l.q_min, 0.8 * l.q_max)
            });
            let h: Vec<f64> = (0..m + 2).map(|_| rng.uniform(lo, hi)).collect();
            let t = Trajectory::from(&Spline::new(&via, &h).unwrap());
            assert_eq!(t.joints(), n);
            assert_matches_plain(&t, &lim, &r, 1000.0);
            // 20 000 samples and more go over threads: the same report
            let long = t.scaled(20.0).unwrap();
            assert_matches_plain(&long, &lim, &r, 1000.0);
        }
        // a trajectory of another joint count is refused, naming both counts
        let other = random_trajectory(&mut rng, 2, n - 1, (0.5, 1.0));
        let e = dense_check(&other, &lim, &r, 100.0)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "limits: expected {} joints (the trajectory's), got {n}",
                n - 1
            )
        );
    }
}

#[test]
fn currents_are_the_formula() {
    let r = Robot::powercube6();
    let lim = arm_limits(&r);
    let mut rng = Rng(3);
    let via = DMatrix::from_fn(4, 6, |_, _| rng.uniform(-1.0, 1.0));
    let t = Trajectory::from(&Spline::new(&via, &[0.4, 1.0, 1.2, 0.9, 0.4]).unwrap());
    let times: Vec<f64> = (0..300).map(|k| -0.5 + k as f64 * 0.017).collect();
    for abs in [true, false] {
        let c = currents(&t, &lim, &r, abs, &times).unwrap();
        let (mut q, mut qd, mut qdd, mut qddd, mut tau) =
            ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
        for (k, &x) in times.iter().enumerate() {
            t.state_at(x, &mut q, &mut qd, &mut qdd, &mut qddd);
            r.rnea(&q, &qd, &qdd, &mut tau);
            let (mut v, mut total) = (-0.0, -0.0);
            for j in 0..6 {
                let l = lim.joint(j);
                let torque = if abs { tau[j].abs() } else { tau[j] };
                v += l.i_gap + l.kb * l.gear * qd[j].abs();
                total += l.i_gap + l.kb * l.gear * qd[j].abs() + l.km / l.gear * torque;
            }
            assert_eq!((c.velocity_part[k], c.total[k]), (v, total), "t = {x}");
        }
    }
}

#[test]
fn bounded_rates_and_sample_counts() {
    let mut rng = Rng(9);
    let t = random_trajectory(&mut rng, 3, 2, (0.5, 1.0));
    let lim = test_limits(2);
    let d = TestDyn(2);
    let msg = |rate: f64| dense_check(&t, &lim, &d, rate).unwrap_err().to_string();
    for bad in [0.0, -5.0, 0.5, 1e9, f64::NAN, f64::INFINITY] {
        assert_eq!(
            msg(bad),
            format!("rate_hz must be a finite number in [1, 100000] Hz, got {bad}")
        );
    }
    assert!(dense_check(&t, &lim, &d, 100_000.0).is_ok() && dense_check(&t, &lim, &d, 1.0).is_ok());
    // a 3000 s trajectory at 1 kHz with 10 joints is 30 million joint-samples: refused
    let via = DMatrix::from_fn(2, 10, |_, j| j as f64 * 0.1);
    let long = Trajectory::from(&Spline::new(&via, &[1000.0; 3]).unwrap());
    let e = dense_check(&long, &test_limits(10), &NoLoad { joints: 10 }, 1000.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "rate_hz = 1000 Hz over 3000 s: 3000001 samples x 10 joints is more than the 20000000 \
         joint-samples one call may take; use at most 666.6667 Hz"
    );
    let e = sample_times("rate_hz", 1e5, 1e12, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("is more than the 20000000 joint-samples"), "{e}");
    let times = vec![0.0; MAX_JOINT_SAMPLES / 2 + 1];
    let e = currents(&t, &lim, &d, true, &times)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "times: 10000001 samples x 2 joints is more than the 20000000 joint-samples one call may take");
    let e = currents(&t, &lim, &d, true, &[0.0, f64::NAN])
        .unwrap_err()
        .to_string();
    assert_eq!(e, "times[1]: sample time must be finite, got NaN");
    let e = dense_check(&t, &test_limits(3), &d, 10.0)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "limits: expected 2 joints (the trajectory's), got 3");
    let e = dense_check(&t, &lim, &TestDyn(4), 10.0)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "dynamics: expected 2 joints (the trajectory's), got 4");
}

/// One joint moving 1 rad in 2 s under a 0.5 rad/s limit: the worst entry is that velocity,
/// in words, at the sample where the speed peaks (the middle).
#[test]
fn worst_violation_in_words() {
    let via = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let t = Trajectory::from(&Spline::new(&via, &[0.5, 1.0, 0.5]).unwrap());
    let j = JointLimits {
        velocity: 0.5,
        acceleration: 10.0,
        jerk: 100.0,
        position_min: -3.0,
        position_max: 3.0,
        i_gap: 0.5,
        kb: 0.01,
        km: 1.0,
        gear: 100.0,
    };
    let lim = Limits::new(vec![j], 25.0).unwrap();
    let rep = dense_check(&t, &lim, &NoLoad { joints: 1 }, 1000.0).unwrap();
    let w = rep.worst();
    assert_eq!((w.family, w.joint), (Family::Velocity, Some(0)));
    assert_eq!(
        w.peak.time, 1.0,
        "symmetric profile: the peak speed at the middle"
    );
    let mut v = [0.0];
    t.velocity_at(1.0, &mut v);
    assert_eq!(w.peak.value, v[0]);
    assert!((v[0] - 1.0).abs() < 1e-12, "{}", v[0]); // 1 rad in 2 s, h = 0.5, 1, 0.5: peak 1 rad/s
    assert_eq!(
        w.to_string(),
        "velocity limit of joint 1 exceeded by 100% at t = 1.000 s (1 rad/s, limit 0.5 rad/s)"
    );
    assert!(!rep.passes(1e-6) && rep.passes(v[0] / 0.5));
    assert_eq!(rep.violations(1e-6).len(), 1);
    // within every limit: the largest ratio, in words
    let relaxed = Limits::new(vec![JointLimits { velocity: 2.0, ..j }], 25.0).unwrap();
    let rep = dense_check(&t, &relaxed, &NoLoad { joints: 1 }, 1000.0).unwrap();
    let w = rep.worst();
    assert!(rep.passes(0.0) && rep.violations(0.0).is_empty());
    assert!(w.to_string().starts_with("largest ratio: "), "{w}");
    assert_eq!(rep.entries().count(), 5);
    assert_eq!(rep.family(Family::Current).len(), 1);
}
