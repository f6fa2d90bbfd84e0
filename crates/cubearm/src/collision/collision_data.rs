//! The scratch a collision model writes during checks.

use super::{CollisionModel, Obb};
use crate::kinematics::Frame;
use crate::model::DOF;
use nalgebra::{Matrix3, Vector3};

/// Scratch for [`CollisionModel`] checks (as Pinocchio's `Data` beside its `Model`): link poses,
/// body spheres and the robot's boxes in the base frame at the configuration being checked (a
/// box is placed only when a test needs it). Make one per thread with [`CollisionModel::data`]
/// and reuse it: checks then allocate nothing.
#[derive(Debug, Clone)]
pub struct CollisionData {
    /// Robot boxes in the base frame, in [`CollisionModel::box_ids`] order (valid where
    /// `stamp == generation`).
    pub(crate) world: Vec<Obb>,
    /// Per box: the check that last placed it.
    pub(crate) stamp: Vec<u64>,
    /// Number of the current check.
    pub(crate) generation: u64,
    /// Per body (0 base = identity, k link k): pose in the base frame.
    pub(crate) frames: [Frame; DOF + 1],
    /// Per body (0 base, k link k): centre of its bounding sphere in the base frame, m.
    pub(crate) body_center: [Vector3<f64>; DOF + 1],
    /// Per body: radius of that sphere, m.
    pub(crate) body_radius: [f64; DOF + 1],
}

impl CollisionData {
    /// Scratch sized for `model`.
    pub fn new(model: &CollisionModel) -> Self {
        let mut d = CollisionData {
            world: Vec::new(),
            stamp: Vec::new(),
            generation: 0,
            frames: [Frame::identity(); DOF + 1],
            body_center: [Vector3::zeros(); DOF + 1],
            body_radius: [0.0; DOF + 1],
        };
        d.fit(model.num_boxes());
        d
    }

    /// Resizes for `n` boxes (allocates only when the size changes).
    pub(crate) fn fit(&mut self, n: usize) {
        if self.world.len() != n {
            let zero = Obb::new(Vector3::zeros(), Matrix3::identity(), Vector3::zeros());
            self.world.resize(n, zero);
            self.stamp.clear();
            self.stamp.resize(n, 0);
            self.generation = 0;
        }
    }
}
