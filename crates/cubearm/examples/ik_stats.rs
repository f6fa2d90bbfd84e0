//! Success rate and time per solve of the numerical IK on random reachable poses, per arm:
//! `cargo run --release -p cubearm --example ik_stats [N]` (N poses per arm, default 10000).
//!
//! The poses are FK of uniform random configurations within the limits; each solve starts from
//! the middle of the joint box (it knows nothing of the target) and returns the first solution
//! (`numerical::nearest_into` on the core `Model`, what `ik::ik_nearest` runs for an arm of the
//! numerical class; the UR5 and the Z1 have closed forms, bypassed here). Single thread. The percentiles are wall-clock per solve (run it
//! on an idle machine for numbers to quote); the last column is the thread's CPU time per solve
//! (Linux `/proc/thread-self/schedstat`), which a busy machine does not inflate.
#[path = "../tests/ik_common/mod.rs"]
mod ik_common;

use cubearm::ik::{flange_target, ik_into, numerical, IkSolutions, NumericalOptions};
use ik_common::{middle, panda, ur5, xarm7, z1, Lcg};
use std::time::Instant;

/// This thread's CPU time so far, s (0 where the kernel does not say).
fn cpu_time() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map_or(10_000, |s| s.parse().expect("N must be a number"));
    let opts = NumericalOptions::default();
    println!("{n} random reachable poses per arm, numerical IK from the middle of the limits");
    println!("arm      solved     median us  p90 us  p99 us  max us  mean us  CPU us");
    for (c, seed) in [(panda(), 1), (xarm7(), 2), (ur5(), 3), (z1(), 4)] {
        let mut g = Lcg(seed);
        let q_ref = middle(&c);
        let mut q = vec![0.0; c.rows.len()];
        let robot = c.robot();
        let poses: Vec<_> = (0..n)
            .map(|_| flange_target(&robot, &c.fk(&g.q(&c))))
            .collect();
        let mut times = Vec::with_capacity(n);
        let mut solved = 0;
        let cpu0 = cpu_time();
        for t in &poses {
            let t0 = Instant::now();
            let ok = numerical::nearest_into(robot.model(), t, &q_ref, &opts, &mut q).is_ok();
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            solved += ok as usize;
        }
        let cpu = (cpu_time() - cpu0) * 1e6 / n as f64;
        let mean = times.iter().sum::<f64>() / n as f64;
        times.sort_by(f64::total_cmp);
        let at = |p: f64| times[((n as f64 * p) as usize).min(n - 1)];
        println!(
            "{:<8} {:>6.2}%  {:>9.1} {:>7.1} {:>7.1} {:>7.0} {:>8.1} {:>7.1}",
            c.name,
            100.0 * solved as f64 / n as f64,
            at(0.5),
            at(0.9),
            at(0.99),
            times[n - 1],
            mean,
            cpu
        );
    }
    // the closed form on the same UR5 poses, for scale
    let c = ur5();
    let robot = c.robot();
    let mut g = Lcg(3);
    let poses: Vec<_> = (0..n).map(|_| c.fk(&g.q(&c))).collect();
    let mut out = IkSolutions::with_capacity(6, 256);
    let cpu0 = cpu_time();
    let mut total = 0;
    for t in &poses {
        total += ik_into(&robot, t, &[0.0; 6], &mut out).count();
    }
    println!(
        "ur5 closed form ({}): {:.2} us CPU per pose for all {:.1} solutions (every 2 pi turn within +-2 pi)",
        robot.ik_solver().name(),
        (cpu_time() - cpu0) * 1e6 / n as f64,
        total as f64 / n as f64
    );
}
