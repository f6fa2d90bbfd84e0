//! Why a pair of robot boxes is not tested.

use std::fmt;

/// Why [`super::CollisionModel::new`] left a pair out of the tested list.
#[derive(Debug, Clone, PartialEq)]
pub enum SkipReason {
    /// Both boxes are on one rigid body: their relative pose never changes (they may overlap on
    /// purpose, to cover one part with several boxes).
    SameBody,
    /// The bodies are joined by one joint (base and link 1, or links `i` and `i + 1`). Their
    /// boxes meet at the joint by construction; the joint limits are what keeps the real parts
    /// apart (the paper: "the joint limits ... let avoid collision between the neighboring
    /// links"). Kept only with [`super::CollisionOptions::skip_adjacent`] `= false`.
    Adjacent,
    /// Proven apart: for every configuration within the joint limits widened by
    /// [`super::CollisionOptions::limit_padding`] the two boxes are at least `clearance` apart
    /// (see [`super::CollisionModel`] for the proof). Checks with a margin of at least
    /// `clearance / sqrt(3)`, or at configurations outside the widened limits, test the pair
    /// anyway.
    Unreachable {
        /// A lower bound of the distance between the boxes over the widened limits, m (> 0).
        clearance: f64,
    },
    /// The robot file lists the two bodies ([`crate::model::Model::skip_pairs`], e.g. from an
    /// SRDF's `<disable_collisions>`): a person's word, not a proof. Never tested by a
    /// self-collision check, whatever the margin or configuration; environment checks are not
    /// affected.
    Listed {
        /// The reason the file gives.
        reason: String,
    },
}

impl fmt::Display for SkipReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SkipReason::SameBody => write!(f, "same body"),
            SkipReason::Adjacent => write!(f, "adjacent bodies"),
            SkipReason::Unreachable { clearance } => {
                write!(f, "unreachable (at least {:.1} mm apart)", clearance * 1e3)
            }
            SkipReason::Listed { reason } => write!(f, "listed: {reason}"),
        }
    }
}
