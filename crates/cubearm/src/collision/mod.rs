//! Collision checking with oriented bounding boxes (the paper's section III, Fig. 1).
//!
//! The base and each link carry a few boxes (from the robot file: `[[base_box]]` in the base
//! frame, `[[joint.box]]` in link frame `i`), placed through forward kinematics. Two boxes are in
//! collision when they come closer than a margin; the test is the separating axis test
//! ([`intersect_obb_obb`]). A [`CollisionModel`] decides once which pairs need testing (not the
//! same body, not adjacent bodies, not listed by the robot file's `[[collision.skip]]`, not
//! provably apart within the joint limits), then checks
//! configurations ([`CollisionModel::check`], [`CollisionModel::collisions`]) and whole
//! trajectories ([`first_collision_along_trajectory`]) against itself and environment boxes.
//!
//! Units: m, rad, s. Frames: boxes of the environment and every box returned are in the world
//! frame (the robot's `[[base_box]]` boxes are fixed in its base frame, placed by
//! [`crate::model::Model::base`]).
//!
//! ```
//! use cubearm::collision::{intersect_obb_obb, Obb};
//! use nalgebra::Vector3;
//! let table = Obb::axis_aligned(Vector3::new(0.5, 0.0, -0.02), Vector3::new(0.5, 0.5, 0.02));
//! let cube = Obb::axis_aligned(Vector3::new(0.5, 0.0, 0.05), Vector3::repeat(0.045));
//! assert!(!intersect_obb_obb(&table, &cube, 0.0));
//! assert!(intersect_obb_obb(&table, &cube, 0.01)); // 5 mm apart
//! ```

mod always_colliding;
mod ball;
mod body;
mod box_id;
mod box_pair;
mod collision_data;
mod collision_model;
mod collision_options;
mod contact;
mod error;
mod first_collision_along_trajectory;
mod intersect_obb_obb;
mod obb;
mod reach;
mod skip_reason;
mod skipped_pair;
mod trajectory_hit;

pub use always_colliding::{always_colliding_pairs, MAX_ALWAYS_SAMPLES};
pub use body::Body;
pub use box_id::BoxId;
pub use box_pair::BoxPair;
pub use collision_data::CollisionData;
pub use collision_model::CollisionModel;
pub use collision_options::CollisionOptions;
pub use contact::Contact;
pub use error::CollisionError;
pub use first_collision_along_trajectory::{
    first_collision_along_trajectory, MAX_TRAJECTORY_SAMPLES,
};
pub use intersect_obb_obb::{intersect_obb_obb, SAT_EPSILON};
pub use obb::Obb;
pub use skip_reason::SkipReason;
pub use skipped_pair::SkippedPair;
pub use trajectory_hit::TrajectoryHit;
