//! Rigid-body dynamics (the paper's section II-C): `tau = M(q) qdd + C(q, qd) qd + F(qd) + G(q)`.
//!
//! * [`rnea`]: inverse dynamics by the recursive Newton-Euler algorithm (Craig's MDH recursion),
//!   and [`rnea_batch`] for many states at once;
//! * [`rnea_vjp`]: the gradient of a weighted torque sum `c . tau` by one adjoint sweep;
//! * [`mass_matrix`]: the joint-space inertia matrix by the composite rigid body algorithm;
//! * [`forward_dynamics`]: `qdd = M^-1 (tau - C qd - F - G)`.
//!
//! Gravity comes from the robot file, link 6 includes the payload, and friction
//! (`F = viscous qd + coulomb sign(qd)`, zero for the paper's arm) enters [`rnea`] and
//! [`forward_dynamics`] but not [`coriolis`] or [`gravity`].

mod crba;
mod forward;
mod lanes;
mod rnea;
mod rnea_vjp;
mod sincos;

pub use crba::mass_matrix;
pub use forward::forward_dynamics;
pub(crate) use rnea::sign as rnea_sign;
pub(crate) use rnea::RneaModel;
pub use rnea::{
    coriolis, gravity, nonlinear_effects, rnea, rnea_batch, rnea_batch_with, rnea_with,
};
pub use rnea_vjp::{rnea_vjp, RneaVjp};
