//! Forward kinematics and the Jacobian (the paper's section II-B).

mod fk;
mod frame;
mod jacobian;

pub use fk::{fk, link_poses, mdh_transform};
pub use frame::{matrix_to_rpy, rpy_to_matrix, Frame};
pub use jacobian::jacobian;
