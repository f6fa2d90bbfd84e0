//! The rigid body a box belongs to.

use crate::model::MAX_DOF;
use std::fmt;

/// Who carries a box: the fixed base (with its support), one of the links, or the environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Body {
    /// The base frame: boxes of [`crate::model::Model::base_boxes`].
    Base,
    /// Link `i` (1 to dof), moved by joint `i`: boxes of `robot.joints[i - 1].boxes`, fixed in
    /// link frame `i`.
    Link(usize),
    /// A box of the environment slice given to a check (world frame).
    Environment,
}

impl Body {
    /// Number of the body in the chain: 0 for the base, `i` for link `i`; `None` for the
    /// environment.
    pub fn chain_index(self) -> Option<usize> {
        match self {
            Body::Base => Some(0),
            Body::Link(i) => Some(i),
            Body::Environment => None,
        }
    }

    /// The body with chain number `k` (0 = base, 1 to dof = links).
    ///
    /// # Panics
    /// If `k > MAX_DOF`.
    pub fn from_chain_index(k: usize) -> Body {
        assert!(k <= MAX_DOF, "chain index {k} > {MAX_DOF}");
        if k == 0 {
            Body::Base
        } else {
            Body::Link(k)
        }
    }
}

impl fmt::Display for Body {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Body::Base => write!(f, "base"),
            Body::Link(i) => write!(f, "link {i}"),
            Body::Environment => write!(f, "environment"),
        }
    }
}
