//! Recursive Newton-Euler inverse dynamics over the MDH frames (Craig, eqs. 6.45-6.53).
//!
//! Written for speed, with the same torques as the textbook form (to rounding):
//! * each MDH rotation `RotX(alpha) RotZ(theta)` is applied as two planar rotations, and the
//!   origin offset `p = RotX(alpha) (a, 0, d)` is crossed in the frame between them, where its
//!   y is zero, instead of building and multiplying 3x3 matrices;
//! * each link enters through its mass, first moment `m c` and inertia about the joint frame's
//!   origin (built once with the robot, [`RneaModel`]), so the backward pass needs no `c x F`;
//! * joint 1's parent (the base) does not move, and only the z moment of link 1 is needed;
//! * the six sines and cosines come four at a time from `sincos` (vector code, within ~1 ulp of
//!   libm) instead of six libm calls, which had cost as much as the rest of a batch;
//! * the recursion is generic over the number type, so [`rnea_batch_with`] runs it on four
//!   states at once ([`F64x4`] lanes) with the same operations in the same order: a batch gives
//!   bit-for-bit the torques of single calls. Both are compiled a second time for AVX2, picked
//!   at run time (the wheel targets baseline x86-64); there is no fused multiply-add, so the two
//!   copies round alike too.
//!
//! Everything is on the stack: no allocation per call.

use super::lanes::{F64x4, Real, V3};
use super::sincos::{sin_cos4, sin_cos6};
use crate::model::{Inertial, Joint, Robot, DOF};

/// One joint's constants of the recursion.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RneaJoint {
    /// `sin(alpha)`, `cos(alpha)` of the MDH row.
    sa: f64,
    ca: f64,
    /// MDH `a` and `d`, m.
    a: f64,
    d: f64,
    /// Constant added to the joint angle, rad.
    theta_offset: f64,
    /// Link mass, kg.
    mass: f64,
    /// First moment `m c` in the link frame, kg m.
    mc: [f64; 3],
    /// Inertia about the link frame's origin, `[xx, yy, zz, xy, xz, yz]`, kg m^2.
    io: [f64; 6],
}

/// The constant part of the recursion, derived from the robot's MDH rows and links (link 6 with
/// the payload); built by the robot's constructors.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RneaModel {
    joints: [RneaJoint; DOF],
}

impl RneaModel {
    /// The constants of `joints`, with `link6` (link 6 and the payload) in place of the last link.
    pub(crate) fn new(joints: &[Joint; DOF], link6: &Inertial) -> Self {
        RneaModel {
            joints: std::array::from_fn(|i| {
                let row = &joints[i].mdh;
                let b = if i == DOF - 1 { link6 } else { &joints[i].link };
                let (m, c, ic) = (b.mass, b.com, &b.inertia);
                // parallel axis theorem: I_o = I_c + m (|c|^2 E - c c^T); the tensor is
                // symmetric (the robot file gives six numbers), so its upper triangle is kept
                RneaJoint {
                    sa: row.sin_alpha,
                    ca: row.cos_alpha,
                    a: row.a,
                    d: row.d,
                    theta_offset: row.theta_offset,
                    mass: m,
                    mc: [m * c.x, m * c.y, m * c.z],
                    io: [
                        ic[(0, 0)] + m * (c.y * c.y + c.z * c.z),
                        ic[(1, 1)] + m * (c.x * c.x + c.z * c.z),
                        ic[(2, 2)] + m * (c.x * c.x + c.y * c.y),
                        ic[(0, 1)] - m * c.x * c.y,
                        ic[(0, 2)] - m * c.x * c.z,
                        ic[(1, 2)] - m * c.y * c.z,
                    ],
                }
            }),
        }
    }
}

/// The torques (N m) without friction, for `sc[i] = (sin, cos)` of joint `i`'s angle (offset
/// included), `qd` (rad/s), `qdd` (rad/s^2), and `vd0` the base's linear acceleration
/// (`-gravity`, or zero), m/s^2. Inlined into each caller so that it is compiled for the
/// caller's number type and target features.
#[inline(always)]
fn recursion<S: Real>(
    m: &RneaModel,
    sc: &[(S, S); DOF],
    qd: &[S; DOF],
    qdd: &[S; DOF],
    vd0: [f64; 3],
) -> [S; DOF] {
    let zero = S::splat(0.0);
    let j = &m.joints[0];
    // link 1: the base does not move, so w = qd z and wd = qdd z; its force is never needed
    // (the base takes it) and of its moment only z, where w x (I w) vanishes
    let (s, c) = sc[0];
    let mut w = V3::new(zero, zero, qd[0]);
    let mut wd = V3::new(zero, zero, qdd[0]);
    let ga = [
        vd0[0],
        vd0[1] * j.ca + vd0[2] * j.sa,
        vd0[2] * j.ca - vd0[1] * j.sa,
    ];
    let mut vd = V3::<S>::splat(ga).rot_z_t(s, c);
    let mut force = [V3::new(zero, zero, zero); DOF];
    let mut moment = force;
    moment[0].z = qdd[0] * j.io[2] + (vd.y * j.mc[0] - vd.x * j.mc[1]);
    for i in 1..DOF {
        let j = &m.joints[i];
        let (s, c) = sc[i];
        // the parent's motion in the frame rotated by alpha, where p = (a, 0, d)
        let wa = w.rot_x_t(j.sa, j.ca);
        let wda = wd.rot_x_t(j.sa, j.ca);
        let vda = vd.rot_x_t(j.sa, j.ca);
        // origin acceleration: vd + wd x p + w x (w x p)
        let acc = vda
            .add(wda.cross_ad(j.a, j.d))
            .add(wa.cross(wa.cross_ad(j.a, j.d)));
        // then about z by theta: w = R^T w_p + qd z, wd = R^T wd_p + (R^T w_p) x qd z + qdd z
        let wp = wa.rot_z_t(s, c);
        let wdp = wda.rot_z_t(s, c);
        w = V3::new(wp.x, wp.y, wp.z + qd[i]);
        wd = V3::new(wdp.x + wp.y * qd[i], wdp.y - wp.x * qd[i], wdp.z + qdd[i]);
        vd = acc.rot_z_t(s, c);
        // the link's force and its moment about the frame origin
        force[i] = vd
            .scale(j.mass)
            .add(wd.cross_c(j.mc))
            .add(w.cross(w.cross_c(j.mc)));
        moment[i] = wd
            .sym_mul(&j.io)
            .add(w.cross(w.sym_mul(&j.io)))
            .add(vd.c_cross(j.mc));
    }
    let mut tau = [zero; DOF];
    let mut f = force[DOF - 1];
    let mut n = moment[DOF - 1];
    tau[DOF - 1] = n.z;
    for i in (0..DOF - 1).rev() {
        // the child's force and moment brought into frame i: RotZ(theta) first, the offset
        // (a, 0, d) crossed in between, RotX(alpha) last; for i = 0 only n.z is live (the
        // compiler drops the rest)
        let j = &m.joints[i + 1];
        let (s, c) = sc[i + 1];
        let g = f.rot_z(s, c);
        let h = n.rot_z(s, c).add(g.ad_cross(j.a, j.d));
        f = g.rot_x(j.sa, j.ca).add(force[i]);
        n = h.rot_x(j.sa, j.ca).add(moment[i]);
        tau[i] = n.z;
    }
    tau
}

/// `(sin, cos)` of each joint's angle `q[i]` (rad) plus its offset.
#[inline(always)]
fn angles(m: &RneaModel, q: &[f64]) -> [(f64, f64); DOF] {
    let mut x = [0.0; DOF];
    for i in 0..DOF {
        x[i] = m.joints[i].theta_offset + q[i];
    }
    let (s, c) = sin_cos6(x);
    let mut sc = [(0.0, 0.0); DOF];
    for i in 0..DOF {
        sc[i] = (s[i], c[i]);
    }
    sc
}

/// The base's linear acceleration that stands for gravity, m/s^2.
fn base_acceleration(robot: &Robot, with_gravity: bool) -> [f64; 3] {
    if with_gravity {
        let g = &robot.gravity;
        [-g.x, -g.y, -g.z]
    } else {
        [0.0; 3]
    }
}

/// Adds `F(qd)` to `tau` (N m).
#[inline(always)]
pub(super) fn add_friction(robot: &Robot, qd: &[f64], tau: &mut [f64]) {
    for i in 0..DOF {
        let fr = &robot.joints[i].friction;
        tau[i] += fr.viscous * qd[i] + fr.coulomb * sign(qd[i]);
    }
}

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
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { single_avx2(robot, q, qd, qdd, with_gravity, with_friction) };
    }
    single(robot, q, qd, qdd, with_gravity, with_friction)
}

/// [`single`] compiled for AVX2: its three-operand instructions spare the register copies that
/// the SSE2 form of the (partly vectorised) recursion needs.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn single_avx2(
    robot: &Robot,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
    with_gravity: bool,
    with_friction: bool,
) -> [f64; DOF] {
    single(robot, q, qd, qdd, with_gravity, with_friction)
}

/// One state's torques (N m), see [`rnea_with`].
#[inline(always)]
fn single(
    robot: &Robot,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
    with_gravity: bool,
    with_friction: bool,
) -> [f64; DOF] {
    let m = &robot.rnea;
    let mut tau = recursion(
        m,
        &angles(m, q),
        qd,
        qdd,
        base_acceleration(robot, with_gravity),
    );
    if with_friction {
        add_friction(robot, qd, &mut tau);
    }
    tau
}

/// Inverse dynamics of many states: [`rnea_with`] for each row of the row-major `(n, 6)` arrays
/// `q` (rad), `qd` (rad/s), `qdd` (rad/s^2), written into the same rows of `tau` (N m).
///
/// Four states go through the recursion at once (vector lanes; AVX2 is used when the CPU has
/// it), which makes a long batch about twice as fast per state as single calls; the torques are
/// bit-for-bit those of [`rnea_with`].
///
/// # Panics
/// When the four slices do not have the same length, a multiple of 6.
///
/// # Example
/// ```
/// let r = cubearm::Robot::powercube6();
/// let q = [0.1; 12]; // two states
/// let z = [0.0; 12];
/// let mut tau = [0.0; 12];
/// cubearm::dynamics::rnea_batch_with(&r, &q, &z, &z, true, true, &mut tau);
/// assert_eq!(tau[6..], cubearm::dynamics::gravity(&r, &[0.1; 6])[..]);
/// ```
pub fn rnea_batch_with(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    with_gravity: bool,
    with_friction: bool,
    tau: &mut [f64],
) {
    assert!(
        q.len() % DOF == 0 && qd.len() == q.len() && qdd.len() == q.len() && tau.len() == q.len(),
        "rnea_batch_with: q, qd, qdd and tau must have the same length, a multiple of {DOF}; \
         got {}, {}, {}, {}",
        q.len(),
        qd.len(),
        qdd.len(),
        tau.len()
    );
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { batch_avx2(robot, q, qd, qdd, with_gravity, tau) };
    } else {
        batch(robot, q, qd, qdd, with_gravity, tau);
    }
    #[cfg(not(target_arch = "x86_64"))]
    batch(robot, q, qd, qdd, with_gravity, tau);
    if with_friction {
        for (t, v) in tau.chunks_exact_mut(DOF).zip(qd.chunks_exact(DOF)) {
            add_friction(robot, v, t);
        }
    }
}

/// [`batch`] compiled for AVX2: one instruction per [`F64x4`] operation instead of two.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn batch_avx2(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    with_gravity: bool,
    tau: &mut [f64],
) {
    batch(robot, q, qd, qdd, with_gravity, tau)
}

/// The torques without friction of every row, four rows at a time, the last `n % 4` one by one.
#[inline(always)]
fn batch(robot: &Robot, q: &[f64], qd: &[f64], qdd: &[f64], with_gravity: bool, tau: &mut [f64]) {
    const L: usize = 4;
    const BLOCK: usize = L * DOF;
    let m = &robot.rnea;
    let vd0 = base_acceleration(robot, with_gravity);
    let blocks = q.len() / BLOCK * BLOCK;
    let (q4, q1) = q.split_at(blocks);
    let (qd4, qd1) = qd.split_at(blocks);
    let (qdd4, qdd1) = qdd.split_at(blocks);
    let (t4, t1) = tau.split_at_mut(blocks);
    for (((q, qd), qdd), t) in q4
        .chunks_exact(BLOCK)
        .zip(qd4.chunks_exact(BLOCK))
        .zip(qdd4.chunks_exact(BLOCK))
        .zip(t4.chunks_exact_mut(BLOCK))
    {
        // transpose the 4 x 6 block: lane l of joint i is row l's element i (plain loops: the
        // closures of array::from_fn were not inlined into the AVX2 copy)
        let zero = F64x4::splat(0.0);
        let mut sc = [(zero, zero); DOF];
        let mut qdv = [zero; DOF];
        let mut qddv = [zero; DOF];
        for i in 0..DOF {
            let mut x = [0.0; L];
            for l in 0..L {
                x[l] = m.joints[i].theta_offset + q[l * DOF + i];
                qdv[i].0[l] = qd[l * DOF + i];
                qddv[i].0[l] = qdd[l * DOF + i];
            }
            let (s, c) = sin_cos4(x);
            sc[i] = (F64x4(s), F64x4(c));
        }
        let out = recursion(m, &sc, &qdv, &qddv, vd0);
        for i in 0..DOF {
            for l in 0..L {
                t[l * DOF + i] = out[i].0[l];
            }
        }
    }
    for (((q, qd), qdd), t) in q1
        .chunks_exact(DOF)
        .zip(qd1.chunks_exact(DOF))
        .zip(qdd1.chunks_exact(DOF))
        .zip(t1.chunks_exact_mut(DOF))
    {
        let row = |a: &[f64]| -> [f64; DOF] { a.try_into().expect("a row of 6") };
        t.copy_from_slice(&recursion(m, &angles(m, q), &row(qd), &row(qdd), vd0));
    }
}

/// [`rnea_batch_with`] with gravity and friction: the torques (N m) of each row of the row-major
/// `(n, 6)` arrays `q` (rad), `qd` (rad/s), `qdd` (rad/s^2), into the same rows of `tau`.
///
/// # Panics
/// When the four slices do not have the same length, a multiple of 6.
pub fn rnea_batch(robot: &Robot, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
    rnea_batch_with(robot, q, qd, qdd, true, true, tau)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The baseline copies (what a CPU without AVX2 runs) give the bits of the AVX2 copies
    /// that the public functions pick on this machine.
    #[test]
    fn baseline_and_avx2_copies_agree() {
        let r = Robot::puma560();
        let mut s: u64 = 3;
        let n = 103;
        let x: Vec<f64> = (0..3 * n * DOF)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                6.0 * ((s >> 11) as f64 / (1u64 << 53) as f64) - 3.0
            })
            .collect();
        let (q, rest) = x.split_at(n * DOF);
        let (qd, qdd) = rest.split_at(n * DOF);
        let mut base = vec![0.0; n * DOF];
        batch(&r, q, qd, qdd, true, &mut base);
        let mut public = vec![0.0; n * DOF];
        rnea_batch_with(&r, q, qd, qdd, true, false, &mut public);
        assert_eq!(base, public);
        for k in 0..n {
            let row = |a: &[f64]| -> [f64; DOF] { a[k * DOF..(k + 1) * DOF].try_into().unwrap() };
            let one = single(&r, &row(q), &row(qd), &row(qdd), true, true);
            assert_eq!(one, rnea_with(&r, &row(q), &row(qd), &row(qdd), true, true));
            assert_eq!(
                base[k * DOF..(k + 1) * DOF],
                rnea_with(&r, &row(q), &row(qd), &row(qdd), true, false)
            );
        }
    }
}
