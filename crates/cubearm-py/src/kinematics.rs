//! Forward kinematics and the Jacobian, single or batch.

use crate::arrays::{flat, joint_rows, map_rows, output, row_major};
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
            flat(map_rows(rows.len(), |i| {
                row_major::<4, 4, 16>(&kinematics::fk(r, &rows[i]).to_matrix())
            }))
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
            map_rows(rows.len(), |i| {
                kinematics::link_poses(r, &rows[i])
                    .iter()
                    .flat_map(|f| row_major::<4, 4, 16>(&f.to_matrix()))
                    .collect::<Vec<f64>>()
            })
            .concat()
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
            flat(map_rows(rows.len(), |i| {
                row_major::<6, 6, 36>(&kinematics::jacobian(r, &rows[i]))
            }))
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
