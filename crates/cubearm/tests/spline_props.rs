//! Interpolation, rest-to-rest ends and C2 continuity of the spline on random inputs.
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

mod common;

use common::case;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn interpolates_rests_and_is_c2(c in case(1..=30, 1..=4, 0.05, 4.0)) {
        let s = c.spline();
        let (n, nj) = (s.knot_count(), s.joints());
        let h = s.h().to_vec();
        for j in 0..nj {
            // scale of each derivative order over the knots, for relative tolerances
            let mut scale = [1.0f64; 3];
            for i in 0..n - 1 {
                for o in 0..3 {
                    scale[o] = scale[o]
                        .max(s.value(i, j, 0.0, o).abs())
                        .max(s.value(i, j, h[i], o).abs());
                }
            }
            // every real via-point is passed exactly (evaluated from both adjacent intervals)
            for p in 0..c.via.nrows() {
                let k = s.knot_of_point(p);
                let want = c.via[(p, j)];
                if k < n - 1 {
                    prop_assert!((s.value(k, j, 0.0, 0) - want).abs() <= 1e-12 * scale[0]);
                }
                if k > 0 {
                    prop_assert!((s.value(k - 1, j, h[k - 1], 0) - want).abs() <= 1e-10 * scale[0]);
                }
                let mut q = vec![0.0; nj];
                s.position_at(s.knot_times()[k], &mut q);
                prop_assert!((q[j] - want).abs() <= 1e-10 * scale[0]);
            }
            // rest at both ends: velocity and acceleration zero
            for o in 1..3 {
                prop_assert!(s.value(0, j, 0.0, o).abs() <= 1e-10 * scale[o], "start o={}", o);
                prop_assert!(s.value(n - 2, j, h[n - 2], o).abs() <= 1e-10 * scale[o], "end o={}", o);
            }
            // C2 at every interior knot: left limit == right limit for q, q', q''
            for k in 1..n - 1 {
                for o in 0..3 {
                    let left = s.value(k - 1, j, h[k - 1], o);
                    let right = s.value(k, j, 0.0, o);
                    prop_assert!((left - right).abs() <= 1e-10 * scale[o],
                        "knot {} order {}: {} vs {}", k, o, left, right);
                }
            }
        }
        // knot times and duration
        prop_assert!((s.duration() - h.iter().sum::<f64>()).abs() < 1e-12 * s.duration());
        prop_assert_eq!(s.knot_times()[0], 0.0);
    }

    #[test]
    fn clamps_to_rest_outside(c in case(1..=5, 1..=3, 0.1, 2.0)) {
        let s = c.spline();
        let nj = s.joints();
        let m = c.via.nrows() - 1;
        let out = s.sample(&[-0.5, s.duration() + 0.5]);
        for j in 0..nj {
            prop_assert_eq!(out.position[(0, j)], c.via[(0, j)]);
            prop_assert_eq!(out.position[(1, j)], c.via[(m, j)]);
            for mat in [&out.velocity, &out.acceleration, &out.jerk] {
                prop_assert_eq!(mat[(0, j)], 0.0);
                prop_assert_eq!(mat[(1, j)], 0.0);
            }
        }
    }
}
