//! Objective and constraint families of the time-jerk optimal planner, with analytic
//! gradients w.r.t. the interval lengths `h` (paper, section III).
//!
//! * [`objective()`]: `J(h) = kT * N * sum(h) + kJ * sum_j int jerk_j^2 dt`.
//! * Constraint families, each `g(h) >= 0` when feasible, dimensionless, with a dense row-major
//!   Jacobian: [`velocity`], [`acceleration`], [`jerk`], [`position()`],
//!   [`current_candidates`] (the paper's `t*_i` method) and [`current_dense`].
//! * [`Problem`]: builds the spline once per `h` and stacks everything, reusing buffers.
//! * [`dense_check()`]: validation by dense sampling of a spline (the check itself lives in
//!   [`crate::trajectory::dense_check`]).
//!
//! Every family has a row count independent of `h` (needed by SQP solvers): extremes that
//! may or may not exist inside an interval are folded into a per-interval maximum.

mod arm;
mod candidates;
mod current;
mod current_exact;
mod dense_check;
mod dynamics;
mod error;
mod kinematic;
mod limits;
mod nlp;
mod objective;
mod plan;
mod position;
mod problem;
pub mod sqp;
mod start;

pub use candidates::{t_star, Candidate, CandidateKind};
#[cfg(test)]
pub(crate) use current::current_of;
pub use current::{current_candidates, current_dense, current_rows, total_current, CurrentScratch};
pub use current_exact::current_exact;
pub use dense_check::{dense_check, DenseReport};
pub use dynamics::{central_differences, InverseDynamics, NoLoad, TorquePartials};
pub use error::PlanError;
pub use kinematic::{
    acceleration, acceleration_rows, jerk, jerk_rows, velocity, velocity_hull, velocity_hull_rows,
    velocity_rows,
};
pub use limits::{JointLimits, Limits};
pub use nlp::row_name;
pub use objective::{objective, objective_gauss_newton, Weights};
pub use plan::{plan, plan_with, robot_limits, Method, Plan, PlanOptions, PlanStats};
pub use position::{position, position_rows};
pub use problem::{CurrentMode, Evaluation, Layout, Options, Problem, VelocityRows};
pub use start::{balanced, initial_h, refine, segment_times, H_MAX, H_MIN};
