//! Inverse kinematics (the paper's section II-B), dispatched on the arm's class.
//!
//! [`IkSolver::for_model`] recognises the class from the geometry (never the name); the robot
//! keeps its solver ([`crate::Robot::ik_solver`]). [`ik_into`], [`ik`] and [`ik_nearest`] take
//! the **tool pose in the world frame**, turn it into the flange pose in the base frame
//! (`base^-1 * T * tool^-1`), let the solver find every raw solution, and keep those within the
//! joint limits (every `2 pi` representation that fits).
//!
//! Classes:
//! * **OPW** (`opw.rs`, `opw_geometry.rs`): joint 2 perpendicular to joint 1, joint 3 parallel to
//!   joint 2, and a spherical wrist (the paper's arm, the PUMA 560, most industrial 6-axis arms).
//!   The pose splits into the wrist centre (joints 1-3: shoulder and elbow, two choices each)
//!   and the wrist orientation (joints 4-6: two choices): up to 8 solutions.
//! * any other arm: [`IkSolver::Unsupported`], whose calls return [`IkStatus::Unsupported`]
//!   with the reason.
//!
//! Singular poses of the OPW class get a documented choice, never NaN:
//! * wrist singular or nearly so (`|sin q5| <` [`WRIST_NEAR`], axes 4 and 6 aligned or
//!   nearly): `q4` is kept at the reference's value as far as a tool tilt of [`WRIST_TILT`]
//!   (1e-9 rad) allows, fully at the singularity itself, and `q6` carries the rotation, so
//!   repeated calls with the previous solution as `q_ref` return continuous angles (why and how
//!   far: [`WRIST_TILT`]); where the two wrist branches coincide one is dropped.
//! * shoulder singular (wrist centre on the joint 1 axis): `q1` is kept at the reference's value
//!   (and the reference + pi branch).

mod atan2;
pub mod numerical;
mod opw;
mod opw_geometry;
mod select;
mod solutions;
mod solver;
mod status;
mod three_parallel;

pub use numerical::{Chain, NumericalOptions};
pub use opw::{solve_branches, Branches, WRIST_NEAR, WRIST_TILT};
pub use opw_geometry::OpwGeometry;
pub use select::{flange_target, ik, ik_into, ik_nearest};
pub use solutions::IkSolutions;
pub use solver::IkSolver;
pub use status::IkStatus;
pub use three_parallel::ThreeParallel;
