//! Every analytic gradient of the planner (objective and each constraint family, the current
//! with a nonlinear test dynamics, both torque options and both current modes) against central
//! finite differences of the whole evaluation, in the paper's class (variables `h`) and with
//! free inserted knots (variables `h` and the free knot positions).
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

mod common;

use common::{test_limits, Rng, TestDyn};
use cubearm::planner::{CurrentMode, Options, Problem, VelocityRows, Weights};
use cubearm::spline::KnotLayout;
use nalgebra::DMatrix;

/// FD of (objective, constraints) w.r.t. the variables with step `rel * max(|x_l|, 0.3)`;
/// row-major (1 + rows) x vars.
fn fd(p: &mut Problem<TestDyn>, h: &[f64], rel: f64) -> Vec<f64> {
    let nh = h.len();
    let rows = 1 + p.layout().len();
    let mut out = vec![0.0; rows * nh];
    for l in 0..nh {
        let e = rel * h[l].abs().max(0.3);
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
    check_layout(rng, KnotLayout::paper(m), nj, options, tally)
}

fn check_layout(rng: &mut Rng, layout: KnotLayout, nj: usize, options: Options, tally: &mut Tally) {
    let m = layout.segments();
    let via = DMatrix::from_fn(m + 1, nj, |_, _| rng.uniform(-2.0, 2.0));
    let mut h: Vec<f64> = (0..layout.knot_count() - 1)
        .map(|_| rng.uniform(0.3, 2.0))
        .collect();
    h.extend((0..layout.free_count() * nj).map(|_| rng.uniform(-2.0, 2.0)));
    let weights = Weights {
        k_t: 10.0,
        k_j: 1.0,
    };
    let mut p =
        Problem::with_layout(&via, layout, test_limits(nj), weights, options, TestDyn(nj)).unwrap();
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
            ..Default::default()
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
            ..Default::default()
        },
        16,
        0x0bad_cafe,
    );
}

#[test]
fn gradients_exact_current() {
    run(
        Options {
            abs_torque: true,
            current: CurrentMode::Exact {
                windows: 3,
                samples: 4,
            },
            ..Default::default()
        },
        16,
        0x5eed,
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

#[test]
fn gradients_free_knots() {
    // every family over h and the free knot positions, 1-3 knots inserted per segment
    for (options, seed) in [
        (Options::default(), 7u64),
        (
            Options {
                abs_torque: true,
                current: CurrentMode::Dense { samples: 9 },
                ..Default::default()
            },
            8,
        ),
        (
            Options {
                abs_torque: true,
                current: CurrentMode::Exact {
                    windows: 3,
                    samples: 4,
                },
                ..Default::default()
            },
            9,
        ),
        (
            // the refinement's velocity rows (knot velocities, middle Bernstein coefficients)
            Options {
                abs_torque: true,
                current: CurrentMode::Exact {
                    windows: 3,
                    samples: 4,
                },
                velocity: VelocityRows::Hull,
            },
            10,
        ),
    ] {
        let mut rng = Rng(seed);
        let mut tally = Tally::default();
        for c in 0..12 {
            let m = 1 + c % 4;
            let k = if m == 1 { 2 + c % 2 } else { 1 + c % 3 };
            let nj = 1 + (c * 5) % 4;
            let layout = KnotLayout::uniform(m, k).unwrap();
            check_layout(&mut rng, layout, nj, options, &mut tally);
        }
        eprintln!(
            "free knots {options:?}: {} rows checked, {} skipped",
            tally.checked, tally.skipped
        );
        assert!(tally.checked > 500 && tally.skipped * 50 <= tally.checked);
    }
}
