//! Forward dynamics: the accelerations that given torques produce.

use super::{mass_matrix, nonlinear_effects};
use crate::error::{Error, Result};
use crate::model::{Robot, DOF};
use nalgebra::Vector6;

/// Joint accelerations (rad/s^2) for torques `tau` (N m) at `q` (rad), `qd` (rad/s):
/// `M(q) qdd = tau - C(q, qd) qd - F(qd) - G(q)`, solved by Cholesky.
///
/// # Errors
/// [`Error::Dynamics`] when the mass matrix is not positive definite (a link with no mass).
pub fn forward_dynamics(
    robot: &Robot,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    tau: &[f64; DOF],
) -> Result<[f64; DOF]> {
    let m = mass_matrix(robot, q);
    let b = nonlinear_effects(robot, q, qd);
    let rhs = Vector6::from_fn(|i, _| tau[i] - b[i]);
    let chol = m.cholesky().ok_or_else(|| {
        Error::Dynamics("the mass matrix is not positive definite at this configuration".into())
    })?;
    let x = chol.solve(&rhs);
    Ok(std::array::from_fn(|i| x[i]))
}
