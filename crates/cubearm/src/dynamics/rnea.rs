//! Recursive Newton-Euler inverse dynamics over the MDH frames (Craig, eqs. 6.45-6.53).

use crate::kinematics::mdh_transform;
use crate::model::{Inertial, Robot, DOF};
use nalgebra::{Matrix3, Vector3};

/// Inverse dynamics with switches for the gravity and friction terms.
///
/// # Arguments
/// * `q`, `qd`, `qdd` - joint angles (rad), velocities (rad/s), accelerations (rad/s^2).
/// * `with_gravity` - include `G(q)`; `with_friction` - include `F(qd)`.
///
/// # Returns
/// Joint torques, N m.
pub fn rnea_with(
    robot: &Robot,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
    with_gravity: bool,
    with_friction: bool,
) -> [f64; DOF] {
    let z = Vector3::z();
    let mut rot = [Matrix3::zeros(); DOF];
    let mut pos = [Vector3::zeros(); DOF];
    let mut force = [Vector3::zeros(); DOF];
    let mut moment = [Vector3::zeros(); DOF];
    let mut w = Vector3::zeros();
    let mut wd = Vector3::zeros();
    let mut vd = if with_gravity {
        -robot.gravity
    } else {
        Vector3::zeros()
    };
    for i in 0..DOF {
        let t = mdh_transform(&robot.joints[i].mdh, q[i]);
        let rt = t.r.transpose();
        // acceleration of frame i's origin, from the parent's motion (in frame i)
        vd = rt * (wd.cross(&t.p) + w.cross(&w.cross(&t.p)) + vd);
        let w_parent = rt * w;
        w = w_parent + z * qd[i];
        wd = rt * wd + w_parent.cross(&(z * qd[i])) + z * qdd[i];
        let body: &Inertial = if i == DOF - 1 {
            &robot.link6_with_payload
        } else {
            &robot.joints[i].link
        };
        let vdc = wd.cross(&body.com) + w.cross(&w.cross(&body.com)) + vd;
        force[i] = body.mass * vdc;
        moment[i] = body.inertia * wd + w.cross(&(body.inertia * w));
        rot[i] = t.r;
        pos[i] = t.p;
    }
    let mut tau = [0.0; DOF];
    let mut f = Vector3::zeros();
    let mut n = Vector3::zeros();
    for i in (0..DOF).rev() {
        let body = if i == DOF - 1 {
            &robot.link6_with_payload
        } else {
            &robot.joints[i].link
        };
        let (f_child, n_child) = if i + 1 < DOF {
            (
                rot[i + 1] * f,
                rot[i + 1] * n + pos[i + 1].cross(&(rot[i + 1] * f)),
            )
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        n = moment[i] + n_child + body.com.cross(&force[i]);
        f = f_child + force[i];
        tau[i] = n.z;
        if with_friction {
            let fr = &robot.joints[i].friction;
            tau[i] += fr.viscous * qd[i] + fr.coulomb * sign(qd[i]);
        }
    }
    tau
}

/// `sign(x)` with `sign(0) = 0` (Coulomb friction at rest; the planner's velocity kinks).
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Inverse dynamics: the joint torques (N m) for `q` (rad), `qd` (rad/s), `qdd` (rad/s^2),
/// gravity and friction included.
///
/// # Example
/// ```
/// let r = cubearm::Robot::powercube6();
/// let tau = cubearm::dynamics::rnea(&r, &[0.0; 6], &[0.0; 6], &[0.0; 6]);
/// assert!(tau[1].abs() > 1.0); // joint 2 holds the arm against gravity
/// ```
pub fn rnea(robot: &Robot, q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF]) -> [f64; DOF] {
    rnea_with(robot, q, qd, qdd, true, true)
}

/// The gravity torques `G(q)`, N m.
pub fn gravity(robot: &Robot, q: &[f64; DOF]) -> [f64; DOF] {
    rnea_with(robot, q, &[0.0; DOF], &[0.0; DOF], true, false)
}

/// The Coriolis and centripetal torques `C(q, qd) qd`, N m (no gravity, no friction).
pub fn coriolis(robot: &Robot, q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; DOF] {
    rnea_with(robot, q, qd, &[0.0; DOF], false, false)
}

/// `C(q, qd) qd + F(qd) + G(q)`, N m: the torques at zero acceleration.
pub fn nonlinear_effects(robot: &Robot, q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; DOF] {
    rnea_with(robot, q, qd, &[0.0; DOF], true, true)
}
