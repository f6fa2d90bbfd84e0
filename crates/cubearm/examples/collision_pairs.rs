//! Prints the collision model of the paper's arm with the boxes of powercube6_boxes.toml: the
//! tested pairs, the skipped ones with their reasons, and the reach radii behind the trajectory
//! step. Run with `cargo run --example pairs`.

use cubearm::collision::{CollisionModel, CollisionOptions, SkipReason};

fn main() {
    let robot = cubearm::Robot::powercube6();
    let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
    println!(
        "{} boxes, {} tested pairs, {} skipped",
        model.num_boxes(),
        model.pairs().len(),
        model.skipped().len()
    );
    for p in model.pairs() {
        println!("test  {p}");
    }
    for s in model.skipped() {
        if matches!(s.reason, SkipReason::Unreachable { .. }) {
            println!("skip  {} : {}", s.pair, s.reason);
        }
    }
    let count =
        |f: fn(&SkipReason) -> bool| model.skipped().iter().filter(|s| f(&s.reason)).count();
    println!(
        "skipped: {} same body, {} adjacent, {} unreachable",
        count(|r| *r == SkipReason::SameBody),
        count(|r| *r == SkipReason::Adjacent),
        count(|r| matches!(r, SkipReason::Unreachable { .. }))
    );
    println!(
        "reach radii r[j][k] (mm): distance from joint j's axis to link k's boxes, upper bound"
    );
    for j in 1..=6 {
        let row: Vec<String> = (1..=6)
            .map(|k| format!("{:6.0}", model.reach_radius(j, k) * 1e3))
            .collect();
        println!("  joint {j}: {}", row.join(""));
    }
    let v: [f64; 6] = std::array::from_fn(|i| robot.joints[i].limits.velocity);
    let s = model.max_point_speed(&v);
    println!(
        "at the Table II velocity limits a box point moves at most {s:.2} m/s; step for a 5 mm margin {:.3} ms",
        model.trajectory_step(&v, 0.005).unwrap() * 1e3
    );
}
