//! Inverse dynamics, mass matrix and forward dynamics, single or batch, for any number of joints.

use crate::arrays::{
    fill_blocks, fill_rows, joint_arg, map_rows, output, same_rows, JointArg, JointRows,
};
use crate::errors::{guard, to_py};
use crate::model::PyRobot;
use cubearm::dynamics as dy;
use numpy::PyArrayDyn;
use pyo3::prelude::*;

/// Rows per call of the core's batch RNEA: a multiple of its four lanes, long enough to make
/// the call's overhead negligible, short enough to share a batch between the threads.
const RNEA_BLOCK: usize = 64;

/// Reads named joint arguments of the robot's dof and equal shape (fixed-size arrays: no
/// allocation on the single-call path).
fn read<'py, const K: usize>(
    py: Python<'py>,
    dof: usize,
    named: [(&str, &Bound<'py, PyAny>); K],
) -> PyResult<[JointArg<'py>; K]> {
    let mut args: [Option<JointArg<'py>>; K] = std::array::from_fn(|_| None);
    for (slot, (name, x)) in args.iter_mut().zip(named) {
        *slot = Some(joint_arg(py, name, x, dof)?);
    }
    let args = args.map(|a| a.expect("every argument was read"));
    let rows: [JointRows<'_>; K] = std::array::from_fn(|k| args[k].rows());
    let refs: [&JointRows<'_>; K] = std::array::from_fn(|k| &rows[k]);
    same_rows(py, &named.map(|(n, _)| n), &refs)?;
    drop(rows);
    Ok(args)
}

/// Joint torques (N m; N for prismatic joints) for q, qd, qdd; gravity and friction included.
#[pyfunction]
fn rnea<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    qdd: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        // the NumPy buffers themselves, and the core's batch over blocks of rows (four states
        // per vector pass): no copy into rows, no call per state
        let r = &robot.inner;
        let n = r.dof();
        let args = read(py, n, [("q", q), ("qd", qd), ("qdd", qdd)])?;
        let a = args.each_ref().map(|x| x.rows());
        let (q, qd, qdd) = (&a[0].flat, &a[1].flat, &a[2].flat);
        Ok(fill_blocks(
            py,
            a[0].len(),
            &[n],
            a[0].batched,
            RNEA_BLOCK,
            |first, out| {
                let span = first * n..first * n + out.len();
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
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let r = &robot.inner;
        let args = read(py, r.dof(), [("q", q)])?;
        let a = args.each_ref().map(|x| x.rows());
        Ok(fill_rows(
            py,
            a[0].len(),
            &[r.dof()],
            a[0].batched,
            |i, out| out.copy_from_slice(&dy::gravity(r, a[0].row(i))),
        ))
    })
}

/// Coriolis and centripetal torques C(q, qd) qd, N m.
#[pyfunction]
fn coriolis<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let r = &robot.inner;
        let args = read(py, r.dof(), [("q", q), ("qd", qd)])?;
        let a = args.each_ref().map(|x| x.rows());
        Ok(fill_rows(
            py,
            a[0].len(),
            &[r.dof()],
            a[0].batched,
            |i, out| out.copy_from_slice(&dy::coriolis(r, a[0].row(i), a[1].row(i))),
        ))
    })
}

/// C(q, qd) qd + F(qd) + G(q), N m.
#[pyfunction]
fn nonlinear_effects<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let r = &robot.inner;
        let args = read(py, r.dof(), [("q", q), ("qd", qd)])?;
        let a = args.each_ref().map(|x| x.rows());
        Ok(fill_rows(
            py,
            a[0].len(),
            &[r.dof()],
            a[0].batched,
            |i, out| out.copy_from_slice(&dy::nonlinear_effects(r, a[0].row(i), a[1].row(i))),
        ))
    })
}

/// Joint-space inertia matrices (CRBA): (dof, dof) or (n, dof, dof).
#[pyfunction]
fn mass_matrix<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let r = &robot.inner;
        let n = r.dof();
        let args = read(py, n, [("q", q)])?;
        let a = args.each_ref().map(|x| x.rows());
        Ok(fill_rows(
            py,
            a[0].len(),
            &[n, n],
            a[0].batched,
            |i, out| dy::mass_matrix_into(r, a[0].row(i), out),
        ))
    })
}

/// Joint accelerations for torques tau at q, qd.
#[pyfunction]
fn forward_dynamics<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let r = &robot.inner;
        let n = r.dof();
        let args = read(py, n, [("q", q), ("qd", qd), ("tau", tau)])?;
        let a = args.each_ref().map(|x| x.rows());
        let out: cubearm::Result<Vec<cubearm::JointVec>> = py.detach(|| {
            map_rows(a[0].len(), |i| {
                dy::forward_dynamics(r, a[0].row(i), a[1].row(i), a[2].row(i))
            })
            .into_iter()
            .collect()
        });
        let rows = out.map_err(|e| to_py(py, e))?;
        let k = rows.len();
        Ok(output(
            py,
            rows.into_iter().flatten().collect(),
            k,
            &[n],
            a[0].batched,
        ))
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
