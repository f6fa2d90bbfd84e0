//! The native `Robot`: a frozen wrapper of the core's `cubearm::Robot` (a model with its IK
//! solver and dynamics constants).

use crate::errors::{guard, input, to_py};
use cubearm::model::{builtin_names, builtin_toml, Inertial, Obb};
use cubearm::Robot;
use nalgebra::{Matrix3, Vector3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The native robot (wrapped by `cubearm.Robot`).
#[pyclass(name = "Robot", module = "cubearm._native", frozen)]
pub struct PyRobot {
    pub inner: Robot,
}

fn vec3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn mat3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

fn mat4(f: &cubearm::Frame) -> [[f64; 4]; 4] {
    let m = f.to_matrix();
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

fn inertial_dict<'py>(py: Python<'py>, b: &Inertial) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mass", b.mass)?;
    d.set_item("com", vec3(&b.com))?;
    d.set_item("inertia", mat3(&b.inertia))?;
    Ok(d)
}

fn boxes_list<'py>(py: Python<'py>, boxes: &[Obb]) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for b in boxes {
        let d = PyDict::new(py);
        d.set_item("center", vec3(&b.center))?;
        d.set_item("rotation", mat3(&b.rotation))?;
        d.set_item("size", vec3(&b.size))?;
        l.append(d)?;
    }
    Ok(l)
}

#[pymethods]
impl PyRobot {
    /// A built-in robot by name.
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<Self> {
        guard(py, || {
            Robot::builtin(name)
                .map(|inner| PyRobot { inner })
                .map_err(|e| to_py(py, e))
        })
    }

    /// A robot from the text of a robot file; `origin` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>"))]
    fn from_toml(py: Python<'_>, text: &str, origin: &str) -> PyResult<Self> {
        guard(py, || {
            Robot::from_toml(text, origin)
                .map(|inner| PyRobot { inner })
                .map_err(|e| to_py(py, e))
        })
    }

    /// A copy with a payload fixed to the flange: mass (kg), com (m, flange frame), inertia
    /// about the com (kg m^2, 3x3).
    fn with_payload(
        &self,
        py: Python<'_>,
        mass: f64,
        com: [f64; 3],
        inertia: [[f64; 3]; 3],
    ) -> PyResult<Self> {
        guard(py, || {
            let all: Vec<f64> = std::iter::once(mass)
                .chain(com)
                .chain(inertia.iter().flatten().copied())
                .collect();
            if all.iter().any(|v| !v.is_finite()) {
                return Err(input(
                    py,
                    "payload: mass, com and inertia must be finite".into(),
                ));
            }
            let m = Matrix3::from_fn(|i, j| inertia[i][j]);
            if (m - m.transpose()).amax() > 1e-12 * m.amax().max(1.0) {
                return Err(input(py, "payload: inertia must be symmetric".into()));
            }
            let p = Inertial {
                mass,
                com: Vector3::from(com),
                inertia: m,
            };
            self.inner
                .with_payload(p)
                .map(|inner| PyRobot { inner })
                .map_err(|e| to_py(py, e))
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// The IK class the solver recognised: `opw`, `three_parallel` or `numerical`.
    #[getter]
    fn ik_class(&self) -> &'static str {
        self.inner.ik_solver().name()
    }

    /// Whether every joint has a motor model.
    #[getter]
    fn has_motor_model(&self) -> bool {
        self.inner.has_motor_model()
    }

    /// Everything in the robot, SI units, as plain Python data.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let r = &self.inner;
            let d = PyDict::new(py);
            d.set_item("name", &r.name)?;
            d.set_item("description", &r.description)?;
            d.set_item("dof", r.dof())?;
            d.set_item("gravity", vec3(&r.gravity))?;
            d.set_item("base", mat4(&r.base))?;
            d.set_item("tool", mat4(&r.tool))?;
            d.set_item("ik_class", r.ik_solver().name())?;
            if let cubearm::ik::IkSolver::Unsupported(why) = r.ik_solver() {
                d.set_item("ik_unsupported", why)?;
            }
            if let cubearm::ik::IkSolver::Numerical(_) = r.ik_solver() {
                // why no closed form applies, naming the joint (users ask why IK is iterative)
                d.set_item(
                    "ik_no_closed_form",
                    cubearm::ik::IkSolver::why_not_closed_form(r),
                )?;
            }
            let joints = PyList::empty(py);
            for j in &r.joints {
                let jd = PyDict::new(py);
                jd.set_item("name", &j.name)?;
                jd.set_item("kind", j.kind.name())?;
                jd.set_item("continuous", j.limits.is_continuous())?;
                jd.set_item("alpha", j.mdh.alpha)?;
                jd.set_item("a", j.mdh.a)?;
                jd.set_item("d", j.mdh.d)?;
                jd.set_item("theta_offset", j.mdh.theta_offset)?;
                jd.set_item("q_min", j.limits.q_min)?;
                jd.set_item("q_max", j.limits.q_max)?;
                let l = &j.limits;
                let ld = PyDict::new(py);
                ld.set_item("velocity", l.velocity)?;
                ld.set_item("acceleration", l.acceleration)?;
                ld.set_item("jerk", l.jerk)?;
                ld.set_item("effort", l.effort)?;
                jd.set_item("limits", ld)?;
                match &j.motor {
                    None => jd.set_item("motor", py.None())?,
                    Some(m) => {
                        let md = PyDict::new(py);
                        md.set_item("module", &m.module)?;
                        md.set_item("max_current", m.max_current)?;
                        md.set_item("gear_ratio", m.gear_ratio)?;
                        md.set_item("igap", m.igap)?;
                        md.set_item("kb", m.kb)?;
                        md.set_item("km", m.km)?;
                        jd.set_item("motor", md)?;
                    }
                }
                jd.set_item("link", inertial_dict(py, &j.link)?)?;
                let fd = PyDict::new(py);
                fd.set_item("viscous", j.friction.viscous)?;
                fd.set_item("coulomb", j.friction.coulomb)?;
                jd.set_item("friction", fd)?;
                jd.set_item("boxes", boxes_list(py, &j.boxes)?)?;
                joints.append(jd)?;
            }
            d.set_item("joints", joints)?;
            match &r.payload {
                Some(p) => d.set_item("payload", inertial_dict(py, p)?)?,
                None => d.set_item("payload", py.None())?,
            }
            d.set_item("base_boxes", boxes_list(py, &r.base_boxes)?)?;
            let skip: Vec<(String, String, String)> = r
                .skip_pairs
                .iter()
                .map(|p| {
                    (
                        cubearm::model::body_name(p.bodies[0]),
                        cubearm::model::body_name(p.bodies[1]),
                        p.reason.clone(),
                    )
                })
                .collect();
            d.set_item("skip_pairs", skip)?;
            Ok(d)
        })
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        guard(py, || {
            Ok(format!(
                "Robot({:?}: {})",
                self.inner.name, self.inner.description
            ))
        })
    }
}

/// Names of the built-in robot files.
#[pyfunction]
fn builtin_robot_names(py: Python<'_>) -> PyResult<Vec<&'static str>> {
    guard(py, || Ok(builtin_names().to_vec()))
}

/// The TOML text of a built-in robot file.
#[pyfunction]
fn builtin_robot_toml(py: Python<'_>, name: &str) -> PyResult<&'static str> {
    guard(py, || {
        builtin_toml(name).ok_or_else(|| {
            crate::errors::py_error(
                py,
                "ModelError",
                format!(
                    "no built-in robot {name:?}; there are {:?}",
                    builtin_names()
                ),
                &[("origin", "builtin".into()), ("key", "name".into())],
            )
        })
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobot>()?;
    m.add_function(wrap_pyfunction!(builtin_robot_names, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_robot_toml, m)?)?;
    Ok(())
}
