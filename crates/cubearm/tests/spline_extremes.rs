//! Exact per-interval extremes against dense sampling.
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

mod common;

use common::case;
use cubearm::spline::{Place, Range, Spline};
use proptest::prelude::*;

const SAMPLES: usize = 4000;

/// Checks a reported range against dense samples of `order` on interval `i`.
fn check(s: &Spline, i: usize, j: usize, order: usize, r: &Range) -> Result<(), TestCaseError> {
    let h = s.h()[i];
    let vals: Vec<f64> = (0..=SAMPLES)
        .map(|k| s.value(i, j, h * k as f64 / SAMPLES as f64, order))
        .collect();
    let scale = vals.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let (dmin, dmax) = vals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    // the reported extreme bounds every sample ...
    prop_assert!(
        dmax <= r.max.value + 1e-12 * scale,
        "order {order}: dense max {dmax} > {}",
        r.max.value
    );
    prop_assert!(
        dmin >= r.min.value - 1e-12 * scale,
        "order {order}: dense min {dmin} < {}",
        r.min.value
    );
    // ... and is attained by the spline at the reported point inside the interval
    for e in [r.min, r.max] {
        prop_assert!(e.s >= 0.0 && e.s <= h && e.interval == i);
        prop_assert!((s.value(i, j, e.s, order) - e.value).abs() <= 1e-12 * scale);
        prop_assert!((e.t - (s.knot_times()[i] + e.s)).abs() <= 1e-12 * s.duration());
        match e.place {
            Place::Start => prop_assert_eq!(e.s, 0.0),
            Place::End => prop_assert_eq!(e.s, h),
            // interior: the next derivative vanishes (stationary point)
            Place::Interior => {
                let d = s.value(i, j, e.s, order + 1).abs();
                let dscale = (0..=8).fold(1.0f64, |m, k| {
                    m.max(s.value(i, j, h * k as f64 / 8.0, order + 1).abs())
                });
                prop_assert!(d <= 1e-9 * dscale, "interior derivative {d}");
            }
        }
    }
    // the sampled extremes are close to the exact ones (grid resolution)
    let slack = 1e-5 * scale;
    prop_assert!(dmax >= r.max.value - slack && dmin <= r.min.value + slack);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(60))]

    #[test]
    fn extremes_bound_dense_samples(c in case(1..=10, 1..=3, 0.1, 3.0)) {
        let s = c.spline();
        for j in 0..s.joints() {
            for i in 0..s.interval_count() {
                check(&s, i, j, 0, &s.position_range(i, j))?;
                check(&s, i, j, 1, &s.velocity_range(i, j))?;
                check(&s, i, j, 2, &s.acceleration_range(i, j))?;
                let jerk = s.jerk(i, j);
                let h = s.h()[i];
                for f in [0.0, 0.3, 1.0] {
                    let v = s.value(i, j, f * h, 3);
                    prop_assert!((v - jerk).abs() <= 1e-12 * jerk.abs().max(1.0));
                }
                // velocity roots are roots
                for &r in s.velocity_roots(i, j).as_slice() {
                    let vs = (0..=8).fold(1.0f64, |m, k| m.max(s.value(i, j, h * k as f64 / 8.0, 1).abs()));
                    prop_assert!(s.value(i, j, r, 1).abs() <= 1e-10 * vs);
                }
            }
        }
    }
}

#[test]
fn virtual_knot_can_leave_the_range() {
    // A short first interval after which the joint must move far: the virtual knot undershoots
    // below the start position, which the position range of interval 0/1 reports.
    let via = nalgebra::DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 2.0]);
    let s = Spline::new(&via, &[1.0, 1.0, 0.2, 0.2]).unwrap();
    let lowest = (0..4)
        .map(|i| s.position_range(i, 0).min.value)
        .fold(f64::INFINITY, f64::min);
    assert!(lowest < -1e-3, "expected an undershoot, got {lowest}");
    assert!(s.knot_positions()[(3, 0)] > 2.0 || lowest < 0.0);
}
