//! Why an IK call has (no) solutions.

use std::fmt;

/// The outcome of an IK call: how many solutions, or why there are none.
#[derive(Debug, Clone, PartialEq)]
pub enum IkStatus {
    /// This many solutions within the joint limits.
    Solved(usize),
    /// No joint values reach the pose; the text says how far off it is.
    OutOfReach(String),
    /// Solutions exist, but every one is outside the joint limits; the text names the joints.
    /// (The numerical solver cannot prove "every": it says so when no start converged within
    /// the limits while one did without them.)
    OutsideLimits(String),
    /// The arm has no IK solver of its class yet; the text says why its geometry fits none.
    Unsupported(String),
    /// The numerical solver reached the pose from no start; the text gives the smallest
    /// residual it came to (the pose may still be reachable: a numerical search proves nothing).
    NotConverged(String),
}

impl IkStatus {
    /// The reason as one word: `solved`, `out_of_reach`, `outside_limits`, `unsupported`,
    /// `not_converged`.
    pub fn reason(&self) -> &'static str {
        match self {
            IkStatus::Solved(_) => "solved",
            IkStatus::OutOfReach(_) => "out_of_reach",
            IkStatus::OutsideLimits(_) => "outside_limits",
            IkStatus::Unsupported(_) => "unsupported",
            IkStatus::NotConverged(_) => "not_converged",
        }
    }

    /// The number of solutions (0 unless solved).
    pub fn count(&self) -> usize {
        match self {
            IkStatus::Solved(n) => *n,
            _ => 0,
        }
    }
}

impl fmt::Display for IkStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IkStatus::Solved(n) => write!(f, "{n} solutions within the joint limits"),
            IkStatus::OutOfReach(s) => write!(f, "out of reach: {s}"),
            IkStatus::OutsideLimits(s) => write!(f, "outside joint limits: {s}"),
            IkStatus::Unsupported(s) => write!(f, "no IK solver for this arm: {s}"),
            IkStatus::NotConverged(s) => write!(f, "did not converge: {s}"),
        }
    }
}
