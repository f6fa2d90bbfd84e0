//! The `Robot`: a [`Model`] with what each algorithm precomputes from it.

use crate::dynamics::DynamicsModel;
use crate::error::Result;
use crate::ik::IkSolver;
use crate::model::{Inertial, Model};

/// A validated [`Model`] together with each algorithm's precomputed data: the IK solver of the
/// arm's class ([`IkSolver::for_model`]) and the constants of the dynamics recursions (with the
/// payload). It derefs to the [`Model`], so every function that takes a `&Model` takes a
/// `&Robot` as well; those that need the precomputed parts (IK, dynamics, plants) take a
/// `&Robot`. Never changes: build another one (e.g. [`Robot::with_payload`]) for a changed arm.
///
/// # Example
/// ```
/// use cubearm::{Model, Robot};
/// let mut m = Model::builtin("powercube6").unwrap();
/// m.gravity = nalgebra::Vector3::zeros(); // change the description, then build the robot
/// let r = Robot::new(m).unwrap();
/// assert_eq!(r.dof(), 6);
/// assert_eq!(r.ik_solver().name(), "opw");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    model: Model,
    ik: IkSolver,
    pub(crate) dynamics: DynamicsModel,
}

impl std::ops::Deref for Robot {
    type Target = Model;
    fn deref(&self) -> &Model {
        &self.model
    }
}

impl AsRef<Model> for Robot {
    fn as_ref(&self) -> &Model {
        &self.model
    }
}

impl Robot {
    /// Validates `model` (origin: its name) and builds what the algorithms precompute.
    ///
    /// # Errors
    /// As [`Model::validate`]. Every valid arm has an IK solver: a closed form where the
    /// geometry has one, else the numerical one ([`IkSolver::for_model`]).
    pub fn new(model: Model) -> Result<Robot> {
        model.validate(&model.name)?;
        Ok(Robot {
            ik: IkSolver::for_model(&model),
            dynamics: DynamicsModel::new(&model),
            model,
        })
    }

    /// Reads a robot file's text (see [`Model::from_toml`]).
    ///
    /// # Errors
    /// As [`Model::from_toml`].
    ///
    /// # Example
    /// ```
    /// let r = cubearm::Robot::from_toml(cubearm::model::builtin_toml("puma560").unwrap(), "puma560.toml").unwrap();
    /// assert_eq!(r.joints[2].mdh.a, 0.4318);
    /// ```
    pub fn from_toml(text: &str, origin: &str) -> Result<Robot> {
        Robot::new(Model::from_toml(text, origin)?)
    }

    /// Reads a robot file from disk (see [`Model::from_file`]).
    ///
    /// # Errors
    /// As [`Model::from_file`].
    pub fn from_file(path: &std::path::Path) -> Result<Robot> {
        Robot::new(Model::from_file(path)?)
    }

    /// A built-in robot by name (see [`crate::model::builtin_names`]).
    ///
    /// # Errors
    /// [`crate::Error::Model`] for an unknown name.
    pub fn builtin(name: &str) -> Result<Robot> {
        Robot::new(Model::builtin(name)?)
    }

    /// The paper's arm, built in (`robots/powercube6.toml`).
    pub fn powercube6() -> Robot {
        Self::builtin("powercube6").expect("the built-in powercube6 file is valid")
    }

    /// The PUMA 560 in Craig's MDH form, built in (`robots/puma560.toml`).
    pub fn puma560() -> Robot {
        Self::builtin("puma560").expect("the built-in puma560 file is valid")
    }

    /// The description.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The description, to change and build another robot from.
    pub fn into_model(self) -> Model {
        self.model
    }

    /// The IK solver of the arm's class.
    pub fn ik_solver(&self) -> &IkSolver {
        &self.ik
    }

    /// A copy with `payload` fixed to the flange (replaces any earlier one).
    ///
    /// # Errors
    /// [`crate::Error::Model`] for a physically impossible payload.
    pub fn with_payload(&self, payload: Inertial) -> Result<Robot> {
        Robot::new(self.model.with_payload(payload)?)
    }
}
