//! The one place where core errors become Python exceptions (defined in `cubearm/errors.py`).

use cubearm::Error;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Builds an instance of `cubearm.errors.<class>` with `message` and keyword attributes.
pub fn py_error(py: Python<'_>, class: &str, message: String, attrs: &[(&str, String)]) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let cls = py.import("cubearm.errors")?.getattr(class)?;
        let kwargs = pyo3::types::PyDict::new(py);
        for (k, v) in attrs {
            kwargs.set_item(*k, v)?;
        }
        let inst = cls.call((message.clone(),), Some(&kwargs))?;
        Ok(PyErr::from_value(inst))
    };
    build().unwrap_or_else(|e| e)
}

/// Maps a core error to the matching Python exception.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::Model { origin, key, .. } => {
            py_error(py, "ModelError", msg, &[("origin", origin), ("key", key)])
        }
        Error::Input(_) => py_error(py, "InputError", msg, &[]),
        Error::Ik(status) => py_error(py, "IkError", msg, &[("reason", status.reason().into())]),
        Error::Dynamics(_) => py_error(py, "DynamicsError", msg, &[]),
        Error::Plan(_) => py_error(py, "PlanningError", msg, &[]),
        // a malformed trajectory, file or sampling request is the caller's input
        Error::Trajectory(e) => py_error(py, "InputError", e.to_string(), &[]),
        Error::Collision(_) => py_error(py, "CollisionError", msg, &[]),
    }
}

/// An input error (shape, NaN) as the Python `InputError`.
pub fn input(py: Python<'_>, message: String) -> PyErr {
    py_error(py, "InputError", message, &[])
}

/// Runs `f`, turning a panic into `CubearmError` ("internal error") so none reaches Python.
pub fn guard<T>(py: Python<'_>, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(py_error(
                py,
                "CubearmError",
                format!("internal error in cubearm (please report): {what}"),
                &[],
            ))
        }
    }
}
