//! Prints the robot boxes in the base frame at a configuration (degrees on the command line), one
//! box a line: `body index cx cy cz r00 r01 r02 r10 r11 r12 r20 r21 r22 hx hy hz` (m), for drawing
//! or for comparison with other libraries. `cargo run --example dump_boxes -- 0 40 -225 0 0 0`.

use cubearm::collision::{CollisionModel, CollisionOptions};

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("six angles in degrees"))
        .collect();
    let q: [f64; 6] = std::array::from_fn(|i| a.get(i).copied().unwrap_or(0.0).to_radians());
    let model =
        CollisionModel::new(&cubearm::Robot::powercube6(), CollisionOptions::default()).unwrap();
    for (id, b) in model.boxes_world(&q) {
        let r = b.rotation;
        println!(
            "{} {} {} {} {} {} {} {} {} {} {} {} {} {} {} {} {}",
            id.body.chain_index().unwrap(),
            id.index,
            b.center.x,
            b.center.y,
            b.center.z,
            r[(0, 0)],
            r[(0, 1)],
            r[(0, 2)],
            r[(1, 0)],
            r[(1, 1)],
            r[(1, 2)],
            r[(2, 0)],
            r[(2, 1)],
            r[(2, 2)],
            b.half_extents.x,
            b.half_extents.y,
            b.half_extents.z
        );
    }
}
