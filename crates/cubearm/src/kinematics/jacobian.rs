//! The geometric Jacobian in the base frame.

use super::link_poses;
use crate::model::{Robot, DOF};
use nalgebra::Matrix6;

/// Geometric Jacobian of the flange in the base frame at `q` (rad).
///
/// Rows 0-2 map joint velocities (rad/s) to the linear velocity of the flange origin (m/s), rows
/// 3-5 to the flange's angular velocity (rad/s), both in base-frame axes (Pinocchio's
/// `LOCAL_WORLD_ALIGNED`, roboticstoolbox's `jacob0`).
pub fn jacobian(robot: &Robot, q: &[f64; DOF]) -> Matrix6<f64> {
    let poses = link_poses(robot, q);
    let pe = poses[DOF - 1].p;
    let mut j = Matrix6::zeros();
    for (i, f) in poses.iter().enumerate() {
        let z = f.r.column(2).into_owned();
        let v = z.cross(&(pe - f.p));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
    }
    j
}
