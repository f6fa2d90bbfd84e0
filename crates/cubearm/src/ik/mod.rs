//! Closed-form inverse kinematics (the paper's section II-B).
//!
//! For every arm whose joint 2 axis is perpendicular to joint 1's, joint 3's parallel to joint 2's,
//! and whose last three axes meet in a spherical wrist (the class of the paper's arm and the PUMA
//! 560, "OPW" arms), the pose splits into the wrist centre (joints 1-3: shoulder and elbow, two
//! choices each) and the wrist orientation (joints 4-6: two choices): up to 8 solutions. The
//! geometry is derived from the MDH rows when the robot is built ([`OpwGeometry`]).
//!
//! Singular poses get a documented choice, never NaN:
//! * wrist singular (`q5` at 0 or pi, axes 4 and 6 aligned): `q4` is kept at the reference's
//!   value and `q6` carries the rotation; the flipped wrist branch coincides and is dropped.
//! * shoulder singular (wrist centre on the joint 1 axis): `q1` is kept at the reference's value
//!   (and the reference + pi branch).

mod atan2;
mod geometry;
mod select;
mod solve;

pub use geometry::OpwGeometry;
pub use select::{ik, ik_into, ik_nearest, IkStatus};
pub use solve::{solve_branches, Branches};
