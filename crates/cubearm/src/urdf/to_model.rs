//! An imported URDF chain ([`ImportedArm`]) as a [`Model`]: `Model::from_urdf`,
//! `Robot::from_urdf`.
//!
//! What a URDF does not say is filled in as follows (each filled value is named in the arm's
//! notes and marked `# DEFAULT` in a written robot file, see [`super::robot_file`]):
//!
//! | missing in the URDF                  | value                                         |
//! |--------------------------------------|-----------------------------------------------|
//! | position limits (continuous joint)   | none: `q_min = -inf`, `q_max = +inf`          |
//! | velocity limit (absent or 0)         | [`DEFAULT_VELOCITY`] rad/s or m/s             |
//! | acceleration limit (URDF has none)   | [`ACCELERATION_PER_VELOCITY`] x velocity, /s  |
//! | jerk limit (URDF has none)           | [`JERK_PER_ACCELERATION`] x acceleration, /s  |
//! | effort limit (absent or 0)           | [`DEFAULT_EFFORT`] N m or N (no torque limit) |
//! | motor model                          | none (`motor: None`)                          |
//! | gravity                              | [`crate::model::STANDARD_GRAVITY`]            |
//!
//! Why defaults and not an error when planning: every planner, the trajectory checks and the
//! controller's saturation read these limits, and an arm without them could not even be
//! simulated; the defaults are conservative (full speed reached in 0.5 s, full acceleration in
//! 0.1 s), so a plan made with them is slow rather than violent, and the robot file says where
//! they stand so a user replaces them with the arm's real values. A missing motor model stays
//! missing: kinematics and dynamics need none, and what needs one (motor currents, the current
//! limit, the PowerCube plant) fails with an error naming the joint ([`Model::motor`]).
//!
//! A cubearm-exported URDF (see [`super::to_urdf`]) carries the values URDF has no element for
//! (acceleration, jerk, motor model, description, gravity) in `<cubearm:...>` elements, which
//! the import reads back, so `import(export(m)) == m`.

use super::import::{import_urdf_file, import_urdf_str, ImportedArm, JointKind, UrdfOptions};
use crate::error::Result;
use crate::model::{self, Joint, JointLimits, Model};
use crate::Robot;
use std::path::Path;

/// Velocity limit of a joint whose URDF gives none (or 0): 1 rad/s (revolute) or 1 m/s
/// (prismatic), below the top speed of common arms.
pub const DEFAULT_VELOCITY: f64 = 1.0;
/// Acceleration limit per velocity limit, 1/s, for every imported joint (URDF has no
/// acceleration limit): full speed in 0.5 s.
pub const ACCELERATION_PER_VELOCITY: f64 = 2.0;
/// Jerk limit per acceleration limit, 1/s (URDF has no jerk limit): full acceleration in 0.1 s.
pub const JERK_PER_ACCELERATION: f64 = 10.0;
/// Effort limit of a joint whose URDF gives none (or 0): the largest the model accepts, N m or
/// N, i.e. no torque limit (the planner's torque constraint never binds).
pub const DEFAULT_EFFORT: f64 = 1e7;

/// Which limits of an imported joint were filled in ([`limits_of`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Defaulted {
    /// The velocity limit is [`DEFAULT_VELOCITY`].
    pub velocity: bool,
    /// The acceleration limit is a default.
    pub acceleration: bool,
    /// The jerk limit is a default.
    pub jerk: bool,
    /// The effort limit is [`DEFAULT_EFFORT`].
    pub effort: bool,
}

/// The limits of one imported joint, with the defaults of the module table for what is missing.
pub fn limits_of(j: &super::import::ImportedJoint) -> (JointLimits, Defaulted) {
    let [q_min, q_max] = j
        .position_limits
        .unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
    let velocity = j.max_velocity.unwrap_or(DEFAULT_VELOCITY);
    let acceleration = j
        .max_acceleration
        .unwrap_or(ACCELERATION_PER_VELOCITY * velocity);
    let jerk = j.max_jerk.unwrap_or(JERK_PER_ACCELERATION * acceleration);
    let effort = j.max_effort.unwrap_or(DEFAULT_EFFORT);
    (
        JointLimits {
            q_min,
            q_max,
            velocity,
            acceleration,
            jerk,
            effort,
        },
        Defaulted {
            velocity: j.max_velocity.is_none(),
            acceleration: j.max_acceleration.is_none(),
            jerk: j.max_jerk.is_none(),
            effort: j.max_effort.is_none(),
        },
    )
}

impl ImportedArm {
    /// The arm as a validated [`Model`]: MDH rows, kinds, limits (with the defaults of the
    /// module table), no motor model unless the URDF carries cubearm's, links and boxes in the
    /// MDH link frames, the base boxes moved into MDH frame 0 (`base^-1`), base and tool frames.
    ///
    /// # Errors
    /// [`crate::Error::Model`] (origin: the URDF) for what [`Model::validate`] refuses, e.g.
    /// a position limit beyond +-4 pi, or a merged link whose inertia is not positive definite.
    pub fn to_model(&self) -> Result<Model> {
        let joints = self
            .joints
            .iter()
            .map(|j| {
                let kind = match j.kind {
                    JointKind::Prismatic => model::JointKind::Prismatic,
                    JointKind::Revolute | JointKind::Continuous => model::JointKind::Revolute,
                };
                Joint {
                    name: j.name.clone(),
                    kind,
                    mdh: j.mdh,
                    limits: limits_of(j).0,
                    motor: j.motor.clone(),
                    link: j.link,
                    friction: j.friction,
                    boxes: j.boxes.clone(),
                }
            })
            .collect();
        let to_base = self.base.inverse();
        let m = Model {
            name: self.name.clone(),
            description: self.description.clone().unwrap_or_else(|| {
                format!(
                    "imported from {} (base link {}, tip link {})",
                    Path::new(&self.source)
                        .file_name()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_else(|| self.source.clone()),
                    self.base_link,
                    self.tip_link
                )
            }),
            joints,
            base: self.base,
            tool: self.tool,
            gravity: self
                .gravity
                .unwrap_or_else(|| model::STANDARD_GRAVITY.into()),
            payload: None,
            base_boxes: self
                .base_boxes
                .iter()
                .map(|b| super::shape_box::moved(b, &to_base))
                .collect(),
            skip_pairs: self.skip_pairs.clone(),
        };
        m.validate(&self.source)?;
        Ok(m)
    }
}

impl Model {
    /// Imports the serial chain of a URDF file (see [`crate::urdf::import`] for the choices
    /// made and [`crate::urdf::to_model`] for the limits filled in).
    ///
    /// # Arguments
    /// * `path` - the `.urdf` file (meshes resolved from its directory and
    ///   `options.package_paths`).
    /// * `options` - base and tip links, held joints, package paths, missing-mesh policy.
    ///
    /// # Errors
    /// [`crate::Error::Model`] naming the file, the element and what is wrong.
    pub fn from_urdf(path: &Path, options: &UrdfOptions) -> Result<Model> {
        import_urdf_file(path, options)?.to_model()
    }

    /// As [`Model::from_urdf`] from URDF text; `origin` names it in errors; relative mesh paths
    /// are not resolved (only `package://` through `options.package_paths` and absolute ones).
    ///
    /// # Errors
    /// As [`Model::from_urdf`].
    ///
    /// # Example
    /// ```
    /// use cubearm::urdf::import::UrdfOptions;
    /// let text = r#"<robot name="pendulum"><link name="base"/>
    ///   <link name="arm"><inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
    ///     <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.001"/></inertial></link>
    ///   <joint name="swing" type="continuous"><parent link="base"/><child link="arm"/>
    ///     <axis xyz="0 1 0"/></joint></robot>"#;
    /// let m = cubearm::Model::from_urdf_str(text, "pendulum.urdf", &UrdfOptions::default()).unwrap();
    /// assert!(m.joints[0].limits.is_continuous());
    /// assert!(m.joints[0].motor.is_none());
    /// ```
    pub fn from_urdf_str(text: &str, origin: &str, options: &UrdfOptions) -> Result<Model> {
        import_urdf_str(text, origin, None, options)?.to_model()
    }
}

impl Robot {
    /// A robot from a URDF file (see [`Model::from_urdf`]).
    ///
    /// # Errors
    /// As [`Model::from_urdf`].
    pub fn from_urdf(path: &Path, options: &UrdfOptions) -> Result<Robot> {
        Robot::new(Model::from_urdf(path, options)?)
    }

    /// A robot from URDF text (see [`Model::from_urdf_str`]).
    ///
    /// # Errors
    /// As [`Model::from_urdf`].
    pub fn from_urdf_str(text: &str, origin: &str, options: &UrdfOptions) -> Result<Robot> {
        Robot::new(Model::from_urdf_str(text, origin, options)?)
    }
}
