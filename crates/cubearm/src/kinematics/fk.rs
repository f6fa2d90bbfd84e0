//! Forward kinematics over the MDH rows, with the base and tool frames.

use crate::model::{check_len, with_dof, Frame, Joint, JointKind, MdhRow, Model, MAX_DOF};
use arrayvec::ArrayVec;
use nalgebra::{Matrix3, Vector3};

/// Link poses, one per joint (at most [`MAX_DOF`]), on the stack.
pub type LinkPoses = ArrayVec<Frame, MAX_DOF>;

/// The transform of one MDH row at joint value `q` (rad or m):
/// `RotX(alpha) TransX(a) RotZ(theta) TransZ(d)` with `theta = theta_offset + q` for a revolute
/// joint, `d + q` in place of `d` for a prismatic one.
#[inline]
pub fn mdh_transform(row: &MdhRow, kind: JointKind, q: f64) -> Frame {
    let (theta, d) = match kind {
        JointKind::Revolute => (row.theta_offset + q, row.d),
        JointKind::Prismatic => (row.theta_offset, row.d + q),
    };
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = (row.sin_alpha, row.cos_alpha);
    Frame {
        r: Matrix3::new(ct, -st, 0.0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca),
        p: Vector3::new(row.a, -sa * d, ca * d),
    }
}

/// The link frames of an arm of `N` joints in the base frame at `q`, into `out` (const-generic
/// so that the product unrolls; see `model::with_dof`).
#[inline(always)]
pub(crate) fn chain<const N: usize>(model: &Model, q: &[f64], out: &mut [Frame]) {
    let joints: &[Joint; N] = model.joints[..N].try_into().expect("N joints");
    let q: &[f64; N] = q.try_into().expect("N joint values");
    let mut acc = mdh_transform(&joints[0].mdh, joints[0].kind, q[0]);
    out[0] = acc;
    for i in 1..N {
        acc = acc.compose(&mdh_transform(&joints[i].mdh, joints[i].kind, q[i]));
        out[i] = acc;
    }
}

/// Poses of the link frames in the **base** frame (MDH frame 0) at `q`, into `out[..dof]`.
#[inline]
pub(crate) fn chain_poses_into(model: &Model, q: &[f64], out: &mut [Frame]) {
    with_dof!(model.dof(), N => chain::<N>(model, q, out))
}

/// The flange pose of an arm of `N` joints in the base frame at `q`.
#[inline(always)]
fn flange_in_base<const N: usize>(model: &Model, q: &[f64]) -> Frame {
    let joints: &[Joint; N] = model.joints[..N].try_into().expect("N joints");
    let q: &[f64; N] = q.try_into().expect("N joint values");
    let mut acc = mdh_transform(&joints[0].mdh, joints[0].kind, q[0]);
    for i in 1..N {
        acc = acc.compose(&mdh_transform(&joints[i].mdh, joints[i].kind, q[i]));
    }
    acc
}

/// Poses of the link frames in the **world** frame at `q` (rad or m, the model's dof), into
/// `out[..dof]`; the last one is the flange. No allocation.
///
/// # Panics
/// If `q` or `out` is shorter than the model's dof (`q` must have exactly the dof).
pub fn link_poses_into(model: &Model, q: &[f64], out: &mut [Frame]) {
    check_len("link_poses: q", model.dof(), q.len());
    chain_poses_into(model, q, out);
    if !model.base.is_identity() {
        for f in &mut out[..model.dof()] {
            *f = model.base.compose(f);
        }
    }
}

/// Poses of the link frames in the world frame at `q` (rad or m); the last one is the flange.
///
/// # Panics
/// If `q` does not have the model's dof.
pub fn link_poses(model: &Model, q: &[f64]) -> LinkPoses {
    let mut out = [Frame::identity(); MAX_DOF];
    link_poses_into(model, q, &mut out);
    out[..model.dof()].iter().copied().collect()
}

/// The flange pose (last link frame) in the world frame at `q` (rad or m).
///
/// # Panics
/// If `q` does not have the model's dof.
pub fn flange_pose(model: &Model, q: &[f64]) -> Frame {
    check_len("flange_pose: q", model.dof(), q.len());
    let f = with_dof!(model.dof(), N => flange_in_base::<N>(model, q));
    if model.base.is_identity() {
        f
    } else {
        model.base.compose(&f)
    }
}

/// The tool pose in the world frame at `q` (rad or m): `base * T_01 ... T_{n-1,n} * tool`.
///
/// # Panics
/// If `q` does not have the model's dof.
///
/// # Example
/// ```
/// let r = cubearm::Robot::powercube6();
/// let t = cubearm::kinematics::fk(&r, &[0.0; 6]);
/// assert!((t.p - nalgebra::Vector3::new(0.29, 0.0, 0.987)).norm() < 1e-12);
/// ```
pub fn fk(model: &Model, q: &[f64]) -> Frame {
    check_len("fk: q", model.dof(), q.len());
    let f = flange_pose(model, q);
    if model.tool.is_identity() {
        f
    } else {
        f.compose(&model.tool)
    }
}
