//! The planning problem handed to SciPy: objective, constraints and their gradients w.r.t. h.

use crate::arrays::output;
use crate::errors::{guard, input, to_py};
use crate::model::PyRobot;
use crate::spline::{via_matrix, PySpline};
use crate::trajectory::PyTrajectory;
use cubearm::planner::{
    plan_with, t_star, CandidateKind, CurrentMode, JointLimits, Limits, Method, Options,
    PlanOptions, Problem, VelocityRows, Weights,
};
use cubearm::spline::KnotLayout;
use cubearm::trajectory::Trajectory;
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

/// The current mode from its name: "candidates" (the paper's t*), "dense" (max over `samples`
/// points per interval), "exact" (refined maxima over 3 windows of `samples` points).
fn current_mode(py: Python<'_>, name: &str, samples: usize) -> PyResult<CurrentMode> {
    match name {
        "candidates" => Ok(CurrentMode::Candidates),
        "dense" => Ok(CurrentMode::Dense { samples }),
        "exact" => Ok(CurrentMode::Exact {
            windows: 3,
            samples,
        }),
        other => Err(input(
            py,
            format!("current_mode must be 'exact', 'candidates' or 'dense', got {other:?}"),
        )),
    }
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
    /// current_mode "exact" | "candidates" | "dense"; dense_samples per interval (per window
    /// for "exact"); abs_torque; inserted: knots per segment (None: the paper's class; then the
    /// variables are h and the free knot positions, joint-major).
    #[new]
    #[pyo3(signature = (robot, via_points, limits_si, current_limit, kt, kj, current_mode, dense_samples, abs_torque, inserted = None))]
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
        inserted: Option<Vec<usize>>,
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
            let named = self::current_mode(py, current_mode, dense_samples)?;
            let mode = if current_limit.is_some() {
                named
            } else {
                CurrentMode::Off
            };
            let lim = limits(py, &robot.inner, &limits_si, current_limit)?;
            // the rich class's rows as planner::plan writes them (velocity hull rows)
            let options = Options {
                abs_torque,
                current: mode,
                velocity: if inserted.is_some() {
                    VelocityRows::Hull
                } else {
                    VelocityRows::Interval
                },
            };
            let weights = Weights { k_t: kt, k_j: kj };
            let layout = match inserted {
                Some(ins) => KnotLayout::new(ins)
                    .map_err(|e| to_py(py, cubearm::planner::PlanError::Spline(e).into()))?,
                None => KnotLayout::paper(via.nrows() - 1),
            };
            Problem::with_layout(&via, layout, lim, weights, options, robot.inner.clone())
                .map(|inner| PyPlanProblem { inner })
                .map_err(|e| to_py(py, e.into()))
        })
    }

    /// Number of variables: m + 2 intervals in the paper's class; intervals plus 6 x free
    /// knots with inserted knots.
    #[getter]
    fn n_vars(&self, py: Python<'_>) -> PyResult<usize> {
        guard(py, || Ok(self.inner.n_vars()))
    }

    /// Number of interval lengths (the first variables).
    #[getter]
    fn n_intervals(&self, py: Python<'_>) -> PyResult<usize> {
        guard(py, || Ok(self.inner.n_intervals()))
    }

    /// The name of constraint row `row` (e.g. "jerk limit of joint 2 between via-points 1
    /// and 2"), for the last evaluated point.
    fn row_name(&self, py: Python<'_>, row: usize) -> PyResult<String> {
        guard(py, || {
            if row >= self.inner.layout().len() {
                return Err(input(
                    py,
                    format!("row must be < {}, got {row}", self.inner.layout().len()),
                ));
            }
            Ok(cubearm::planner::row_name(&self.inner, row))
        })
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

    /// Objective, gradient (n_vars,), constraints g >= 0 (rows,), Jacobian (rows, n_vars) at
    /// x = [h (s), free knot positions (rad)] (the paper's class: h only, m + 2).
    #[allow(clippy::type_complexity)]
    fn evaluate<'py>(
        &mut self,
        py: Python<'py>,
        x: Vec<f64>,
    ) -> PyResult<(
        f64,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
    )> {
        guard(py, || {
            let n = self.inner.n_vars();
            let e = self.inner.evaluate(&x).map_err(|e| to_py(py, e.into()))?;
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

/// The whole plan in Rust (`cubearm::planner::plan_with`): returns (trajectory, objective,
/// stats); the trajectory has the spline's knots (inserted ones included) and its via knots.
/// `method` "knots" (with `knots` per segment) or "paper"; `h0` starts the paper stage.
#[pyfunction]
#[pyo3(signature = (robot, via_points, limits_si, current_limit, kt, kj, method, knots, current_mode, samples, abs_torque, h0, max_iter, check_rate_hz))]
#[allow(clippy::too_many_arguments)]
fn plan<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    via_points: PyReadonlyArrayDyn<'_, f64>,
    limits_si: JointArrays,
    current_limit: Option<f64>,
    kt: f64,
    kj: f64,
    method: &str,
    knots: usize,
    current_mode: &str,
    samples: usize,
    abs_torque: bool,
    h0: Option<Vec<f64>>,
    max_iter: usize,
    check_rate_hz: f64,
) -> PyResult<(PyTrajectory, f64, Bound<'py, PyDict>)> {
    guard(py, || {
        let via = via_matrix(py, &via_points, robot.inner.dof())?;
        let lim = limits(py, &robot.inner, &limits_si, current_limit)?;
        let method = match method {
            "paper" => Method::Paper,
            "knots" => Method::Knots { per_segment: knots },
            other => {
                return Err(input(
                    py,
                    format!("method must be 'knots' or 'paper', got {other:?}"),
                ))
            }
        };
        let mut opts = PlanOptions {
            weights: Weights { k_t: kt, k_j: kj },
            current_limit,
            limits: Some(lim.joints().to_vec()),
            method,
            current_mode: self::current_mode(py, current_mode, samples)?,
            abs_torque,
            h0,
            check_rate_hz,
            ..Default::default()
        };
        opts.sqp.max_iter = max_iter;
        let r = robot.inner.clone();
        let p = py
            .detach(|| plan_with(r.clone(), cubearm::planner::robot_limits(&r), &via, &opts))
            .map_err(|e| to_py(py, e.into()))?;
        let st = &p.stats;
        let d = PyDict::new(py);
        let status = |s: Option<cubearm::planner::sqp::SqpStatus>| s.map(|s| s.describe());
        d.set_item("iterations", st.iterations[0] + st.iterations[1])?;
        d.set_item("iterations_paper", st.iterations[0])?;
        d.set_item("iterations_knots", st.iterations[1])?;
        d.set_item("evaluations", st.evaluations[0] + st.evaluations[1])?;
        d.set_item("message", status(st.status[0]))?;
        d.set_item("message_knots", status(st.status[1]))?;
        d.set_item("paper_objective", st.paper_objective)?;
        d.set_item("objective_before_repair", st.objective_before_repair)?;
        d.set_item("repair_scale", st.repair_scale)?;
        d.set_item("wall_time_s", st.wall_time_s)?;
        d.set_item("solve_time_s", st.solve_time_s)?;
        d.set_item("check_time_s", st.check_time_s)?;
        d.set_item("check_ratio", st.check_ratio)?;
        let inner = Trajectory::from(&p.spline);
        Ok((PyTrajectory { inner }, p.objective, d))
    })
}

/// The variables `[h, free]` of `knots` inserted knots per segment that reproduce `spline` (of
/// the paper's class) exactly, and the layout: (inserted per segment, x0).
#[pyfunction]
fn spline_refine(
    py: Python<'_>,
    spline: &PySpline,
    knots: usize,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    guard(py, || {
        let s = &spline.inner;
        if !s.layout().is_paper() {
            return Err(input(
                py,
                "spline_refine: the spline must be of the paper's class".into(),
            ));
        }
        let m = s.layout().segments();
        let k = if m == 1 { knots.max(2) } else { knots.max(1) };
        let layout = KnotLayout::uniform(m, k)
            .map_err(|e| to_py(py, cubearm::planner::PlanError::Spline(e).into()))?;
        Ok((
            layout.inserted().to_vec(),
            cubearm::planner::refine(s, &layout),
        ))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlanProblem>()?;
    m.add_function(wrap_pyfunction!(spline_refine, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(spline_t_star, m)?)?;
    Ok(())
}
