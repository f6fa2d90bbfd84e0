//! Plans a trajectory through joint via-points in Rust: `cargo run --release --example 01_plan`.
//!
//! The paper's kind of task (targets near the joint limits) with the 25 A current limit, in
//! the paper's class and in the default class with inserted knots; prints duration, objective,
//! iterations, time and the dense check of both, and the result as a `Trajectory` (the 1 kHz
//! check of every limit, the JSON file and its exact round trip). With an argument `N` it plans `N` random-walk
//! sets of 8 via-points instead and prints the medians.

use cubearm::planner::{plan, Method, PlanOptions};
use cubearm::trajectory::{dense_check, Trajectory};
use cubearm::Robot;
use nalgebra::DMatrix;

fn main() {
    let robot = Robot::powercube6();
    let deg = std::f64::consts::PI / 180.0;
    let task = [
        [0.0, -60.0, -90.0, 0.0, -30.0, 0.0],
        [150.0, -110.0, -150.0, 120.0, 90.0, 150.0],
        [-150.0, -200.0, -40.0, -150.0, -100.0, -160.0],
        [0.0, -60.0, -90.0, 0.0, -30.0, 0.0],
    ];
    let via = DMatrix::from_fn(4, 6, |i, j| task[i][j] * deg);
    let sets: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0);
    if sets == 0 {
        for method in [Method::Paper, Method::default()] {
            let mut opts = PlanOptions {
                method,
                ..Default::default()
            };
            opts.sqp.trace = std::env::var_os("CUBEARM_SQP_TRACE").is_some();
            if std::env::var_os("CUBEARM_NO_CURRENT").is_some() {
                opts.current_limit = None;
            }
            if let Some(k) = std::env::var("CUBEARM_KJ")
                .ok()
                .and_then(|v| v.parse().ok())
            {
                opts.weights.k_j = k;
            }
            let p = plan(&robot, &via, &opts).expect("the paper's task is feasible");
            println!(
                "{method:?}: duration {:.4} s, objective {:.4}, iterations {:?}, {:.2} ms \
                 (solve {:.2} ms, check {:.2} ms), largest ratio to a limit {:.6}",
                p.spline.duration(),
                p.objective,
                p.stats.iterations,
                p.stats.wall_time_s * 1e3,
                p.stats.solve_time_s * 1e3,
                p.stats.check_time_s * 1e3,
                p.stats.check_ratio
            );
            // the result as a Trajectory: the dense check (with the robot's dynamics for the
            // current) and the JSON file `cubearm run` reads, back bit for bit
            let traj = p.trajectory();
            let limits = p.limits.clone();
            let report = dense_check(&traj, &limits, &robot, 1000.0).expect("a valid check");
            let worst = report.worst();
            let back = Trajectory::from_json(&traj.to_json()).expect("its own JSON");
            assert_eq!(back.knot_positions(), traj.knot_positions());
            println!(
                "  {} knots, via knots {:?}; 1 kHz check: worst ratio {:.6} ({:?}); JSON round trip exact",
                traj.knot_count(),
                traj.via_knots(),
                worst.peak.ratio,
                worst.family
            );
        }
        return;
    }
    // random walks inside the joint ranges (10% margin), steps N(0, 0.4 rad)
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = || {
        seed ^= seed >> 12;
        seed ^= seed << 25;
        seed ^= seed >> 27;
        (seed.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    let (lo, hi) = (robot.q_min(), robot.q_max());
    for limit in [None, Some(25.0)] {
        for method in [Method::Paper, Method::default()] {
            let mut times = Vec::new();
            let mut durations = Vec::new();
            for _ in 0..sets {
                let mut via = DMatrix::zeros(8, 6);
                for j in 0..6 {
                    let m = 0.1 * (hi[j] - lo[j]);
                    via[(0, j)] = lo[j] + m + (hi[j] - lo[j] - 2.0 * m) * uniform();
                    for k in 1..8 {
                        let g: f64 = (0..12).map(|_| uniform()).sum::<f64>() - 6.0;
                        via[(k, j)] = (via[(k - 1, j)] + 0.4 * g).clamp(lo[j] + m, hi[j] - m);
                    }
                }
                let opts = PlanOptions {
                    method,
                    current_limit: limit,
                    ..Default::default()
                };
                match plan(&robot, &via, &opts) {
                    Ok(p) => {
                        times.push(p.stats.wall_time_s);
                        durations.push(p.spline.duration());
                    }
                    Err(e) => println!("  {method:?} {limit:?}: {e}"),
                }
            }
            times.sort_by(f64::total_cmp);
            durations.sort_by(f64::total_cmp);
            if !times.is_empty() {
                println!(
                    "{method:?}, current limit {limit:?}: {} of {sets} planned, median wall {:.2} ms, median duration {:.3} s",
                    times.len(),
                    times[times.len() / 2] * 1e3,
                    durations[durations.len() / 2]
                );
            }
        }
    }
}
