//! Forward kinematics and the Jacobian, single or batch.

use crate::arrays::{joint_rows, output, push_row_major};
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
        let data = py.detach(|| {
            let mut out = Vec::with_capacity(rows.len() * 16);
            for q in &rows {
                push_row_major(&mut out, &kinematics::fk(r, q).to_matrix());
            }
            out
        });
        Ok(output(py, data, rows.len(), &[4, 4], batched))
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
        let data = py.detach(|| {
            let mut out = Vec::with_capacity(rows.len() * 96);
            for q in &rows {
                for f in kinematics::link_poses(r, q) {
                    push_row_major(&mut out, &f.to_matrix());
                }
            }
            out
        });
        Ok(output(py, data, rows.len(), &[6, 4, 4], batched))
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
        let data = py.detach(|| {
            let mut out = Vec::with_capacity(rows.len() * 36);
            for q in &rows {
                push_row_major(&mut out, &kinematics::jacobian(r, q));
            }
            out
        });
        Ok(output(py, data, rows.len(), &[6, 6], batched))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fk, m)?)?;
    m.add_function(wrap_pyfunction!(link_poses, m)?)?;
    m.add_function(wrap_pyfunction!(jacobian, m)?)?;
    Ok(())
}
