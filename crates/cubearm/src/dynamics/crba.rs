//! The composite rigid body algorithm, in base-frame coordinates.
//!
//! For joint j, the bodies j..n move as one composite body when only joint j moves; its momentum
//! for the unit twist of axis j, projected on axis i <= j, is `M[i][j]`. The composite is kept as
//! mass, first moment and rotational inertia about the base origin, so no 6x6 algebra is needed.
//! Each joint's unit twist at the base origin is `(w, v) = (z, p x z)` for a revolute joint and
//! `(0, z)` for a prismatic one.

use crate::kinematics::chain_poses_into;
use crate::model::{check_len, Frame, JointKind, MAX_DOF};
use crate::robot::Robot;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// The joint-space inertia matrix `M(q)` at `q` (rad or m), into `out` (`dof x dof`, symmetric,
/// so row- and column-major alike): kg m^2 between revolute joints, kg between prismatic ones,
/// kg m across. No allocation.
///
/// # Panics
/// If `q` does not have the robot's dof or `out` holds fewer than `dof^2` numbers.
pub fn mass_matrix_into(robot: &Robot, q: &[f64], out: &mut [f64]) {
    let n = robot.dof();
    check_len("mass_matrix: q", n, q.len());
    assert!(
        out.len() >= n * n,
        "mass_matrix: out must hold {n} x {n} numbers, got {}",
        out.len()
    );
    let mut poses = [Frame::identity(); MAX_DOF];
    chain_poses_into(robot, q, &mut poses);
    let zero = Vector3::zeros();
    let mut twist = [(zero, zero); MAX_DOF];
    for (i, (f, kind)) in poses.iter().zip(&robot.dynamics.kinds).enumerate() {
        let z: Vector3<f64> = f.r.column(2).into_owned();
        twist[i] = match kind {
            JointKind::Revolute => (z, f.p.cross(&z)),
            JointKind::Prismatic => (zero, z),
        };
    }
    let mut mass = 0.0;
    let mut first = Vector3::zeros(); // sum m c, kg m
    let mut rot = Matrix3::zeros(); // inertia about the base origin, kg m^2
    for j in (0..n).rev() {
        let body = &robot.dynamics.bodies[j];
        let f = &poses[j];
        let c = f.p + f.r * body.com;
        mass += body.mass;
        first += body.mass * c;
        rot += f.r * body.inertia * f.r.transpose()
            + body.mass * (Matrix3::identity() * c.dot(&c) - c * c.transpose());
        let (w, v) = twist[j];
        let lin = mass * v + w.cross(&first);
        let ang = rot * w + first.cross(&v);
        for (i, (wi, vi)) in twist[..=j].iter().enumerate() {
            let m = wi.dot(&ang) + vi.dot(&lin);
            out[i * n + j] = m;
            out[j * n + i] = m;
        }
    }
}

/// The joint-space inertia matrix `M(q)` (symmetric positive definite) at `q` (rad or m); see
/// [`mass_matrix_into`], which does not allocate.
///
/// # Panics
/// If `q` does not have the robot's dof.
pub fn mass_matrix(robot: &Robot, q: &[f64]) -> DMatrix<f64> {
    let n = robot.dof();
    let mut buf = [0.0; MAX_DOF * MAX_DOF];
    mass_matrix_into(robot, q, &mut buf);
    DMatrix::from_row_slice(n, n, &buf[..n * n])
}
