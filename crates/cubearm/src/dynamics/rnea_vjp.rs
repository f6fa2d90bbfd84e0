//! Reverse-mode derivative of the recursive Newton-Euler algorithm: the gradient of one weighted
//! sum of the joint torques, `c . tau(q, qd, qdd)`, with respect to `q`, `qd` and `qdd`.
//!
//! Why by hand: the planner's current constraint needs exactly this vector-Jacobian product
//! (`c_j = KM_j/G_j sign(tau_j)`) at every interval's `t*` in every evaluation. Central
//! differences cost 24 RNEA calls and a CRBA per point; this adjoint sweep costs about three RNEA
//! calls and is exact. It mirrors [`super::rnea_with`] line by line, in reverse.

use crate::kinematics::mdh_transform;
use crate::model::{Inertial, Robot, DOF};
use nalgebra::{Matrix3, Vector3};

/// Torques and the gradient of `c . tau`; see [`rnea_vjp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RneaVjp {
    /// Joint torques `tau`, N m (gravity and friction included, as [`super::rnea`]).
    pub tau: [f64; DOF],
    /// `d (c . tau) / d q`, N m/rad per unit weight.
    pub d_q: [f64; DOF],
    /// `d (c . tau) / d qd`, N m s/rad per unit weight.
    pub d_qd: [f64; DOF],
    /// `d (c . tau) / d qdd` (= `M(q) c`), N m s^2/rad per unit weight.
    pub d_qdd: [f64; DOF],
}

fn body(robot: &Robot, i: usize) -> &Inertial {
    if i == DOF - 1 {
        &robot.link6_with_payload
    } else {
        &robot.joints[i].link
    }
}

/// `d/dw [y . (w x (w x p))]` = `y (w.p) + p (y.w) - 2 w (y.p)`.
fn grad_double_cross(y: &Vector3<f64>, w: &Vector3<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    y * w.dot(p) + p * y.dot(w) - w * (2.0 * y.dot(p))
}

/// Inverse dynamics and the gradient of the weighted torque sum `c . tau`.
///
/// # Arguments
/// * `q`, `qd`, `qdd` - joint angles (rad), velocities (rad/s), accelerations (rad/s^2).
/// * `c` - weights of the torques (any unit `u`; the gradient is in `u` times the torque
///   derivative's unit).
/// * `with_gravity`, `with_friction` - as [`super::rnea_with`].
///
/// # Returns
/// `tau` (N m) and `d(c . tau)/dq`, `d(c . tau)/dqd`, `d(c . tau)/dqdd`. The Coulomb term's
/// sign step contributes nothing (its derivative is zero away from `qd = 0`).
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
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
    c: &[f64; DOF],
    with_gravity: bool,
    with_friction: bool,
) -> RneaVjp {
    let z = Vector3::z();
    let zero = Vector3::zeros();
    // forward pass, keeping what the adjoint needs
    let mut rot = [Matrix3::zeros(); DOF];
    let mut pos = [zero; DOF];
    let (mut w, mut wd, mut vd, mut wp) = ([zero; DOF], [zero; DOF], [zero; DOF], [zero; DOF]);
    let (mut f_body, mut n_body) = ([zero; DOF], [zero; DOF]);
    let gravity_acc = if with_gravity { -robot.gravity } else { zero };
    for i in 0..DOF {
        let t = mdh_transform(&robot.joints[i].mdh, q[i]);
        let rt = t.r.transpose();
        let (w0, wd0, vd0) = if i == 0 {
            (zero, zero, gravity_acc)
        } else {
            (w[i - 1], wd[i - 1], vd[i - 1])
        };
        vd[i] = rt * (wd0.cross(&t.p) + w0.cross(&w0.cross(&t.p)) + vd0);
        wp[i] = rt * w0;
        w[i] = wp[i] + z * qd[i];
        wd[i] = rt * wd0 + wp[i].cross(&(z * qd[i])) + z * qdd[i];
        let b = body(robot, i);
        let vdc = wd[i].cross(&b.com) + w[i].cross(&w[i].cross(&b.com)) + vd[i];
        f_body[i] = b.mass * vdc;
        n_body[i] = b.inertia * wd[i] + w[i].cross(&(b.inertia * w[i]));
        rot[i] = t.r;
        pos[i] = t.p;
    }
    // backward pass: link forces f_i and moments n_i
    let (mut f, mut n) = ([zero; DOF], [zero; DOF]);
    let mut tau = [0.0; DOF];
    for i in (0..DOF).rev() {
        let b = body(robot, i);
        let (fc, nc) = if i + 1 < DOF {
            let fc = rot[i + 1] * f[i + 1];
            (fc, rot[i + 1] * n[i + 1] + pos[i + 1].cross(&fc))
        } else {
            (zero, zero)
        };
        n[i] = n_body[i] + nc + b.com.cross(&f_body[i]);
        f[i] = fc + f_body[i];
        tau[i] = n[i].z;
    }
    let mut out = RneaVjp {
        tau,
        d_q: [0.0; DOF],
        d_qd: [0.0; DOF],
        d_qdd: [0.0; DOF],
    };
    // adjoint of the backward pass, base to tip: n_bar_i = c_i z + R_i^T n_bar_{i-1},
    // f_bar_i = R_i^T (f_bar_{i-1} + n_bar_{i-1} x p_i); R_i's angle enters through R_i n_i, R_i f_i
    let (mut f_bar, mut n_bar) = ([zero; DOF], [zero; DOF]);
    for i in 0..DOF {
        let rt = rot[i].transpose();
        let (a, bf) = if i == 0 {
            (zero, zero)
        } else {
            (
                rt * n_bar[i - 1],
                rt * (f_bar[i - 1] + n_bar[i - 1].cross(&pos[i])),
            )
        };
        n_bar[i] = a + z * c[i];
        f_bar[i] = bf;
        // d(R x)/dq = R (z x x), and y . R (z x x) = ((x x (R^T y)).z
        out.d_q[i] += n[i].cross(&a).z + f[i].cross(&bf).z;
    }
    // adjoint of the forward pass, tip to base
    let (mut w_bar, mut wd_bar, mut vd_bar) = ([zero; DOF], [zero; DOF], [zero; DOF]);
    for i in (0..DOF).rev() {
        let b = body(robot, i);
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
        // w_i = wp_i + z qd_i;  wd_i = R^T wd_{i-1} + wp_i x z qd_i + z qdd_i
        out.d_qdd[i] += wd_bar[i].z;
        out.d_qd[i] += w_bar[i].z + wd_bar[i].dot(&wp[i].cross(&z));
        let wp_bar = w_bar[i] + z.cross(&wd_bar[i]) * qd[i];
        // vd_i = R^T u_i;  wp_i = R^T w_{i-1}; d(R^T x)/dq = (R^T x) x z
        let rotated_wd = wd[i] - wp[i].cross(&z) * qd[i] - z * qdd[i];
        out.d_q[i] +=
            vd_bar[i].cross(&vd[i]).z + wp_bar.cross(&wp[i]).z + wd_bar[i].cross(&rotated_wd).z;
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
        super::rnea::add_friction(robot, qd, &mut out.tau);
        for ((d, ci), j) in out.d_qd.iter_mut().zip(c).zip(&robot.joints) {
            *d += ci * j.friction.viscous;
        }
    }
    out
}
