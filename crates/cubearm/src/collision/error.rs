//! The errors of the collision module.

use thiserror::Error;

/// What can go wrong when building a collision model or checking a trajectory.
///
/// Per-configuration checks ([`super::CollisionModel::check`]) return no error: a NaN joint angle or
/// margin makes them report a collision (fail safe).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CollisionError {
    /// A [`super::CollisionOptions`] field is out of range.
    #[error("collision option {name} = {value} is invalid: {expected}")]
    InvalidOption {
        /// The field, e.g. `limit_padding`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is expected, e.g. `finite and >= 0 (rad)`.
        expected: &'static str,
    },
    /// A margin (m) that must be finite and > 0 (trajectory checks need one to choose the step).
    #[error("margin must be finite and > 0 m, got {0}")]
    InvalidMargin(f64),
    /// A trajectory duration (s) that is negative or not finite.
    #[error("trajectory duration must be finite and >= 0 s, got {0}")]
    InvalidDuration(f64),
    /// A joint velocity bound (rad/s) that is not finite and > 0.
    #[error("velocity bound of joint {joint} must be finite and > 0 rad/s, got {value}")]
    InvalidVelocityBound {
        /// Joint number, 1 to 6.
        joint: usize,
        /// The bound given, rad/s.
        value: f64,
    },
    /// Two samples of the trajectory are further apart than the velocity bound allows, so the
    /// step chosen from that bound does not cover the motion between them.
    #[error(
        "joint {joint} moves at {speed} rad/s (mean over the step ending at t = {t} s), above the bound {bound} rad/s"
    )]
    VelocityBoundExceeded {
        /// Joint number, 1 to 6.
        joint: usize,
        /// End of the step, s.
        t: f64,
        /// Mean speed over the step, rad/s.
        speed: f64,
        /// The bound given, rad/s.
        bound: f64,
    },
    /// The trajectory returned a NaN or infinite joint angle.
    #[error("trajectory returned a non-finite angle for joint {joint} at t = {t} s")]
    NonFiniteTrajectory {
        /// Joint number, 1 to 6.
        joint: usize,
        /// Time, s.
        t: f64,
    },
    /// An environment box is malformed.
    #[error("environment box {index}: {message}")]
    InvalidBox {
        /// Index in the environment slice.
        index: usize,
        /// What is wrong.
        message: &'static str,
    },
    /// The step the bounds require gives more samples than [`super::MAX_TRAJECTORY_SAMPLES`].
    #[error("the trajectory needs {needed} samples (step {step} s), more than the limit {limit}")]
    TooManySamples {
        /// Samples needed.
        needed: f64,
        /// The step, s.
        step: f64,
        /// The limit.
        limit: u64,
    },
}
