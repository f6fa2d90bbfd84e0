//! Forward dynamics: the accelerations that given torques produce.

use super::cholesky::solve_spd;
use super::{mass_matrix_into, nonlinear_effects};
use crate::error::{Error, Result};
use crate::model::{check_len, with_dof, JointVec, MAX_DOF};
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
    let b = nonlinear_effects(robot, q, qd);
    let mut rhs = [0.0; MAX_DOF];
    for i in 0..n {
        rhs[i] = tau[i] - b[i];
    }
    // M on an exact-size stack array (zeroing a MAX_DOF^2 one cost a tenth of the call)
    let x = with_dof!(n, N => {
        let mut m = [[0.0; N]; N];
        mass_matrix_into(robot, q, m.as_flattened_mut());
        solve_spd(m.as_flattened(), N, &rhs[..N])
    });
    x.ok_or_else(|| {
        Error::Dynamics("the mass matrix is not positive definite at this configuration".into())
    })
}
