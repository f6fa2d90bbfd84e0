//! # cubearm
//!
//! The core of cubearm: from Cartesian targets to smooth, limit-respecting joint trajectories for
//! serial arms of 1 to 16 joints such as the paper's 6-DOF arm of Amtec PowerCube modules. Pure
//! Rust, f64, SI units (rad, m, s, N m, A) everywhere.
//!
//! Each section of the paper has its module:
//! * [`model`]: the arm's constant description (Tables I-V), its frames and its TOML robot file;
//!   [`Robot`] holds a model with what the algorithms precompute from it;
//! * [`kinematics`]: forward kinematics and the Jacobian (II-B);
//! * [`ik`]: inverse kinematics dispatched on the arm's class, all solutions within the limits
//!   (II-B);
//! * [`dynamics`]: inverse dynamics, mass matrix, forward dynamics (II-C);
//! * [`spline`]: rest-to-rest cubic splines through via-points, with derivatives w.r.t. the
//!   interval lengths (III);
//! * [`planner`]: the time-jerk objective and every constraint family with gradients (III);
//! * [`trajectory`]: the planned trajectory as a product: evaluation, the dense check of every
//!   limit with where it is worst, the motor current, JSON in and out;
//! * [`collision`]: oriented bounding boxes, the separating-axis test, self- and environment
//!   collision of configurations and trajectories (III);
//! * [`control`]: discrete pole-placement tracking control and its time-stamped loop (IV);
//! * [`plant`]: the plants it drives: the ideal double integrator and the simulated PowerCube
//!   arm (IV, V);
//! * [`urdf`]: export to URDF, for other tools.
//!
//! The README's example:
//! ```
//! use cubearm::{Robot, kinematics::fk, ik::ik, dynamics::rnea};
//! let robot = Robot::powercube6();                    // or Robot::from_file(path), Robot::new(model)
//! let pose = fk(&robot, &[0.1, -0.5, -1.0, 0.2, 0.7, 0.3]);
//! let (solutions, status) = ik(&robot, &pose);        // IkSolutions: rows of robot.dof() values
//! let tau = rnea(&robot, solutions.get(0), &[0.0; 6], &[0.0; 6]);
//! assert!(!solutions.is_empty() && tau.len() == 6, "{status}");
//! ```
#![warn(missing_docs)]

pub mod collision;
pub mod control;
pub mod dynamics;
pub mod error;
pub mod ik;
pub mod kinematics;
pub mod model;
pub mod planner;
pub mod plant;
mod robot;
pub mod spline;
pub mod trajectory;
pub mod urdf;

#[cfg(test)]
mod test_util;

pub use error::{Error, Result};
pub use kinematics::Frame;
pub use model::{JointVec, Model, MAX_DOF};
pub use robot::Robot;
