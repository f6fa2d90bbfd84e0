//! The module's own servo: a PID on the joint position and velocity errors to the ramp set-point,
//! producing joint torque within the module's torque and current limits.
//!
//! The M5 API exposes the module's controller parameters as `C0`, `Damp` and `A0` (m5apiw32.h), but
//! no public source maps them to gains, so the gains here are a textbook design: PD placed for a
//! nominal inertia at [`BANDWIDTH`] with [`DAMPING`], and a slow integral that takes up gravity.
//! The module's current and velocity loops run far faster than anything the host sees, so the PD
//! acts as a continuous-time servo; [`super::Integrator`] integrates it implicitly, which keeps it
//! stable however light the load.

/// Natural frequency of the position loop at the nominal inertia, rad/s. Chosen: 20 Hz, within the
/// 10-30 Hz of harmonic-drive position servos, and 12x the tracking loop's fastest pole (10 rad/s),
/// so that to the tracking loop a module looks like the double integrator it was designed for. At
/// 10 Hz joint 1 of the stretched arm (8.8x its nominal inertia, 3.4 Hz) rings with the tracking
/// loop.
pub const BANDWIDTH: f64 = std::f64::consts::TAU * 20.0;

/// Damping ratio at the nominal inertia. Chosen: critical, no set-point overshoot.
pub const DAMPING: f64 = 1.0;

/// Integral corner as a fraction of [`BANDWIDTH`]. Chosen: a tenth, slow enough to keep the PID
/// stable up to 20x the nominal inertia (Routh: `kd kp > J ki`), fast enough to take up a gravity
/// change within a fraction of a second.
pub const INTEGRAL_RATIO: f64 = 0.1;

/// The gains of one module's PID (joint side).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoGains {
    /// Position gain, N m / rad.
    pub kp: f64,
    /// Velocity gain, N m s / rad.
    pub kd: f64,
    /// Integral gain, N m / (rad s).
    pub ki: f64,
}

impl ServoGains {
    /// `kp = J w^2`, `kd = 2 zeta J w`, `ki = kp w r` for the nominal inertia `inertia` (kg m^2),
    /// natural frequency `bandwidth` (rad/s), damping ratio `damping` and integral ratio `r`.
    pub fn for_inertia(inertia: f64, bandwidth: f64, damping: f64, r: f64) -> Self {
        let kp = inertia * bandwidth * bandwidth;
        ServoGains {
            kp,
            kd: 2.0 * damping * inertia * bandwidth,
            ki: kp * bandwidth * r,
        }
    }

    /// Gains for a joint whose inertia ranges over `[j_min, j_max]` (kg m^2): designed at the
    /// geometric mean, so that the worst ratio to either end is as small as it can be.
    pub fn for_inertia_range(j_min: f64, j_max: f64) -> Self {
        Self::for_inertia((j_min * j_max).sqrt(), BANDWIDTH, DAMPING, INTEGRAL_RATIO)
    }
}

/// One module's PID with its integral state.
#[derive(Debug, Clone, PartialEq)]
pub struct Servo {
    /// The gains.
    pub gains: ServoGains,
    integral: f64,
}

impl Servo {
    /// A servo with an empty integral.
    pub fn new(gains: ServoGains) -> Self {
        Servo {
            gains,
            integral: 0.0,
        }
    }

    /// Loads the integral so that at zero error the servo gives `torque` (N m): a module that has
    /// been holding its load.
    pub fn hold(&mut self, torque: f64) {
        self.integral = if self.gains.ki > 0.0 {
            torque / self.gains.ki
        } else {
            0.0
        };
    }

    /// The torque (N m) before limits, `kp (p - q) + kd (v - qd) + ki I`, for the set-point `p`
    /// (rad), `v` (rad/s) at the joint's `q` (rad), `qd` (rad/s), written as `c - kp q - kd qd`:
    /// returns `c` (N m), the part that does not depend on the joint's state.
    pub fn drive(&self, p: f64, v: f64) -> f64 {
        let g = &self.gains;
        g.kp * p + g.kd * v + g.ki * self.integral
    }

    /// The torque (N m) at the joint's `q` (rad), `qd` (rad/s) with `drive` from [`Self::drive`],
    /// within `+-limit` (N m).
    pub fn torque(&self, drive: f64, q: f64, qd: f64, limit: f64) -> f64 {
        (drive - self.gains.kp * q - self.gains.kd * qd).clamp(-limit, limit)
    }

    /// Integrates the position error `p - q` (rad) over `h` (s), except while the torque `tau`
    /// (N m) sits at `+-limit` in the error's direction (anti-windup).
    pub fn integrate(&mut self, p: f64, q: f64, tau: f64, limit: f64, h: f64) {
        let e = p - q;
        if tau.abs() < limit || tau.signum() != e.signum() {
            self.integral += e * h;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// A point inertia under the servo, the PD taken implicitly as the plant does.
    fn simulate(j_true: f64, gains: ServoGains, load: f64, seconds: f64) -> (f64, f64) {
        let mut s = Servo::new(gains);
        let (mut q, mut qd) = (0.0, 0.0);
        let h = 1e-3;
        for _ in 0..(seconds / h) as usize {
            let c = s.drive(0.1, 0.0);
            // (J + h kd + h^2 kp) qd' = J qd + h (c - kp q - load)
            let g = &s.gains;
            qd = (j_true * qd + h * (c - g.kp * q - load)) / (j_true + h * g.kd + h * h * g.kp);
            q += h * qd;
            let tau = s.torque(c, q, qd, 1e3);
            s.integrate(0.1, q, tau, 1e3, h);
        }
        (q, qd)
    }

    #[test]
    fn gains_by_hand() {
        let g = ServoGains::for_inertia(2.0, 10.0, 0.5, 0.1);
        assert_eq!((g.kp, g.kd, g.ki), (200.0, 20.0, 200.0));
    }

    #[test]
    fn settles_on_the_set_point_against_a_constant_load_over_the_inertia_range() {
        // Joint 1's inertia spans 78x over its workspace (0.036 to 2.83 kg m^2), and far lighter
        // loads are still stable.
        let (j_min, j_max) = (0.036, 2.83);
        let g = ServoGains::for_inertia_range(j_min, j_max);
        for j in [j_min / 100.0, j_min, (j_min * j_max).sqrt(), j_max] {
            let (q, qd) = simulate(j, g, 20.0, 8.0);
            assert_abs_diff_eq!(q, 0.1, epsilon = 1e-6);
            assert_abs_diff_eq!(qd, 0.0, epsilon = 1e-5);
        }
    }

    #[test]
    fn holding_gives_the_held_torque_at_zero_error() {
        let mut s = Servo::new(ServoGains::for_inertia(
            1.0,
            BANDWIDTH,
            DAMPING,
            INTEGRAL_RATIO,
        ));
        s.hold(-20.5);
        let c = s.drive(0.3, 0.0);
        assert_abs_diff_eq!(s.torque(c, 0.3, 0.0, 100.0), -20.5, epsilon = 1e-9);
    }

    #[test]
    fn saturates_without_winding_up() {
        let mut s = Servo::new(ServoGains::for_inertia(
            1.0,
            BANDWIDTH,
            DAMPING,
            INTEGRAL_RATIO,
        ));
        for _ in 0..1000 {
            let tau = s.torque(s.drive(1.0, 0.0), 0.0, 0.0, 5.0);
            assert_eq!(tau, 5.0);
            s.integrate(1.0, 0.0, tau, 5.0, 1e-3);
        }
        // No integral was gathered while saturated, so at zero error the torque is zero.
        assert_eq!(s.torque(s.drive(0.0, 0.0), 0.0, 0.0, 5.0), 0.0);
    }
}
