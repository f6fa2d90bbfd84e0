//! The geometric Jacobian of the tool frame in world axes.

use super::fk::chain;
use crate::model::{check_len, with_dof, Frame, JointKind, Model, MAX_DOF};
use nalgebra::{Matrix6xX, Vector3};

/// Geometric Jacobian of the tool frame at `q` (rad or m) in world axes, into `out`: a 6 x dof
/// matrix, **row-major** (`out[r * dof + c]`), as NumPy holds it. No allocation.
///
/// Rows 0-2 map joint velocities (rad/s or m/s) to the linear velocity of the tool frame's origin
/// (m/s), rows 3-5 to its angular velocity (rad/s), both in world axes (Pinocchio's
/// `LOCAL_WORLD_ALIGNED` of the tool frame, roboticstoolbox's `jacob0`). A revolute column is
/// `(z_i x (p_tool - p_i), z_i)`, a prismatic one `(z_i, 0)`.
///
/// # Panics
/// If `q` does not have the model's dof or `out` holds fewer than `6 * dof` numbers.
pub fn jacobian_into(model: &Model, q: &[f64], out: &mut [f64]) {
    let n = model.dof();
    check_len("jacobian: q", n, q.len());
    assert!(
        out.len() >= 6 * n,
        "jacobian: out must hold 6 x {n} numbers, got {}",
        out.len()
    );
    with_dof!(n, N => columns::<N>(model, q, out))
}

/// The Jacobian of an arm of `N` joints (const-generic so that the loops unroll).
#[inline(always)]
fn columns<const N: usize>(model: &Model, q: &[f64], out: &mut [f64]) {
    let out = &mut out[..6 * N];
    let joints: &[crate::model::Joint; N] = model.joints[..N].try_into().expect("N joints");
    let mut poses = [Frame::identity(); N];
    chain::<N>(model, q, &mut poses);
    // the tool origin, in the base frame
    let flange = poses[N - 1];
    let pe = flange.r * model.tool.p + flange.p;
    let world = model.base.r;
    let rotate = !model.base.is_identity();
    for (i, f) in poses.iter().enumerate() {
        let z: Vector3<f64> = f.r.column(2).into_owned();
        let (mut v, mut w) = match joints[i].kind {
            JointKind::Revolute => (z.cross(&(pe - f.p)), z),
            JointKind::Prismatic => (z, Vector3::zeros()),
        };
        if rotate {
            v = world * v;
            w = world * w;
        }
        for r in 0..3 {
            out[r * N + i] = v[r];
            out[(r + 3) * N + i] = w[r];
        }
    }
}

/// Geometric Jacobian of the tool frame at `q` in world axes (see [`jacobian_into`], which
/// does not allocate).
///
/// # Panics
/// If `q` does not have the model's dof.
pub fn jacobian(model: &Model, q: &[f64]) -> Matrix6xX<f64> {
    let n = model.dof();
    let mut buf = [0.0; 6 * MAX_DOF];
    jacobian_into(model, q, &mut buf);
    Matrix6xX::from_row_slice(&buf[..6 * n])
}
