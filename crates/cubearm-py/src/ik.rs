//! Inverse kinematics (dispatched on the arm's class), single or batch, tool poses in the world.

use crate::arrays::{joint_arg, joint_vector, map_blocks, map_rows, output, pose_arg, poses};
use crate::errors::{guard, input, to_py};
use crate::model::PyRobot;
use cubearm::ik::{ik_into, ik_nearest as core_nearest, IkSolutions, IkStatus};
use cubearm::{Error, Frame};
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyList;

/// Poses per task of the flat batch.
const BLOCK: usize = 64;

/// The error for a malformed pose `i` of `T` (`T` itself when not a batch).
fn pose_error(py: Python<'_>, batched: bool, i: usize, e: &Error) -> PyErr {
    let at = if batched {
        format!("T[{i}]")
    } else {
        "T".into()
    };
    let msg = e.to_string();
    input(
        py,
        format!("{at}: {}", msg.trim_start_matches("invalid input: ")),
    )
}

fn frames(py: Python<'_>, t: &Bound<'_, PyAny>) -> PyResult<(Vec<Frame>, bool)> {
    let (ms, batched) = pose_arg(py, "T", t)?;
    let out = ms
        .iter()
        .enumerate()
        .map(|(i, m)| Frame::from_matrix(m).map_err(|e| pose_error(py, batched, i, &e)))
        .collect::<PyResult<Vec<_>>>()?;
    Ok((out, batched))
}

/// One reference row per pose, flat (`n * dof` values).
fn reference(
    py: Python<'_>,
    q_ref: Option<&Bound<'_, PyAny>>,
    n: usize,
    dof: usize,
) -> PyResult<Vec<f64>> {
    match q_ref {
        None => Ok(vec![0.0; n * dof]),
        Some(a) => {
            let a = joint_arg(py, "q_ref", a, dof)?;
            let rows = a.rows();
            if !rows.batched {
                Ok(rows.row(0).repeat(n))
            } else if rows.len() == n {
                Ok(rows.flat.into_owned())
            } else {
                Err(input(
                    py,
                    format!(
                        "q_ref: expected {n} rows (one per pose), got {}",
                        rows.len()
                    ),
                ))
            }
        }
    }
}

/// Every solution within the joint limits: T (4, 4) -> (k, dof); T (n, 4, 4) -> list of (k, dof).
#[pyfunction]
#[pyo3(signature = (robot, t, q_ref = None))]
fn ik<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    t: &Bound<'py, PyAny>,
    q_ref: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(py, || {
        let r = &robot.inner;
        let (fs, batched) = frames(py, t)?;
        let refs = reference(py, q_ref, fs.len(), r.dof())?;
        let sols = if batched {
            solve_all(py, r, &fs, &refs)
        } else {
            // one pose keeps the GIL (fast path of single calls)
            let mut buf = IkSolutions::with_capacity(r.dof(), 8);
            ik_into(r, &fs[0], &refs, &mut buf);
            vec![buf]
        };
        let arr = |s: &IkSolutions| {
            output(
                py,
                s.as_flat().to_vec(),
                s.len(),
                &[s.len(), r.dof()],
                false,
            )
        };
        if batched {
            let l = PyList::empty(py);
            for s in &sols {
                l.append(arr(s))?;
            }
            Ok(l.into_any())
        } else {
            Ok(arr(&sols[0]).into_any())
        }
    })
}

fn solve_all(py: Python<'_>, r: &cubearm::Robot, fs: &[Frame], refs: &[f64]) -> Vec<IkSolutions> {
    let n = r.dof();
    py.detach(|| {
        map_rows(fs.len(), |i| {
            let mut buf = IkSolutions::with_capacity(n, 8);
            ik_into(r, &fs[i], &refs[i * n..(i + 1) * n], &mut buf);
            buf
        })
    })
}

/// Every solution of a batch of poses as one array: T (n, 4, 4) -> (q (total, dof), index
/// (total,)), `index[k]` the pose of solution k. No per-pose Python objects.
#[pyfunction]
#[pyo3(signature = (robot, t, q_ref = None))]
#[allow(clippy::type_complexity)]
fn ik_batch<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    t: PyReadonlyArrayDyn<'py, f64>,
    q_ref: Option<PyReadonlyArrayDyn<'py, f64>>,
) -> PyResult<(
    Bound<'py, PyArrayDyn<f64>>,
    Bound<'py, numpy::PyArray1<i64>>,
)> {
    guard(py, || {
        let r = &robot.inner;
        let dof = r.dof();
        let (ms, batched) = poses(py, "T", &t)?;
        let refs = reference(py, q_ref.as_ref().map(|a| a.as_any()), ms.len(), dof)?;
        // Blocks of 64 poses, each checked and solved into one buffer on all cores: no
        // allocation per pose, and the serial part is one copy per block (the per-pose Vecs,
        // the serial pose checks and flattening were a third of a 2-thread batch).
        type Block = Result<(Vec<f64>, Vec<i64>), (usize, Error)>;
        let blocks: Vec<Block> = py.detach(|| {
            map_blocks(ms.len(), BLOCK, |range| {
                let (mut q, mut index) = (Vec::new(), Vec::new());
                let mut buf = IkSolutions::with_capacity(dof, 16);
                for i in range {
                    let f = Frame::from_matrix(&ms[i]).map_err(|e| (i, e))?;
                    ik_into(r, &f, &refs[i * dof..(i + 1) * dof], &mut buf);
                    q.extend_from_slice(buf.as_flat());
                    index.extend(std::iter::repeat_n(i as i64, buf.len()));
                }
                Ok((q, index))
            })
        });
        let blocks = blocks
            .into_iter()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|(i, e)| pose_error(py, batched, i, &e))?;
        let total: usize = blocks.iter().map(|b| b.1.len()).sum();
        let (mut q, mut index) = (Vec::with_capacity(total * dof), Vec::with_capacity(total));
        for (bq, bi) in &blocks {
            q.extend_from_slice(bq);
            index.extend_from_slice(bi);
        }
        Ok((
            output(py, q, total, &[total, dof], false),
            numpy::PyArray1::from_vec(py, index),
        ))
    })
}

fn status_tuple(s: &IkStatus) -> (&'static str, String, usize) {
    (s.reason(), s.to_string(), s.count())
}

/// Why a pose has (no) solutions: `(reason, message, count)`, reason one of `solved`,
/// `out_of_reach`, `outside_limits`, `not_converged`, `unsupported`; a list of those for a batch.
#[pyfunction]
fn ik_status<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    t: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(py, || {
        let (fs, batched) = frames(py, t)?;
        let r = &robot.inner;
        let zero = vec![0.0; r.dof()];
        let st: Vec<IkStatus> = py.detach(|| {
            let mut buf = IkSolutions::with_capacity(r.dof(), 8);
            fs.iter().map(|f| ik_into(r, f, &zero, &mut buf)).collect()
        });
        if batched {
            let l = PyList::empty(py);
            for s in &st {
                l.append(status_tuple(s))?;
            }
            Ok(l.into_any())
        } else {
            Ok(status_tuple(&st[0]).into_pyobject(py)?.into_any())
        }
    })
}

/// The valid solution nearest to `q_ref`: T (4, 4) -> (dof,); T (n, 4, 4) -> (n, dof).
/// Raises `IkError` naming the pose when one has no valid solution.
#[pyfunction]
#[pyo3(signature = (robot, t, q_ref, weights = None))]
fn ik_nearest<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    t: &Bound<'py, PyAny>,
    q_ref: &Bound<'py, PyAny>,
    weights: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let r = &robot.inner;
        let dof = r.dof();
        if let Some(w) = &weights {
            joint_vector(py, "weights", w, dof)?;
        }
        let (fs, batched) = frames(py, t)?;
        let refs = reference(py, Some(q_ref), fs.len(), dof)?;
        let solve = || -> Result<Vec<cubearm::JointVec>, (usize, Error)> {
            fs.iter()
                .zip(refs.chunks_exact(dof))
                .enumerate()
                .map(|(i, (f, q0))| core_nearest(r, f, q0, weights.as_deref()).map_err(|e| (i, e)))
                .collect()
        };
        // one pose keeps the GIL (fast path of single calls)
        let res = if batched { py.detach(solve) } else { solve() };
        match res {
            Ok(v) => Ok(output(
                py,
                v.iter().flatten().copied().collect(),
                v.len(),
                &[dof],
                batched,
            )),
            Err((i, e)) => {
                let err = to_py(py, e);
                if batched {
                    let msg = format!("pose {i}: {}", err.value(py));
                    let reason: String = err.value(py).getattr("reason")?.extract()?;
                    Err(crate::errors::py_error(
                        py,
                        "IkError",
                        msg,
                        &[("reason", reason), ("index", i.to_string())],
                    ))
                } else {
                    Err(err)
                }
            }
        }
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(ik, m)?)?;
    m.add_function(wrap_pyfunction!(ik_batch, m)?)?;
    m.add_function(wrap_pyfunction!(ik_status, m)?)?;
    m.add_function(wrap_pyfunction!(ik_nearest, m)?)?;
    Ok(())
}
