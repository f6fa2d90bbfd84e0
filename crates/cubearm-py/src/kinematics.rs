//! Forward kinematics and the Jacobian, single or batch, for any number of joints.

use crate::arrays::{fill_rows, joint_arg, write_matrix};
use crate::errors::guard;
use crate::model::PyRobot;
use cubearm::kinematics;
use cubearm::{Frame, MAX_DOF};
use numpy::PyArrayDyn;
use pyo3::prelude::*;

/// Tool poses in the world frame: q (dof,) -> (4, 4); q (n, dof) -> (n, 4, 4).
#[pyfunction]
fn fk<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let r = &robot.inner;
        let q = joint_arg(py, "q", q, r.dof())?;
        let rows = q.rows();
        Ok(fill_rows(
            py,
            rows.len(),
            &[4, 4],
            rows.batched,
            |i, out| write_matrix(&kinematics::fk(r, rows.row(i)).to_matrix(), out),
        ))
    })
}

/// Link poses in the world frame: q (dof,) -> (dof, 4, 4); q (n, dof) -> (n, dof, 4, 4).
#[pyfunction]
fn link_poses<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let r = &robot.inner;
        let n = r.dof();
        let q = joint_arg(py, "q", q, n)?;
        let rows = q.rows();
        Ok(fill_rows(
            py,
            rows.len(),
            &[n, 4, 4],
            rows.batched,
            |i, out| {
                let mut poses = [Frame::identity(); MAX_DOF];
                kinematics::link_poses_into(r, rows.row(i), &mut poses);
                for (k, f) in poses[..n].iter().enumerate() {
                    write_matrix(&f.to_matrix(), &mut out[16 * k..16 * (k + 1)]);
                }
            },
        ))
    })
}

/// Geometric Jacobians of the tool frame in world axes: (6, dof) or (n, 6, dof); rows [linear;
/// angular].
#[pyfunction]
fn jacobian<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let r = &robot.inner;
        let n = r.dof();
        let q = joint_arg(py, "q", q, n)?;
        let rows = q.rows();
        Ok(fill_rows(
            py,
            rows.len(),
            &[6, n],
            rows.batched,
            |i, out| kinematics::jacobian_into(r, rows.row(i), out),
        ))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fk, m)?)?;
    m.add_function(wrap_pyfunction!(link_poses, m)?)?;
    m.add_function(wrap_pyfunction!(jacobian, m)?)?;
    Ok(())
}
