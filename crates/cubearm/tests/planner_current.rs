//! The candidate method of the current constraint: t* maximises the velocity part over the
//! interval; the dense mode bounds it; dense_check agrees with the exact families.
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

mod common;

use common::{test_limits, Rng, TestDyn};
use cubearm::planner::{
    current_candidates, current_dense, dense_check, t_star, total_current, velocity, CandidateKind,
    CurrentScratch, NoLoad,
};
use cubearm::spline::{Spline, SplineGradient};
use nalgebra::DMatrix;

fn random_spline(rng: &mut Rng, m: usize, nj: usize) -> Spline {
    let via = DMatrix::from_fn(m + 1, nj, |_, _| rng.uniform(-2.0, 2.0));
    let h: Vec<f64> = (0..m + 2).map(|_| rng.uniform(0.2, 2.0)).collect();
    Spline::new(&via, &h).unwrap()
}

#[test]
fn t_star_maximises_velocity_sum() {
    let mut rng = Rng(7);
    let mut kinds = [0usize; 3];
    for c in 0..200 {
        let (m, nj) = (1 + c % 8, 1 + c % 6);
        let s = random_spline(&mut rng, m, nj);
        let lim = test_limits(nj);
        for i in 0..s.interval_count() {
            let cand = t_star(&s, &lim, i);
            let h = s.h()[i];
            let sum = |x: f64| -> f64 {
                (0..nj)
                    .map(|j| lim.joint(j).velocity_weight() * s.value(i, j, x, 1).abs())
                    .sum()
            };
            let dense = (0..=2000)
                .map(|k| sum(h * k as f64 / 2000.0))
                .fold(0.0, f64::max);
            assert!(
                dense <= cand.velocity_sum + 1e-12 * dense.max(1.0),
                "{dense} > {:?}",
                cand
            );
            assert!((sum(cand.s) - cand.velocity_sum).abs() <= 1e-12 * dense.max(1.0));
            assert!(cand.s >= 0.0 && cand.s <= h);
            match cand.kind {
                CandidateKind::Start | CandidateKind::End => kinds[0] += 1,
                CandidateKind::WeightedZero => kinds[1] += 1,
                _ => kinds[2] += 1,
            }
        }
    }
    // both kinds of winners occur (ends and interior stationary points)
    assert!(kinds[0] > 50 && kinds[1] > 50, "{kinds:?}");
}

#[test]
fn dense_mode_bounds_candidate_method() {
    // I(t*) <= max_t I(t); dense mode with many samples approaches that maximum from below.
    let mut rng = Rng(99);
    let mut gap = 0.0f64;
    for c in 0..40 {
        let (m, nj) = (1 + c % 6, 1 + c % 6);
        let s = random_spline(&mut rng, m, nj);
        let g = SplineGradient::new(&s);
        let lim = test_limits(nj);
        let dy = TestDyn(nj);
        let nh = s.interval_count();
        let mut sc = CurrentScratch::new(nj, nh);
        let (mut gc, mut gd) = (vec![0.0; nh], vec![0.0; nh]);
        let mut jac = vec![0.0; nh * nh];
        current_candidates(&s, &g, &lim, &dy, true, &mut sc, &mut gc, &mut jac);
        let t_star: Vec<f64> = sc.t_star().iter().map(|c| c.t).collect();
        current_dense(&s, &g, &lim, &dy, true, 3001, &mut sc, &mut gd, &mut jac);
        for i in 0..nh {
            // row = 1 - I/Ilim: the dense row is the smaller one (up to sampling resolution)
            assert!(
                gd[i] <= gc[i] + 1e-6,
                "interval {i}: dense {} candidate {}",
                gd[i],
                gc[i]
            );
            gap = gap.max(gc[i] - gd[i]);
            // the candidate row is the current at t*
            let at = total_current(&s, &lim, &dy, true, t_star[i]);
            assert!((1.0 - at / lim.current() - gc[i]).abs() < 1e-12);
        }
    }
    eprintln!("largest gap candidate vs dense current: {:.4} Ilim", gap);
    assert!(
        gap > 0.0,
        "the torque term makes the candidate method miss some maxima"
    );
}

#[test]
fn no_load_current_is_velocity_part() {
    let mut rng = Rng(3);
    let s = random_spline(&mut rng, 4, 3);
    let lim = test_limits(3);
    for i in 0..s.interval_count() {
        let c = t_star(&s, &lim, i);
        let igap: f64 = lim.joints().iter().map(|l| l.i_gap).sum();
        let at = total_current(&s, &lim, &NoLoad { joints: 3 }, true, c.t);
        assert!((at - igap - c.velocity_sum).abs() < 1e-12);
    }
}

#[test]
fn dense_check_agrees_with_exact_families() {
    let mut rng = Rng(11);
    for c in 0..20 {
        let (m, nj) = (1 + c % 7, 1 + c % 4);
        let s = random_spline(&mut rng, m, nj);
        let lim = test_limits(nj);
        let rep = dense_check(&s, &lim, 20_000.0, &TestDyn(nj)).unwrap();
        assert!(rep.samples as f64 >= s.duration() * 20_000.0);
        let g = SplineGradient::new(&s);
        let nh = s.interval_count();
        let mut gv = vec![0.0; nj * nh];
        let mut jac = vec![0.0; nj * nh * nh];
        velocity(&s, &g, &lim, &mut gv, &mut jac);
        for j in 0..nj {
            // exact per-interval maxima, as ratios
            let exact_v = (0..nh).map(|i| 1.0 - gv[j * nh + i]).fold(0.0, f64::max);
            assert!(rep.velocity[j] <= exact_v + 1e-12 && rep.velocity[j] >= exact_v - 1e-4);
            let exact_a = (0..nh)
                .map(|i| {
                    s.acceleration_range(i, j).max_abs().value.abs() / lim.joint(j).acceleration
                })
                .fold(0.0, f64::max);
            assert!(
                rep.acceleration[j] <= exact_a + 1e-12 && rep.acceleration[j] >= exact_a - 1e-3
            );
            let exact_j =
                (0..nh).map(|i| s.jerk(i, j).abs()).fold(0.0, f64::max) / lim.joint(j).jerk;
            assert!((rep.jerk[j] - exact_j).abs() < 1e-12);
            let l = lim.joint(j);
            let (cen, half) = (
                (l.position_max + l.position_min) / 2.0,
                (l.position_max - l.position_min) / 2.0,
            );
            let exact_p = (0..nh)
                .map(|i| {
                    let r = s.position_range(i, j);
                    ((r.max.value - cen).abs().max((r.min.value - cen).abs())) / half
                })
                .fold(0.0, f64::max);
            assert!(rep.position[j] <= exact_p + 1e-12 && rep.position[j] >= exact_p - 1e-4);
        }
        assert!((rep.current - rep.max_current / lim.current()).abs() < 1e-15);
    }
}
