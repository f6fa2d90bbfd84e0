//! Analytic derivatives of the spline w.r.t. h against central finite differences.
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

mod common;

use common::{assert_rows_close, case, fd_jacobian, Rng};
use cubearm::spline::{Spline, SplineGradient};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(60))]

    #[test]
    fn knot_and_local_derivatives(c in case(1..=12, 1..=3, 0.2, 2.5), seed in 1u64..u64::MAX) {
        let s = c.spline();
        let g = SplineGradient::new(&s);
        let (n, nh, nj) = (s.knot_count(), s.interval_count(), s.joints());
        let mut rng = Rng(seed);
        for j in 0..nj {
            // knot accelerations and positions (virtual ones move), squared jerk
            let mut ana = Vec::new();
            for k in 0..n {
                ana.extend_from_slice(g.d_acceleration(k, j));
            }
            for k in 0..n {
                ana.extend_from_slice(g.d_position(k, j));
            }
            ana.extend_from_slice(g.d_squared_jerk(j));
            let (_, num) = fd_jacobian(&c.h, |h| {
                let t = Spline::new(&c.via, h).unwrap();
                let mut v: Vec<f64> = t.knot_accelerations().column(j).iter().copied().collect();
                v.extend(t.knot_positions().column(j).iter());
                v.push(t.squared_jerk(j));
                v
            });
            assert_rows_close("knots", &ana, &num, nh, 1e-6, 1e-6);
            // local partials at fixed offset s (fraction of the interval length kept fixed in
            // absolute terms: s < min(h) so the FD stays on the same interval)
            let i = (rng.next_f64() * (n - 1) as f64) as usize;
            let s_loc = rng.uniform(0.0, 0.99) * c.h[i];
            let mut ana = Vec::new();
            for o in 0..4 {
                let mut row = vec![0.0; nh];
                let mut coef = [0.0; 4];
                coef[o] = 1.0;
                g.add_partial(&s, i, j, s_loc, coef, &mut row);
                ana.extend(row);
            }
            let (_, num) = fd_jacobian(&c.h, |h| {
                let t = Spline::new(&c.via, h).unwrap();
                (0..4).map(|o| t.value(i, j, s_loc, o)).collect()
            });
            assert_rows_close("local", &ana, &num, nh, 1e-6, 1e-3);
        }
    }
}

#[test]
fn two_points_gradient() {
    // m = 1: both knots 1 and 2 are virtual, all rows of the system are modified.
    let via = nalgebra::DMatrix::from_row_slice(2, 2, &[0.1, -1.0, 1.2, 0.4]);
    let h = [0.3, 0.9, 0.6];
    let s = Spline::new(&via, &h).unwrap();
    let g = SplineGradient::new(&s);
    for j in 0..2 {
        let mut ana = Vec::new();
        for k in 0..4 {
            ana.extend_from_slice(g.d_acceleration(k, j));
            ana.extend_from_slice(g.d_position(k, j));
        }
        let (_, num) = fd_jacobian(&h, |hh| {
            let t = Spline::new(&via, hh).unwrap();
            (0..4)
                .flat_map(|k| [t.knot_accelerations()[(k, j)], t.knot_positions()[(k, j)]])
                .collect()
        });
        assert_rows_close("m=1", &ana, &num, 3, 1e-7, 1e-6);
    }
}
