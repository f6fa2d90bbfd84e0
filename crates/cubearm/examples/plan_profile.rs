//! Profiling harness of `planner::plan` on CPU time (the machine is shared: wall time lies).
//!
//! `cargo run --release --example plan_profile -- [--kj K] [--kt K] [--current A] [--knots K]
//! [--paper] [--trace] [--reps N] FILE...`: each FILE holds one via set (rows = points, six
//! columns, rad, whitespace separated). Prints per set: duration, objective, iterations and
//! evaluations of both stages, QP active-set changes, and the thread CPU time of the call.

use cubearm::planner::{plan, Method, PlanOptions};
use cubearm::Robot;
use nalgebra::DMatrix;

/// Thread CPU time, s (CLOCK_THREAD_CPUTIME_ID).
fn cpu() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid clock id and a valid out pointer
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn read(path: &str) -> DMatrix<f64> {
    let text = std::fs::read_to_string(path).expect("readable via file");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn main() {
    let mut opts = PlanOptions {
        current_limit: None,
        ..Default::default()
    };
    let mut files = Vec::new();
    let mut reps = 1;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut num = || args.next().and_then(|v| v.parse::<f64>().ok()).unwrap();
        match a.as_str() {
            "--kj" => opts.weights.k_j = num(),
            "--kt" => opts.weights.k_t = num(),
            "--current" => opts.current_limit = Some(num()),
            "--knots" => {
                opts.method = Method::Knots {
                    per_segment: num() as usize,
                }
            }
            "--paper" => opts.method = Method::Paper,
            "--trace" => opts.sqp.trace = true,
            "--reps" => reps = num() as usize,
            "--refine-iter" => opts.refine_max_iter = num() as usize,
            _ => files.push(a),
        }
    }
    let robot = Robot::powercube6();
    let mut total = 0.0;
    for f in &files {
        let via = read(f);
        let mut best = f64::INFINITY;
        let mut out = None;
        for _ in 0..reps {
            let t = cpu();
            let p = plan(&robot, &via, &opts);
            best = best.min(cpu() - t);
            out = Some(p);
        }
        total += best;
        let name = std::path::Path::new(f)
            .file_stem()
            .unwrap()
            .to_string_lossy();
        match out.unwrap() {
            Ok(p) => println!(
                "{name:>8} n={} T={:.5} f={:.6} it={:?} ev={:?} st={:?} qp={:?} check={:.6} cpu={:.2}ms",
                via.nrows(),
                p.spline.duration(),
                p.objective,
                p.stats.iterations,
                p.stats.evaluations,
                p.stats.status.map(|s| s.map(|s| format!("{s:?}"))),
                p.stats.qp_steps,
                p.stats.check_ratio,
                best * 1e3
            ),
            Err(e) => println!("{name:>8} n={} ERROR {e} cpu={:.2}ms", via.nrows(), best * 1e3),
        }
    }
    println!("total cpu {:.2} ms", total * 1e3);
}
