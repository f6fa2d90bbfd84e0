//! One Levenberg-Marquardt descent on the 6-D pose error, within box limits.
//!
//! The error is `e = [p* - p; s log(R* R^T)]` (world axes, rotation scaled by the length `s`
//! so that metres and radians weigh alike), its Jacobian the geometric one with the angular
//! rows scaled by `s`. Each step solves `(J J^T + lambda I) y = e`, `dq = J^T y` (a 6x6
//! Cholesky whatever the number of joints), with `lambda = mu |e|^2 + LAMBDA_MIN` (Sugihara
//! 2011: large far from the pose, vanishing at it, so the last steps are Gauss-Newton's and
//! converge quadratically) and `mu` raised on a rejected step, lowered on an accepted one.
//! Joint limits: a joint the step would take past a limit moves onto it and is held there while
//! the other joints are solved again for the rest of the error (a projected step). Everything
//! lives in fixed-size arrays: no allocation.

use super::Chain;
use crate::model::{Frame, MAX_DOF};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// The floor of the damping (m^2): keeps the 6x6 system positive definite at a singular
/// configuration without slowing the final Gauss-Newton steps (the squared singular values of
/// an arm's Jacobian are ~1e-2..1 m^2).
const LAMBDA_MIN: f64 = 1e-12;
/// Initial and largest `mu` (1 / m^2); above the largest the descent is stuck. `mu` falls by
/// `MU_DOWN` on an accepted step and rises by `MU_UP` on a rejected one (x0.5 / x4 took 3-22%
/// fewer steps per solve than x0.1 / x10 on the Panda, xArm7, UR5 and Z1, 2000 random poses
/// each; x0.3 / x3 and x0.7 / x3 were within 10% of it).
const MU_START: f64 = 1.0;
const MU_MAX: f64 = 1e8;
const MU_DOWN: f64 = 0.5;
const MU_UP: f64 = 4.0;
/// A start whose `|e|^2` fell by less than `STALL_RATIO` over the last `STALL_STEPS` steps while
/// still more than `STALL_NEAR` (m or rad) from the pose is abandoned: a local minimum, most
/// often against a joint limit, and a restart is cheaper. (Measured on 10,000 random poses
/// each: steps per solve fell from 31-62 to 15-22 on the Panda, xArm7, UR5 and Z1, the success
/// rate unchanged. Without the `STALL_NEAR` guard it also dropped starts that converge slowly
/// along an ill-conditioned valley, some 1 pose in 1000; those that still stall this way near a
/// singular configuration are taken up again at the end, see `numerical::Search::polish`.)
const STALL_STEPS: usize = 8;
const STALL_RATIO: f64 = 0.5;
const STALL_NEAR: f64 = 1e-5;

/// What one descent ends with.
#[derive(Debug, Clone, Copy)]
pub(super) struct Outcome {
    /// Whether the pose was reached within the tolerances.
    pub converged: bool,
    /// Position and rotation error at the end, m and rad.
    pub position: f64,
    pub rotation: f64,
}

/// The settings of a descent.
pub(super) struct Descent<'a, C: Chain + ?Sized> {
    pub chain: &'a C,
    pub target: &'a Frame,
    pub lo: &'a [f64],
    pub hi: &'a [f64],
    /// Rotation scale, m/rad.
    pub scale: f64,
    pub max_steps: usize,
    /// Whether a start that stalls far from the pose is abandoned early.
    pub abandon: bool,
    pub position_tolerance: f64,
    pub rotation_tolerance: f64,
}

/// The rotation error `log(rt r^T)` as a rotation vector (world axes, rad).
pub(super) fn rotation_error(rt: &Matrix3<f64>, r: &Matrix3<f64>) -> Vector3<f64> {
    let m = rt * r.transpose();
    // sin(theta) times the axis
    let v = 0.5
        * Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        );
    let c = 0.5 * (m.trace() - 1.0);
    let s = v.norm();
    let theta = s.atan2(c);
    if c > -0.9 {
        // theta / sin(theta), its series where sin(theta) is tiny (error < 1e-17 below 1e-4)
        let f = if s < 1e-4 {
            1.0 + s * s / 6.0
        } else {
            theta / s
        };
        return v * f;
    }
    // near pi the skew part has lost the axis' digits: read it from the symmetric part,
    // (M + M^T) / 2 = c I + (1 - c) a a^T, at its largest diagonal entry; v gives the sign
    let b = 0.5 * (m + m.transpose());
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let ak = ((b[(k, k)] - c) / (1.0 - c)).max(0.0).sqrt();
    let mut a: Vector3<f64> = (b.column(k) - c * Vector3::ith(k, 1.0)) / ((1.0 - c) * ak);
    if a.dot(&v) < 0.0 {
        a = -a;
    }
    a * theta
}

/// Fixed-size scratch of a descent.
pub(super) struct Scratch {
    jac: [Vector6<f64>; MAX_DOF],
    trial_jac: [Vector6<f64>; MAX_DOF],
    trial: [f64; MAX_DOF],
    step: [f64; MAX_DOF],
}

impl Scratch {
    pub(super) fn new() -> Self {
        Scratch {
            jac: [Vector6::zeros(); MAX_DOF],
            trial_jac: [Vector6::zeros(); MAX_DOF],
            trial: [0.0; MAX_DOF],
            step: [0.0; MAX_DOF],
        }
    }
}

impl<C: Chain + ?Sized> Descent<'_, C> {
    /// The weighted error and its parts' sizes (m, rad) at `pose`.
    fn error(&self, pose: &Frame) -> (Vector6<f64>, f64, f64) {
        let dp = self.target.p - pose.p;
        let dr = rotation_error(&self.target.r, &pose.r);
        let e = Vector6::new(
            dp.x,
            dp.y,
            dp.z,
            self.scale * dr.x,
            self.scale * dr.y,
            self.scale * dr.z,
        );
        (e, dp.norm(), dr.norm())
    }

    /// Runs from `q` (`dof` values, within the limits) and leaves the end point in it.
    pub(super) fn run(&self, q: &mut [f64], s: &mut Scratch) -> Outcome {
        let dof = q.len();
        let scale = self.scale;
        let weigh = |j: &mut Vector6<f64>| {
            for r in 3..6 {
                j[r] *= scale;
            }
        };
        let pose = self.chain.pose_jacobian(q, &mut s.jac[..dof]);
        s.jac[..dof].iter_mut().for_each(weigh);
        let (mut e, mut pos, mut rot) = self.error(&pose);
        let mut f = e.norm_squared();
        let mut mu = MU_START;
        // |e|^2 of the last STALL_STEPS steps, a ring
        let mut history = [f64::INFINITY; STALL_STEPS];
        let mut steps = 0;
        while steps < self.max_steps {
            if pos <= self.position_tolerance && rot <= self.rotation_tolerance {
                return Outcome {
                    converged: true,
                    position: pos,
                    rotation: rot,
                };
            }
            steps += 1;
            let slot = steps % STALL_STEPS;
            if self.abandon
                && f > STALL_RATIO * history[slot]
                && (pos > STALL_NEAR || rot > STALL_NEAR)
            {
                break;
            }
            history[slot] = f;
            let lambda = mu * f + LAMBDA_MIN;
            if !self.step(q, &s.jac[..dof], &e, lambda, &mut s.step[..dof]) {
                mu *= MU_UP;
                if mu > MU_MAX {
                    break;
                }
                continue;
            }
            // the step stays within the limits; the clamp only removes rounding
            for (j, t) in s.trial[..dof].iter_mut().enumerate() {
                *t = clamp(q[j] + s.step[j], self.lo[j], self.hi[j]);
            }
            let pose = self
                .chain
                .pose_jacobian(&s.trial[..dof], &mut s.trial_jac[..dof]);
            let (te, tpos, trot) = self.error(&pose);
            let tf = te.norm_squared();
            if tf < f {
                q.copy_from_slice(&s.trial[..dof]);
                s.jac[..dof].swap_with_slice(&mut s.trial_jac[..dof]);
                s.jac[..dof].iter_mut().for_each(weigh);
                (e, pos, rot, f) = (te, tpos, trot, tf);
                mu = (mu * MU_DOWN).max(1e-12);
            } else {
                mu *= MU_UP;
                if mu > MU_MAX {
                    break;
                }
            }
        }
        Outcome {
            converged: pos <= self.position_tolerance && rot <= self.rotation_tolerance,
            position: pos,
            rotation: rot,
        }
    }

    /// The damped step from `q` within the limits: a joint the step would take past a limit
    /// moves onto it and is held there, and the others are solved again for what is left of
    /// the error (the projected step, which still descends where plain clamping may not).
    /// False if the 6x6 system is not positive definite (never with `lambda > 0` in exact
    /// arithmetic; guarded against a non-finite Jacobian).
    fn step(
        &self,
        q: &[f64],
        jac: &[Vector6<f64>],
        e: &Vector6<f64>,
        lambda: f64,
        dq: &mut [f64],
    ) -> bool {
        let dof = q.len();
        let mut held = [false; MAX_DOF];
        for _ in 0..=dof {
            let mut a = Matrix6::from_diagonal_element(lambda);
            let mut rest = *e;
            for j in 0..dof {
                if held[j] {
                    rest -= jac[j] * dq[j];
                } else {
                    a.syger(1.0, &jac[j], &jac[j], 1.0);
                }
            }
            let Some(ch) = a.cholesky() else {
                return false;
            };
            let y = ch.solve(&rest);
            let mut again = false;
            for j in 0..dof {
                if held[j] {
                    continue;
                }
                dq[j] = jac[j].dot(&y);
                let to = q[j] + dq[j];
                if to < self.lo[j] || to > self.hi[j] {
                    dq[j] = clamp(to, self.lo[j], self.hi[j]) - q[j];
                    held[j] = true;
                    again = true;
                }
            }
            if !again {
                break;
            }
        }
        dq.iter().all(|v| v.is_finite())
    }
}

/// `x` clamped onto `[lo, hi]` (no panic, unlike `f64::clamp`, should a bound be NaN).
#[inline]
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    x.max(lo).min(hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    #[test]
    fn rotation_error_is_the_rotation_vector() {
        // rotations by every angle up to pi about a few axes, the difference r -> rt
        let base = Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        for axis in [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.2, -0.9, 0.4),
            Vector3::new(-0.5, 0.5, 0.7),
        ] {
            let axis = Unit::new_normalize(axis);
            for k in 0..=1000 {
                let theta = std::f64::consts::PI * k as f64 / 1000.0 * (1.0 - 1e-15);
                let d = Rotation3::from_axis_angle(&axis, theta);
                let rt = (d * base).into_inner();
                let e = rotation_error(&rt, base.matrix());
                let want = axis.into_inner() * theta;
                assert!(
                    (e - want).amax() < 1e-12,
                    "theta {theta}: {e:?} vs {want:?}"
                );
            }
        }
    }
}
