//! A dense SQP method for smooth (and mildly nonsmooth) inequality-constrained problems:
//! `min f(x)  s.t.  g(x) >= 0,  lo <= x <= hi`.
//!
//! * Quasi-Newton: a damped BFGS matrix (Powell's damping keeps it positive definite), in
//!   variables scaled by their start value so that the identity is a sensible first guess.
//! * Subproblem: the strictly convex QP of [`qp`] (Goldfarb-Idnani dual active set); when the
//!   linearised rows are inconsistent, an elastic QP relaxes the violated rows in proportion
//!   to their violation (one extra variable, heavily penalised), as SLSQP does.
//! * Globalisation: the l1 merit function `f + sum_r rho_r max(0, -g_r)` with multiplier-based
//!   penalties and an Armijo backtracking line search.
//! * Termination: [`SqpStatus::Converged`] when the iterate is feasible within `feas_tol` and the
//!   QP's predicted change `|grad f . d| + sum_r lambda_r |g_r|` is below `tol` (relative to
//!   `|f|`), otherwise a reason ([`SqpStatus`]).

mod bfgs;
pub mod qp;
mod solve;

pub use solve::{solve, Nlp, SqpResult, SqpSettings, SqpStatus};
