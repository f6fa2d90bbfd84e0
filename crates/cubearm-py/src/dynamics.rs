//! Inverse dynamics, mass matrix and forward dynamics, single or batch.

use crate::arrays::{
    fill_blocks, fill_rows, joint_rows, joint_slice, map_rows, output, same_rows, write_matrix,
};
use crate::errors::{guard, to_py};
use crate::model::PyRobot;
use cubearm::{dynamics as dy, DOF};
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

type Rows = Vec<[f64; DOF]>;

/// Rows per call of the core's batch RNEA: a multiple of its four lanes, long enough to make
/// the call's overhead negligible, short enough to share a batch between the threads.
const RNEA_BLOCK: usize = 64;

/// Reads named joint arrays of equal shape.
fn read<'py>(
    py: Python<'py>,
    named: &[(&str, &PyReadonlyArrayDyn<'py, f64>)],
) -> PyResult<(Vec<Rows>, bool)> {
    let mut all = Vec::new();
    let mut lens = Vec::new();
    for (name, a) in named {
        let (rows, b) = joint_rows(py, name, a)?;
        lens.push((rows.len(), b));
        all.push(rows);
    }
    let names: Vec<&str> = named.iter().map(|(n, _)| *n).collect();
    same_rows(py, &names, &lens)?;
    Ok((all, lens[0].1))
}

fn vectors<'py>(py: Python<'py>, v: Rows, batched: bool) -> Bound<'py, PyArrayDyn<f64>> {
    let n = v.len();
    output(py, v.into_iter().flatten().collect(), n, &[DOF], batched)
}

/// Joint torques (N m) for q (rad), qd (rad/s), qdd (rad/s^2); gravity and friction included.
#[pyfunction]
fn rnea<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArrayDyn<'py, f64>,
    qd: PyReadonlyArrayDyn<'py, f64>,
    qdd: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        // the NumPy buffers themselves, and the core's batch over blocks of rows (four states
        // per vector pass): no copy into rows, no call per state
        let (q, bq) = joint_slice(py, "q", &q)?;
        let (qd, bqd) = joint_slice(py, "qd", &qd)?;
        let (qdd, bqdd) = joint_slice(py, "qdd", &qdd)?;
        let rows = |a: &[f64], b: bool| (a.len() / DOF, b);
        same_rows(
            py,
            &["q", "qd", "qdd"],
            &[rows(&q, bq), rows(&qd, bqd), rows(&qdd, bqdd)],
        )?;
        let r = &robot.inner;
        Ok(fill_blocks(
            py,
            q.len() / DOF,
            &[DOF],
            bq,
            RNEA_BLOCK,
            |first, out| {
                let span = first * DOF..first * DOF + out.len();
                dy::rnea_batch(r, &q[span.clone()], &qd[span.clone()], &qdd[span], out)
            },
        ))
    })
}

/// Gravity torques G(q), N m.
#[pyfunction]
fn gravity<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let (a, b) = read(py, &[("q", &q)])?;
        let r = &robot.inner;
        Ok(fill_rows(py, a[0].len(), &[DOF], b, |i, out| {
            out.copy_from_slice(&dy::gravity(r, &a[0][i]))
        }))
    })
}

/// Coriolis and centripetal torques C(q, qd) qd, N m.
#[pyfunction]
fn coriolis<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArrayDyn<'py, f64>,
    qd: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let (a, b) = read(py, &[("q", &q), ("qd", &qd)])?;
        let r = &robot.inner;
        Ok(fill_rows(py, a[0].len(), &[DOF], b, |i, out| {
            out.copy_from_slice(&dy::coriolis(r, &a[0][i], &a[1][i]))
        }))
    })
}

/// C(q, qd) qd + F(qd) + G(q), N m.
#[pyfunction]
fn nonlinear_effects<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArrayDyn<'py, f64>,
    qd: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let (a, b) = read(py, &[("q", &q), ("qd", &qd)])?;
        let r = &robot.inner;
        Ok(fill_rows(py, a[0].len(), &[DOF], b, |i, out| {
            out.copy_from_slice(&dy::nonlinear_effects(r, &a[0][i], &a[1][i]))
        }))
    })
}

/// Joint-space inertia matrices (CRBA), kg m^2: (6, 6) or (n, 6, 6).
#[pyfunction]
fn mass_matrix<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let (a, b) = read(py, &[("q", &q)])?;
        let r = &robot.inner;
        Ok(fill_rows(py, a[0].len(), &[DOF, DOF], b, |i, out| {
            write_matrix(&dy::mass_matrix(r, &a[0][i]), out)
        }))
    })
}

/// Joint accelerations (rad/s^2) for torques tau (N m) at q (rad), qd (rad/s).
#[pyfunction]
fn forward_dynamics<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: PyReadonlyArrayDyn<'py, f64>,
    qd: PyReadonlyArrayDyn<'py, f64>,
    tau: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let (a, b) = read(py, &[("q", &q), ("qd", &qd), ("tau", &tau)])?;
        let r = &robot.inner;
        let out: cubearm::Result<Rows> = py.detach(|| {
            map_rows(a[0].len(), |i| {
                dy::forward_dynamics(r, &a[0][i], &a[1][i], &a[2][i])
            })
            .into_iter()
            .collect()
        });
        Ok(vectors(py, out.map_err(|e| to_py(py, e))?, b))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(rnea, m)?)?;
    m.add_function(wrap_pyfunction!(gravity, m)?)?;
    m.add_function(wrap_pyfunction!(coriolis, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_effects, m)?)?;
    m.add_function(wrap_pyfunction!(mass_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(forward_dynamics, m)?)?;
    Ok(())
}
