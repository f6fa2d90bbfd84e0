//! A pair of robot boxes that is not tested, with the reason.

use super::{BoxPair, SkipReason};

/// A pair of robot boxes left out of the tested list, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedPair {
    /// The two boxes.
    pub pair: BoxPair,
    /// Why they are not tested.
    pub reason: SkipReason,
}
