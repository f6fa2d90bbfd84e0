//! Typed errors of the core crate.

use thiserror::Error;

/// Every error the core returns. Each variant names what was wrong and where.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A robot file (or a robot built in code) is malformed or physically impossible.
    #[error("{origin}: {key}: {message}")]
    Model {
        /// The file name, or `<string>` for text given directly.
        origin: String,
        /// The key (with its joint), e.g. `joint 3 link.mass`.
        key: String,
        /// What is wrong, e.g. `must be >= 0, got -1`.
        message: String,
    },
    /// An argument has the wrong size or holds NaN or infinite numbers.
    #[error("invalid input: {0}")]
    Input(String),
    /// Inverse kinematics found no solution within the joint limits.
    #[error("no inverse kinematics solution: {0}")]
    Ik(crate::ik::IkStatus),
    /// A dynamics computation failed (e.g. a singular mass matrix).
    #[error("dynamics: {0}")]
    Dynamics(String),
    /// A collision query got invalid input (a bad box, margin, velocity bound).
    #[error("collision: {0}")]
    Collision(#[from] crate::collision::CollisionError),
    /// A planning problem is malformed (limits, via-points, options).
    #[error("planning: {0}")]
    Plan(#[from] crate::planner::PlanError),
    /// A trajectory is malformed (knots, file) or a sampling request is out of bounds.
    #[error("trajectory: {0}")]
    Trajectory(#[from] crate::trajectory::TrajectoryError),
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that every number is finite; `what` names the argument in the error.
pub(crate) fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::Input(format!(
            "{what}[{i}] must be finite, got {}",
            values[i]
        ))),
    }
}

/// The text of a file (a robot file, a URDF, an SRDF) and its name for error messages.
///
/// # Errors
/// [`Error::Model`] naming the file, key `(file)`, with the system's reason.
pub(crate) fn read_text_file(path: &std::path::Path) -> Result<(String, String)> {
    let origin = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((text, origin)),
        Err(e) => Err(Error::Model {
            origin,
            key: "(file)".into(),
            message: e.to_string(),
        }),
    }
}
