//! Time of one full check of one configuration (run with
//! `cargo test --release --test timing -- --ignored --nocapture`; see also
//! `examples/bench_check.rs`).

#[path = "collision_common/mod.rs"]
mod common;

use cubearm::collision::{CollisionModel, CollisionOptions, Obb};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Instant;

#[test]
#[ignore = "timing: run in release with --ignored --nocapture"]
fn one_check_takes_under_a_microsecond() {
    let robot = common::robot();
    let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
    let mut data = model.data();
    let env = [
        Obb::axis_aligned(Vector3::new(0.3, 0.0, -0.52), Vector3::new(0.8, 0.8, 0.02)),
        Obb::axis_aligned(Vector3::new(-0.8, 0.0, 0.3), Vector3::new(0.02, 1.0, 0.8)),
        Obb::axis_aligned(Vector3::new(0.6, 0.4, -0.35), Vector3::new(0.1, 0.1, 0.15)),
    ];
    let mut seed = 1u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    // collision-free configurations: every tested pair is looked at
    let free: Vec<[f64; 6]> = (0..50_000)
        .map(|_| {
            std::array::from_fn(|i| {
                let j = &robot.joints[i].limits;
                j.q_min + (j.q_max - j.q_min) * rnd()
            })
        })
        .filter(|q| !model.check(&mut data, q, &env, 0.01))
        .collect();
    // fastest of 200 batches of 500 (the machine may be shared)
    let mut best = f64::INFINITY;
    for b in 0..200 {
        let t0 = Instant::now();
        for i in 0..500 {
            black_box(model.check(
                &mut data,
                black_box(&free[(b * 500 + i) % free.len()]),
                &env,
                0.01,
            ));
        }
        best = best.min(t0.elapsed().as_secs_f64() / 500.0);
    }
    println!(
        "one check, {} tested pairs + {} environment boxes, collision-free q: {:.0} ns",
        model.pairs().len(),
        env.len(),
        best * 1e9
    );
    if !cfg!(debug_assertions) {
        assert!(best < 1e-6, "{best} s per check");
    }
}
