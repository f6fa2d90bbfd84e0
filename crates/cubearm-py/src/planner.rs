//! The planning problem handed to SciPy: objective, constraints and their gradients w.r.t. h.

use crate::arrays::output;
use crate::errors::{guard, input, to_py};
use crate::model::PyRobot;
use crate::spline::{via_matrix, PySpline};
use cubearm::planner::{
    t_star, CandidateKind, CurrentMode, JointLimits, Limits, Options, Problem, Weights,
};
use cubearm::Robot;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Per-joint limits (SI): velocity, acceleration, jerk, position min and max, each (dof,).
pub(crate) type JointArrays = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// The planner's (and the dense check's) limits of `robot` from the per-joint arrays `l` and
/// the current limit `current` (A). With `current` the motor model of every joint is needed
/// (an error names the first joint without one). Without, the limit is `f64::MAX` (the current
/// is measured, never over it) and the coefficients are the robot's motor model, or zero for a
/// robot without one (the current is then 0 A).
pub(crate) fn limits(
    py: Python<'_>,
    robot: &Robot,
    l: &JointArrays,
    current: Option<f64>,
) -> PyResult<Limits> {
    let n = robot.dof();
    for (name, v) in [
        ("velocity limits", &l.0),
        ("acceleration limits", &l.1),
        ("jerk limits", &l.2),
        ("position minima", &l.3),
        ("position maxima", &l.4),
    ] {
        if v.len() != n {
            return Err(input(
                py,
                format!("{name}: expected shape ({n},), got ({},)", v.len()),
            ));
        }
    }
    let joints = (0..n)
        .map(|j| {
            let (i_gap, kb, km, gear) = if current.is_none() && !robot.has_motor_model() {
                (0.0, 0.0, 0.0, 1.0)
            } else {
                let m = robot.motor(j)?;
                (m.igap, m.kb, m.km, m.gear_ratio)
            };
            Ok(JointLimits {
                velocity: l.0[j],
                acceleration: l.1[j],
                jerk: l.2[j],
                position_min: l.3[j],
                position_max: l.4[j],
                i_gap,
                kb,
                km,
                gear,
            })
        })
        .collect::<cubearm::Result<Vec<_>>>()
        .map_err(|e| to_py(py, e))?;
    Limits::new(joints, current.unwrap_or(f64::MAX)).map_err(|e| to_py(py, e.into()))
}

pub(crate) fn kind_name(k: CandidateKind) -> String {
    match k {
        CandidateKind::Start => "start".into(),
        CandidateKind::End => "end".into(),
        CandidateKind::VelocityZero { joint } => format!("velocity_zero:{}", joint + 1),
        CandidateKind::WeightedZero => "weighted_zero".into(),
        CandidateKind::Sample => "sample".into(),
    }
}

/// The NLP for fixed via-points (wrapped by `cubearm.plan`).
#[pyclass(name = "PlanProblem", module = "cubearm._native")]
pub struct PyPlanProblem {
    inner: Problem<Robot>,
}

#[pymethods]
impl PyPlanProblem {
    /// Args: robot; via_points (m + 1, dof) rad; limits (velocity, acceleration, jerk, position
    /// min, position max), each (dof,), SI; current_limit A (None: no current rows); kt, kj;
    /// current_mode "candidates" | "dense"; dense_samples per interval; abs_torque.
    #[new]
    #[pyo3(signature = (robot, via_points, limits_si, current_limit, kt, kj, current_mode, dense_samples, abs_torque))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: &PyRobot,
        via_points: PyReadonlyArrayDyn<'_, f64>,
        limits_si: JointArrays,
        current_limit: Option<f64>,
        kt: f64,
        kj: f64,
        current_mode: &str,
        dense_samples: usize,
        abs_torque: bool,
    ) -> PyResult<Self> {
        guard(py, || {
            let via = via_matrix(py, &via_points, robot.inner.dof())?;
            // the work per evaluation grows with it: the same range as cubearm._bounds.DENSE_SAMPLES
            if !(2..=1000).contains(&dense_samples) {
                return Err(input(
                    py,
                    format!("dense_samples must be in 2..1000 samples per interval, got {dense_samples}"),
                ));
            }
            let mode = match (current_limit, current_mode) {
                (None, _) => CurrentMode::Off,
                (Some(_), "candidates") => CurrentMode::Candidates,
                (Some(_), "dense") => CurrentMode::Dense {
                    samples: dense_samples,
                },
                (Some(_), other) => {
                    return Err(input(
                        py,
                        format!("current_mode must be 'candidates' or 'dense', got {other:?}"),
                    ))
                }
            };
            let lim = limits(py, &robot.inner, &limits_si, current_limit)?;
            let options = Options {
                abs_torque,
                current: mode,
            };
            let weights = Weights { k_t: kt, k_j: kj };
            Problem::new(&via, lim, weights, options, robot.inner.clone())
                .map(|inner| PyPlanProblem { inner })
                .map_err(|e| to_py(py, e.into()))
        })
    }

    /// Number of variables (intervals), m + 2.
    #[getter]
    fn n_vars(&self, py: Python<'_>) -> PyResult<usize> {
        guard(py, || Ok(self.inner.n_vars()))
    }

    /// Row ranges of the constraint families: {family: (start, stop)}; rows of the kinematic
    /// families are joint-major (joint j, interval i) -> j * intervals + i (position: two rows,
    /// min then max, per joint and interval).
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let l = self.inner.layout();
            let d = PyDict::new(py);
            for (k, r) in [
                ("velocity", &l.velocity),
                ("acceleration", &l.acceleration),
                ("jerk", &l.jerk),
                ("position", &l.position),
                ("current", &l.current),
            ] {
                d.set_item(k, (r.start, r.end))?;
            }
            Ok(d)
        })
    }

    /// Objective, gradient (m + 2,), constraints g >= 0 (rows,), Jacobian (rows, m + 2) at h (s).
    #[allow(clippy::type_complexity)]
    fn evaluate<'py>(
        &mut self,
        py: Python<'py>,
        h: Vec<f64>,
    ) -> PyResult<(
        f64,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
    )> {
        guard(py, || {
            let n = self.inner.n_vars();
            let e = self.inner.evaluate(&h).map_err(|e| to_py(py, e.into()))?;
            let rows = e.constraints.len();
            Ok((
                e.objective,
                output(py, e.gradient.clone(), n, &[n], false),
                output(py, e.constraints.clone(), rows, &[rows], false),
                output(py, e.jacobian.clone(), rows, &[rows, n], false),
            ))
        })
    }

    /// After `evaluate`: per interval (t* s, kind, current at t* A) of the current rows.
    fn t_star(&self, py: Python<'_>) -> PyResult<Vec<(f64, String, f64)>> {
        guard(py, || {
            Ok({
                let sc = self.inner.current_scratch();
                sc.t_star()
                    .iter()
                    .zip(sc.currents())
                    .map(|(c, i)| (c.t, kind_name(c.kind), *i))
                    .collect()
            })
        })
    }

    /// The spline at the last evaluated h.
    fn spline(&self, py: Python<'_>) -> PyResult<PySpline> {
        guard(py, || {
            Ok({
                PySpline {
                    inner: self.inner.spline().clone(),
                }
            })
        })
    }
}

/// The paper's t*_i of every interval: (t* s, kind, velocity sum A) (no torque needed).
#[pyfunction]
fn spline_t_star(
    py: Python<'_>,
    robot: &PyRobot,
    spline: &PySpline,
) -> PyResult<Vec<(f64, String, f64)>> {
    guard(py, || {
        let l = limits(py, &robot.inner, &robot_limits(&robot.inner), Some(1.0))?;
        Ok((0..spline.inner.interval_count())
            .map(|i| {
                let c = t_star(&spline.inner, &l, i);
                (c.t, kind_name(c.kind), c.velocity_sum)
            })
            .collect())
    })
}

/// The robot file's limits as [`JointArrays`].
pub(crate) fn robot_limits(r: &Robot) -> JointArrays {
    let f = |g: &dyn Fn(&cubearm::model::JointLimits) -> f64| {
        r.joints.iter().map(|j| g(&j.limits)).collect()
    };
    (
        f(&|l| l.velocity),
        f(&|l| l.acceleration),
        f(&|l| l.jerk),
        f(&|l| l.q_min),
        f(&|l| l.q_max),
    )
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlanProblem>()?;
    m.add_function(wrap_pyfunction!(spline_t_star, m)?)?;
    Ok(())
}
