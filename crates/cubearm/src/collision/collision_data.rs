//! The scratch a collision model writes during checks.

use super::{CollisionModel, Obb};
use crate::model::Frame;
use nalgebra::{Matrix3, Vector3};

/// Scratch for [`CollisionModel`] checks (as Pinocchio's `Data` beside its `Model`): link poses,
/// body spheres and the robot's boxes in the world frame at the configuration being checked (a
/// box is placed only when a test needs it). Make one per thread with [`CollisionModel::data`]
/// and reuse it: checks then allocate nothing.
#[derive(Debug, Clone)]
pub struct CollisionData {
    /// Robot boxes in the world frame, in [`CollisionModel::box_ids`] order (valid where
    /// `stamp == generation`).
    pub(crate) world: Vec<Obb>,
    /// Per box: the check that last placed it.
    pub(crate) stamp: Vec<u64>,
    /// Number of the current check.
    pub(crate) generation: u64,
    /// Per body (0 base, k link k): pose in the world frame.
    pub(crate) frames: Vec<Frame>,
    /// Per body (0 base, k link k): centre of its bounding sphere in the world frame, m.
    pub(crate) body_center: Vec<Vector3<f64>>,
    /// Per body: radius of that sphere, m.
    pub(crate) body_radius: Vec<f64>,
}

impl CollisionData {
    /// Scratch sized for `model`.
    pub fn new(model: &CollisionModel) -> Self {
        let mut d = CollisionData {
            world: Vec::new(),
            stamp: Vec::new(),
            generation: 0,
            frames: Vec::new(),
            body_center: Vec::new(),
            body_radius: Vec::new(),
        };
        d.fit(model.num_boxes(), model.num_bodies());
        d
    }

    /// Resizes for `n` boxes on `bodies` bodies (allocates only when a size changes).
    pub(crate) fn fit(&mut self, n: usize, bodies: usize) {
        if self.frames.len() != bodies {
            self.frames.resize(bodies, Frame::identity());
            self.body_center.resize(bodies, Vector3::zeros());
            self.body_radius.resize(bodies, 0.0);
        }
        if self.world.len() != n {
            let zero = Obb::new(Vector3::zeros(), Matrix3::identity(), Vector3::zeros());
            self.world.resize(n, zero);
            self.stamp.clear();
            self.stamp.resize(n, 0);
            self.generation = 0;
        }
    }
}
