//! Forward dynamics: the accelerations that given torques produce.

use super::cholesky::Cholesky;
use super::{mass_matrix_into, nonlinear_effects};
use crate::error::{Error, Result};
use crate::model::{check_len, JointVec, MAX_DOF};
use crate::robot::Robot;

/// Joint accelerations (rad/s^2 or m/s^2) for torques `tau` (N m or N) at `q`, `qd`:
/// `M(q) qdd = tau - C(q, qd) qd - F(qd) - G(q)`, solved by Cholesky. No allocation.
///
/// # Errors
/// [`Error::Dynamics`] when the mass matrix is not positive definite (e.g. links without mass).
///
/// # Panics
/// If an argument does not have the robot's dof.
pub fn forward_dynamics(robot: &Robot, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<JointVec> {
    let n = robot.dof();
    check_len("forward_dynamics: tau", n, tau.len());
    let mut m = [0.0; MAX_DOF * MAX_DOF];
    mass_matrix_into(robot, q, &mut m);
    let b = nonlinear_effects(robot, q, qd);
    let mut rhs = [0.0; MAX_DOF];
    for i in 0..n {
        rhs[i] = tau[i] - b[i];
    }
    let chol = Cholesky::new(&m[..n * n], n).ok_or_else(|| {
        Error::Dynamics("the mass matrix is not positive definite at this configuration".into())
    })?;
    let x = chol.solve(&rhs[..n]);
    Ok(x[..n].iter().copied().collect())
}
