//! Errors of the planner: invalid limits, weights or options, mismatched sizes.

use crate::spline::SplineError;
use crate::trajectory::TrajectoryError;
use std::fmt;

/// Why a planner input was rejected. Joints are numbered from 1 as in the paper (`joint 1` is
/// column 0 of the via-point matrix); other indices are 0-based array positions.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanError {
    /// A per-joint limit is invalid.
    Limit {
        /// Joint number, 1-based.
        joint: usize,
        /// Which limit, e.g. `"velocity limit VC"`.
        limit: &'static str,
        /// The rule it broke, e.g. `"must be > 0 rad/s"`.
        rule: &'static str,
        /// Offending value.
        value: f64,
    },
    /// `PCmin >= PCmax` for a joint.
    PositionOrder {
        /// Joint number, 1-based.
        joint: usize,
        /// Lower position limit, rad.
        min: f64,
        /// Upper position limit, rad.
        max: f64,
    },
    /// The total current limit `Ilim` is not finite or not > 0 A.
    CurrentLimit {
        /// Offending value, A.
        value: f64,
    },
    /// A weight or option value is invalid.
    Option {
        /// Name of the field, e.g. `"k_t"`.
        name: &'static str,
        /// The rule it broke.
        rule: &'static str,
        /// Offending value.
        value: f64,
    },
    /// Two inputs disagree on the number of joints.
    JointCount {
        /// Which input is wrong, e.g. `"limits"` or `"dynamics"`.
        what: &'static str,
        /// Number of joints of the via-points.
        expected: usize,
        /// Number given by `what`.
        got: usize,
    },
    /// A real via-point lies outside the joint's position limits.
    ViaOutOfRange {
        /// Row of the via matrix (0-based).
        point: usize,
        /// Joint number, 1-based.
        joint: usize,
        /// The via-point, rad.
        value: f64,
        /// Lower limit, rad.
        min: f64,
        /// Upper limit, rad.
        max: f64,
    },
    /// The spline could not be built (wrong `h`, bad via-points).
    Spline(SplineError),
    /// A trajectory operation failed (e.g. a dense check's rate out of range).
    Trajectory(TrajectoryError),
    /// Holding a via-point at rest already draws more than the current limit: no timing helps.
    HoldCurrent {
        /// Row of the via matrix (0-based).
        point: usize,
        /// Current at rest there, A.
        current: f64,
        /// The limit, A.
        limit: f64,
    },
    /// No trajectory meeting every limit was found: the solver ended at a point that still
    /// exceeds `limit` (in words, e.g. "jerk limit of joint 2 between via-points 3 and 4").
    Infeasible {
        /// The most violated limit.
        limit: String,
        /// By how much, as a fraction of the limit.
        violation: f64,
        /// How the solver ended.
        solver: &'static str,
    },
    /// The trajectory found leaves a position limit and a uniform slow-down cannot help.
    PositionRepair {
        /// Largest distance from the range's centre over its half-width (> 1).
        ratio: f64,
    },
    /// A current limit was asked for but a joint has no motor model to predict its current.
    MissingMotor {
        /// Joint number, 1-based.
        joint: usize,
    },
    /// The solver failed on a problem whose start was feasible (a bug to report).
    Solver {
        /// How the solver ended.
        status: &'static str,
        /// Iterations taken.
        iterations: usize,
    },
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Limit {
                joint,
                limit,
                rule,
                value,
            } => write!(f, "joint {joint}: {limit} {rule}, got {value}"),
            Self::MissingMotor { joint } => write!(
                f,
                "joint {joint} has no motor model ([joint.motor]): the current limit needs one \
                 (plan without a current limit, or add the motor model)"
            ),
            Self::PositionOrder { joint, min, max } => write!(
                f,
                "joint {joint}: position limits need PCmin < PCmax, got PCmin {min} and PCmax {max}"
            ),
            Self::CurrentLimit { value } => {
                write!(
                    f,
                    "current limit Ilim must be finite and > 0 A, got {value}"
                )
            }
            Self::Option { name, rule, value } => write!(f, "{name} {rule}, got {value}"),
            Self::JointCount {
                what,
                expected,
                got,
            } => write!(
                f,
                "{what}: joint count {got} does not match the {expected} columns of the via-points"
            ),
            Self::ViaOutOfRange {
                point,
                joint,
                value,
                min,
                max,
            } => write!(
                f,
                "via[{point}] joint {joint}: position {value} rad outside the limits [{min}, {max}]"
            ),
            Self::Spline(e) => write!(f, "{e}"),
            Self::Trajectory(e) => write!(f, "{e}"),
            Self::HoldCurrent {
                point,
                current,
                limit,
            } => write!(
                f,
                "current limit: holding via-point {point} at rest already needs {current:.2} A > {limit} A; no timing can meet the limit"
            ),
            Self::Infeasible {
                limit,
                violation,
                solver,
            } => write!(
                f,
                "no feasible trajectory found: the {limit} is still exceeded by {:.3}% (solver: {solver}); relax that limit or move the via-points away from it",
                100.0 * violation
            ),
            Self::PositionRepair { ratio } => write!(
                f,
                "the trajectory leaves a position limit between via-points (ratio {ratio:.6}); move the via-points away from the limit"
            ),
            Self::Solver { status, iterations } => write!(
                f,
                "the solver did not converge ({status} after {iterations} iterations) although its start met every limit"
            ),
        }
    }
}

impl std::error::Error for PlanError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Spline(e) => Some(e),
            Self::Trajectory(e) => Some(e),
            _ => None,
        }
    }
}

impl From<TrajectoryError> for PlanError {
    fn from(e: TrajectoryError) -> Self {
        Self::Trajectory(e)
    }
}

impl From<SplineError> for PlanError {
    fn from(e: SplineError) -> Self {
        Self::Spline(e)
    }
}
