//! Collision checking: the robot's boxes against themselves and environment boxes, single or
//! batch, along a planned trajectory, and a raw batch OBB-OBB test (for comparisons with FCL).
//!
//! Bodies are named as in Python: `"base"`, `"link1"` .. `"link<dof>"`, `"env"`.

use crate::arrays::{joint_slice, joint_vector, output};
use crate::errors::{guard, input, to_py};
use crate::model::PyRobot;
use crate::trajectory::{robot_joints, PyTrajectory};
use cubearm::collision::{
    first_collision_along_trajectory, intersect_obb_obb, Body, BoxId, CollisionData,
    CollisionModel, CollisionOptions, Contact, Obb, SkipReason,
};
use cubearm::MAX_DOF;
use nalgebra::{Matrix3, Vector3};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList};

/// Batches at least this long are split over threads (rayon).
const PARALLEL_MIN: usize = 256;

/// A box name as Python sees it: (body, index).
type Named = (&'static str, usize);

/// Link names as Python sees them, `link1` .. `link16`.
const LINKS: [&str; MAX_DOF] = [
    "link1", "link2", "link3", "link4", "link5", "link6", "link7", "link8", "link9", "link10",
    "link11", "link12", "link13", "link14", "link15", "link16",
];

fn body_name(b: Body) -> &'static str {
    match b {
        Body::Base => "base",
        Body::Link(k) => LINKS.get(k.wrapping_sub(1)).copied().unwrap_or("link?"),
        Body::Environment => "env",
    }
}

fn named(id: BoxId) -> Named {
    (body_name(id.body), id.index)
}

fn contact_tuple(c: &Contact) -> (&'static str, usize, &'static str, usize) {
    (
        body_name(c.a.body),
        c.a.index,
        body_name(c.b.body),
        c.b.index,
    )
}

/// Reads `(k, 3)` centres, `(k, 3, 3)` rotations and `(k, 3)` half extents into boxes, with the
/// shape and finiteness checks; `what` names the argument in errors.
fn read_boxes(
    py: Python<'_>,
    what: &str,
    centers: &PyReadonlyArrayDyn<'_, f64>,
    rotations: &PyReadonlyArrayDyn<'_, f64>,
    half: &PyReadonlyArrayDyn<'_, f64>,
) -> PyResult<Vec<Obb>> {
    let (c, r, h) = (centers.as_array(), rotations.as_array(), half.as_array());
    let k = match c.shape() {
        [k, 3] => *k,
        s => {
            return Err(input(
                py,
                format!("{what} centers: expected shape (k, 3), got {s:?}"),
            ))
        }
    };
    if r.shape() != [k, 3, 3] {
        return Err(input(
            py,
            format!(
                "{what} rotations: expected shape ({k}, 3, 3), got {:?}",
                r.shape()
            ),
        ));
    }
    if h.shape() != [k, 3] {
        return Err(input(
            py,
            format!(
                "{what} half extents: expected shape ({k}, 3), got {:?}",
                h.shape()
            ),
        ));
    }
    for (name, it) in [
        ("centers", c.iter().copied().collect::<Vec<f64>>()),
        ("rotations", r.iter().copied().collect()),
        ("half extents", h.iter().copied().collect()),
    ] {
        if let Some(x) = it.iter().find(|x| !x.is_finite()) {
            return Err(input(py, format!("{what} {name} must be finite, got {x}")));
        }
    }
    Ok((0..k)
        .map(|i| {
            Obb::new(
                Vector3::new(c[[i, 0]], c[[i, 1]], c[[i, 2]]),
                Matrix3::from_fn(|a, b| r[[i, a, b]]),
                Vector3::new(h[[i, 0]], h[[i, 1]], h[[i, 2]]),
            )
        })
        .collect())
}

/// Environment boxes (validated: finite, half extents > 0, orthonormal rotations).
type EnvArrays<'py> = (
    PyReadonlyArrayDyn<'py, f64>,
    PyReadonlyArrayDyn<'py, f64>,
    PyReadonlyArrayDyn<'py, f64>,
);

fn read_env(py: Python<'_>, env: Option<EnvArrays<'_>>) -> PyResult<Vec<Obb>> {
    let Some((c, r, h)) = env else {
        return Ok(Vec::new());
    };
    let boxes = read_boxes(py, "env", &c, &r, &h)?;
    for (i, b) in boxes.iter().enumerate() {
        if b.half_extents.iter().any(|&v| v <= 0.0) {
            return Err(input(
                py,
                format!(
                    "environment box {i}: every size must be > 0 m, got {:?}",
                    (2.0 * b.half_extents).as_slice()
                ),
            ));
        }
        if let Err(e) = b.validate() {
            let msg = e.to_string().replacen("environment box 0", "", 1);
            return Err(input(
                py,
                format!("environment box {i}{}", msg.trim_start_matches(' ')),
            ));
        }
    }
    Ok(boxes)
}

fn check_margin(py: Python<'_>, margin: f64) -> PyResult<f64> {
    if margin.is_finite() && margin >= 0.0 {
        Ok(margin)
    } else {
        Err(input(
            py,
            format!("margin must be finite and >= 0 m, got {margin}"),
        ))
    }
}

/// `f(data, i)` for `i in 0..n` in order, with one scratch per thread, on all cores for long
/// batches.
fn map_with_data<T: Send, F>(model: &CollisionModel, n: usize, f: F) -> Vec<T>
where
    F: Fn(&mut CollisionData, usize) -> T + Sync + Send,
{
    use rayon::prelude::*;
    if n >= PARALLEL_MIN {
        (0..n)
            .into_par_iter()
            .with_min_len(64)
            .map_init(|| model.data(), |d, i| f(d, i))
            .collect()
    } else {
        let mut d = model.data();
        (0..n).map(|i| f(&mut d, i)).collect()
    }
}

/// The collision model of a robot (wrapped by `cubearm.collision.CollisionModel`).
#[pyclass(name = "CollisionModel", module = "cubearm._native", frozen)]
pub struct PyCollisionModel {
    inner: CollisionModel,
}

#[pymethods]
impl PyCollisionModel {
    /// Builds the model of `robot`'s boxes; the options are the core's `CollisionOptions`.
    #[new]
    #[pyo3(signature = (robot, skip_adjacent = true, skip_unreachable = true, skip_base_vs_environment = true, limit_padding = 0.05, min_clearance = 1e-4))]
    fn new(
        py: Python<'_>,
        robot: &PyRobot,
        skip_adjacent: bool,
        skip_unreachable: bool,
        skip_base_vs_environment: bool,
        limit_padding: f64,
        min_clearance: f64,
    ) -> PyResult<Self> {
        guard(py, || {
            let options = CollisionOptions {
                skip_adjacent,
                skip_unreachable,
                skip_base_vs_environment,
                limit_padding,
                min_clearance,
            };
            let r = &robot.inner;
            py.detach(|| CollisionModel::new(r, options))
                .map(|inner| PyCollisionModel { inner })
                .map_err(|e| to_py(py, e.into()))
        })
    }

    /// The options as a dict.
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let o = self.inner.options();
            let d = PyDict::new(py);
            d.set_item("skip_adjacent", o.skip_adjacent)?;
            d.set_item("skip_unreachable", o.skip_unreachable)?;
            d.set_item("skip_base_vs_environment", o.skip_base_vs_environment)?;
            d.set_item("limit_padding", o.limit_padding)?;
            d.set_item("min_clearance", o.min_clearance)?;
            Ok(d)
        })
    }

    /// Every robot box as (body, index), base first then links 1 to dof.
    fn box_ids(&self, py: Python<'_>) -> PyResult<Vec<Named>> {
        guard(py, || Ok(self.inner.box_ids().map(named).collect()))
    }

    /// The tested pairs: (a body, a index, b body, b index).
    fn pairs(&self, py: Python<'_>) -> PyResult<Vec<(&'static str, usize, &'static str, usize)>> {
        guard(py, || {
            Ok({
                self.inner
                    .pairs()
                    .iter()
                    .map(|p| {
                        (
                            body_name(p.a.body),
                            p.a.index,
                            body_name(p.b.body),
                            p.b.index,
                        )
                    })
                    .collect()
            })
        })
    }

    /// The skipped pairs: (a body, a index, b body, b index, reason, clearance m or None, the
    /// robot file's reason or None), reason one of `same_body`, `adjacent`, `listed`,
    /// `unreachable`.
    #[allow(clippy::type_complexity)]
    fn skipped(
        &self,
        py: Python<'_>,
    ) -> PyResult<
        Vec<(
            &'static str,
            usize,
            &'static str,
            usize,
            &'static str,
            Option<f64>,
            Option<String>,
        )>,
    > {
        guard(py, || {
            Ok({
                self.inner
                    .skipped()
                    .iter()
                    .map(|s| {
                        let (reason, clearance, note) = match &s.reason {
                            SkipReason::SameBody => ("same_body", None, None),
                            SkipReason::Adjacent => ("adjacent", None, None),
                            SkipReason::Listed { reason } => ("listed", None, Some(reason.clone())),
                            SkipReason::Unreachable { clearance } => {
                                ("unreachable", Some(*clearance), None)
                            }
                        };
                        (
                            body_name(s.pair.a.body),
                            s.pair.a.index,
                            body_name(s.pair.b.body),
                            s.pair.b.index,
                            reason,
                            clearance,
                            note,
                        )
                    })
                    .collect()
            })
        })
    }

    /// Whether each configuration collides: q (dof,) -> bool; q (n, dof) -> (n,) bool array.
    /// `env` is (centers (k, 3), rotations (k, 3, 3), half extents (k, 3)) or None.
    #[pyo3(signature = (q, env = None, margin = 0.0))]
    fn check<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        env: Option<EnvArrays<'py>>,
        margin: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(py, || {
            let m = &self.inner;
            let q = crate::arrays::joint_arg(py, "q", q, m.model().dof())?;
            let rows = q.rows();
            let env = read_env(py, env)?;
            let margin = check_margin(py, margin)?;
            if !rows.batched {
                // one configuration keeps the GIL (fast path of single calls)
                let hit = m.check(&mut m.data(), rows.row(0), &env, margin);
                return Ok(PyBool::new(py, hit).to_owned().into_any());
            }
            let out: Vec<bool> = py.detach(|| {
                map_with_data(m, rows.len(), |d, i| m.check(d, rows.row(i), &env, margin))
            });
            if rows.batched {
                Ok(out.into_pyarray(py).into_any())
            } else {
                Ok(PyBool::new(py, out[0]).to_owned().into_any())
            }
        })
    }

    /// Every colliding pair: q (dof,) -> list of (a body, a index, b body, b index); q (n, dof) ->
    /// a list of such lists. `factory`, if given, is called with the four fields instead of
    /// building a tuple.
    #[pyo3(signature = (q, env = None, margin = 0.0, factory = None))]
    fn collisions<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
        env: Option<EnvArrays<'py>>,
        margin: f64,
        factory: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(py, || {
            let m = &self.inner;
            let rows = joint_slice(py, "q", &q, m.model().dof())?;
            let batched = rows.batched;
            let env = read_env(py, env)?;
            let margin = check_margin(py, margin)?;
            let found: Vec<Vec<Contact>> = py.detach(|| {
                map_with_data(m, rows.len(), |d, i| {
                    m.collisions(d, rows.row(i), &env, margin)
                })
            });
            let make = |cs: &[Contact]| -> PyResult<Bound<'py, PyList>> {
                let l = PyList::empty(py);
                for c in cs {
                    let t = contact_tuple(c);
                    match &factory {
                        Some(f) => l.append(f.call1(t)?)?,
                        None => l.append(t)?,
                    }
                }
                Ok(l)
            };
            if batched {
                let l = PyList::empty(py);
                for cs in &found {
                    l.append(make(cs)?)?;
                }
                Ok(l.into_any())
            } else {
                Ok(make(&found[0])?.into_any())
            }
        })
    }

    /// Every robot box in the world frame: a dict with `body` (list of m names), `index` (m,),
    /// `center` (m, 3) or (n, m, 3), `rotation` (m, 3, 3) or (n, m, 3, 3), `size` (m, 3) (full
    /// edge lengths), m.
    fn boxes<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let m = &self.inner;
            let dof = m.model().dof();
            let rows = joint_slice(py, "q", &q, dof)?;
            let batched = rows.batched;
            let nb = m.num_boxes();
            let placed: Vec<Vec<(BoxId, Obb)>> =
                py.detach(|| crate::arrays::map_rows(rows.len(), |i| m.boxes_world(rows.row(i))));
            let n = rows.len();
            let mut centers = Vec::with_capacity(n * nb * 3);
            let mut rots = Vec::with_capacity(n * nb * 9);
            for boxes in &placed {
                for (_, b) in boxes {
                    centers.extend_from_slice(b.center.as_slice());
                    for i in 0..3 {
                        for j in 0..3 {
                            rots.push(b.rotation[(i, j)]);
                        }
                    }
                }
            }
            let first = m.boxes_world(&vec![0.0; dof]);
            let sizes: Vec<f64> = first
                .iter()
                .flat_map(|(_, b)| (2.0 * b.half_extents).as_slice().to_vec())
                .collect();
            let d = PyDict::new(py);
            d.set_item(
                "body",
                first
                    .iter()
                    .map(|(id, _)| body_name(id.body))
                    .collect::<Vec<_>>(),
            )?;
            d.set_item(
                "index",
                first
                    .iter()
                    .map(|(id, _)| id.index as i64)
                    .collect::<Vec<_>>()
                    .into_pyarray(py),
            )?;
            d.set_item("center", output(py, centers, n, &[nb, 3], batched))?;
            d.set_item("rotation", output(py, rots, n, &[nb, 3, 3], batched))?;
            d.set_item("size", output(py, sizes, nb, &[nb, 3], false))?;
            Ok(d)
        })
    }

    /// The sampling step (s) of trajectory checks for velocity bounds `v_max` (rad/s, (dof,))
    /// and `margin` (m, > 0).
    fn trajectory_step(&self, py: Python<'_>, v_max: Vec<f64>, margin: f64) -> PyResult<f64> {
        guard(py, || {
            joint_vector(py, "v_max", &v_max, self.inner.model().dof())?;
            self.inner
                .trajectory_step(&v_max, margin)
                .map_err(|e| to_py(py, e.into()))
        })
    }

    /// Upper bound of the speed of any box point (m/s) when each joint moves at most at
    /// `v_max` (rad/s, (dof,)).
    fn max_point_speed(&self, py: Python<'_>, v_max: Vec<f64>) -> PyResult<f64> {
        guard(py, || {
            joint_vector(py, "v_max", &v_max, self.inner.model().dof())?;
            if let Some((j, v)) = v_max
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
            {
                return Err(input(
                    py,
                    format!("v_max[{j}] must be finite and >= 0 rad/s, got {v}"),
                ));
            }
            Ok(self.inner.max_point_speed(&v_max))
        })
    }

    /// The first collision along a planned trajectory, checked with the core's bound-based step.
    ///
    /// `v_max` (rad/s per joint): bounds of the joint speeds; `None` takes the trajectory's
    /// exact peak speeds (quadratic per interval) plus 1e-6 relative. Returns a dict: `hit` (None
    /// or (t s, q (dof,) rad, (a body, a index, b body, b index))), `step` (s), `samples`, `v_max`.
    #[pyo3(signature = (trajectory, v_max = None, env = None, margin = 0.005))]
    fn first_collision_along_trajectory<'py>(
        &self,
        py: Python<'py>,
        trajectory: &PyTrajectory,
        v_max: Option<Vec<f64>>,
        env: Option<EnvArrays<'py>>,
        margin: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let m = &self.inner;
            let dof = m.model().dof();
            let env = read_env(py, env)?;
            let s = &trajectory.inner;
            robot_joints(py, m.model(), s)?;
            if let Some(v) = &v_max {
                joint_vector(py, "v_max", v, dof)?;
            }
            let v = v_max.unwrap_or_else(|| peak_speeds(s));
            let step = m
                .trajectory_step(&v, margin)
                .map_err(|e| to_py(py, e.into()))?;
            let duration = s.duration();
            let res = py.detach(|| {
                let mut data = m.data();
                first_collision_along_trajectory(
                    m,
                    &mut data,
                    |t, q| s.position_at(t, q),
                    duration,
                    &v,
                    &env,
                    margin,
                )
            });
            let hit = res.map_err(|e| to_py(py, e.into()))?;
            let d = PyDict::new(py);
            match hit {
                None => d.set_item("hit", py.None())?,
                Some(h) => d.set_item("hit", (h.t, h.q.to_vec(), contact_tuple(&h.contact)))?,
            }
            d.set_item("step", step)?;
            d.set_item("samples", (duration / step).ceil() as u64 + 1)?;
            d.set_item("v_max", v.to_vec())?;
            Ok(d)
        })
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        guard(py, || {
            Ok({
                format!(
                    "CollisionModel({} boxes, {} tested pairs, {} skipped)",
                    self.inner.num_boxes(),
                    self.inner.pairs().len(),
                    self.inner.skipped().len()
                )
            })
        })
    }
}

/// Per joint, the largest |velocity| of the trajectory (exact: the velocity is quadratic on each
/// interval), widened by 1e-6 relative and 1e-9 rad/s absolute so that the bound is strictly
/// positive and survives rounding.
fn peak_speeds(s: &cubearm::trajectory::Trajectory) -> Vec<f64> {
    (0..s.joints())
        .map(|j| s.peak_speed(j) * (1.0 + 1e-6) + 1e-9)
        .collect()
}

/// The separating axis test on pairs of boxes: row i of the A arrays against row i of the B
/// arrays; centers (n, 3), rotations (n, 3, 3) (columns are the box axes), half extents (n, 3),
/// margin m. Returns (n,) bool.
#[pyfunction]
#[pyo3(signature = (centers_a, rot_a, half_a, centers_b, rot_b, half_b, margin = 0.0))]
#[allow(clippy::too_many_arguments)]
fn obb_intersect<'py>(
    py: Python<'py>,
    centers_a: PyReadonlyArrayDyn<'py, f64>,
    rot_a: PyReadonlyArrayDyn<'py, f64>,
    half_a: PyReadonlyArrayDyn<'py, f64>,
    centers_b: PyReadonlyArrayDyn<'py, f64>,
    rot_b: PyReadonlyArrayDyn<'py, f64>,
    half_b: PyReadonlyArrayDyn<'py, f64>,
    margin: f64,
) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
    guard(py, || {
        let a = read_boxes(py, "a", &centers_a, &rot_a, &half_a)?;
        let b = read_boxes(py, "b", &centers_b, &rot_b, &half_b)?;
        if a.len() != b.len() {
            return Err(input(
                py,
                format!(
                    "a and b must hold the same number of boxes, got {} and {}",
                    a.len(),
                    b.len()
                ),
            ));
        }
        if let Some(i) = a
            .iter()
            .chain(&b)
            .position(|x| x.half_extents.iter().any(|&v| v < 0.0))
        {
            return Err(input(
                py,
                format!(
                    "box {} of {}: half extents must be >= 0",
                    i % a.len(),
                    if i < a.len() { "a" } else { "b" }
                ),
            ));
        }
        let margin = check_margin(py, margin)?;
        let out: Vec<bool> = py.detach(|| {
            crate::arrays::map_rows(a.len(), |i| intersect_obb_obb(&a[i], &b[i], margin))
        });
        let n = out.len();
        Ok(
            numpy::ndarray::Array::from_shape_vec(numpy::ndarray::IxDyn(&[n]), out)
                .expect("shape matches data")
                .into_pyarray(py),
        )
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCollisionModel>()?;
    m.add_function(wrap_pyfunction!(obb_intersect, m)?)?;
    Ok(())
}
