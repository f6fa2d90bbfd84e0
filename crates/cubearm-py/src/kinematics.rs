//! Forward kinematics and the Jacobian, single or batch.

use crate::arrays::{fill_rows, joint_rows, write_matrix};
use crate::errors::guard;
use crate::model::PyRobot;
use cubearm::kinematics;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

/// Flange poses: q (6,) -> (4, 4); q (n, 6) -> (n, 4, 4).
#[pyfunction]
fn fk<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let (rows, batched) = joint_rows(py, "q", &q)?;
        let r = &robot.inner;
        Ok(fill_rows(py, rows.len(), &[4, 4], batched, |i, out| {
            write_matrix(&kinematics::fk(r, &rows[i]).to_matrix(), out)
        }))
    })
}

/// Link poses: q (6,) -> (6, 4, 4); q (n, 6) -> (n, 6, 4, 4).
#[pyfunction]
fn link_poses<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let (rows, batched) = joint_rows(py, "q", &q)?;
        let r = &robot.inner;
        Ok(fill_rows(py, rows.len(), &[6, 4, 4], batched, |i, out| {
            for (k, f) in kinematics::link_poses(r, &rows[i]).iter().enumerate() {
                write_matrix(&f.to_matrix(), &mut out[16 * k..16 * (k + 1)]);
            }
        }))
    })
}

/// Geometric Jacobians in the base frame: (6, 6) or (n, 6, 6); rows [linear; angular].
#[pyfunction]
fn jacobian<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let (rows, batched) = joint_rows(py, "q", &q)?;
        let r = &robot.inner;
        Ok(fill_rows(py, rows.len(), &[6, 6], batched, |i, out| {
            write_matrix(&kinematics::jacobian(r, &rows[i]), out)
        }))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fk, m)?)?;
    m.add_function(wrap_pyfunction!(link_poses, m)?)?;
    m.add_function(wrap_pyfunction!(jacobian, m)?)?;
    Ok(())
}
