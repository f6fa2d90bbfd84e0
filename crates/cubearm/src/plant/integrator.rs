//! Integration of the arm under its servos over one step: the rigid-body dynamics
//! `M(q) qdd = tau - C(q, qd) qd - F(qd) - G(q)` with the servo torques
//! `tau_j = clamp(c_j - kp_j q_j - kd_j qd_j, +-limit_j)`.

use crate::dynamics::{forward_dynamics, mass_matrix_into, nonlinear_effects, Cholesky};
use crate::error::{Error, Result};
use crate::model::MAX_DOF;
use crate::Robot;

/// How one step is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Linearly implicit Euler: the servos' PD taken at the end of the step,
    /// `(M + h Kd + h^2 Kp) qd' = M qd + h (c - Kp q - b)`, then `q' = q + h qd'`, with `M` and the
    /// bias `b` at the start (refreshed every few steps). Stable for any gains and inertia (the
    /// stiff servo costs no small steps); first order, with a numerical damping of the servo of
    /// about `h w / 2` (6 % at 1 ms and 20 Hz).
    #[default]
    ImplicitEuler,
    /// Classical fourth-order Runge-Kutta, servo torque evaluated in every stage (explicit): the
    /// reference for small steps (unstable once `h |eig(M^-1 Kd)|` exceeds about 2.8).
    Rk4,
}

/// The servos over one step: `tau_j = clamp(c_j - kp_j q_j - kd_j qd_j, +-limit_j)`, with `c`
/// (N m) held over the step; the first `n` entries are the joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ServoLaw {
    /// Number of joints.
    pub(crate) n: usize,
    /// State-independent part, N m.
    pub(crate) c: [f64; MAX_DOF],
    /// Position gains, N m / rad.
    pub(crate) kp: [f64; MAX_DOF],
    /// Velocity gains, N m s / rad.
    pub(crate) kd: [f64; MAX_DOF],
    /// Torque limits, N m.
    pub(crate) limit: [f64; MAX_DOF],
}

impl ServoLaw {
    /// A law for `n` joints with every entry zero.
    pub(crate) fn zero(n: usize) -> Self {
        ServoLaw {
            n,
            c: [0.0; MAX_DOF],
            kp: [0.0; MAX_DOF],
            kd: [0.0; MAX_DOF],
            limit: [0.0; MAX_DOF],
        }
    }

    /// Torques (N m) at `q` (rad), `qd` (rad/s).
    fn torque(&self, q: &[f64], qd: &[f64]) -> [f64; MAX_DOF] {
        let mut t = [0.0; MAX_DOF];
        for j in 0..self.n {
            t[j] = (self.c[j] - self.kp[j] * q[j] - self.kd[j] * qd[j])
                .clamp(-self.limit[j], self.limit[j]);
        }
        t
    }
}

/// `M(q)`, the bias `b = C qd + F + G` and the factor of `M + h Kd + h^2 Kp`, at one state: they
/// change little over a few milliseconds and are the costly part of a step (1.2 us against 0.1 us
/// for the rest).
#[derive(Debug, Clone)]
pub(crate) struct ArmDynamics {
    n: usize,
    /// `M`, row-major `n x n`.
    m: [f64; MAX_DOF * MAX_DOF],
    bias: [f64; MAX_DOF],
    /// Factor with every servo unsaturated.
    free: Cholesky,
}

impl ArmDynamics {
    /// The dynamics at `q` (rad), `qd` (rad/s) for steps of `h` (s) under servos with gains `kp`,
    /// `kd`.
    ///
    /// # Errors
    /// [`Error::Dynamics`] when the mass matrix is not positive definite.
    pub(crate) fn at(
        robot: &Robot,
        q: &[f64],
        qd: &[f64],
        h: f64,
        kp: &[f64],
        kd: &[f64],
    ) -> Result<Self> {
        let n = robot.dof();
        let mut m = [0.0; MAX_DOF * MAX_DOF];
        mass_matrix_into(robot, q, &mut m);
        let free = factor(&m, n, h, kp, kd, &[true; MAX_DOF])?;
        let mut bias = [0.0; MAX_DOF];
        bias[..n].copy_from_slice(&nonlinear_effects(robot, q, qd));
        Ok(ArmDynamics { n, m, bias, free })
    }
}

/// The factor of `M + h diag(kd) + h^2 diag(kp)` over the joints whose servo is `active`.
fn factor(
    m: &[f64; MAX_DOF * MAX_DOF],
    n: usize,
    h: f64,
    kp: &[f64],
    kd: &[f64],
    active: &[bool; MAX_DOF],
) -> Result<Cholesky> {
    let mut a = *m;
    for j in (0..n).filter(|&j| active[j]) {
        a[j * n + j] += h * kd[j] + h * h * kp[j];
    }
    Cholesky::new(&a[..n * n], n).ok_or_else(|| {
        Error::Dynamics("the mass matrix is not positive definite at this configuration".into())
    })
}

impl Integrator {
    /// Advances `q` (rad), `qd` (rad/s) by `h` (s) under the servo `law`; `dynamics` is used by
    /// [`Integrator::ImplicitEuler`] (and may be a few steps old). Returns the servo torques over
    /// the step (N m): at its end for the implicit method, at its start for RK4.
    ///
    /// # Errors
    /// [`Error::Dynamics`] when the mass matrix is not positive definite.
    pub(crate) fn step(
        self,
        robot: &Robot,
        dynamics: &ArmDynamics,
        law: &ServoLaw,
        q: &mut [f64],
        qd: &mut [f64],
        h: f64,
    ) -> Result<[f64; MAX_DOF]> {
        match self {
            Integrator::ImplicitEuler => implicit_euler(dynamics, law, q, qd, h),
            Integrator::Rk4 => rk4(robot, law, q, qd, h),
        }
    }
}

/// See [`Integrator::ImplicitEuler`]. A servo that would exceed its limit at the end of the step
/// gives its limit instead (and drops out of the implicit part); at most one re-solve per joint.
fn implicit_euler(
    d: &ArmDynamics,
    law: &ServoLaw,
    q: &mut [f64],
    qd: &mut [f64],
    h: f64,
) -> Result<[f64; MAX_DOF]> {
    let n = d.n;
    let mut active = [true; MAX_DOF];
    let mut fixed = [0.0; MAX_DOF];
    let mut refactored: Option<Cholesky> = None;
    loop {
        let mut rhs = [0.0; MAX_DOF];
        for i in 0..n {
            let mqd: f64 = (0..n).map(|k| d.m[i * n + k] * qd[k]).sum();
            let drive = if active[i] {
                law.c[i] - law.kp[i] * q[i]
            } else {
                fixed[i]
            };
            rhs[i] = mqd + h * (drive - d.bias[i]);
        }
        let v = refactored.as_ref().unwrap_or(&d.free).solve(&rhs[..n]);
        let mut tau = [0.0; MAX_DOF];
        let mut saturated = false;
        for j in 0..n {
            tau[j] = if active[j] {
                law.c[j] - law.kp[j] * (q[j] + h * v[j]) - law.kd[j] * v[j]
            } else {
                fixed[j]
            };
            if active[j] && tau[j].abs() > law.limit[j] {
                active[j] = false;
                fixed[j] = law.limit[j].copysign(tau[j]);
                saturated = true;
            }
        }
        if !saturated {
            qd[..n].copy_from_slice(&v[..n]);
            for (qj, vj) in q.iter_mut().zip(&v[..n]) {
                *qj += h * vj;
            }
            return Ok(tau);
        }
        refactored = Some(factor(&d.m, n, h, &law.kp, &law.kd, &active)?);
    }
}

/// See [`Integrator::Rk4`].
fn rk4(
    robot: &Robot,
    law: &ServoLaw,
    q: &mut [f64],
    qd: &mut [f64],
    h: f64,
) -> Result<[f64; MAX_DOF]> {
    let n = law.n;
    type V = [f64; MAX_DOF];
    let f = |q: &V, qd: &V| -> Result<V> {
        let a = forward_dynamics(robot, &q[..n], &qd[..n], &law.torque(q, qd)[..n])?;
        let mut out = [0.0; MAX_DOF];
        out[..n].copy_from_slice(&a);
        Ok(out)
    };
    let along = |x: &V, dx: &V, s: f64| -> V {
        let mut out = [0.0; MAX_DOF];
        for j in 0..n {
            out[j] = x[j] + s * dx[j];
        }
        out
    };
    let (mut q0, mut v0) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
    q0[..n].copy_from_slice(q);
    v0[..n].copy_from_slice(qd);
    let tau0 = law.torque(&q0, &v0);
    let a1 = f(&q0, &v0)?;
    let (q2, v2) = (along(&q0, &v0, h / 2.0), along(&v0, &a1, h / 2.0));
    let a2 = f(&q2, &v2)?;
    let (q3, v3) = (along(&q0, &v2, h / 2.0), along(&v0, &a2, h / 2.0));
    let a3 = f(&q3, &v3)?;
    let (q4, v4) = (along(&q0, &v3, h), along(&v0, &a3, h));
    let a4 = f(&q4, &v4)?;
    for j in 0..n {
        q[j] = q0[j] + h / 6.0 * (v0[j] + 2.0 * v2[j] + 2.0 * v3[j] + v4[j]);
        qd[j] = v0[j] + h / 6.0 * (a1[j] + 2.0 * a2[j] + 2.0 * a3[j] + a4[j]);
    }
    Ok(tau0)
}

/// The state at fraction `s` in `[0, 1]` of a step of length `h` (s) from `(q0, v0)` to `(q1, v1)`,
/// by cubic Hermite interpolation: reading the arm between steps does not disturb it.
pub(crate) fn hermite(q0: f64, v0: f64, q1: f64, v1: f64, h: f64, s: f64) -> (f64, f64) {
    let (s2, s3) = (s * s, s * s * s);
    let q = (2.0 * s3 - 3.0 * s2 + 1.0) * q0
        + (s3 - 2.0 * s2 + s) * h * v0
        + (3.0 * s2 - 2.0 * s3) * q1
        + (s3 - s2) * h * v1;
    let v = (6.0 * s2 - 6.0 * s) * (q0 - q1) / h
        + (3.0 * s2 - 4.0 * s + 1.0) * v0
        + (3.0 * s2 - 2.0 * s) * v1;
    (q, v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::mass_matrix;
    use nalgebra::DVector;

    const DOF: usize = 6;
    const Q0: [f64; DOF] = [0.3, -1.2, -0.8, 0.5, 0.9, -0.4];
    const V0: [f64; DOF] = [0.4, -0.3, 0.6, -1.0, 0.8, 1.5];

    fn limp() -> ServoLaw {
        let mut law = ServoLaw::zero(DOF);
        law.limit = [f64::INFINITY; MAX_DOF];
        law
    }

    fn arr(x: &[f64]) -> [f64; MAX_DOF] {
        let mut a = [0.0; MAX_DOF];
        a[..x.len()].copy_from_slice(x);
        a
    }

    /// `seconds` of motion under `law` from `Q0`, `V0`, dynamics refreshed every step.
    fn integrate(
        robot: &Robot,
        method: Integrator,
        law: &ServoLaw,
        h: f64,
        seconds: f64,
    ) -> ([f64; DOF], [f64; DOF]) {
        let (mut q, mut qd) = (Q0, V0);
        let mut d = ArmDynamics::at(robot, &q, &qd, h, &law.kp, &law.kd).unwrap();
        for _ in 0..(seconds / h).round() as usize {
            if method == Integrator::ImplicitEuler {
                d = ArmDynamics::at(robot, &q, &qd, h, &law.kp, &law.kd).unwrap();
            }
            method.step(robot, &d, law, &mut q, &mut qd, h).unwrap();
        }
        (q, qd)
    }

    fn max_diff(a: &[f64; DOF], b: &[f64; DOF]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn free_fall_against_a_fine_reference() {
        // A limp arm falling and swinging for 0.3 s under gravity, the hardest case: no servo damps
        // the error. Reference: RK4 at 0.1 ms.
        let r = Robot::powercube6();
        let law = limp();
        let (q_ref, v_ref) = integrate(&r, Integrator::Rk4, &law, 1e-4, 0.3);
        let (q_rk, v_rk) = integrate(&r, Integrator::Rk4, &law, 1e-3, 0.3);
        let (eq, ev) = (max_diff(&q_rk, &q_ref), max_diff(&v_rk, &v_ref));
        assert!(eq < 1e-7 && ev < 1e-6, "{eq} {ev}");
        // First order: 6 mrad and 0.011 rad/s off after 0.3 s at 1 ms; halving the step halves it.
        let (q_ie, v_ie) = integrate(&r, Integrator::ImplicitEuler, &law, 1e-3, 0.3);
        let (eq, ev) = (max_diff(&q_ie, &q_ref), max_diff(&v_ie, &v_ref));
        assert!(eq < 1e-2 && ev < 5e-2, "{eq} {ev}");
        let (q_half, _) = integrate(&r, Integrator::ImplicitEuler, &law, 5e-4, 0.3);
        let ratio = eq / max_diff(&q_half, &q_ref);
        assert!((1.7..2.3).contains(&ratio), "{ratio}");
    }

    #[test]
    fn a_stiff_servo_is_stable_and_accurate_at_1_ms() {
        // Servos ten times stiffer than the plant's (joint 2 at 200 Hz): explicit RK4 at 1 ms
        // diverges, the implicit step settles where the fine reference does.
        let r = Robot::powercube6();
        let m = mass_matrix(&r, &Q0);
        let w = std::f64::consts::TAU * 200.0;
        let kp: [f64; DOF] = std::array::from_fn(|j| m[(j, j)] * w * w);
        let kd: [f64; DOF] = std::array::from_fn(|j| 2.0 * m[(j, j)] * w);
        let g = crate::dynamics::gravity(&r, &Q0);
        // Holding Q0 with gravity fed forward: c = kp Q0 + g.
        let law = ServoLaw {
            n: DOF,
            c: arr(&std::array::from_fn::<f64, DOF, _>(|j| {
                kp[j] * Q0[j] + g[j]
            })),
            kp: arr(&kp),
            kd: arr(&kd),
            limit: [f64::INFINITY; MAX_DOF],
        };
        let (q_ref, _) = integrate(&r, Integrator::Rk4, &law, 2e-5, 0.1);
        let (q_ie, v_ie) = integrate(&r, Integrator::ImplicitEuler, &law, 1e-3, 0.1);
        assert!(
            max_diff(&q_ie, &q_ref) < 1e-4,
            "{}",
            max_diff(&q_ie, &q_ref)
        );
        assert!(v_ie.iter().all(|v| v.abs() < 1e-3));
        // Explicit RK4 at 1 ms: h |eig(M^-1 Kd)| is far above its 2.8, it blows up.
        let (mut q, mut qd) = (Q0, V0);
        let d = ArmDynamics::at(&r, &q, &qd, 1e-3, &law.kp, &law.kd).unwrap();
        let blew_up = (0..300).any(|_| {
            let step = Integrator::Rk4.step(&r, &d, &law, &mut q, &mut qd, 1e-3);
            step.is_err() || max_diff(&q, &Q0).is_nan() || max_diff(&q, &Q0) >= 1.0
        });
        assert!(blew_up);
    }

    #[test]
    fn saturated_servos_give_their_limit() {
        let r = Robot::powercube6();
        let mut law = limp();
        law.kp = [1e4; MAX_DOF];
        law.kd = [1e2; MAX_DOF];
        law.c = std::array::from_fn(|j| law.kp[j] * (Q0.get(j).unwrap_or(&0.0) + 1.0));
        law.limit = [5.0; MAX_DOF];
        let (mut q, mut qd) = (Q0, [0.0; DOF]);
        let d = ArmDynamics::at(&r, &q, &qd, 1e-3, &law.kp, &law.kd).unwrap();
        let tau = Integrator::ImplicitEuler
            .step(&r, &d, &law, &mut q, &mut qd, 1e-3)
            .unwrap();
        assert_eq!(tau[..DOF], [5.0; DOF]);
        // With every servo at its limit the step is forward dynamics under 5 N m.
        let a = forward_dynamics(&r, &Q0, &[0.0; DOF], &[5.0; DOF]).unwrap();
        for j in 0..DOF {
            assert!((qd[j] - 1e-3 * a[j]).abs() < 1e-9 * a[j].abs().max(1.0));
        }
    }

    #[test]
    fn without_gravity_kinetic_energy_and_joint_1_momentum_are_kept() {
        // No gravity, no torque, no friction: the kinetic energy qd' M qd / 2 is constant, and so
        // is the momentum conjugate to joint 1 (M does not depend on q1): (M qd)_1.
        let mut model = Robot::powercube6().into_model();
        model.gravity = nalgebra::Vector3::zeros();
        let r = Robot::new(model).unwrap();
        let energy_momentum = |q: &[f64; DOF], v: &[f64; DOF]| {
            let m = mass_matrix(&r, q);
            let v = DVector::from_column_slice(v);
            let p = &m * &v;
            (0.5 * v.dot(&p), p[0])
        };
        let (e0, p0) = energy_momentum(&Q0, &V0);
        let (q1, v1) = integrate(&r, Integrator::Rk4, &limp(), 1e-3, 1.0);
        let (e1, p1) = energy_momentum(&q1, &v1);
        assert!(((e1 - e0) / e0).abs() < 1e-8, "{e0} {e1}");
        assert!((p1 - p0).abs() < 1e-8 * p0.abs().max(1.0), "{p0} {p1}");
        let (q2, v2) = integrate(&r, Integrator::ImplicitEuler, &limp(), 1e-3, 1.0);
        let (e2, p2) = energy_momentum(&q2, &v2);
        assert!(((e2 - e0) / e0).abs() < 1e-2, "{e0} {e2}");
        assert!((p2 - p0).abs() < 1e-2 * p0.abs().max(1.0), "{p0} {p2}");
    }

    #[test]
    fn hermite_is_exact_for_cubics() {
        // q(t) = 1 + 2t - 3t^2 + 4t^3 over [0, h].
        let q = |t: f64| 1.0 + 2.0 * t - 3.0 * t * t + 4.0 * t * t * t;
        let v = |t: f64| 2.0 - 6.0 * t + 12.0 * t * t;
        let h = 0.7;
        for k in 0..=10 {
            let s = k as f64 / 10.0;
            let (qi, vi) = hermite(q(0.0), v(0.0), q(h), v(h), h, s);
            assert!((qi - q(s * h)).abs() < 1e-12 && (vi - v(s * h)).abs() < 1e-12);
        }
    }
}
