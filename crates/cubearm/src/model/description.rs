//! The `Model`: the constant description of a serial arm that every algorithm reads.

use super::{Frame, Inertial, Joint, JointVec, Motor, Obb, SkipPair, MAX_DOF};
use crate::error::{Error, Result};
use nalgebra::Vector3;

/// The constant description of a serial arm of 1 to [`MAX_DOF`] joints (see the [module
/// docs](super) for the frames).
///
/// Build one from a robot file ([`Model::from_toml`], [`Model::from_file`], [`Model::builtin`])
/// or in code ([`Model::new`], then change the public fields and call [`Model::validate`]).
/// Algorithms take a `&Model`; those that precompute from it (the IK solver, the dynamics
/// constants) are built by their own modules and held together by [`crate::Robot`], which
/// validates the model it is given.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Name, e.g. `powercube6`.
    pub name: String,
    /// One line about the arm.
    pub description: String,
    /// The joints, base to flange.
    pub joints: Vec<Joint>,
    /// Pose of the chain's base (MDH frame 0) in the world frame.
    pub base: Frame,
    /// Pose of the tool frame in the flange frame (the last link frame).
    pub tool: Frame,
    /// Gravity in the world frame, m/s^2 (e.g. `[0, 0, -9.81]`).
    pub gravity: Vector3<f64>,
    /// A payload fixed to the flange (mass properties in the flange frame), if any.
    pub payload: Option<Inertial>,
    /// Collision boxes fixed in the base frame (MDH frame 0: the base and its support).
    pub base_boxes: Vec<Obb>,
    /// Body pairs the self-collision check never tests (the robot file's `[[collision.skip]]`,
    /// an SRDF's `<disable_collisions>`), each with its reason; empty by default.
    pub skip_pairs: Vec<SkipPair>,
}

/// Standard gravity along the world's -z, m/s^2.
pub const STANDARD_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

impl Model {
    /// A validated model of `joints` with the defaults of a robot file: base and tool frames at
    /// the identity, standard gravity along -z, no payload, no base boxes, no skipped pairs.
    ///
    /// # Errors
    /// As [`Model::validate`] (origin: the name).
    ///
    /// # Example
    /// ```
    /// use cubearm::model::{Joint, JointLimits, MdhRow, Model};
    /// let lim = JointLimits { q_min: -3.0, q_max: 3.0, velocity: 2.0, acceleration: 10.0, jerk: 50.0, effort: 20.0 };
    /// let m = Model::new("pendulum", vec![Joint::revolute("j1", MdhRow::new(0.0, 0.0, 0.0, 0.0), lim)]).unwrap();
    /// assert_eq!(m.dof(), 1);
    /// ```
    pub fn new(name: &str, joints: Vec<Joint>) -> Result<Model> {
        let m = Model {
            name: name.to_string(),
            description: String::new(),
            joints,
            base: Frame::identity(),
            tool: Frame::identity(),
            gravity: Vector3::from(STANDARD_GRAVITY),
            payload: None,
            base_boxes: Vec::new(),
            skip_pairs: Vec::new(),
        };
        m.validate(name)?;
        Ok(m)
    }

    /// Number of joints.
    #[inline]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Lower position limits (rad or m; `-inf` for continuous joints).
    pub fn q_min(&self) -> JointVec {
        self.joints.iter().map(|j| j.limits.q_min).collect()
    }

    /// Upper position limits (rad or m; `+inf` for continuous joints).
    pub fn q_max(&self) -> JointVec {
        self.joints.iter().map(|j| j.limits.q_max).collect()
    }

    /// Whether every joint of `q` is within its position limits, with a tolerance `tol` (rad or
    /// m). False for NaN values and for a `q` of the wrong length.
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        q.len() == self.dof()
            && self
                .joints
                .iter()
                .zip(q)
                .all(|(j, &v)| v >= j.limits.q_min - tol && v <= j.limits.q_max + tol)
    }

    /// Whether every joint has a motor model (what the current limit and the PowerCube plant
    /// need).
    pub fn has_motor_model(&self) -> bool {
        self.joints.iter().all(|j| j.motor.is_some())
    }

    /// The motor model of joint `j` (0-based).
    ///
    /// # Errors
    /// [`Error::Model`] naming the joint and the missing `[joint.motor]` table.
    pub fn motor(&self, j: usize) -> Result<&Motor> {
        let joint = &self.joints[j];
        joint.motor.as_ref().ok_or_else(|| Error::Model {
            origin: self.name.clone(),
            key: format!("joint {} ({}) motor", j + 1, joint.name),
            message: "missing: the motor model ([joint.motor] with module, max_current, \
                      gear_ratio, igap, kb, km) is needed for motor currents"
                .into(),
        })
    }

    /// Every joint's motor model, or the error of the first joint without one (see
    /// [`Model::motor`]).
    pub fn motors(&self) -> Result<Vec<&Motor>> {
        (0..self.dof()).map(|j| self.motor(j)).collect()
    }

    /// The last link's mass properties with the payload merged in (flange frame): the body the
    /// dynamics moves with the last joint.
    pub fn last_body(&self) -> Inertial {
        let last = self.joints[self.dof() - 1].link;
        self.payload.map_or(last, |p| last.combine(&p))
    }

    /// A copy with `payload` fixed to the flange (replaces any earlier one).
    ///
    /// # Errors
    /// [`Error::Model`] for a physically impossible payload (key `payload`).
    pub fn with_payload(&self, payload: Inertial) -> Result<Model> {
        let mut m = self.clone();
        m.payload = Some(payload);
        m.validate(&self.name)?;
        Ok(m)
    }

    /// A built-in robot file by name (see [`super::builtin_names`]).
    ///
    /// # Errors
    /// [`Error::Model`] for an unknown name.
    pub fn builtin(name: &str) -> Result<Model> {
        let text = super::builtin_toml(name).ok_or_else(|| Error::Model {
            origin: "builtin".into(),
            key: "name".into(),
            message: format!(
                "no built-in robot {name:?}; there are {:?}",
                super::builtin_names()
            ),
        })?;
        Self::from_toml(text, &format!("{name}.toml"))
    }

    /// Reads a robot file from disk; errors name the file.
    ///
    /// # Errors
    /// [`Error::Model`] for an unreadable file and everything [`Model::from_toml`] refuses.
    pub fn from_file(path: &std::path::Path) -> Result<Model> {
        let (text, origin) = crate::error::read_text_file(path)?;
        Self::from_toml(&text, &origin)
    }
}

/// Capacity guard for the fixed-size storage of the algorithms.
const _: () = assert!(MAX_DOF >= 10);
