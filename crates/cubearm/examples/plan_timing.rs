//! Timing of one full evaluation (objective + gradient + every constraint + Jacobian) for six
//! joints and 8 or 64 via-points, and of the tridiagonal solver against nalgebra's dense LU.
//!
//! Run with `cargo run --release --example timing`.

use cubearm::planner::{
    CurrentMode, InverseDynamics, JointLimits, Limits, NoLoad, Options, Problem, Weights,
};
use cubearm::spline::{Spline, SplineGradient};
use nalgebra::DMatrix;
use std::hint::black_box;
use std::time::Instant;

/// A cheap smooth 6-joint stand-in for RNEA (O(J^2) per call); its partials use the trait's
/// default central differences (6 J + 1 = 37 calls per current row).
struct ToyDyn;

impl InverseDynamics for ToyDyn {
    fn joints(&self) -> usize {
        6
    }
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        let sv: f64 = (0..6).map(|k| q[k].sin() * qd[k]).sum();
        for j in 0..6 {
            let mut t = 0.0;
            for k in 0..6 {
                let m = 0.2 * (q[j] - q[k]).cos() + if j == k { 1.5 } else { 0.0 };
                t += m * qdd[k];
            }
            tau[j] = t + 0.3 * qd[j] * sv + 3.9 * (q[j] + 0.3 * q[(j + 1) % 6]).cos();
        }
    }
}

/// Median time per call in microseconds of `f`, over `batches` batches of `iters` calls.
fn time_us<F: FnMut()>(mut f: F, iters: usize) -> f64 {
    let mut v: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_secs_f64() * 1e6 / iters as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[3]
}

fn limits() -> Limits {
    let j = JointLimits {
        velocity: 2.6,
        acceleration: 10.4,
        jerk: 50.0,
        position_min: -4.0,
        position_max: 4.0,
        i_gap: 2.7754,
        kb: 0.0464,
        km: 10.228,
        gear: 161.0,
    };
    Limits::new(vec![j; 6], 25.0).unwrap()
}

fn via(points: usize) -> DMatrix<f64> {
    DMatrix::from_fn(points, 6, |p, j| {
        (0.7 * p as f64 + 1.3 * j as f64).sin() * 2.0
    })
}

fn h(points: usize) -> Vec<f64> {
    (0..points + 1)
        .map(|i| 0.5 + 0.3 * ((i * 7) % 5) as f64)
        .collect()
}

fn full<D: InverseDynamics>(points: usize, mode: CurrentMode, dy: D, label: &str) {
    let opts = Options {
        abs_torque: true,
        current: mode,
        ..Default::default()
    };
    let mut p = Problem::new(&via(points), limits(), Weights::default(), opts, dy).unwrap();
    let hv = h(points);
    let rows = p.layout().len();
    let iters = if points > 16 { 200 } else { 5000 };
    let us = time_us(
        || {
            black_box(p.evaluate(black_box(&hv)).unwrap());
        },
        iters,
    );
    println!(
        "  {points:>2} via-points, {rows:>4} rows x {:>2} vars, {label:<34} {us:>9.2} us",
        hv.len()
    );
}

fn solver(points: usize) {
    let (v, hv) = (via(points), h(points));
    let mut s = Spline::new(&v, &hv).unwrap();
    let mut g = SplineGradient::new(&s);
    let iters = if points > 16 { 2000 } else { 20000 };
    let tri = time_us(
        || {
            s.rebuild(black_box(&hv)).unwrap();
            g.update(&s);
            black_box(&g);
        },
        iters,
    );
    // dense LU: factor the same matrix, solve the same number of right-hand sides
    // (6 positions + 6 (m + 2) derivatives); right-hand-side assembly not counted.
    let a = s.system_matrix();
    let n = a.nrows();
    let rhs = DMatrix::from_fn(n, 6 * (points + 2), |r, c| (r + 3 * c) as f64 * 0.01);
    let dense = time_us(
        || {
            let lu = black_box(&a).clone().lu();
            let mut b = rhs.clone();
            lu.solve_mut(&mut b);
            black_box(b);
        },
        iters / 4 + 1,
    );
    println!(
        "  system {n:>2} x {n:<2}: tridiagonal rebuild + gradient {tri:>8.2} us, \
         dense LU factor + solve only {dense:>8.2} us ({:.0}x)",
        dense / tri
    );
}

fn main() {
    println!("full evaluation (objective + gradient + all constraints + Jacobian), 6 joints:");
    for points in [8, 64] {
        full(
            points,
            CurrentMode::Off,
            NoLoad { joints: 6 },
            "no current rows",
        );
        full(
            points,
            CurrentMode::Candidates,
            NoLoad { joints: 6 },
            "current, candidates, no load",
        );
        full(
            points,
            CurrentMode::Candidates,
            ToyDyn,
            "current, candidates, toy dyn (FD)",
        );
        full(
            points,
            CurrentMode::Dense { samples: 32 },
            ToyDyn,
            "current, dense 32/interval, toy",
        );
    }
    let mut tau = [0.0; 6];
    let x = [0.1; 6];
    let per_call = time_us(
        || {
            ToyDyn.rnea(black_box(&x), &x, &x, &mut tau);
            black_box(tau);
        },
        100_000,
    );
    println!("  (toy rnea: {per_call:.3} us per call; a real RNEA costs more, times 37 per row)");
    println!("spline solver (6 joints):");
    for points in [8, 32, 64, 70] {
        solver(points);
    }
}
