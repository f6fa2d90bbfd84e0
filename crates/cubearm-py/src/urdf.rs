//! URDF export.

use crate::errors::guard;
use crate::model::PyRobot;
use pyo3::prelude::*;

/// The robot as a URDF document.
#[pyfunction]
fn to_urdf(py: Python<'_>, robot: &PyRobot) -> PyResult<String> {
    guard(py, || Ok(cubearm::urdf::to_urdf(&robot.inner)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(to_urdf, m)?)?;
    Ok(())
}
