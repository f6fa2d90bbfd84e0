//! Reverse-mode derivative of the recursive Newton-Euler algorithm: the gradient of one weighted
//! sum of the joint torques, `c . tau(q, qd, qdd)`, with respect to `q`, `qd` and `qdd`.
//!
//! Why by hand: the planner's current constraint needs exactly this vector-Jacobian product
//! (`c_j = KM_j/G_j sign(tau_j)`) at every interval's `t*` in every evaluation. Central
//! differences cost 24 RNEA calls and a CRBA per point; this adjoint sweep costs about three RNEA
//! calls and is exact. It mirrors the textbook RNEA (Craig) line by line, in reverse, for
//! revolute and prismatic joints.

use crate::kinematics::mdh_transform;
use crate::model::{check_len, JointKind, JointVec, MAX_DOF};
use crate::robot::Robot;
use nalgebra::{Matrix3, Vector3};

/// Torques and the gradient of `c . tau`; see [`rnea_vjp`].
#[derive(Debug, Clone, PartialEq)]
pub struct RneaVjp {
    /// Joint torques `tau`, N m or N (gravity and friction included, as [`super::rnea`]).
    pub tau: JointVec,
    /// `d (c . tau) / d q`, per unit weight.
    pub d_q: JointVec,
    /// `d (c . tau) / d qd`, per unit weight.
    pub d_qd: JointVec,
    /// `d (c . tau) / d qdd` (= `M(q) c`), per unit weight.
    pub d_qdd: JointVec,
}

/// `d/dw [y . (w x (w x p))]` = `y (w.p) + p (y.w) - 2 w (y.p)`.
fn grad_double_cross(y: &Vector3<f64>, w: &Vector3<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    y * w.dot(p) + p * y.dot(w) - w * (2.0 * y.dot(p))
}

/// Inverse dynamics and the gradient of the weighted torque sum `c . tau`.
///
/// # Arguments
/// * `q`, `qd`, `qdd` - joint values (rad or m), velocities, accelerations (the robot's dof).
/// * `c` - weights of the torques (any unit `u`; the gradient is in `u` times the torque
///   derivative's unit).
/// * `with_gravity`, `with_friction` - as [`super::rnea_with`].
///
/// # Returns
/// `tau` and `d(c . tau)/dq`, `d(c . tau)/dqd`, `d(c . tau)/dqdd`. The Coulomb term's sign step
/// contributes nothing (its derivative is zero away from `qd = 0`).
///
/// # Panics
/// If an argument does not have the robot's dof.
///
/// # Example
/// ```
/// use cubearm::dynamics::{mass_matrix, rnea_vjp};
/// let r = cubearm::Robot::powercube6();
/// let q = [0.1, -0.4, 0.3, 0.2, 0.5, -0.1];
/// let c = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
/// let g = rnea_vjp(&r, &q, &[0.0; 6], &[0.0; 6], &c, true, true);
/// let m = mass_matrix(&r, &q); // d tau / d qdd
/// assert!((g.d_qdd[3] - m[(1, 3)]).abs() < 1e-12);
/// ```
pub fn rnea_vjp(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    c: &[f64],
    with_gravity: bool,
    with_friction: bool,
) -> RneaVjp {
    let dof = robot.dof();
    check_len("rnea_vjp: q", dof, q.len());
    check_len("rnea_vjp: qd", dof, qd.len());
    check_len("rnea_vjp: qdd", dof, qdd.len());
    check_len("rnea_vjp: c", dof, c.len());
    let dm = &robot.dynamics;
    let z = Vector3::z();
    let zero = Vector3::zeros();
    const N: usize = MAX_DOF;
    // forward pass, keeping what the adjoint needs
    let mut rot = [Matrix3::zeros(); N];
    let mut pos = [zero; N];
    // d p_i / d q_i of a prismatic joint, in frame i - 1: RotX(alpha) z
    let mut dpos = [zero; N];
    let (mut w, mut wd, mut vd, mut wp) = ([zero; N], [zero; N], [zero; N], [zero; N]);
    let (mut f_body, mut n_body) = ([zero; N], [zero; N]);
    let gravity_acc = if with_gravity {
        -Vector3::from(dm.gravity)
    } else {
        zero
    };
    let prismatic = |i: usize| dm.kinds[i] == JointKind::Prismatic;
    for i in 0..dof {
        let joint = &robot.joints[i];
        let t = mdh_transform(&joint.mdh, joint.kind, q[i]);
        let rt = t.r.transpose();
        let (w0, wd0, vd0) = if i == 0 {
            (zero, zero, gravity_acc)
        } else {
            (w[i - 1], wd[i - 1], vd[i - 1])
        };
        wp[i] = rt * w0;
        vd[i] = rt * (wd0.cross(&t.p) + w0.cross(&w0.cross(&t.p)) + vd0);
        if prismatic(i) {
            w[i] = wp[i];
            wd[i] = rt * wd0;
            vd[i] += 2.0 * w[i].cross(&(z * qd[i])) + z * qdd[i];
            dpos[i] = Vector3::new(0.0, -joint.mdh.sin_alpha, joint.mdh.cos_alpha);
        } else {
            w[i] = wp[i] + z * qd[i];
            wd[i] = rt * wd0 + wp[i].cross(&(z * qd[i])) + z * qdd[i];
        }
        let b = &dm.bodies[i];
        let vdc = wd[i].cross(&b.com) + w[i].cross(&w[i].cross(&b.com)) + vd[i];
        f_body[i] = b.mass * vdc;
        n_body[i] = b.inertia * wd[i] + w[i].cross(&(b.inertia * w[i]));
        rot[i] = t.r;
        pos[i] = t.p;
    }
    // backward pass: link forces f_i and moments n_i
    let (mut f, mut n) = ([zero; N], [zero; N]);
    let mut tau = [0.0; N];
    for i in (0..dof).rev() {
        let b = &dm.bodies[i];
        let (fc, nc) = if i + 1 < dof {
            let fc = rot[i + 1] * f[i + 1];
            (fc, rot[i + 1] * n[i + 1] + pos[i + 1].cross(&fc))
        } else {
            (zero, zero)
        };
        n[i] = n_body[i] + nc + b.com.cross(&f_body[i]);
        f[i] = fc + f_body[i];
        tau[i] = if prismatic(i) { f[i].z } else { n[i].z };
    }
    let (mut d_q, mut d_qd, mut d_qdd) = ([0.0; N], [0.0; N], [0.0; N]);
    // adjoint of the backward pass, base to tip: n_bar_i = c_i z (revolute) + R_i^T n_bar_{i-1},
    // f_bar_i = c_i z (prismatic) + R_i^T (f_bar_{i-1} + n_bar_{i-1} x p_i); joint i's value
    // enters through R_i n_i, R_i f_i (revolute) or p_i (prismatic)
    let (mut f_bar, mut n_bar) = ([zero; N], [zero; N]);
    for i in 0..dof {
        let rt = rot[i].transpose();
        let (a, bf) = if i == 0 {
            (zero, zero)
        } else {
            (
                rt * n_bar[i - 1],
                rt * (f_bar[i - 1] + n_bar[i - 1].cross(&pos[i])),
            )
        };
        if prismatic(i) {
            n_bar[i] = a;
            f_bar[i] = bf + z * c[i];
            if i > 0 {
                // n_bar_{i-1} . (dp x R f_i) = dp . ((R f_i) x n_bar_{i-1})
                d_q[i] += dpos[i].dot(&(rot[i] * f[i]).cross(&n_bar[i - 1]));
            }
        } else {
            n_bar[i] = a + z * c[i];
            f_bar[i] = bf;
            // d(R x)/dq = R (z x x), and y . R (z x x) = ((x x (R^T y)).z
            d_q[i] += n[i].cross(&a).z + f[i].cross(&bf).z;
        }
    }
    // adjoint of the forward pass, tip to base
    let (mut w_bar, mut wd_bar, mut vd_bar) = ([zero; N], [zero; N], [zero; N]);
    for i in (0..dof).rev() {
        let b = &dm.bodies[i];
        // link i's own force and moment
        let fb_bar = f_bar[i] + n_bar[i].cross(&b.com);
        let nb_bar = n_bar[i];
        let vdc_bar = b.mass * fb_bar;
        vd_bar[i] += vdc_bar;
        wd_bar[i] += b.com.cross(&vdc_bar) + b.inertia * nb_bar;
        let iw = b.inertia * w[i];
        w_bar[i] += grad_double_cross(&vdc_bar, &w[i], &b.com)
            + iw.cross(&nb_bar)
            + b.inertia * nb_bar.cross(&w[i]);
        let wp_bar;
        if prismatic(i) {
            // w_i = wp_i; wd_i = R^T wd_{i-1}; vd_i = R^T u_i + 2 w_i x z qd_i + z qdd_i
            d_qdd[i] += vd_bar[i].z;
            d_qd[i] += vd_bar[i].dot(&(2.0 * w[i].cross(&z)));
            wp_bar = w_bar[i] + 2.0 * qd[i] * z.cross(&vd_bar[i]);
            if i > 0 {
                // u_i = wd_{i-1} x p + w_{i-1} x (w_{i-1} x p) + vd_{i-1}, p = p_i(q_i)
                let u_bar = rot[i] * vd_bar[i];
                let e = &dpos[i];
                let du = wd[i - 1].cross(e) + w[i - 1].cross(&w[i - 1].cross(e));
                d_q[i] += u_bar.dot(&du);
            }
        } else {
            // w_i = wp_i + z qd_i;  wd_i = R^T wd_{i-1} + wp_i x z qd_i + z qdd_i
            d_qdd[i] += wd_bar[i].z;
            d_qd[i] += w_bar[i].z + wd_bar[i].dot(&wp[i].cross(&z));
            wp_bar = w_bar[i] + z.cross(&wd_bar[i]) * qd[i];
            // vd_i = R^T u_i;  wp_i = R^T w_{i-1}; d(R^T x)/dq = (R^T x) x z
            let rotated_wd = wd[i] - wp[i].cross(&z) * qd[i] - z * qdd[i];
            d_q[i] +=
                vd_bar[i].cross(&vd[i]).z + wp_bar.cross(&wp[i]).z + wd_bar[i].cross(&rotated_wd).z;
        }
        if i > 0 {
            let r = &rot[i];
            let u_bar = r * vd_bar[i];
            let p = &pos[i];
            vd_bar[i - 1] += u_bar;
            wd_bar[i - 1] += r * wd_bar[i] + p.cross(&u_bar);
            w_bar[i - 1] += r * wp_bar + grad_double_cross(&u_bar, &w[i - 1], p);
        }
    }
    if with_friction {
        super::rnea::add_friction(dm, qd, &mut tau[..dof]);
        for (i, fr) in dm.friction.iter().enumerate() {
            d_qd[i] += c[i] * fr.viscous;
        }
    }
    let take = |a: &[f64; N]| a[..dof].iter().copied().collect();
    RneaVjp {
        tau: take(&tau),
        d_q: take(&d_q),
        d_qd: take(&d_qd),
        d_qdd: take(&d_qdd),
    }
}
