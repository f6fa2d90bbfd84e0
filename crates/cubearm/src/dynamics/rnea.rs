//! Recursive Newton-Euler inverse dynamics over the MDH frames (Craig, eqs. 6.45-6.53), for any
//! number of joints, revolute or prismatic.
//!
//! Written for speed, with the same torques as the textbook form (to rounding):
//! * each MDH rotation `RotX(alpha) RotZ(theta)` is applied as two planar rotations, and the
//!   origin offset `p = RotX(alpha) (a, 0, d)` is crossed in the frame between them, where its
//!   y is zero, instead of building and multiplying 3x3 matrices;
//! * each link enters through its mass, first moment `m c` and inertia about the joint frame's
//!   origin (built once with the robot, [`DynamicsModel`]), so the backward pass needs no
//!   `c x F`;
//! * joint 1's parent (the base) does not move, and of a revolute joint 1's link only the z
//!   moment is needed;
//! * the sines and cosines come four at a time from `sincos` (vector code, within ~1 ulp of
//!   libm) instead of one libm call each, which had cost as much as the rest of a batch;
//! * the recursion is generic over the number type, so [`rnea_batch_with`] runs it on four
//!   states at once ([`F64x4`] lanes) with the same operations in the same order: a batch gives
//!   bit-for-bit the torques of single calls. Both are compiled a second time for AVX2, picked
//!   at run time (the wheel targets baseline x86-64); there is no fused multiply-add, so the two
//!   copies round alike too.
//!
//! A prismatic joint's variable adds to `d` (lane-varying in the offset crosses) and adds
//! `2 w x qd z + qdd z` to the link's acceleration; its generalised force is the link force's z.
//! The kernels are const-generic over the joint count and dispatched on the robot's (see
//! `model::with_dof`): per-joint values live in exact-size arrays on the stack, no allocation
//! per call.

use super::constants::{DynamicsModel, RneaJoint};
use super::lanes::{F64x4, Real, V3};
use super::sincos::sin_cos4;
use crate::model::{check_len, with_dof, JointVec, MAX_DOF};
use crate::robot::Robot;

/// The torques (N m, or N for prismatic joints) without friction of an arm of `N` joints, for
/// `sc[i] = (sin, cos)` of joint `i`'s angle (offset included), `q` (the joint values, read for
/// prismatic joints), `qd`, `qdd`, and `vd0` the base's linear acceleration (`-gravity`, or
/// zero), m/s^2. Inlined into each caller so that it is compiled for the caller's number type,
/// joint count and target features.
#[inline(always)]
fn recursion<S: Real, const N: usize>(
    m: &DynamicsModel,
    sc: &[(S, S); N],
    q: &[S; N],
    qd: &[S; N],
    qdd: &[S; N],
    vd0: [f64; 3],
) -> [S; N] {
    let joints: &[RneaJoint; N] = m.joints[..N].try_into().expect("N joints");
    let zero = S::splat(0.0);
    let j = &joints[0];
    let (s, c) = sc[0];
    let ga = [
        vd0[0],
        vd0[1] * j.ca + vd0[2] * j.sa,
        vd0[2] * j.ca - vd0[1] * j.sa,
    ];
    let mut force = [V3::new(zero, zero, zero); N];
    let mut moment = force;
    let (mut w, mut wd, mut vd);
    if j.prismatic {
        // the base does not move: w = wd = 0, vd = R^T vd0 + qdd z
        w = V3::new(zero, zero, zero);
        wd = w;
        vd = V3::<S>::splat(ga).rot_z_t(s, c);
        vd.z = vd.z + qdd[0];
        force[0] = vd.scale(j.mass);
        moment[0] = vd.c_cross(j.mc);
    } else {
        // the base does not move, so w = qd z and wd = qdd z; the link's force is never needed
        // (the base takes it) and of its moment only z, where w x (I w) vanishes
        w = V3::new(zero, zero, qd[0]);
        wd = V3::new(zero, zero, qdd[0]);
        vd = V3::<S>::splat(ga).rot_z_t(s, c);
        moment[0].z = qdd[0] * j.io[2] + (vd.y * j.mc[0] - vd.x * j.mc[1]);
    }
    for i in 1..N {
        let j = &joints[i];
        let (s, c) = sc[i];
        // the parent's motion in the frame rotated by alpha, where p = (a, 0, d)
        let wa = w.rot_x_t(j.sa, j.ca);
        let wda = wd.rot_x_t(j.sa, j.ca);
        let vda = vd.rot_x_t(j.sa, j.ca);
        if j.prismatic {
            // origin acceleration with p = (a, 0, d + q); then w, wd only rotate, and the slide
            // adds 2 w x qd z + qdd z
            let dq = q[i] + S::splat(j.d);
            let acc = vda
                .add(wda.cross_ad_s(j.a, dq))
                .add(wa.cross(wa.cross_ad_s(j.a, dq)));
            w = wa.rot_z_t(s, c);
            wd = wda.rot_z_t(s, c);
            let v = acc.rot_z_t(s, c);
            let two_qd = qd[i] + qd[i];
            vd = V3::new(v.x + w.y * two_qd, v.y - w.x * two_qd, v.z + qdd[i]);
        } else {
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
        }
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
    let mut tau = [zero; N];
    let mut f = force[N - 1];
    let mut nm = moment[N - 1];
    tau[N - 1] = if joints[N - 1].prismatic { f.z } else { nm.z };
    for i in (0..N - 1).rev() {
        // the child's force and moment brought into frame i: RotZ(theta) first, the offset
        // (a, 0, d) crossed in between, RotX(alpha) last; for a revolute i = 0 only n.z is live
        // (the compiler drops the rest)
        let j = &joints[i + 1];
        let (s, c) = sc[i + 1];
        let g = f.rot_z(s, c);
        let h = if j.prismatic {
            nm.rot_z(s, c)
                .add(g.ad_cross_s(j.a, q[i + 1] + S::splat(j.d)))
        } else {
            nm.rot_z(s, c).add(g.ad_cross(j.a, j.d))
        };
        f = g.rot_x(j.sa, j.ca).add(force[i]);
        nm = h.rot_x(j.sa, j.ca).add(moment[i]);
        tau[i] = if joints[i].prismatic { f.z } else { nm.z };
    }
    tau
}

/// `(sin, cos)` of each joint's angle (offset included; a prismatic joint's is its offset),
/// four at a time.
#[inline(always)]
fn angles<const N: usize>(m: &DynamicsModel, q: &[f64; N]) -> [(f64, f64); N] {
    let joints: &[RneaJoint; N] = m.joints[..N].try_into().expect("N joints");
    let mut x = [0.0; MAX_DOF];
    for i in 0..N {
        let j = &joints[i];
        x[i] = if j.prismatic {
            j.theta_offset
        } else {
            j.theta_offset + q[i]
        };
    }
    let mut sc = [(0.0, 0.0); N];
    for k in (0..N).step_by(4) {
        let (s, c) = sin_cos4([x[k], x[k + 1], x[k + 2], x[k + 3]]);
        for l in 0..4.min(N - k) {
            sc[k + l] = (s[l], c[l]);
        }
    }
    sc
}

/// The base's linear acceleration that stands for gravity, m/s^2 (base frame).
#[inline(always)]
fn base_acceleration(m: &DynamicsModel, with_gravity: bool) -> [f64; 3] {
    if with_gravity {
        let g = &m.gravity;
        [-g[0], -g[1], -g[2]]
    } else {
        [0.0; 3]
    }
}

/// Adds `F(qd)` to `tau` (N m or N).
#[inline(always)]
pub(super) fn add_friction(m: &DynamicsModel, qd: &[f64], tau: &mut [f64]) {
    for (i, fr) in m.friction.iter().enumerate() {
        tau[i] += fr.viscous * qd[i] + fr.coulomb * sign(qd[i]);
    }
}

/// [`add_friction`] for an arm of `N` joints.
#[inline(always)]
fn add_friction_n<const N: usize>(m: &DynamicsModel, qd: &[f64; N], tau: &mut [f64; N]) {
    let fr: &[crate::model::Friction; N] = m.friction[..N].try_into().expect("N joints");
    for i in 0..N {
        tau[i] += fr[i].viscous * qd[i] + fr[i].coulomb * sign(qd[i]);
    }
}

#[inline(always)]
#[track_caller]
fn check_state(robot: &Robot, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let n = robot.dof();
    check_len("rnea: q", n, q.len());
    check_len("rnea: qd", n, qd.len());
    check_len("rnea: qdd", n, qdd.len());
}

/// Inverse dynamics with switches for the gravity and friction terms.
///
/// # Arguments
/// * `q`, `qd`, `qdd` - joint values (rad or m), velocities (rad/s or m/s), accelerations
///   (rad/s^2 or m/s^2), the robot's dof each.
/// * `with_gravity` - include `G(q)`; `with_friction` - include `F(qd)`.
///
/// # Returns
/// Joint torques (N m; N for prismatic joints).
///
/// # Panics
/// If an argument does not have the robot's dof.
pub fn rnea_with(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    with_gravity: bool,
    with_friction: bool,
) -> JointVec {
    check_state(robot, q, qd, qdd);
    let m = &robot.dynamics;
    let mut out = JointVec::new_const();
    with_dof!(robot.dof(), N => {
        let (q, qd, qdd): (&[f64; N], &[f64; N], &[f64; N]) =
            (q.try_into().unwrap(), qd.try_into().unwrap(), qdd.try_into().unwrap());
        let mut t = single_dispatch::<N>(m, q, qd, qdd, with_gravity);
        if with_friction {
            add_friction_n(m, qd, &mut t);
        }
        out.try_extend_from_slice(&t).expect("N <= MAX_DOF");
    });
    out
}

/// [`single`], in its AVX2 copy when the CPU has AVX2.
#[inline(always)]
fn single_dispatch<const N: usize>(
    m: &DynamicsModel,
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    with_gravity: bool,
) -> [f64; N] {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { single_avx2::<N>(m, q, qd, qdd, with_gravity) };
    }
    single::<N>(m, q, qd, qdd, with_gravity)
}

/// [`single`] compiled for AVX2: its three-operand instructions spare the register copies that
/// the SSE2 form of the (partly vectorised) recursion needs.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn single_avx2<const N: usize>(
    m: &DynamicsModel,
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    with_gravity: bool,
) -> [f64; N] {
    single::<N>(m, q, qd, qdd, with_gravity)
}

/// One state's torques without friction (N m or N), see [`rnea_with`].
#[inline(always)]
fn single<const N: usize>(
    m: &DynamicsModel,
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    with_gravity: bool,
) -> [f64; N] {
    recursion::<f64, N>(
        m,
        &angles(m, q),
        q,
        qd,
        qdd,
        base_acceleration(m, with_gravity),
    )
}

/// Inverse dynamics of many states: [`rnea_with`] for each row of the row-major `(n, dof)`
/// arrays `q` (rad or m), `qd`, `qdd`, written into the same rows of `tau` (N m or N).
///
/// Four states go through the recursion at once (vector lanes; AVX2 is used when the CPU has
/// it), which makes a long batch about twice as fast per state as single calls; the torques are
/// bit-for-bit those of [`rnea_with`].
///
/// # Panics
/// When the four slices do not have the same length, a multiple of the robot's dof.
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
    let dof = robot.dof();
    assert!(
        q.len() % dof == 0 && qd.len() == q.len() && qdd.len() == q.len() && tau.len() == q.len(),
        "rnea_batch_with: q, qd, qdd and tau must have the same length, a multiple of {dof}; \
         got {}, {}, {}, {}",
        q.len(),
        qd.len(),
        qdd.len(),
        tau.len()
    );
    let m = &robot.dynamics;
    with_dof!(dof, N => {
        batch_dispatch::<N>(m, q, qd, qdd, with_gravity, tau)
    });
    if with_friction {
        for (t, v) in tau.chunks_exact_mut(dof).zip(qd.chunks_exact(dof)) {
            add_friction(m, v, t);
        }
    }
}

/// [`batch`], in its AVX2 copy when the CPU has AVX2.
#[inline(always)]
fn batch_dispatch<const N: usize>(
    m: &DynamicsModel,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    with_gravity: bool,
    tau: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { batch_avx2::<N>(m, q, qd, qdd, with_gravity, tau) };
    }
    batch::<N>(m, q, qd, qdd, with_gravity, tau)
}

/// [`batch`] compiled for AVX2: one instruction per [`F64x4`] operation instead of two.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn batch_avx2<const N: usize>(
    m: &DynamicsModel,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    with_gravity: bool,
    tau: &mut [f64],
) {
    batch::<N>(m, q, qd, qdd, with_gravity, tau)
}

/// The torques without friction of every row, four rows at a time, the last `n % 4` one by one.
#[inline(always)]
fn batch<const N: usize>(
    m: &DynamicsModel,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    with_gravity: bool,
    tau: &mut [f64],
) {
    const L: usize = 4;
    let block = L * N;
    let vd0 = base_acceleration(m, with_gravity);
    let blocks = q.len() / block * block;
    let (q4, q1) = q.split_at(blocks);
    let (qd4, qd1) = qd.split_at(blocks);
    let (qdd4, qdd1) = qdd.split_at(blocks);
    let (t4, t1) = tau.split_at_mut(blocks);
    let zero = F64x4::splat(0.0);
    for (((q, qd), qdd), t) in q4
        .chunks_exact(block)
        .zip(qd4.chunks_exact(block))
        .zip(qdd4.chunks_exact(block))
        .zip(t4.chunks_exact_mut(block))
    {
        // transpose the 4 x N block: lane l of joint i is row l's element i (plain loops: the
        // closures of array::from_fn were not inlined into the AVX2 copy)
        let joints: &[RneaJoint; N] = m.joints[..N].try_into().expect("N joints");
        let mut sc = [(zero, zero); N];
        let mut qv = [zero; N];
        let mut qdv = [zero; N];
        let mut qddv = [zero; N];
        for i in 0..N {
            let j = &joints[i];
            let mut x = [0.0; L];
            for l in 0..L {
                qv[i].0[l] = q[l * N + i];
                x[l] = if j.prismatic {
                    j.theta_offset
                } else {
                    j.theta_offset + q[l * N + i]
                };
                qdv[i].0[l] = qd[l * N + i];
                qddv[i].0[l] = qdd[l * N + i];
            }
            let (s, c) = sin_cos4(x);
            sc[i] = (F64x4(s), F64x4(c));
        }
        let out = recursion::<F64x4, N>(m, &sc, &qv, &qdv, &qddv, vd0);
        for i in 0..N {
            for l in 0..L {
                t[l * N + i] = out[i].0[l];
            }
        }
    }
    for (((q, qd), qdd), t) in q1
        .chunks_exact(N)
        .zip(qd1.chunks_exact(N))
        .zip(qdd1.chunks_exact(N))
        .zip(t1.chunks_exact_mut(N))
    {
        let row = |a: &[f64]| -> [f64; N] { a.try_into().expect("a row") };
        t.copy_from_slice(&single::<N>(m, &row(q), &row(qd), &row(qdd), with_gravity));
    }
}

/// [`rnea_batch_with`] with gravity and friction: the torques (N m or N) of each row of the
/// row-major `(n, dof)` arrays `q`, `qd`, `qdd`, into the same rows of `tau`.
///
/// # Panics
/// When the four slices do not have the same length, a multiple of the robot's dof.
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

/// Inverse dynamics: the joint torques (N m, or N for prismatic joints) for `q` (rad or m),
/// `qd` (rad/s or m/s), `qdd` (rad/s^2 or m/s^2), gravity and friction included.
///
/// # Panics
/// If an argument does not have the robot's dof.
///
/// # Example
/// ```
/// let r = cubearm::Robot::powercube6();
/// let tau = cubearm::dynamics::rnea(&r, &[0.0; 6], &[0.0; 6], &[0.0; 6]);
/// assert!(tau[1].abs() > 1.0); // joint 2 holds the arm against gravity
/// ```
pub fn rnea(robot: &Robot, q: &[f64], qd: &[f64], qdd: &[f64]) -> JointVec {
    rnea_with(robot, q, qd, qdd, true, true)
}

/// The gravity torques `G(q)`, N m (N for prismatic joints).
///
/// # Panics
/// If `q` does not have the robot's dof.
pub fn gravity(robot: &Robot, q: &[f64]) -> JointVec {
    let z = [0.0; MAX_DOF];
    let n = robot.dof();
    check_len("gravity: q", n, q.len());
    rnea_with(robot, q, &z[..n], &z[..n], true, false)
}

/// The Coriolis and centripetal torques `C(q, qd) qd`, N m (no gravity, no friction).
///
/// # Panics
/// If `q` or `qd` does not have the robot's dof.
pub fn coriolis(robot: &Robot, q: &[f64], qd: &[f64]) -> JointVec {
    let z = [0.0; MAX_DOF];
    check_len("coriolis: qd", robot.dof(), qd.len());
    rnea_with(robot, q, qd, &z[..robot.dof()], false, false)
}

/// `C(q, qd) qd + F(qd) + G(q)`, N m: the torques at zero acceleration.
///
/// # Panics
/// If `q` or `qd` does not have the robot's dof.
pub fn nonlinear_effects(robot: &Robot, q: &[f64], qd: &[f64]) -> JointVec {
    let z = [0.0; MAX_DOF];
    check_len("nonlinear_effects: qd", robot.dof(), qd.len());
    rnea_with(robot, q, qd, &z[..robot.dof()], true, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The baseline copies (what a CPU without AVX2 runs) give the bits of the AVX2 copies
    /// that the public functions pick on this machine.
    #[test]
    fn baseline_and_avx2_copies_agree() {
        let r = Robot::puma560();
        let dof = r.dof();
        let mut s: u64 = 3;
        let n = 103;
        let x: Vec<f64> = (0..3 * n * dof)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                6.0 * ((s >> 11) as f64 / (1u64 << 53) as f64) - 3.0
            })
            .collect();
        let (q, rest) = x.split_at(n * dof);
        let (qd, qdd) = rest.split_at(n * dof);
        let mut base = vec![0.0; n * dof];
        batch::<6>(&r.dynamics, q, qd, qdd, true, &mut base);
        let mut public = vec![0.0; n * dof];
        rnea_batch_with(&r, q, qd, qdd, true, false, &mut public);
        assert_eq!(base, public);
        for k in 0..n {
            let row = |a: &[f64]| -> [f64; 6] { a[k * dof..(k + 1) * dof].try_into().unwrap() };
            let one = single::<6>(&r.dynamics, &row(q), &row(qd), &row(qdd), true);
            assert_eq!(
                one[..],
                rnea_with(&r, &row(q), &row(qd), &row(qdd), true, false)[..]
            );
            assert_eq!(
                base[k * dof..(k + 1) * dof],
                rnea_with(&r, &row(q), &row(qd), &row(qdd), true, false)[..]
            );
        }
    }
}
