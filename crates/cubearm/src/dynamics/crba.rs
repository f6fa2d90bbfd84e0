//! The composite rigid body algorithm, in base-frame coordinates.
//!
//! For joint j, the bodies j..6 move as one composite body when only joint j moves; its momentum
//! for the unit twist of axis j, projected on axis i <= j, is `M[i][j]`. The composite is kept as
//! mass, first moment and rotational inertia about the base origin, so no 6x6 algebra is needed.

use crate::kinematics::link_poses;
use crate::model::{Robot, DOF};
use nalgebra::{Matrix3, Matrix6, Vector3};

/// The joint-space inertia matrix `M(q)`, kg m^2 (symmetric positive definite), at `q` (rad).
pub fn mass_matrix(robot: &Robot, q: &[f64; DOF]) -> Matrix6<f64> {
    let poses = link_poses(robot, q);
    let mut mass = 0.0;
    let mut first = Vector3::zeros(); // sum m c, kg m
    let mut rot = Matrix3::zeros(); // inertia about the base origin, kg m^2
    let mut out = Matrix6::zeros();
    let mut momentum = [(Vector3::zeros(), Vector3::zeros()); DOF];
    for j in (0..DOF).rev() {
        let body = if j == DOF - 1 {
            &robot.link6_with_payload
        } else {
            &robot.joints[j].link
        };
        let f = &poses[j];
        let c = f.p + f.r * body.com;
        mass += body.mass;
        first += body.mass * c;
        rot += f.r * body.inertia * f.r.transpose()
            + body.mass * (Matrix3::identity() * c.dot(&c) - c * c.transpose());
        let w = f.r.column(2).into_owned();
        let v = f.p.cross(&w);
        let lin = mass * v + w.cross(&first);
        let ang = rot * w + first.cross(&v);
        momentum[j] = (ang, lin);
        for i in 0..=j {
            let zi = poses[i].r.column(2).into_owned();
            let vi = poses[i].p.cross(&zi);
            let (a, l) = momentum[j];
            let m = zi.dot(&a) + vi.dot(&l);
            out[(i, j)] = m;
            out[(j, i)] = m;
        }
    }
    out
}
