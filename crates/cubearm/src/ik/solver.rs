//! The IK dispatch: the solver of an arm's class, recognised from its geometry.

use super::numerical::{self, NumericalOptions};
use super::opw::{solve_branches, Unreachable};
use super::select::{filter_into, Filter};
use super::{IkSolutions, IkStatus, OpwGeometry, ThreeParallel};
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
    /// The three-parallel-axes closed form (`three_parallel.rs`): 6 revolute joints, joints 2-4
    /// parallel, joints 5 and 6 perpendicular and meeting (the UR family); up to 8 solutions.
    ThreeParallel(ThreeParallel),
    /// The numerical solver (`numerical/`) for every other arm, redundant ones included:
    /// distinct solutions from deterministic restarts, nearest to `q_ref` first.
    Numerical(NumericalOptions),
    /// No solver for the arm; the text says why. (Every valid model has at least the
    /// numerical one; this variant remains for callers that build a solver by hand.)
    Unsupported(String),
}

impl IkSolver {
    /// The solver of `model`'s class: the first class whose recogniser accepts the geometry,
    /// else [`IkSolver::Unsupported`] with each recogniser's reason.
    ///
    /// Tried in order: OPW, three parallel axes, then the numerical solver for everything else.
    ///
    /// # Example
    /// ```
    /// use cubearm::{ik::IkSolver, Robot};
    /// assert_eq!(IkSolver::for_model(&Robot::powercube6()).name(), "opw");
    /// ```
    pub fn for_model(model: &Model) -> IkSolver {
        if let Ok(g) = OpwGeometry::from_model(model) {
            return IkSolver::Opw(g);
        }
        if let Ok(g) = ThreeParallel::from_model(model) {
            return IkSolver::ThreeParallel(g);
        }
        IkSolver::Numerical(NumericalOptions::default())
    }

    /// Why `model` is of no closed-form class: each recogniser's reason, naming the joint
    /// (empty when one accepts it).
    pub fn why_not_closed_form(model: &Model) -> String {
        let at = |joint: Option<usize>| {
            joint.map_or(String::new(), |j| {
                format!("joint {} ({}): ", j + 1, model.joints[j].name)
            })
        };
        match (
            OpwGeometry::from_model(model),
            ThreeParallel::from_model(model),
        ) {
            (Err((j1, w1)), Err((j2, w2))) => format!(
                "not of the OPW class ({}{w1}); not of the three-parallel-axes class ({}{w2})",
                at(j1),
                at(j2)
            ),
            _ => String::new(),
        }
    }

    /// The class as one word: `opw`, `three_parallel`, `numerical`, `unsupported`.
    pub fn name(&self) -> &'static str {
        match self {
            IkSolver::Opw(_) => "opw",
            IkSolver::ThreeParallel(_) => "three_parallel",
            IkSolver::Numerical(_) => "numerical",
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
    /// * `q_ref` - reference joint values (model's dof): the free values at singular poses
    ///   (closed forms), the first start and the order of the solutions (numerical).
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
                f.add_all(&b.q[..b.len], out);
                f.finish(model, out)
            }
            IkSolver::ThreeParallel(g) => g.solve_into(model, flange, q_ref, out),
            IkSolver::Numerical(opts) => {
                let mut found = numerical::Found::new();
                match numerical::search(model, flange, q_ref, opts, &mut found) {
                    Ok(Ok(())) => {
                        // every representation within the limits, nearest to q_ref first
                        let status = filter_into(model, found.iter(model.dof()), out);
                        out.sort_by_distance(q_ref);
                        status
                    }
                    Ok(Err(status)) => status,
                    // only non-finite inputs get here (the lengths are checked by the caller)
                    Err(e) => IkStatus::NotConverged(format!("no search: {e}")),
                }
            }
            IkSolver::Unsupported(why) => IkStatus::Unsupported(why.clone()),
        }
    }
}
