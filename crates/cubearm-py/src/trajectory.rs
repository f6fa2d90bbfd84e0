//! The planned trajectory: knots, sampling, the motor current, the dense check, JSON.

use crate::arrays::output;
use crate::errors::{guard, input, to_py};
use crate::model::PyRobot;
use crate::planner::{limits as planner_limits, robot_limits, JointArrays};
use crate::spline::{via_matrix, PySpline};
use cubearm::planner::t_star;
use cubearm::spline::Spline;
use cubearm::trajectory::{
    currents, dense_check, Family, Knots, Metadata, PlannedLimits, Trajectory, Violation,
    MAX_JOINT_SAMPLES,
};
use nalgebra::DMatrix;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Value};

type Array<'py> = Bound<'py, PyArrayDyn<f64>>;

/// A C2 piecewise-cubic joint trajectory through via-points, at rest at both ends.
#[pyclass(name = "Trajectory", module = "cubearm._native", frozen)]
pub struct PyTrajectory {
    pub inner: Trajectory,
}

fn trajectory_error(py: Python<'_>, e: cubearm::trajectory::TrajectoryError) -> PyErr {
    to_py(py, e.into())
}

/// Reads a `(rows, joints)` float array into row-major data, checked finite.
fn rows_of(
    py: Python<'_>,
    name: &str,
    a: &PyReadonlyArrayDyn<'_, f64>,
    rows: usize,
) -> PyResult<(Vec<f64>, usize)> {
    let v = a.as_array();
    let s = v.shape();
    if s.len() != 2 || s[0] != rows {
        return Err(input(
            py,
            format!("{name}: expected shape ({rows}, joints), got {s:?}"),
        ));
    }
    let data: Vec<f64> = v.iter().copied().collect();
    if let Some(i) = data.iter().position(|x| !x.is_finite()) {
        return Err(input(
            py,
            format!(
                "{name}[{}, {}] must be finite, got {}",
                i / s[1],
                i % s[1],
                data[i]
            ),
        ));
    }
    Ok((data, s[1]))
}

/// Sample times from a 1-D float array (s): finite, at most the cap of joint-samples.
fn times_of<'a>(
    py: Python<'_>,
    t: &'a PyReadonlyArrayDyn<'_, f64>,
    joints: usize,
) -> PyResult<std::borrow::Cow<'a, [f64]>> {
    let shape = t.as_array().shape().to_vec();
    if shape.len() != 1 {
        return Err(input(
            py,
            format!("t: expected a 1-d array of times (s), got shape {shape:?}"),
        ));
    }
    if shape[0].saturating_mul(joints) > MAX_JOINT_SAMPLES {
        return Err(input(
            py,
            format!(
                "t: {} times x {joints} joints is more than the {MAX_JOINT_SAMPLES} joint-samples one call may take",
                shape[0]
            ),
        ));
    }
    let t = match t.as_slice() {
        Ok(s) => std::borrow::Cow::Borrowed(s),
        Err(_) => std::borrow::Cow::Owned(t.as_array().iter().copied().collect()),
    };
    if let Some(i) = t.iter().position(|x| !x.is_finite()) {
        return Err(input(py, format!("t[{i}] must be finite, got {}", t[i])));
    }
    Ok(t)
}

fn matrix_rows<'py>(py: Python<'py>, data: &[f64], joints: usize) -> Array<'py> {
    let n = data.len() / joints;
    output(py, data.to_vec(), n, &[n, joints], false)
}

#[pymethods]
impl PyTrajectory {
    /// From knots: times (n,) s from 0, strictly increasing; positions (n, J) rad;
    /// accelerations (n, J) rad/s^2; via: knot indices of the real via-points.
    #[new]
    fn new(
        py: Python<'_>,
        times: Vec<f64>,
        positions: PyReadonlyArrayDyn<'_, f64>,
        accelerations: PyReadonlyArrayDyn<'_, f64>,
        via: Vec<usize>,
    ) -> PyResult<Self> {
        guard(py, || {
            let n = times.len();
            let (positions, joints) = rows_of(py, "positions", &positions, n)?;
            let (accelerations, ja) = rows_of(py, "accelerations", &accelerations, n)?;
            if ja != joints {
                return Err(input(
                    py,
                    format!("accelerations: expected {joints} columns (as positions), got {ja}"),
                ));
            }
            let knots = Knots {
                joints,
                times,
                positions,
                accelerations,
                via,
            };
            Trajectory::new(knots)
                .map(|inner| PyTrajectory { inner })
                .map_err(|e| trajectory_error(py, e))
        })
    }

    /// The paper's class through via_points ((m + 1, 6), rad) with interval lengths h
    /// ((m + 2,), s): the rest-to-rest spline with two virtual knots.
    #[staticmethod]
    fn paper(
        py: Python<'_>,
        via_points: PyReadonlyArrayDyn<'_, f64>,
        h: Vec<f64>,
    ) -> PyResult<Self> {
        guard(py, || {
            let via = via_matrix(py, &via_points, 0)?;
            Spline::new(&via, &h)
                .map(|s| PyTrajectory {
                    inner: Trajectory::from(&s),
                })
                .map_err(|e| to_py(py, cubearm::planner::PlanError::Spline(e).into()))
        })
    }

    /// The trajectory of a spline (paper class).
    #[staticmethod]
    fn from_spline(spline: &PySpline) -> Self {
        PyTrajectory {
            inner: Trajectory::from(&spline.inner),
        }
    }

    /// Number of joints.
    #[getter]
    fn joints(&self) -> usize {
        self.inner.joints()
    }

    /// Knot times, s, (n,).
    #[getter]
    fn knot_times(&self) -> Vec<f64> {
        self.inner.knot_times().to_vec()
    }

    /// Interval lengths, s, (n - 1,).
    #[getter]
    fn intervals(&self) -> Vec<f64> {
        self.inner.intervals().to_vec()
    }

    /// Knot positions, rad, (n, J).
    #[getter]
    fn knot_positions<'py>(&self, py: Python<'py>) -> Array<'py> {
        matrix_rows(py, self.inner.knot_positions(), self.inner.joints())
    }

    /// Knot accelerations, rad/s^2, (n, J).
    #[getter]
    fn knot_accelerations<'py>(&self, py: Python<'py>) -> Array<'py> {
        matrix_rows(py, self.inner.knot_accelerations(), self.inner.joints())
    }

    /// Knot indices of the real via-points.
    #[getter]
    fn via_knots(&self) -> Vec<usize> {
        self.inner.via_knots().to_vec()
    }

    /// Total duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Whether it is the paper's class (two virtual knots, second and second-to-last).
    #[getter]
    fn is_paper_class(&self) -> bool {
        self.inner.is_paper_class()
    }

    /// Integrated squared jerk per joint, rad^2/s^5.
    fn squared_jerk(&self) -> Vec<f64> {
        (0..self.inner.joints())
            .map(|j| self.inner.squared_jerk(j))
            .collect()
    }

    /// Per joint the exact largest |velocity| over the trajectory, rad/s.
    fn peak_speeds(&self) -> Vec<f64> {
        (0..self.inner.joints())
            .map(|j| self.inner.peak_speed(j))
            .collect()
    }

    /// The dense check's sample times at rate_hz: k / rate_hz up to the duration, and the
    /// duration itself, s (bounded like the check).
    fn sample_times(&self, py: Python<'_>, rate_hz: f64) -> PyResult<Vec<f64>> {
        guard(py, || {
            cubearm::trajectory::sample_times(
                "rate_hz",
                rate_hz,
                self.inner.duration(),
                self.inner.joints(),
            )
            .map_err(|e| trajectory_error(py, e))
        })
    }

    /// The same path c times slower (c > 0): times * c, velocities / c, accelerations / c^2.
    fn scaled(&self, py: Python<'_>, c: f64) -> PyResult<Self> {
        guard(py, || {
            self.inner
                .scaled(c)
                .map(|inner| PyTrajectory { inner })
                .map_err(|e| trajectory_error(py, e))
        })
    }

    /// Position, velocity, acceleration and jerk at times t (s, (k,)), each (k, J); at rest
    /// outside [0, duration].
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, Array<'py>)> {
        guard(py, || {
            let nj = self.inner.joints();
            let t = times_of(py, &t, nj)?;
            let n = t.len() * nj;
            let mut out = [(); 4].map(|_| vec![0.0; n]);
            py.detach(|| {
                let [q, qd, qdd, qddd] = &mut out;
                self.inner.sample_into(&t, q, qd, qdd, qddd);
            });
            let [q, qd, qdd, qddd] = out;
            let k = t.len();
            let arr = |v: Vec<f64>| output(py, v, k, &[k, nj], false);
            Ok((arr(q), arr(qd), arr(qdd), arr(qddd)))
        })
    }

    /// The trajectory file (format cubearm-trajectory-2) with the given metadata: robot name;
    /// limits (velocity, acceleration, jerk, position min, position max) SI or None;
    /// current_limit A or None; objective (finite) or None; settings and stats: dicts of JSON values
    /// (None, bool, int, float, str, lists, dicts; non-finite floats become null); environment:
    /// the cell it was checked in (a dict of JSON values) or None.
    #[pyo3(signature = (robot, limits, current_limit, objective, settings, stats, environment = None))]
    #[allow(clippy::too_many_arguments)]
    fn to_json(
        &self,
        py: Python<'_>,
        robot: String,
        limits: Option<JointArrays>,
        current_limit: Option<f64>,
        objective: Option<f64>,
        settings: &Bound<'_, PyDict>,
        stats: &Bound<'_, PyDict>,
        environment: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<String> {
        guard(py, || {
            let limits = limits.map(
                |(velocity, acceleration, jerk, position_min, position_max)| PlannedLimits {
                    velocity,
                    acceleration,
                    jerk,
                    position_min,
                    position_max,
                    current: current_limit,
                },
            );
            if let Some(l) = &limits {
                l.validate(self.inner.joints())
                    .map_err(|m| input(py, format!("limits: {m}")))?;
            }
            if let Some(x) = objective.filter(|x| !x.is_finite()) {
                return Err(input(
                    py,
                    format!("objective must be finite (or None when unknown), got {x}"),
                ));
            }
            let meta = Metadata {
                robot,
                limits,
                objective,
                settings: object_of(py, "settings", settings)?,
                stats: object_of(py, "stats", stats)?,
                environment: environment
                    .map(|e| object_of(py, "environment", e))
                    .transpose()?,
            };
            Ok(self.inner.clone().with_metadata(meta).to_json())
        })
    }

    /// Reads a trajectory file (cubearm-trajectory-2 or -1): (trajectory, metadata dict with
    /// robot, limits (dict or None), objective, settings, stats, environment (dict or None)).
    #[staticmethod]
    fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<(Self, Bound<'py, PyDict>)> {
        guard(py, || {
            let t = Trajectory::from_json(text).map_err(|e| trajectory_error(py, e))?;
            let m = t.metadata();
            let d = PyDict::new(py);
            d.set_item("robot", &m.robot)?;
            match &m.limits {
                None => d.set_item("limits", py.None())?,
                Some(l) => {
                    let ld = PyDict::new(py);
                    ld.set_item("velocity", l.velocity.clone())?;
                    ld.set_item("acceleration", l.acceleration.clone())?;
                    ld.set_item("jerk", l.jerk.clone())?;
                    let pos: Vec<[f64; 2]> = l
                        .position_min
                        .iter()
                        .zip(&l.position_max)
                        .map(|(a, b)| [*a, *b])
                        .collect();
                    ld.set_item("position", pos)?;
                    ld.set_item("current", l.current)?;
                    d.set_item("limits", ld)?;
                }
            }
            d.set_item("objective", m.objective)?;
            d.set_item("settings", py_of(py, &Value::Object(m.settings.clone()))?)?;
            d.set_item("stats", py_of(py, &Value::Object(m.stats.clone()))?)?;
            match &m.environment {
                None => d.set_item("environment", py.None())?,
                Some(e) => d.set_item("environment", py_of(py, &Value::Object(e.clone()))?)?,
            }
            Ok((
                PyTrajectory {
                    inner: t.with_metadata(Metadata::default()),
                },
                d,
            ))
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Trajectory({} joints, {} knots, {} via-points, {} s)",
            self.inner.joints(),
            self.inner.knot_count(),
            self.inner.via_knots().len(),
            self.inner.duration()
        )
    }
}

/// A Python dict as a JSON object (string keys; values as in [`value_of`]).
fn object_of(py: Python<'_>, name: &str, d: &Bound<'_, PyDict>) -> PyResult<Map<String, Value>> {
    match value_of(py, name, d.as_any(), 0)? {
        Value::Object(m) => Ok(m),
        _ => unreachable!("a dict converts to an object"),
    }
}

/// How deep nested lists and dicts may go (a self-containing list would recurse forever).
const MAX_DEPTH: usize = 32;

/// A Python value as JSON: None, bool, int, float (non-finite: null), str, list/tuple, dict with
/// str keys, and anything with `tolist()` (NumPy arrays and scalars); else an InputError naming
/// `path`.
fn value_of(py: Python<'_>, path: &str, v: &Bound<'_, PyAny>, depth: usize) -> PyResult<Value> {
    if depth > MAX_DEPTH {
        return Err(input(
            py,
            format!("{path}: nested more than {MAX_DEPTH} levels deep"),
        ));
    }
    if v.is_none() {
        return Ok(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = v.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(input(
            py,
            format!("{path}: integer {v} does not fit in 64 bits"),
        ));
    }
    if v.is_instance_of::<PyFloat>() {
        let x: f64 = v.extract()?;
        return Ok(serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            out.push(value_of(py, &format!("{path}[{i}]"), &x?, depth + 1)?);
        }
        return Ok(Value::Array(out));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, x) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                input(
                    py,
                    format!(
                        "{path}: keys must be strings, got {}",
                        k.repr().map_or("?".into(), |r| r.to_string())
                    ),
                )
            })?;
            let value = value_of(py, &format!("{path}[{key:?}]"), &x, depth + 1)?;
            m.insert(key, value);
        }
        return Ok(Value::Object(m));
    }
    if v.hasattr("tolist")? {
        return value_of(py, path, &v.call_method0("tolist")?, depth + 1);
    }
    let kind = v.get_type().name().map_or("?".into(), |n| n.to_string());
    Err(input(
        py,
        format!("{path}: a {kind} cannot be stored in a trajectory file"),
    ))
}

/// A JSON value as a Python object.
fn py_of<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(py_of(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, py_of(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// The trajectory must have the robot's joints: "trajectory: expected 7 joints (the robot's),
/// got 6".
pub(crate) fn robot_joints(
    py: Python<'_>,
    robot: &cubearm::model::Model,
    t: &Trajectory,
) -> PyResult<()> {
    let (n, got) = (robot.dof(), t.joints());
    if got != n {
        return Err(input(
            py,
            format!("trajectory: expected {n} joints (the robot's), got {got}"),
        ));
    }
    Ok(())
}

/// Predicted current at times t (s): (Igap + velocity part, total with the torque term), A.
#[pyfunction]
#[pyo3(signature = (robot, trajectory, t, abs_torque = true))]
fn trajectory_current<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    trajectory: &PyTrajectory,
    t: PyReadonlyArrayDyn<'py, f64>,
    abs_torque: bool,
) -> PyResult<(Array<'py>, Array<'py>)> {
    guard(py, || {
        let r = &robot.inner;
        robot_joints(py, r, &trajectory.inner)?;
        let t = times_of(py, &t, trajectory.inner.joints())?;
        let l = planner_limits(py, r, &robot_limits(r), Some(f64::MAX))?;
        let c = py
            .detach(|| currents(&trajectory.inner, &l, r, abs_torque, &t))
            .map_err(|e| trajectory_error(py, e))?;
        let n = t.len();
        Ok((
            output(py, c.velocity_part, n, &[n], false),
            output(py, c.total, n, &[n], false),
        ))
    })
}

fn peak_dict<'py>(py: Python<'py>, p: &cubearm::trajectory::Peak) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("ratio", p.ratio)?;
    d.set_item("t", p.time)?;
    d.set_item("value", p.value)?;
    d.set_item("limit", p.limit)?;
    Ok(d)
}

/// Dense check at rate_hz of every limit: limits (velocity, acceleration, jerk, position min,
/// position max) SI, per joint, with the robot's motor model and dynamics; current_limit A (None:
/// the current is measured but not limited; `max_current` None for a robot without a motor
/// model, which needs one only with a current limit). Returns a dict: per family the ratios per joint
/// (`velocity`, ..., `current`), `peaks` (per family and joint: ratio, t, value, limit),
/// `max_current`, `max_current_time`, `samples`, `rate_hz`, and `worst` (family, joint 1-based
/// or None, ratio, t, value, limit, message).
#[pyfunction]
#[pyo3(signature = (robot, trajectory, limits, current_limit, rate_hz))]
fn trajectory_check<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    trajectory: &PyTrajectory,
    limits: JointArrays,
    current_limit: Option<f64>,
    rate_hz: f64,
) -> PyResult<Bound<'py, PyDict>> {
    guard(py, || {
        let r = &robot.inner;
        robot_joints(py, r, &trajectory.inner)?;
        let l = planner_limits(py, r, &limits, current_limit)?;
        let rep = py
            .detach(|| dense_check(&trajectory.inner, &l, r, rate_hz))
            .map_err(|e| trajectory_error(py, e))?;
        let d = PyDict::new(py);
        let peaks = PyDict::new(py);
        for f in Family::ALL {
            let ps = rep.family(f);
            let ratio = |p: &cubearm::trajectory::Peak| {
                if f == Family::Current && current_limit.is_none() {
                    0.0
                } else {
                    p.ratio
                }
            };
            if f == Family::Current {
                d.set_item(f.name(), ratio(&ps[0]))?;
                peaks.set_item(f.name(), peak_dict(py, &ps[0])?)?;
            } else {
                d.set_item(f.name(), ps.iter().map(ratio).collect::<Vec<_>>())?;
                let list = PyList::empty(py);
                for p in ps {
                    list.append(peak_dict(py, p)?)?;
                }
                peaks.set_item(f.name(), list)?;
            }
        }
        d.set_item("peaks", peaks)?;
        // a robot without a motor model has no current to report (its coefficients are zero)
        if r.has_motor_model() {
            d.set_item("max_current", rep.current.value)?;
            d.set_item("max_current_time", rep.current.time)?;
        } else {
            d.set_item("max_current", py.None())?;
            d.set_item("max_current_time", py.None())?;
        }
        d.set_item("samples", rep.samples)?;
        d.set_item("rate_hz", rep.rate_hz)?;
        // without a current limit the current cannot be the worst violation
        let worst: Violation = rep
            .entries()
            .filter(|e| current_limit.is_some() || e.family != Family::Current)
            .reduce(|a, b| if b.peak.ratio > a.peak.ratio { b } else { a })
            .expect("at least one joint");
        let w = peak_dict(py, &worst.peak)?;
        w.set_item("family", worst.family.name())?;
        w.set_item("joint", worst.joint.map(|j| j + 1))?;
        w.set_item("message", worst.to_string())?;
        d.set_item("worst", w)?;
        Ok(d)
    })
}

/// The paper's t*_i of every interval of a paper-class trajectory: (t* s, kind, velocity sum A).
#[pyfunction]
fn trajectory_t_star(
    py: Python<'_>,
    robot: &PyRobot,
    trajectory: &PyTrajectory,
) -> PyResult<Vec<(f64, String, f64)>> {
    guard(py, || {
        let t = &trajectory.inner;
        robot_joints(py, &robot.inner, t)?;
        if !t.is_paper_class() {
            return Err(input(
                py,
                "t_star: the paper's t* candidates are defined for the paper's class (two virtual knots) only".into(),
            ));
        }
        let nj = t.joints();
        let via = DMatrix::from_fn(t.via_knots().len(), nj, |p, j| {
            t.knot_position(t.via_knots()[p])[j]
        });
        let spline = Spline::new(&via, t.intervals())
            .map_err(|e| to_py(py, cubearm::planner::PlanError::Spline(e).into()))?;
        let r = &robot.inner;
        let l = planner_limits(py, r, &robot_limits(r), Some(f64::MAX))?;
        Ok((0..spline.interval_count())
            .map(|i| {
                let c = t_star(&spline, &l, i);
                (c.t, crate::planner::kind_name(c.kind), c.velocity_sum)
            })
            .collect())
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(trajectory_current, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_check, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_t_star, m)?)?;
    Ok(())
}
