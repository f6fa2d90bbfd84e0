//! A pair of robot boxes.

use super::BoxId;
use std::fmt;

/// Two boxes of the robot, `a` on the body nearer the base (`a.body < b.body`, or the same body
/// with `a.index < b.index`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BoxPair {
    /// The box nearer the base.
    pub a: BoxId,
    /// The box nearer the flange.
    pub b: BoxId,
}

impl fmt::Display for BoxPair {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} / {}", self.a, self.b)
    }
}
