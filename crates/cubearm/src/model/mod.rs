//! The constant description of a serial arm (the paper's Tables I-V) and its robot file.
//!
//! A [`Model`] holds 1 to [`MAX_DOF`] joints (each a modified DH row, revolute or prismatic,
//! with its limits, an optional motor model, the link's inertia, friction and collision boxes),
//! the base and tool frames, gravity, an optional payload, the base's boxes and the body pairs
//! the self-collision check skips. It is built from
//! a TOML robot file ([`Model::from_toml`]) or in code, validated ([`Model::validate`], with the
//! physical ranges of [`ranges`]), and never changes; algorithms that need scratch space keep it
//! beside the model. This module stands on [`crate::error`] alone: whatever an algorithm
//! precomputes from a model is built by that algorithm's module ([`crate::Robot`] holds them).
//!
//! # Frames (the one convention every module follows)
//! * **World frame**: the frame of the cell. Gravity, environment boxes, task targets and every
//!   pose the API returns are in it.
//! * **Base frame** (MDH frame 0): where the chain starts; [`Model::base`] is its pose in the
//!   world (identity by default). The base's own boxes ([`Model::base_boxes`]) are fixed in it.
//! * **Link frame i** (i = 1..n): MDH frame i, placed by rows 1..i (Craig:
//!   `T_{i-1,i} = RotX(alpha) TransX(a) RotZ(theta) TransZ(d)`); link i's inertia and boxes are
//!   fixed in it. Frame n is the **flange**; a payload is fixed in it.
//! * **Tool frame**: [`Model::tool`] is its pose in the flange frame (identity by default).
//!
//! So `fk(q) = base * T_01(q1) * ... * T_{n-1,n}(qn) * tool` is the tool frame in the world,
//! the Jacobian maps joint velocities to the tool frame origin's linear and angular velocity in
//! world axes, link poses and boxes are in the world, and IK takes the tool pose in the world
//! (it solves for the flange pose `base^-1 * T * tool^-1`).
//!
//! # Joint variables
//! A revolute joint's variable (rad) adds to `theta`, a prismatic joint's (m) to `d`; a
//! continuous joint is revolute with infinite limits ([`JointKind`]). Joint-indexed values
//! (velocities, torques, limits) are in the joint variable's units: rad or m, N m or N.

mod builtin;
mod description;
mod frame;
mod inertial;
mod joint;
pub mod ranges;
mod skip_pair;
mod toml_file;
mod toml_section;
mod validate;

pub use builtin::{builtin_names, builtin_toml};
pub use description::{Model, STANDARD_GRAVITY};
pub use frame::{matrix_to_rpy, rpy_to_matrix, Frame};
pub use inertial::Inertial;
pub use joint::{Friction, Joint, JointKind, JointLimits, MdhRow, Motor, Obb};
pub use skip_pair::{body_name, parse_body_name, SkipPair};

/// Largest number of joints a model may have. Chosen: 16, above every serial arm in common use
/// (7 for redundant arms, 10 or so for arms on linear axes or torsos); the algorithms keep
/// per-joint scratch in fixed arrays of this size on the stack, so no call allocates.
pub const MAX_DOF: usize = 16;

/// A joint-indexed vector on the stack (at most [`MAX_DOF`] entries, as many as the model has
/// joints): what the per-configuration functions return. Derefs to `&[f64]`.
pub type JointVec = arrayvec::ArrayVec<f64, MAX_DOF>;

/// Evaluates `$body` with a `const $N: usize` equal to the runtime joint count `$n` (1 to
/// [`MAX_DOF`]): the hot kernels are const-generic over the joint count and compiled once per
/// count, so their loops unroll and their per-joint values stay in registers as they did when the
/// count was the constant 6 (a runtime-bound loop over `MAX_DOF`-sized arrays made the RNEA 1.6x
/// slower on the 6-joint arms).
///
/// # Panics
/// For a count outside 1 to [`MAX_DOF`] (a validated model has none).
macro_rules! with_dof {
    ($n:expr, $N:ident => $body:expr) => {
        match $n {
            1 => {
                const $N: usize = 1;
                $body
            }
            2 => {
                const $N: usize = 2;
                $body
            }
            3 => {
                const $N: usize = 3;
                $body
            }
            4 => {
                const $N: usize = 4;
                $body
            }
            5 => {
                const $N: usize = 5;
                $body
            }
            6 => {
                const $N: usize = 6;
                $body
            }
            7 => {
                const $N: usize = 7;
                $body
            }
            8 => {
                const $N: usize = 8;
                $body
            }
            9 => {
                const $N: usize = 9;
                $body
            }
            10 => {
                const $N: usize = 10;
                $body
            }
            11 => {
                const $N: usize = 11;
                $body
            }
            12 => {
                const $N: usize = 12;
                $body
            }
            13 => {
                const $N: usize = 13;
                $body
            }
            14 => {
                const $N: usize = 14;
                $body
            }
            15 => {
                const $N: usize = 15;
                $body
            }
            16 => {
                const $N: usize = 16;
                $body
            }
            n => panic!(
                "{n} joints: cubearm handles 1 to {}",
                $crate::model::MAX_DOF
            ),
        }
    };
}
pub(crate) use with_dof;

/// Panics unless `got == expected`, naming the argument: the length check of every function that
/// takes joint values (`what` e.g. `"fk: q"`).
#[inline]
#[track_caller]
pub(crate) fn check_len(what: &str, expected: usize, got: usize) {
    if got != expected {
        panic!("{what}: expected {expected} joint values, got {got}");
    }
}
