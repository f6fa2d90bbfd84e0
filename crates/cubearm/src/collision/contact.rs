//! A pair of boxes found colliding.

use super::BoxId;
use std::fmt;

/// Two boxes closer than the margin: two robot boxes (`a` nearer the base) or a robot box `a`
/// and an environment box `b` (`b.body == Body::Environment`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Contact {
    /// The robot box (nearer the base for a self-collision).
    pub a: BoxId,
    /// The other robot box, or the environment box.
    pub b: BoxId,
}

impl fmt::Display for Contact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} / {}", self.a, self.b)
    }
}
