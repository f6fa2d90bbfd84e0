//! The constant description of an arm (the paper's Tables I-V) and its robot file.
//!
//! A [`Robot`] holds the MDH rows, joint limits, actuator data, link inertia, friction, payload and
//! collision boxes. It is built from a TOML robot file ([`Robot::from_toml`]) and never changes;
//! algorithms that need scratch space keep it beside the robot.

mod builtin;
mod inertial;
mod robot;
mod toml_file;

pub use builtin::{builtin_names, builtin_toml};
pub use inertial::Inertial;
pub use robot::{Actuator, Friction, Joint, MdhRow, Obb, Robot, DOF};
