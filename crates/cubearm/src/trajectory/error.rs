//! Why a trajectory could not be built, read, sampled or checked.

use crate::spline::SplineError;
use thiserror::Error;

/// Errors of the [`trajectory`](super) module. Joints are numbered from 1 as in the paper
/// (`joint 1` is column 0); knot, interval and array indices are 0-based.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrajectoryError {
    /// Fewer than two knots.
    #[error("knots: a trajectory needs at least 2 knots, got {got}")]
    TooFewKnots {
        /// Number of knot times given.
        got: usize,
    },
    /// No joints.
    #[error("knots: a trajectory needs at least 1 joint, got 0")]
    NoJoints,
    /// An array has the wrong length, e.g. positions for 6 knots but times for 7.
    #[error("{field}: expected {expected} values ({rule}), got {got}")]
    Length {
        /// Which array, e.g. `"positions"`.
        field: &'static str,
        /// Required length.
        expected: usize,
        /// Length given.
        got: usize,
        /// Why that length, e.g. `"knots x joints"`.
        rule: &'static str,
    },
    /// A knot value is NaN or infinite.
    #[error("{field}[{knot}] joint {joint}: must be finite, got {value}")]
    NonFinite {
        /// `"positions"` or `"accelerations"`.
        field: &'static str,
        /// Knot index.
        knot: usize,
        /// Joint number, 1-based.
        joint: usize,
        /// Offending value.
        value: f64,
    },
    /// The knot times do not start at 0, are not finite, or do not increase strictly.
    #[error("times[{index}]: {rule}, got {value}")]
    Time {
        /// Index in the knot times.
        index: usize,
        /// The rule, e.g. `"must be greater than times[2] = 1.5 s"`.
        rule: String,
        /// Offending value, s.
        value: f64,
    },
    /// The via-point knot indices are not strictly increasing from 0 to `n - 1`.
    #[error("via: {0}")]
    Via(String),
    /// The knots do not form a rest-to-rest C2 trajectory: a velocity jump at an interior
    /// knot, or a non-zero velocity or acceleration at an end.
    #[error("knot {knot} joint {joint}: {what} is {} (more than the tolerance {tol:.1e}); the knots do not form a rest-to-rest C2 trajectory", short(.value))]
    NotSmooth {
        /// Knot index.
        knot: usize,
        /// Joint number, 1-based.
        joint: usize,
        /// What is wrong, e.g. `"the velocity jump (rad/s)"` or `"the end acceleration (rad/s^2)"`.
        what: &'static str,
        /// Its size.
        value: f64,
        /// The tolerance it exceeded.
        tol: f64,
    },
    /// A sample rate outside `[MIN_RATE_HZ, MAX_RATE_HZ]`.
    #[error("{name} must be a finite number in [{min}, {max}] Hz, got {value}")]
    Rate {
        /// Argument name, e.g. `"rate_hz"`.
        name: &'static str,
        /// Offending value, Hz.
        value: f64,
        /// Lowest rate accepted, Hz.
        min: f64,
        /// Highest rate accepted, Hz.
        max: f64,
    },
    /// More joint-samples than a check or sampling may take.
    #[error("{what}: {samples} samples x {joints} joints is more than the {cap} joint-samples one call may take{hint}")]
    TooManySamples {
        /// What asked, e.g. `"rate_hz = 100000 Hz over 600 s"` or `"times"`.
        what: String,
        /// Time samples asked for.
        samples: usize,
        /// Joints per sample.
        joints: usize,
        /// The cap, joint-samples.
        cap: usize,
        /// How to stay within it (may be empty).
        hint: String,
    },
    /// Two inputs disagree on the number of joints.
    #[error("{what}: expected {expected} joints (the trajectory's), got {got}")]
    JointCount {
        /// Which input, e.g. `"limits"` or `"dynamics"`.
        what: &'static str,
        /// The trajectory's joints.
        expected: usize,
        /// Joints of `what`.
        got: usize,
    },
    /// A sample time is NaN or infinite.
    #[error("times[{index}]: sample time must be finite, got {value}")]
    SampleTime {
        /// Index in the times given.
        index: usize,
        /// Offending value.
        value: f64,
    },
    /// A factor of [`Trajectory::scaled`](super::Trajectory::scaled) that is not finite and > 0.
    #[error("time scale must be finite and > 0, got {0}")]
    Scale(f64),
    /// A malformed trajectory file: `path` names the field (`knots.positions[3][1]`).
    #[error("trajectory JSON: {path}: {message}")]
    Json {
        /// The field, as a path from the top (`""` for the document itself).
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The paper-class spline of a `cubearm-trajectory-1` file could not be built.
    #[error("trajectory JSON (cubearm-trajectory-1): {0}")]
    Spline(#[from] SplineError),
}

/// `x` plainly (`-6`, `0.125`) when that is short, else in scientific notation (`2e-9`).
fn short(x: &f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 8 {
        plain
    } else {
        format!("{x:e}")
    }
}
