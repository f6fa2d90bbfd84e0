//! Names one box.

use super::Body;
use std::fmt;

/// One box: its body and its index among that body's boxes, in file order (the index into
/// `robot.base_boxes`, `robot.joints[i - 1].boxes` or the environment slice).
///
/// # Example
/// ```
/// use cubearm::collision::{Body, BoxId};
/// let id = BoxId { body: Body::Link(4), index: 1 };
/// assert_eq!(id.to_string(), "link 4 box 1");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BoxId {
    /// The body carrying the box.
    pub body: Body,
    /// Index among that body's boxes, from 0.
    pub index: usize,
}

impl fmt::Display for BoxId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} box {}", self.body, self.index)
    }
}
