//! Forward kinematics and the Jacobian (the paper's section II-B), for any number of joints,
//! with the base and tool frames (see [`crate::model`] for the frames).

mod fk;
mod jacobian;

pub use crate::model::{matrix_to_rpy, rpy_to_matrix, Frame};
pub(crate) use fk::chain_poses_into;
pub use fk::{fk, flange_pose, link_poses, link_poses_into, mdh_transform, LinkPoses};
pub use jacobian::{jacobian, jacobian_into};
