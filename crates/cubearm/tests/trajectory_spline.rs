//! The trajectory built from a paper-class spline is the spline: values and every derivative at
//! random times, the exact per-interval extremes, the integrated squared jerk; and building
//! from knots refuses what is not a rest-to-rest C2 trajectory.
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

mod common;

use common::{case, Rng};
use cubearm::spline::Spline;
use cubearm::trajectory::{Knots, Trajectory, TrajectoryError, CONTINUITY_TOL};
use proptest::prelude::*;

/// `a` within `1e-12 * cond * (1 + scale)` of `b`. The trajectory's interval lengths are its
/// knot times' differences, the spline's the `h` it was given: they differ by up to `eps * T`
/// (the rounding of the knot times), which is `eps * T / h` relative on an interval `h`; `cond`
/// (>= 1) carries that factor for short intervals late in a long trajectory, and `scale` is the
/// size of the terms the value is made of on its interval (not the value itself, which may be
/// near 0 by cancellation).
fn close_cond(a: f64, b: f64, cond: f64, scale: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * cond * (1.0 + scale.max(b.abs())),
        "{what}: trajectory {a} vs spline {b}"
    );
}

/// The size of the terms of derivative `order` of joint `j` at time `x` (0 at rest).
fn term_scale(s: &Spline, x: f64, order: usize, j: usize) -> f64 {
    let Some((i, _)) = s.locate(x) else {
        return 0.0;
    };
    let (q, a, h) = (s.knot_positions(), s.knot_accelerations(), s.h()[i]);
    let amax = a[(i, j)].abs().max(a[(i + 1, j)].abs());
    match order {
        0 => q[(i, j)].abs().max(q[(i + 1, j)].abs()) + h * h * amax,
        1 => (q[(i + 1, j)] - q[(i, j)]).abs() / h + h * amax,
        2 => amax,
        _ => 2.0 * amax / h,
    }
}

fn knots_of(t: &Trajectory) -> Knots {
    Knots {
        joints: t.joints(),
        times: t.knot_times().to_vec(),
        positions: t.knot_positions().to_vec(),
        accelerations: t.knot_accelerations().to_vec(),
        via: t.via_knots().to_vec(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Positions, velocities, accelerations and jerks at random times (inside, on knots, before
    /// 0 and after T) agree with the spline's to 1e-12 relative.
    #[test]
    fn equals_the_spline_at_random_times(c in case(1..=9, 1..=7, 1e-3, 20.0), seed in any::<u64>()) {
        let s = c.spline();
        let t = Trajectory::from(&s);
        let nj = s.joints();
        prop_assert_eq!(t.joints(), nj);
        prop_assert_eq!(t.knot_times(), s.knot_times());
        prop_assert!(t.is_paper_class());
        let via: Vec<usize> = (0..s.via().nrows()).map(|p| s.knot_of_point(p)).collect();
        prop_assert_eq!(t.via_knots(), &via[..]);
        let mut rng = Rng(seed | 1);
        let d = s.duration();
        let h_min = s.h().iter().copied().fold(f64::INFINITY, f64::min);
        let cond = (d / (1000.0 * h_min)).max(1.0);
        let close = |a: f64, b: f64, scale: f64, what: &str| close_cond(a, b, cond, scale, what);
        let mut times: Vec<f64> = (0..40).map(|_| rng.uniform(-0.1 * d, 1.1 * d)).collect();
        times.extend_from_slice(s.knot_times());
        let (mut a, mut b) = (vec![0.0; nj], vec![0.0; nj]);
        for &x in &times {
            for order in 0..4 {
                t.derivative_at(order, x, &mut a);
                s.derivative_at(order, x, &mut b);
                for j in 0..nj {
                    close(a[j], b[j], term_scale(&s, x, order, j), &format!("order {order} joint {j} t {x}"));
                }
            }
        }
        // the batch (one search per time, unsorted times) is the single calls exactly
        let ts = t.sample(&times);
        let ss = s.sample(&times);
        for (r, &x) in times.iter().enumerate() {
            for (order, (m, ms)) in [(&ts.position, &ss.position), (&ts.velocity, &ss.velocity),
                                     (&ts.acceleration, &ss.acceleration), (&ts.jerk, &ss.jerk)]
                .into_iter().enumerate()
            {
                t.derivative_at(order, x, &mut a);
                for j in 0..nj {
                    prop_assert_eq!(m[(r, j)], a[j], "sample order {} row {} joint {}", order, r, j);
                    close(m[(r, j)], ms[(r, j)], term_scale(&s, x, order, j), "sample");
                }
            }
        }
        for j in 0..nj {
            close(t.squared_jerk(j), s.squared_jerk(j), 0.0, "squared jerk");
            for i in 0..s.interval_count() {
                for (x, y) in [(t.position_range(i, j), s.position_range(i, j)),
                               (t.velocity_range(i, j), s.velocity_range(i, j)),
                               (t.acceleration_range(i, j), s.acceleration_range(i, j))] {
                    let sc = y.min.value.abs().max(y.max.value.abs());
                    close(x.min.value, y.min.value, sc, "range min");
                    close(x.max.value, y.max.value, sc, "range max");
                }
                close(t.jerk(i, j), s.jerk(i, j), 0.0, "jerk");
            }
        }
    }

    /// Every spline's knots pass the smoothness checks of `Trajectory::new` (no false alarm),
    /// and rebuild the same trajectory.
    #[test]
    fn spline_knots_are_valid_knots(c in case(1..=12, 1..=7, 1e-3, 20.0)) {
        let t = Trajectory::from(&c.spline());
        let back = Trajectory::new(knots_of(&t));
        prop_assert!(back.is_ok(), "{:?}", back.err());
        prop_assert_eq!(back.unwrap(), t);
    }

    /// Slowing down by c: times scale by c, positions stay, velocity / c, acceleration / c^2,
    /// jerk / c^3 (to rounding).
    #[test]
    fn scaled_is_the_same_path_slower(c in case(1..=6, 1..=4, 0.05, 3.0), k in 0.2..5.0f64) {
        let t = Trajectory::from(&c.spline());
        let u = t.scaled(k).unwrap();
        prop_assert!((u.duration() - k * t.duration()).abs() <= 1e-12 * u.duration());
        let nj = t.joints();
        let (mut a, mut b) = (vec![0.0; nj], vec![0.0; nj]);
        for f in [0.0, 0.13, 0.5, 0.77, 1.0] {
            for order in 0..4 {
                t.derivative_at(order, f * t.duration(), &mut a);
                u.derivative_at(order, f * u.duration(), &mut b);
                for j in 0..nj {
                    let want = a[j] / k.powi(order as i32);
                    prop_assert!((b[j] - want).abs() <= 1e-9 * (1.0 + want.abs()), "order {} {} vs {}", order, b[j], want);
                }
            }
        }
    }
}

/// A trajectory with inserted knots (not the paper's class): two paper-class splines through
/// the same point joined at rest are one valid trajectory of 8 knots with three via-points.
#[test]
fn knots_of_a_richer_class() {
    let via1 = nalgebra::DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.5, -0.5]);
    let via2 = nalgebra::DMatrix::from_row_slice(2, 2, &[0.5, -0.5, -0.2, 0.3]);
    let (s1, s2) = (
        Spline::new(&via1, &[0.3, 0.8, 0.4]).unwrap(),
        Spline::new(&via2, &[0.2, 1.1, 0.5]).unwrap(),
    );
    let (t1, t2) = (Trajectory::from(&s1), Trajectory::from(&s2));
    let t0 = t1.duration();
    let mut times = t1.knot_times().to_vec();
    times.extend(t2.knot_times()[1..].iter().map(|x| x + t0));
    let mut positions = t1.knot_positions().to_vec();
    positions.extend_from_slice(&t2.knot_positions()[2..]);
    let mut accelerations = t1.knot_accelerations().to_vec();
    accelerations.extend_from_slice(&t2.knot_accelerations()[2..]);
    let t = Trajectory::new(Knots {
        joints: 2,
        times,
        positions,
        accelerations,
        via: vec![0, 3, 6],
    })
    .unwrap();
    assert!(!t.is_paper_class());
    assert_eq!(t.knot_count(), 7);
    assert_eq!(t.via_times(), vec![0.0, t0, t0 + t2.duration()]);
    assert!(t.is_via(3) && !t.is_via(4));
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    for x in [0.1, 0.9, t0, t0 + 0.05, t0 + 1.6] {
        t.velocity_at(x, &mut a);
        if x < t0 {
            t1.velocity_at(x, &mut b);
        } else {
            t2.velocity_at(x - t0, &mut b);
        }
        for j in 0..2 {
            assert!((a[j] - b[j]).abs() < 1e-12, "t {x}: {a:?} vs {b:?}");
        }
    }
}

#[test]
fn knot_errors_name_the_field() {
    let good = Knots {
        joints: 2,
        times: vec![0.0, 1.0, 2.0],
        positions: vec![0.5, -0.5, 0.5, -0.5, 0.5, -0.5],
        accelerations: vec![0.0; 6],
        via: vec![0, 2],
    };
    assert!(Trajectory::new(good.clone()).is_ok());
    let msg = |k: Knots| Trajectory::new(k).unwrap_err().to_string();
    assert_eq!(
        msg(Knots {
            times: vec![0.0],
            positions: vec![0.0; 2],
            accelerations: vec![0.0; 2],
            via: vec![0],
            ..good.clone()
        }),
        "knots: a trajectory needs at least 2 knots, got 1"
    );
    assert_eq!(
        msg(Knots {
            joints: 0,
            ..good.clone()
        }),
        "knots: a trajectory needs at least 1 joint, got 0"
    );
    assert_eq!(
        msg(Knots {
            positions: vec![0.0; 5],
            ..good.clone()
        }),
        "positions: expected 6 values (knots x joints), got 5"
    );
    let mut p = good.positions.clone();
    p[3] = f64::NAN;
    assert_eq!(
        msg(Knots {
            positions: p,
            ..good.clone()
        }),
        "positions[1] joint 2: must be finite, got NaN"
    );
    let mut a = good.accelerations.clone();
    a[4] = f64::INFINITY;
    assert_eq!(
        msg(Knots {
            accelerations: a,
            ..good.clone()
        }),
        "accelerations[2] joint 1: must be finite, got inf"
    );
    assert_eq!(
        msg(Knots {
            times: vec![0.5, 1.0, 2.0],
            ..good.clone()
        }),
        "times[0]: the first knot time must be 0 s, got 0.5"
    );
    assert_eq!(
        msg(Knots {
            times: vec![0.0, 1.0, 1.0],
            ..good.clone()
        }),
        "times[2]: knot times must increase strictly, but times[1] = 1 s, got 1"
    );
    assert_eq!(
        msg(Knots {
            times: vec![0.0, f64::NAN, 2.0],
            ..good.clone()
        }),
        "times[1]: knot times must be finite, got NaN"
    );
    assert_eq!(
        msg(Knots {
            via: vec![0],
            ..good.clone()
        }),
        "via: a trajectory needs at least 2 via-points (start and end), got 1"
    );
    assert_eq!(
        msg(Knots {
            via: vec![1, 2],
            ..good.clone()
        }),
        "via: the first via-point must be knot 0 (the start), got 1"
    );
    assert_eq!(
        msg(Knots {
            via: vec![0, 1],
            ..good.clone()
        }),
        "via: the last via-point must be knot 2 (the end), got 1"
    );
    assert_eq!(
        msg(Knots {
            via: vec![0, 1, 1, 2],
            ..good.clone()
        }),
        "via: knot indices must increase strictly, but via[2] = 1 follows via[1] = 1"
    );
    // a start velocity, a velocity jump (a kink) at knot 1, a start acceleration
    let e = Trajectory::new(Knots {
        positions: vec![0.5, -0.5, 0.6, -0.5, 0.5, -0.5],
        ..good.clone()
    })
    .unwrap_err();
    assert!(
        matches!(
            e,
            TrajectoryError::NotSmooth {
                knot: 0,
                joint: 1,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string()
            .starts_with("knot 0 joint 1: the start velocity (rad/s) is 9.99"),
        "{e}"
    );
    // joint 2: q = 0, 1, 0 with a = 0, 6, 0 is at rest at both ends but turns at knot 1
    let kink = Knots {
        positions: vec![0.5, 0.0, 0.5, 1.0, 0.5, 0.0],
        accelerations: vec![0.0, 0.0, 0.0, 6.0, 0.0, 0.0],
        ..good.clone()
    };
    assert_eq!(
        msg(kink),
        "knot 1 joint 2: the velocity jump (rad/s) is -6 (more than the tolerance 6.0e-9); \
         the knots do not form a rest-to-rest C2 trajectory"
    );
    let mut a = good.accelerations.clone();
    a[0] = 2.0 * CONTINUITY_TOL;
    let e = msg(Knots {
        accelerations: a,
        ..good.clone()
    });
    assert!(e.starts_with("knot 0 joint 1: the start acceleration (rad/s^2) is 2e-9 (more than the tolerance 1.0e-9)"), "{e}");
    // a perturbation within the tolerance passes
    let mut a = good.accelerations.clone();
    a[4] = 0.5 * CONTINUITY_TOL;
    assert!(Trajectory::new(Knots {
        accelerations: a,
        ..good.clone()
    })
    .is_ok());
    let t = Trajectory::new(good).unwrap();
    assert_eq!(
        t.scaled(0.0).unwrap_err().to_string(),
        "time scale must be finite and > 0, got 0"
    );
}
