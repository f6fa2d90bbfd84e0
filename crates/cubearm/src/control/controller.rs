//! The discrete tracking controller of one joint (paper eq. 12):
//! `u(k) = -kd1 e1(k) - kd2 e2(k) + qdd_ref(k)`, optionally saturated at the module's limits.

use super::Gains;
use crate::model::Model;

/// Limits the commanded acceleration so that the module is never asked for more than it can do.
#[derive(Debug, Clone, PartialEq)]
pub struct Saturation {
    /// Largest |u| per joint, rad/s^2 (m/s^2 for a prismatic joint).
    pub max_acceleration: Vec<f64>,
    /// Largest |velocity| per joint that one period of `u` may lead to, rad/s (m/s).
    pub max_velocity: Vec<f64>,
}

impl Saturation {
    /// The joints' own limits (Table II, from the robot file).
    pub fn from_robot(model: &Model) -> Self {
        Saturation {
            max_acceleration: model.joints.iter().map(|j| j.limits.acceleration).collect(),
            max_velocity: model.joints.iter().map(|j| j.limits.velocity).collect(),
        }
    }
}

/// One sample of a joint's reference: position (rad), velocity (rad/s), acceleration (rad/s^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReference {
    /// Position, rad.
    pub q: f64,
    /// Velocity, rad/s.
    pub qd: f64,
    /// Acceleration, rad/s^2.
    pub qdd: f64,
}

/// The decentralised pole-placement controller: the same [`Gains`] for every joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// The feedback gains and the period they were designed for.
    pub gains: Gains,
    /// Limits applied to `u`, if any.
    pub saturation: Option<Saturation>,
}

impl Controller {
    /// A controller without saturation.
    pub fn new(gains: Gains) -> Self {
        Controller {
            gains,
            saturation: None,
        }
    }

    /// The acceleration command (rad/s^2) for `joint` from its measured position `q` (rad) and
    /// velocity `qd` (rad/s) and its reference at the measurement time.
    pub fn command(&self, joint: usize, q: f64, qd: f64, reference: &JointReference) -> f64 {
        let e1 = q - reference.q;
        let e2 = qd - reference.qd;
        let u = -self.gains.kd[0] * e1 - self.gains.kd[1] * e2 + reference.qdd;
        match &self.saturation {
            None => u,
            Some(s) => saturate(
                u,
                qd,
                s.max_acceleration[joint],
                s.max_velocity[joint],
                self.gains.period,
            ),
        }
    }
}

/// `u` limited to `|u| <= a_max` and to what keeps `|qd + u T| <= v_max`; where both cannot hold
/// (already faster than `v_max`), the acceleration limit wins and `u` brakes at `a_max`.
fn saturate(u: f64, qd: f64, a_max: f64, v_max: f64, period: f64) -> f64 {
    let u = u.clamp(-a_max, a_max);
    if qd + u * period > v_max {
        ((v_max - qd) / period).max(-a_max)
    } else if qd + u * period < -v_max {
        ((-v_max - qd) / period).min(a_max)
    } else {
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design_gains;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    fn paper() -> Controller {
        Controller::new(design_gains(0.0164, [-8.0, -10.0]).unwrap())
    }

    #[test]
    fn is_the_papers_control_law() {
        let c = paper();
        let r = JointReference {
            q: 0.5,
            qd: -0.2,
            qdd: 0.3,
        };
        let u = c.command(0, 0.5 + 0.01, -0.2 - 0.05, &r);
        let want = -c.gains.kd[0] * 0.01 + c.gains.kd[1] * 0.05 + 0.3;
        assert_abs_diff_eq!(u, want, epsilon = 1e-12);
        // Zero error: only the feedforward remains.
        assert_eq!(c.command(3, 0.5, -0.2, &r), 0.3);
    }

    #[test]
    fn saturates_at_the_acceleration_limit() {
        let robot = crate::Robot::powercube6();
        let mut c = paper();
        c.saturation = Some(Saturation::from_robot(&robot));
        let r = JointReference {
            q: 0.0,
            qd: 0.0,
            qdd: 0.0,
        };
        // -90 deg of error asks for 108 rad/s^2; the PR-090 takes 596 deg/s^2 (Table II).
        let u = c.command(1, -std::f64::consts::FRAC_PI_2, 0.0, &r);
        assert_abs_diff_eq!(u, 596f64.to_radians(), epsilon = 1e-9);
    }

    proptest! {
        #[test]
        fn saturated_commands_respect_both_limits(
            u in -100.0f64..100.0, qd in -3.0f64..3.0,
        ) {
            let (a, v, t) = (10.0, 2.6, 0.0164);
            let s = saturate(u, qd, a, v, t);
            prop_assert!(s.abs() <= a + 1e-12);
            if qd.abs() <= v {
                // u = 0 is always allowed, so the velocity limit holds after one period.
                prop_assert!((qd + s * t).abs() <= v + 1e-9);
            } else {
                // Too fast already: brake, never speed up.
                prop_assert!((qd + s * t).abs() < qd.abs());
            }
            // Unsaturated commands pass unchanged.
            if u.abs() <= a && (qd + u * t).abs() <= v {
                prop_assert_eq!(s, u);
            }
        }
    }
}
