//! The paper's arm with its collision boxes (built into `robots/powercube6.toml`).

#![allow(dead_code)]

use cubearm::Robot;

/// The arm with its boxes.
pub fn robot() -> Robot {
    Robot::powercube6()
}
