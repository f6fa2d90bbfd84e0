//! Independent construction: a dense clamped (zero end velocity) cubic spline through the
//! computed knot positions, solved with nalgebra's LU, must reproduce the knot accelerations,
//! including zero accelerations at both ends, and the same values at random times.
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

mod common;

use common::{case, Rng};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// Textbook clamped spline: unknowns M_0..M_{n-1}, end slopes zero.
fn clamped_accelerations(t: &[f64], q: &[f64]) -> DVector<f64> {
    let n = t.len();
    let h: Vec<f64> = (0..n - 1).map(|i| t[i + 1] - t[i]).collect();
    let mut a = DMatrix::zeros(n, n);
    let mut b = DVector::zeros(n);
    a[(0, 0)] = 2.0 * h[0];
    a[(0, 1)] = h[0];
    b[0] = 6.0 * ((q[1] - q[0]) / h[0] - 0.0);
    for k in 1..n - 1 {
        a[(k, k - 1)] = h[k - 1];
        a[(k, k)] = 2.0 * (h[k - 1] + h[k]);
        a[(k, k + 1)] = h[k];
        b[k] = 6.0 * ((q[k + 1] - q[k]) / h[k] - (q[k] - q[k - 1]) / h[k - 1]);
    }
    a[(n - 1, n - 2)] = h[n - 2];
    a[(n - 1, n - 1)] = 2.0 * h[n - 2];
    b[n - 1] = 6.0 * (0.0 - (q[n - 1] - q[n - 2]) / h[n - 2]);
    a.lu().solve(&b).unwrap()
}

/// Textbook evaluation of the clamped spline (independent of the crate's basis code).
fn textbook(t: &[f64], q: &[f64], mm: &DVector<f64>, x: f64) -> (f64, f64) {
    let i = (0..t.len() - 1)
        .rfind(|&i| t[i] <= x)
        .unwrap_or(0)
        .min(t.len() - 2);
    let h = t[i + 1] - t[i];
    let (a, b) = (t[i + 1] - x, x - t[i]);
    let pos = mm[i] * a.powi(3) / (6.0 * h)
        + mm[i + 1] * b.powi(3) / (6.0 * h)
        + (q[i + 1] / h - mm[i + 1] * h / 6.0) * b
        + (q[i] / h - mm[i] * h / 6.0) * a;
    let vel = -mm[i] * a * a / (2.0 * h) + mm[i + 1] * b * b / (2.0 * h) + (q[i + 1] - q[i]) / h
        - (mm[i + 1] - mm[i]) * h / 6.0;
    (pos, vel)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    #[test]
    fn matches_dense_clamped_spline(c in case(1..=30, 1..=3, 0.2, 3.0), seed in 1u64..u64::MAX) {
        let s = c.spline();
        let t = s.knot_times().to_vec();
        let mut rng = Rng(seed);
        for j in 0..s.joints() {
            let q: Vec<f64> = s.knot_positions().column(j).iter().copied().collect();
            let mm = clamped_accelerations(&t, &q);
            let mine = s.knot_accelerations().column(j);
            let scale = mm.amax().max(1.0);
            for k in 0..t.len() {
                prop_assert!((mine[k] - mm[k]).abs() <= 1e-12 * scale,
                    "joint {} knot {}: {} vs {}", j, k, mine[k], mm[k]);
            }
            prop_assert!(mm[0].abs() <= 1e-12 * scale && mm[t.len() - 1].abs() <= 1e-12 * scale);
            let times: Vec<f64> = (0..20).map(|_| rng.uniform(0.0, s.duration())).collect();
            let smp = s.sample(&times);
            let qs = q.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            for (r, &x) in times.iter().enumerate() {
                let (p, v) = textbook(&t, &q, &mm, x);
                prop_assert!((smp.position[(r, j)] - p).abs() <= 1e-12 * (qs + scale));
                prop_assert!((smp.velocity[(r, j)] - v).abs() <= 1e-11 * (qs + scale));
            }
        }
    }
}

#[test]
fn two_points_by_hand() {
    // m = 1, symmetric h: the motion is symmetric, so q(T/2) is the midpoint and the virtual
    // knots mirror each other about it.
    let via = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let s = cubearm::spline::Spline::new(&via, &[0.5, 1.0, 0.5]).unwrap();
    let q = s.knot_positions();
    assert!((q[(1, 0)] + q[(2, 0)] - 1.0).abs() < 1e-14);
    let mut x = [0.0];
    s.position_at(1.0, &mut x);
    assert!((x[0] - 0.5).abs() < 1e-14);
    // the system matrix is the documented one: [[3h0+2h1+h0^2/h1, h1-h2^2/h1],[h1-h0^2/h1, ...]]
    let a = s.system_matrix();
    let want = DMatrix::from_row_slice(2, 2, &[3.75, 0.75, 0.75, 3.75]);
    assert!((a - want).amax() < 1e-14);
}

#[test]
fn extreme_interval_ratios() {
    // the optimizer's bounds are [0.001, 20] s: mix them freely; the column-dominant LU
    // without pivoting must still agree with the pivoted dense solve
    let mut rng = Rng(2024);
    for c in 0..200 {
        let m = 1 + c % 12;
        let via = DMatrix::from_fn(m + 1, 2, |_, _| rng.uniform(-3.0, 3.0));
        let h: Vec<f64> = (0..m + 2)
            .map(|_| if rng.next_f64() < 0.5 { 0.001 } else { 20.0 } * rng.uniform(1.0, 1.5))
            .collect();
        let s = cubearm::spline::Spline::new(&via, &h).unwrap();
        let t = s.knot_times().to_vec();
        for j in 0..2 {
            let q: Vec<f64> = s.knot_positions().column(j).iter().copied().collect();
            let mm = clamped_accelerations(&t, &q);
            let scale = mm.amax().max(1.0);
            for k in 0..t.len() {
                let d = (s.knot_accelerations()[(k, j)] - mm[k]).abs();
                assert!(
                    d <= 1e-9 * scale,
                    "case {c} joint {j} knot {k}: diff {d}, scale {scale}"
                );
            }
            // end conditions, evaluated from the polynomials
            let n = t.len();
            let vs = (0..n - 1).fold(1.0f64, |a, i| a.max(s.value(i, j, 0.0, 1).abs()));
            assert!(s.value(0, j, 0.0, 1).abs() <= 1e-12 * vs);
            assert!(s.value(n - 2, j, h[n - 2], 1).abs() <= 1e-9 * vs);
            for p in 0..=m {
                let k = s.knot_of_point(p);
                let x = if k == 0 {
                    s.value(0, j, 0.0, 0)
                } else {
                    s.value(k - 1, j, h[k - 1], 0)
                };
                let qs = q.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                assert!((x - via[(p, j)]).abs() <= 1e-9 * qs, "case {c}: point {p}");
            }
        }
    }
}
