//! The IK dispatch: the solver of an arm's class, recognised from its geometry.

use super::opw::{solve_branches, Unreachable};
use super::select::Filter;
use super::{IkSolutions, IkStatus, OpwGeometry};
use crate::model::{Frame, Model};

/// The IK solver of one arm, chosen by [`IkSolver::for_model`] from the geometry (never the
/// name). One variant per class, each in its own file; a class is added by a variant, its
/// recogniser in `for_model` and its arm in [`IkSolver::solve_into`], which hands the raw
/// solutions to the shared limit filter.
// one value per robot: its size does not matter, and boxing the geometry would add an
// indirection to every IK call
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum IkSolver {
    /// The OPW closed form (`opw.rs`): 6 revolute joints, joint 2 perpendicular to joint 1, joint
    /// 3 parallel to joint 2, a spherical wrist; up to 8 solutions.
    Opw(OpwGeometry),
    /// No solver of the arm's class yet; the text says why the arm fits none.
    Unsupported(String),
}

impl IkSolver {
    /// The solver of `model`'s class: the first class whose recogniser accepts the geometry,
    /// else [`IkSolver::Unsupported`] with each recogniser's reason.
    pub fn for_model(model: &Model) -> IkSolver {
        match OpwGeometry::from_model(model) {
            Ok(g) => IkSolver::Opw(g),
            Err((joint, why)) => {
                let at = joint.map_or(String::new(), |j| {
                    format!("joint {} ({}): ", j + 1, model.joints[j].name)
                });
                IkSolver::Unsupported(format!(
                    "the arm is not of the OPW class ({at}{why}); \
                     no other IK class is available yet"
                ))
            }
        }
    }

    /// The class as one word: `opw`, `unsupported`.
    pub fn name(&self) -> &'static str {
        match self {
            IkSolver::Opw(_) => "opw",
            IkSolver::Unsupported(_) => "unsupported",
        }
    }

    /// Every solution within the joint limits for the **flange** pose `flange` in the **base**
    /// frame (MDH frame 0), into `out` (reset to the model's dof first). Use
    /// [`super::ik_into`] for a tool pose in the world frame.
    ///
    /// # Arguments
    /// * `model` - the arm the solver was built for (its geometry and limits are the solver's,
    ///   taken from that model; this one names the joints in messages).
    /// * `q_ref` - reference joint values (model's dof): the free values at singular poses.
    ///
    /// # Returns
    /// The [`IkStatus`]: the count, or why there is no solution.
    pub fn solve_into(
        &self,
        model: &Model,
        flange: &Frame,
        q_ref: &[f64],
        out: &mut IkSolutions,
    ) -> IkStatus {
        out.reset(model.dof());
        match self {
            IkSolver::Opw(g) => {
                let b = solve_branches(g, model, flange, q_ref);
                if b.len == 0 {
                    return IkStatus::OutOfReach(match b.unreachable {
                        Some(Unreachable::InsideShoulderOffset { distance, offset }) => format!(
                            "the wrist centre is {distance:.4} m from the joint 1 axis, inside the shoulder offset of {offset:.4} m"
                        ),
                        Some(Unreachable::OutOfReach { distance, min, max }) => format!(
                            "the wrist centre is {distance:.4} m from the shoulder, the arm reaches {min:.4} to {max:.4} m"
                        ),
                        None => "no branch reaches the pose".to_string(),
                    });
                }
                let mut f = Filter::new(&g.ranges, out);
                for q in &b.q[..b.len] {
                    f.add(q, out);
                }
                f.finish(model, out)
            }
            IkSolver::Unsupported(why) => IkStatus::Unsupported(why.clone()),
        }
    }
}
