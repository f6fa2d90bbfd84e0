//! Tracking control: gain design and closed-loop runs over the simulated plants.

use crate::arrays::{joint_slice, joint_vector, output, same_rows};
use crate::errors::{guard, input, to_py};
use crate::model::PyRobot;
use crate::trajectory::{robot_joints, PyTrajectory};
use cubearm::control::{design_gains as core_design, run, RunOptions, Saturation};
use cubearm::plant::{
    module_current, BusTiming, IdealPlant, Plant, PowerCubeConfig, PowerCubePlant,
};
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The most control cycles one simulated run records (about 0.3 GB of signals; 4.5 h at 16.4 ms).
const MAX_CYCLES: f64 = 1e6;

/// Reads one signal of a joint's samples.
type Field = fn(&cubearm::control::JointSamples) -> &Vec<f64>;

/// Discrete pole placement for the sampled double integrator: period T (s), continuous poles
/// (1/s) -> (kd [k1, k2], discrete poles [z1, z2]).
#[pyfunction]
fn design_gains(py: Python<'_>, period: f64, poles: [f64; 2]) -> PyResult<([f64; 2], [f64; 2])> {
    guard(py, || {
        let g = core_design(period, poles).map_err(|e| to_py(py, e))?;
        Ok((g.kd, g.poles_discrete))
    })
}

/// Runs the discrete controller against a simulated plant ("ideal" or "powercube") tracking the
/// trajectory, for t_end s; returns the time-stamped signals as arrays (rows = cycles, cols = joints).
/// `current_error` (mean A, amplitude A) is the simulated model error of the measured current
/// (None: the paper's, [`PowerCubeConfig::paper`]).
#[pyfunction]
#[pyo3(signature = (robot, trajectory, plant, t_end, period, poles, initial_offset, seed, saturation, adapt_period, clean, current_error = None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    trajectory: &PyTrajectory,
    plant: &str,
    t_end: f64,
    period: f64,
    poles: [f64; 2],
    initial_offset: Vec<f64>,
    seed: u64,
    saturation: bool,
    adapt_period: bool,
    clean: bool,
    current_error: Option<(f64, f64)>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(py, || {
        let dof = robot.inner.dof();
        joint_vector(py, "initial_offset", &initial_offset, dof)?;
        // bounded work and memory: the ranges of cubearm._bounds (DURATION_S, PERIOD_S) and at
        // most MAX_CYCLES recorded cycles
        if !(t_end.is_finite() && (0.0..=86_400.0).contains(&t_end)) {
            return Err(input(
                py,
                format!("t_end must be a finite number in [0, 86400] s, got {t_end}"),
            ));
        }
        if !(period.is_finite() && (1e-4..=1.0).contains(&period)) {
            return Err(input(
                py,
                format!("period must be a finite number in [0.0001, 1] s, got {period}"),
            ));
        }
        if t_end / period.min(cubearm::plant::PAPER_PERIOD) > MAX_CYCLES {
            return Err(input(
                py,
                format!("t_end = {t_end} s at a period of {period} s is more than {MAX_CYCLES:.0e} cycles"),
            ));
        }
        if let Some((mean, amplitude)) = current_error {
            if !(mean.is_finite() && amplitude.is_finite() && amplitude >= 0.0) {
                return Err(input(
                    py,
                    format!("current_error: expected a finite mean and amplitude >= 0 A, got ({mean}, {amplitude})"),
                ));
            }
        }
        let r = &robot.inner;
        let gains = core_design(period, poles).map_err(|e| to_py(py, e))?;
        let s = &trajectory.inner;
        robot_joints(py, r, s)?;
        let reference = |t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]| {
            s.position_at(t, q);
            s.velocity_at(t, qd);
            s.acceleration_at(t, qdd);
        };
        let options = RunOptions {
            place: true,
            initial_offset,
            saturation: saturation.then(|| Saturation::from_robot(r)),
            // the predicted current needs the motor model; without one there is none
            robot: r.has_motor_model().then_some(r),
            adapt_to_measured_period: adapt_period,
        };
        // "clean": exact slots at the design period (the discrete design is then exact); else the
        // paper's bus (16.4 ms, jitter, command latency)
        let timing = if clean {
            BusTiming::exact(period, dof)
        } else {
            BusTiming::paper()
        };
        let result = py.detach(|| -> cubearm::Result<_> {
            let mut p: Box<dyn Plant> = match plant {
                "ideal" => Box::new(IdealPlant::new(dof, timing, seed)?),
                "powercube" => {
                    let mut c = if clean {
                        PowerCubeConfig::clean(r)
                    } else {
                        PowerCubeConfig::paper(r, seed)
                    };
                    if clean {
                        c.bus = timing;
                    }
                    if let Some((mean, amplitude)) = current_error {
                        c.current_error_mean = mean;
                        c.current_error_amplitude = amplitude;
                    }
                    Box::new(PowerCubePlant::new(r, c)?)
                }
                other => {
                    return Err(cubearm::Error::Input(format!(
                        "plant must be 'ideal' or 'powercube', got {other:?}"
                    )))
                }
            };
            run(p.as_mut(), &reference, gains, t_end, &options)
        });
        let run = result.map_err(|e| to_py(py, e))?;
        let n = run.joints.iter().map(|j| j.t.len()).min().unwrap_or(0);
        let d = PyDict::new(py);
        let j = &run.joints;
        let fields: [(&str, Field); 7] = [
            ("t", |s| &s.t),
            ("q_ref", |s| &s.q_ref),
            ("qd_ref", |s| &s.qd_ref),
            ("qdd_ref", |s| &s.qdd_ref),
            ("q", |s| &s.q),
            ("qd", |s| &s.qd),
            ("u", |s| &s.u),
        ];
        for (name, get) in fields {
            let rows: Vec<Vec<f64>> = (0..n)
                .map(|k| (0..dof).map(|i| get(&j[i])[k]).collect())
                .collect();
            d.set_item(name, PyArray2::from_vec2(py, &rows)?)?;
        }
        d.set_item("current_t", PyArray1::from_vec(py, run.current_t))?;
        d.set_item(
            "current_measured",
            PyArray1::from_vec(py, run.current_measured),
        )?;
        d.set_item(
            "current_predicted",
            PyArray1::from_vec(py, run.current_predicted),
        )?;
        d.set_item("kd", run.gains.kd)?;
        d.set_item("poles_discrete", run.gains.poles_discrete)?;
        d.set_item("period", run.gains.period)?;
        Ok(d)
    })
}

/// Each module's motor current (A) by the paper's model (`igap + kb G |qd| + km |tau| / G`) at
/// joint velocities `qd` (rad/s) and joint torques `tau` (N m), each (dof,) or (n, dof): the one
/// formula, used by the simulated CAN modules and the pre-motion check. `igap` (A), `kb`
/// (s A / rad) and `km` (A / N m), motor side, (dof,) each, replace the robot file's values.
/// Needs the robot's motor model (a ModelError names the joint without one).
#[pyfunction]
#[pyo3(signature = (robot, qd, tau, igap = None, kb = None, km = None))]
fn motor_currents<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    qd: PyReadonlyArrayDyn<'py, f64>,
    tau: PyReadonlyArrayDyn<'py, f64>,
    igap: Option<Vec<f64>>,
    kb: Option<Vec<f64>>,
    km: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(py, || {
        let dof = robot.inner.dof();
        let v = joint_slice(py, "qd", &qd, dof)?;
        let t = joint_slice(py, "tau", &tau, dof)?;
        same_rows(py, &["qd", "tau"], &[&v, &t])?;
        let mut act: Vec<_> = robot
            .inner
            .motors()
            .map_err(|e| to_py(py, e))?
            .into_iter()
            .cloned()
            .collect();
        for (name, values) in [("igap", igap), ("kb", kb), ("km", km)] {
            let Some(values) = values else { continue };
            joint_vector(py, name, &values, dof)?;
            for (j, &x) in values.iter().enumerate() {
                if !(x.is_finite() && x >= 0.0) {
                    return Err(input(
                        py,
                        format!("{name}[{j}] must be finite and >= 0, got {x}"),
                    ));
                }
                let a = &mut act[j];
                *match name {
                    "igap" => &mut a.igap,
                    "kb" => &mut a.kb,
                    _ => &mut a.km,
                } = x;
            }
        }
        let n = v.len();
        let out: Vec<f64> = (0..n)
            .flat_map(|i| {
                let (act, vr, tr) = (&act, v.row(i), t.row(i));
                (0..dof).map(move |j| module_current(&act[j], vr[j], tr[j]))
            })
            .collect();
        Ok(output(py, out, n, &[dof], v.batched))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(design_gains, m)?)?;
    m.add_function(wrap_pyfunction!(motor_currents, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_class::<PyPowerCubeArm>()?;
    Ok(())
}

/// The simulated PowerCube arm driven module by module with extended ramp commands or motor
/// currents (the physics behind the simulated CAN modules).
#[pyclass(name = "PowerCubeArm", module = "cubearm._native")]
pub struct PyPowerCubeArm {
    plant: PowerCubePlant,
}

#[pymethods]
impl PyPowerCubeArm {
    /// The arm at rest at q (rad, (dof,)); `seed` seeds the plant's randomness, `clean` drops
    /// the quantisation, thresholds and current error. Needs the robot's motor model. `igap`
    /// (A), `kb` (s A / rad) and `km` (A / N m), motor side, (dof,) each, replace the robot
    /// file's values in the simulated modules (their "true" parameters).
    #[new]
    #[pyo3(signature = (robot, q, seed = 0, clean = false, igap = None, kb = None, km = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: &PyRobot,
        q: Vec<f64>,
        seed: u64,
        clean: bool,
        igap: Option<Vec<f64>>,
        kb: Option<Vec<f64>>,
        km: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        guard(py, || {
            let r = &robot.inner;
            let dof = r.dof();
            joint_vector(py, "q", &q, dof)?;
            let c = if clean {
                PowerCubeConfig::clean(r)
            } else {
                PowerCubeConfig::paper(r, seed)
            };
            let mut plant = PowerCubePlant::new(r, c).map_err(|e| to_py(py, e))?;
            for (name, values) in [("igap", igap), ("kb", kb), ("km", km)] {
                let Some(values) = values else { continue };
                joint_vector(py, name, &values, dof)?;
                for (j, &x) in values.iter().enumerate() {
                    let mut m = plant.motors()[j].clone();
                    *match name {
                        "igap" => &mut m.igap,
                        "kb" => &mut m.kb,
                        _ => &mut m.km,
                    } = x;
                    plant.set_motor(j, m).map_err(|e| to_py(py, e))?;
                }
            }
            plant.place(&q).map_err(|e| to_py(py, e))?;
            Ok(PyPowerCubeArm { plant })
        })
    }

    /// Module `joint` (0-based) goes into current mode at `current` (A, signed, capped at the
    /// module's maximum) until its next ramp command.
    fn command_current(&mut self, py: Python<'_>, joint: usize, current: f64) -> PyResult<()> {
        guard(py, || {
            self.plant
                .command_current(joint, current)
                .map_err(|e| to_py(py, e))
        })
    }

    /// True while the modules are in the arm, False on the bench (see `set_loaded`).
    #[getter]
    fn loaded(&self, py: Python<'_>) -> PyResult<bool> {
        guard(py, || Ok(self.plant.loaded()))
    }

    /// Mounts the modules in the arm (True) or puts them on the bench (False: no joint torque,
    /// the paper's unloaded test), at rest where they are, every module in position mode.
    fn set_loaded(&mut self, py: Python<'_>, loaded: bool) -> PyResult<()> {
        guard(py, || {
            self.plant.set_loaded(loaded);
            Ok(())
        })
    }

    /// Puts the arm at rest at q (rad, (dof,)) and its clock at 0 s.
    fn reset(&mut self, py: Python<'_>, q: Vec<f64>) -> PyResult<()> {
        guard(py, || {
            joint_vector(py, "q", &q, self.plant.dof())?;
            self.plant.place(&q).map_err(|e| to_py(py, e))
        })
    }

    /// Module `joint` (0-based) takes the ramp (target rad, velocity rad/s, acceleration rad/s^2).
    fn command_ramp(
        &mut self,
        py: Python<'_>,
        joint: usize,
        target: f64,
        velocity: f64,
        acceleration: f64,
    ) -> PyResult<()> {
        guard(py, || {
            let c = cubearm::plant::RampCommand {
                target,
                velocity,
                acceleration,
            };
            self.plant.command_ramp(joint, c).map_err(|e| to_py(py, e))
        })
    }

    /// Advances to t (s): (q rad, qd rad/s, per-joint motor currents A: the paper's model, or
    /// the commanded current of a module in current mode).
    #[allow(clippy::type_complexity)]
    fn advance(&mut self, py: Python<'_>, t: f64) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        guard(py, || {
            // 1 ms steps: bound the work of one call as cubearm._bounds.DURATION_S bounds a run
            if !(t.is_finite() && (0.0..=86_400.0).contains(&t)) {
                return Err(input(
                    py,
                    format!("t must be a finite time in [0, 86400] s, got {t}"),
                ));
            }
            let (q, qd) = self.plant.advance(t).map_err(|e| to_py(py, e))?;
            let tau = self.plant.torque();
            let i = (0..q.len())
                .map(|j| self.plant.module_current(j, qd[j], tau[j]))
                .collect();
            Ok((q, qd, i))
        })
    }

    /// The set-points of the modules' ramp generators: (positions rad, velocities rad/s). A
    /// module's MOTION and RAMP_END state bits follow its set-point, not the servo's residual.
    fn set_points(&self, py: Python<'_>) -> PyResult<(Vec<f64>, Vec<f64>)> {
        guard(py, || Ok(self.plant.set_points().into_iter().unzip()))
    }

    /// The plant's time, s.
    #[getter]
    fn time(&self, py: Python<'_>) -> PyResult<f64> {
        guard(py, || Ok(self.plant.time()))
    }
}
