//! Rigid-body dynamics (the paper's section II-C): `tau = M(q) qdd + C(q, qd) qd + F(qd) + G(q)`,
//! for any number of revolute and prismatic joints.
//!
//! * [`rnea`]: inverse dynamics by the recursive Newton-Euler algorithm (Craig's MDH recursion),
//!   and [`rnea_batch`] for many states at once;
//! * [`rnea_vjp`]: the gradient of a weighted torque sum `c . tau` by one adjoint sweep;
//! * [`mass_matrix`]: the joint-space inertia matrix by the composite rigid body algorithm;
//! * [`forward_dynamics`]: `qdd = M^-1 (tau - C qd - F - G)`.
//!
//! Each takes the [`crate::Robot`], which holds the constants built once from the model
//! ([`DynamicsModel`]): gravity (world frame in the model, turned into the base frame), the last
//! link with the payload merged in, friction (`F = viscous qd + coulomb sign(qd)`, zero for the
//! paper's arm), which enters [`rnea`] and [`forward_dynamics`] but not [`coriolis`] or
//! [`gravity`]. Torques are in N m for revolute joints and N for prismatic ones.

mod cholesky;
mod constants;
mod crba;
mod forward;
mod lanes;
mod rnea;
mod rnea_vjp;
mod sincos;

pub(crate) use cholesky::Cholesky;
pub use constants::DynamicsModel;
pub use crba::{mass_matrix, mass_matrix_into};
pub use forward::forward_dynamics;
pub(crate) use rnea::sign as rnea_sign;
pub use rnea::{
    coriolis, gravity, nonlinear_effects, rnea, rnea_batch, rnea_batch_with, rnea_with,
};
pub use rnea_vjp::{rnea_vjp, RneaVjp};
