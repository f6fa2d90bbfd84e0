//! `cubearm._native`: thin PyO3 bindings over the `cubearm` core crate.
//!
//! One file per core module (model, kinematics, ik, dynamics, spline, planner, trajectory, urdf); errors map to the Python
//! `cubearm.CubearmError` hierarchy in `errors.rs`. Every entry point validates shapes and
//! finiteness before calling the core, releases the GIL for batch work (one configuration keeps
//! it: releasing and taking it back costs more than the kernel), and turns a Rust panic
//! into `cubearm.CubearmError` instead of letting it cross into Python.

mod arrays;
mod collision;
mod control;
mod dynamics;
mod errors;
mod ik;
mod kinematics;
mod model;
mod planner;
mod spline;
mod trajectory;
mod urdf;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    model::register(m)?;
    kinematics::register(m)?;
    ik::register(m)?;
    dynamics::register(m)?;
    spline::register(m)?;
    planner::register(m)?;
    trajectory::register(m)?;
    control::register(m)?;
    urdf::register(m)?;
    collision::register(m)?;
    Ok(())
}
