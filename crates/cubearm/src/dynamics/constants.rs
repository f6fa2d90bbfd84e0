//! What the dynamics recursions precompute from a model: each joint's row and link in the form
//! the recursions use, the bodies with the payload, gravity in the base frame.

use crate::model::{Friction, Inertial, JointKind, Model, MAX_DOF};
use arrayvec::ArrayVec;

/// One joint's constants of the RNEA recursion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RneaJoint {
    /// `sin(alpha)`, `cos(alpha)` of the MDH row.
    pub(crate) sa: f64,
    pub(crate) ca: f64,
    /// MDH `a` and `d`, m.
    pub(crate) a: f64,
    pub(crate) d: f64,
    /// Constant added to the joint angle (the fixed angle of a prismatic joint), rad.
    pub(crate) theta_offset: f64,
    /// Whether the joint variable adds to `d` (else to `theta`).
    pub(crate) prismatic: bool,
    /// Link mass, kg.
    pub(crate) mass: f64,
    /// First moment `m c` in the link frame, kg m.
    pub(crate) mc: [f64; 3],
    /// Inertia about the link frame's origin, `[xx, yy, zz, xy, xz, yz]`, kg m^2.
    pub(crate) io: [f64; 6],
}

/// The constants of the dynamics algorithms of one model (RNEA, CRBA, forward dynamics, the
/// RNEA's adjoint), built by [`DynamicsModel::new`] and held by [`crate::Robot`]. Gravity is
/// taken from the model once, turned into the base frame.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsModel {
    pub(crate) joints: ArrayVec<RneaJoint, MAX_DOF>,
    /// Every link's mass properties in its frame, the last with the payload merged in.
    pub(crate) bodies: ArrayVec<Inertial, MAX_DOF>,
    pub(crate) friction: ArrayVec<Friction, MAX_DOF>,
    pub(crate) kinds: ArrayVec<JointKind, MAX_DOF>,
    /// Gravity in the base frame (MDH frame 0), m/s^2.
    pub(crate) gravity: [f64; 3],
}

impl DynamicsModel {
    /// The constants of `model` (a validated model: at most [`MAX_DOF`] joints).
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let bodies: ArrayVec<Inertial, MAX_DOF> = (0..n)
            .map(|i| {
                if i + 1 == n {
                    model.last_body()
                } else {
                    model.joints[i].link
                }
            })
            .collect();
        let joints = model
            .joints
            .iter()
            .zip(&bodies)
            .map(|(j, b)| {
                let row = &j.mdh;
                let (m, c, ic) = (b.mass, b.com, &b.inertia);
                // parallel axis theorem: I_o = I_c + m (|c|^2 E - c c^T); the tensor is
                // symmetric (validated), so its upper triangle is kept
                RneaJoint {
                    sa: row.sin_alpha,
                    ca: row.cos_alpha,
                    a: row.a,
                    d: row.d,
                    theta_offset: row.theta_offset,
                    prismatic: j.kind == JointKind::Prismatic,
                    mass: m,
                    mc: [m * c.x, m * c.y, m * c.z],
                    io: [
                        ic[(0, 0)] + m * (c.y * c.y + c.z * c.z),
                        ic[(1, 1)] + m * (c.x * c.x + c.z * c.z),
                        ic[(2, 2)] + m * (c.x * c.x + c.y * c.y),
                        ic[(0, 1)] - m * c.x * c.y,
                        ic[(0, 2)] - m * c.x * c.z,
                        ic[(1, 2)] - m * c.y * c.z,
                    ],
                }
            })
            .collect();
        let g = model.base.r.transpose() * model.gravity;
        DynamicsModel {
            joints,
            bodies,
            friction: model.joints.iter().map(|j| j.friction).collect(),
            kinds: model.joints.iter().map(|j| j.kind).collect(),
            gravity: [g.x, g.y, g.z],
        }
    }

    /// Number of joints.
    #[inline]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
}
