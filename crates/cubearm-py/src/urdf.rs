//! URDF export and import.

use crate::errors::{guard, input, to_py};
use crate::model::PyRobot;
use cubearm::urdf::import::{import_urdf_file, UrdfOptions};
use cubearm::urdf::robot_file::imported_robot_file;
use cubearm::urdf::srdf::Srdf;
use cubearm::urdf::MissingMesh;
use cubearm::Robot;
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What `import_urdf` returns: robot, robot file, notes, held joints, links per body.
type Imported = (
    PyRobot,
    String,
    Vec<String>,
    Vec<(String, f64)>,
    Vec<(String, Vec<String>)>,
);

/// The robot as a URDF document.
#[pyfunction]
fn to_urdf(py: Python<'_>, robot: &PyRobot) -> PyResult<String> {
    guard(py, || Ok(cubearm::urdf::to_urdf(&robot.inner)))
}

/// Imports the serial chain of a URDF file: (robot, text of its robot file, notes, the joints off
/// the chain with the value each is held at, the URDF links of each body: `base`, `link1`, ...).
/// `srdf` is an SRDF file, `srdf_text` SRDF text (not both); `skip_colliding_samples` > 0 also
/// skips the body pairs in collision in every one of that many random poses.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (path, base_link = None, tip_link = None, held = None, package_paths = None, skip_missing_meshes = false, srdf = None, srdf_text = None, skip_colliding_samples = 0))]
fn import_urdf(
    py: Python<'_>,
    path: &str,
    base_link: Option<String>,
    tip_link: Option<String>,
    held: Option<BTreeMap<String, f64>>,
    package_paths: Option<Vec<String>>,
    skip_missing_meshes: bool,
    srdf: Option<String>,
    srdf_text: Option<String>,
    skip_colliding_samples: usize,
) -> PyResult<Imported> {
    guard(py, || {
        let held_joints = held.unwrap_or_default();
        if let Some((name, v)) = held_joints.iter().find(|(_, v)| !v.is_finite()) {
            return Err(input(
                py,
                format!("held: joint {name:?}: the value must be finite, got {v}"),
            ));
        }
        let srdf = match (srdf, srdf_text) {
            (Some(_), Some(_)) => {
                return Err(input(
                    py,
                    "give srdf (a file) or srdf_text, not both".to_string(),
                ))
            }
            (Some(p), None) => Some(Srdf::Path(PathBuf::from(p))),
            (None, Some(t)) => Some(Srdf::Text(t)),
            (None, None) => None,
        };
        let options = UrdfOptions {
            base_link,
            tip_link,
            held_joints,
            package_paths: package_paths
                .unwrap_or_default()
                .into_iter()
                .map(PathBuf::from)
                .collect(),
            missing_meshes: if skip_missing_meshes {
                MissingMesh::Skip
            } else {
                MissingMesh::Error
            },
            srdf,
            always_colliding_samples: skip_colliding_samples,
        };
        let arm = import_urdf_file(Path::new(path), &options).map_err(|e| to_py(py, e))?;
        let (model, text) = imported_robot_file(&arm).map_err(|e| to_py(py, e))?;
        let inner = Robot::new(model).map_err(|e| to_py(py, e))?;
        let mut bodies = vec![("base".to_string(), arm.base_links.clone())];
        for (i, j) in arm.joints.iter().enumerate() {
            bodies.push((format!("link{}", i + 1), j.links.clone()));
        }
        Ok((PyRobot { inner }, text, arm.notes, arm.held_joints, bodies))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(to_urdf, m)?)?;
    m.add_function(wrap_pyfunction!(import_urdf, m)?)?;
    Ok(())
}
