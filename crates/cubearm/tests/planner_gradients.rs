//! Every analytic gradient of the planner (objective and each constraint family, the current
//! with a nonlinear test dynamics, both torque options and both current modes) against central
//! finite differences of the whole evaluation.
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

mod common;

use common::{test_limits, Rng, TestDyn};
use cubearm::planner::{CurrentMode, Options, Problem, Weights};
use nalgebra::DMatrix;

/// FD of (objective, constraints) w.r.t. h with step `rel * h_l`; row-major (1 + rows) x nh.
fn fd(p: &mut Problem<TestDyn>, h: &[f64], rel: f64) -> Vec<f64> {
    let nh = h.len();
    let rows = 1 + p.layout().len();
    let mut out = vec![0.0; rows * nh];
    for l in 0..nh {
        let e = rel * h[l];
        let mut hp = h.to_vec();
        let mut eval = |d: f64| {
            hp[l] = h[l] + d;
            let ev = p.evaluate(&hp).unwrap();
            let mut v = vec![ev.objective];
            v.extend_from_slice(&ev.constraints);
            v
        };
        let (fp, fm) = (eval(e), eval(-e));
        for r in 0..rows {
            out[r * nh + l] = (fp[r] - fm[r]) / (2.0 * e);
        }
    }
    out
}

#[derive(Default)]
struct Tally {
    checked: usize,
    skipped: usize,
}

fn check_case(rng: &mut Rng, m: usize, nj: usize, options: Options, tally: &mut Tally) {
    let via = DMatrix::from_fn(m + 1, nj, |_, _| rng.uniform(-2.0, 2.0));
    let h: Vec<f64> = (0..m + 2).map(|_| rng.uniform(0.3, 2.0)).collect();
    let weights = Weights {
        k_t: 10.0,
        k_j: 1.0,
    };
    let mut p = Problem::new(&via, test_limits(nj), weights, options, TestDyn(nj)).unwrap();
    let ev = p.evaluate(&h).unwrap().clone();
    let nh = h.len();
    let mut ana = ev.gradient.clone();
    ana.extend_from_slice(&ev.jacobian);
    let f1 = fd(&mut p, &h, 1e-5);
    let f2 = fd(&mut p, &h, 2.5e-6);
    let layout = p.layout().clone();
    let family = |r: usize| match r {
        0 => "objective",
        r if layout.velocity.contains(&(r - 1)) => "velocity",
        r if layout.acceleration.contains(&(r - 1)) => "acceleration",
        r if layout.jerk.contains(&(r - 1)) => "jerk",
        r if layout.position.contains(&(r - 1)) => "position",
        _ => "current",
    };
    for r in 0..ana.len() / nh {
        let (a, b1, b2) = (
            &ana[r * nh..][..nh],
            &f1[r * nh..][..nh],
            &f2[r * nh..][..nh],
        );
        let scale = b1.iter().fold(1e-6f64, |m, x| m.max(x.abs()));
        // the two FD estimates disagree only when the steps straddle a switching point
        // (argmax changing between candidates): such rows are not differentiable there
        if b1.iter().zip(b2).any(|(x, y)| (x - y).abs() > 1e-7 * scale) {
            tally.skipped += 1;
            continue;
        }
        tally.checked += 1;
        for l in 0..nh {
            assert!(
                (a[l] - b1[l]).abs() <= 1e-6 * scale,
                "{} row {r} col {l} (m={m}, J={nj}, {options:?}): analytic {} vs fd {}",
                family(r),
                a[l],
                b1[l]
            );
        }
    }
}

fn run(options: Options, cases: usize, seed: u64) {
    let mut rng = Rng(seed);
    let mut tally = Tally::default();
    for c in 0..cases {
        let m = 1 + c % 9;
        let nj = 1 + (c * 7) % 6;
        check_case(&mut rng, m, nj, options, &mut tally);
    }
    eprintln!(
        "{options:?}: {} rows checked, {} skipped",
        tally.checked, tally.skipped
    );
    assert!(
        tally.skipped * 50 <= tally.checked,
        "too many rows skipped: {}",
        tally.skipped
    );
}

#[test]
fn gradients_candidate_abs_torque() {
    run(Options::default(), 24, 0x1234_5678);
}

#[test]
fn gradients_candidate_signed_torque() {
    run(
        Options {
            abs_torque: false,
            current: CurrentMode::Candidates,
        },
        24,
        0xdead_beef,
    );
}

#[test]
fn gradients_dense_current() {
    run(
        Options {
            abs_torque: true,
            current: CurrentMode::Dense { samples: 17 },
        },
        16,
        0x0bad_cafe,
    );
}

#[test]
fn gradient_paper_sized() {
    // six joints, eight via-points
    let mut tally = Tally::default();
    let mut rng = Rng(42);
    check_case(&mut rng, 7, 6, Options::default(), &mut tally);
    assert!(
        tally.checked > 200 && tally.skipped <= 2,
        "{} / {}",
        tally.checked,
        tally.skipped
    );
}
