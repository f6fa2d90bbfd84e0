//! The first collision found along a trajectory.

use super::Contact;
use crate::model::JointVec;

/// The first sample of a trajectory at which a pair is closer than the margin.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryHit {
    /// Time of the sample, s (the true first contact, if any, lies after the previous sample).
    pub t: f64,
    /// The configuration there (rad or m).
    pub q: JointVec,
    /// The first colliding pair there (in [`super::CollisionModel::collisions`] order).
    pub contact: Contact,
}
