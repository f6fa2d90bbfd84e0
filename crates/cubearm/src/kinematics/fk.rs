//! Forward kinematics over the MDH rows.

use super::Frame;
use crate::model::{MdhRow, Robot, DOF};
use nalgebra::{Matrix3, Vector3};

/// The transform of one MDH row at joint angle `q` (rad):
/// `RotX(alpha) TransX(a) RotZ(theta_offset + q) TransZ(d)`.
#[inline]
pub fn mdh_transform(row: &MdhRow, q: f64) -> Frame {
    let (st, ct) = (row.theta_offset + q).sin_cos();
    let (sa, ca) = (row.sin_alpha, row.cos_alpha);
    Frame {
        r: Matrix3::new(ct, -st, 0.0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca),
        p: Vector3::new(row.a, -sa * row.d, ca * row.d),
    }
}

/// Poses of the six link frames in the base frame at `q` (rad); element 5 is the flange.
pub fn link_poses(robot: &Robot, q: &[f64; DOF]) -> [Frame; DOF] {
    let mut out = [Frame::identity(); DOF];
    let mut acc = Frame::identity();
    for i in 0..DOF {
        acc = acc.compose(&mdh_transform(&robot.joints[i].mdh, q[i]));
        out[i] = acc;
    }
    out
}

/// The flange pose (frame 6) in the base frame at `q` (rad).
///
/// # Example
/// ```
/// let r = cubearm::Robot::powercube6();
/// let t = cubearm::kinematics::fk(&r, &[0.0; 6]);
/// assert!((t.p - nalgebra::Vector3::new(0.29, 0.0, 0.987)).norm() < 1e-12);
/// ```
pub fn fk(robot: &Robot, q: &[f64; DOF]) -> Frame {
    link_poses(robot, q)[DOF - 1]
}
