//! A module in current mode (M5 `FCUR`): the host commands the motor current `I` (A) instead of a
//! ramp, and the joint goes as fast as that current lets it.
//!
//! The physics is the paper's motor model (section III, Table V; [`super::module_current`]),
//! `I = igap + kb G |qd| + km |tau| / G`, read as what the motor does with the current it is
//! given: of `|I|`, `igap` keeps the unloaded motor turning, `kb G |qd|` its speed, and the rest
//! drives the joint torque. As a torque source on the joint side (`sign` = the current's),
//!
//! `tau = sign(I) G (|I| - igap) / km - (G^2 kb / km) qd`,
//!
//! a constant drive with a viscous damping [`CurrentDrive::damping`]; at a steady velocity the
//! joint torque equals its load and solving for `qd` gives [`settled_velocity`], the motor model
//! solved for the velocity. Two settings of the plant:
//!
//! * **loaded** (the module in the arm): this torque drives the arm's rigid-body dynamics, so
//!   the load is the arm's (gravity, inertia, other joints) and the velocity's time constant
//!   is the joint inertia over the damping (the physics, not a parameter);
//! * **unloaded** (the paper's bench test, no joint torque): the velocity goes to the
//!   settled velocity at zero torque with the first-order time constant
//!   [`BENCH_TIME_CONSTANT`] ([`bench_step`], exact).
//!
//! A current below `igap` does not turn the motor (no drive). The commanded current is capped
//! at the module's `max_current`. The ramp generator's thresholds (smallest velocity and
//! acceleration) do not apply: there is no ramp in current mode.

use crate::model::Motor;

/// Time constant of an unloaded module's velocity in current mode, s. Chosen: no public source
/// gives a module's rotor inertia; 30 ms is that of a motor-side inertia of 1.4e-4 kg m^2 over a
/// PR-090's damping `G^2 kb / km` (118 N m s / rad), and short against the 0.25 s that
/// identification lets a current level settle.
pub const BENCH_TIME_CONSTANT: f64 = 0.03;

/// What one module is told to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModuleMode {
    /// Follow the ramp generator's set-point with the servo (extended ramp, step, velocity,
    /// halt commands).
    Position,
    /// Drive the commanded motor current, A (signed; capped at the module's maximum).
    Current(f64),
}

/// The joint torque of a module in current mode: `tau = torque - damping * qd`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentDrive {
    /// Torque at rest, N m (N for a prismatic joint): `sign(I) G (|I| - igap) / km`, zero for
    /// `|I| <= igap`.
    pub torque: f64,
    /// Viscous damping, N m s / rad (N s / m): `G^2 kb / km`.
    pub damping: f64,
}

impl CurrentDrive {
    /// The drive of the module with motor `m` at the commanded current `current` (A, capped at
    /// `m.max_current`).
    ///
    /// A motor with `km = 0` (no torque per current in the model) gives no drive.
    pub fn new(m: &Motor, current: f64) -> Self {
        if m.km <= 0.0 {
            return CurrentDrive {
                torque: 0.0,
                damping: 0.0,
            };
        }
        let i = current.abs().min(m.max_current);
        let g = m.gear_ratio;
        CurrentDrive {
            torque: (i - m.igap).max(0.0) * g / m.km * current.signum(),
            damping: g * g * m.kb / m.km,
        }
    }
}

/// The joint velocity (rad/s, m/s) at which a module at current `current` (A, capped at
/// `m.max_current`) settles against the joint torque `tau` (N m): the motor model solved for
/// `|qd|`, `(|I| - igap - km |tau| / G) / (kb G)`, zero when the current does not exceed what the
/// load takes, signed as the current. Infinite for `kb = 0` (nothing limits the speed).
///
/// # Example
/// ```
/// use cubearm::plant::{module_current, settled_velocity};
/// let m = cubearm::Robot::powercube6().motor(0).unwrap().clone();
/// let v = settled_velocity(&m, 4.0, 10.0);
/// assert!((module_current(&m, v, 10.0) - 4.0).abs() < 1e-12);
/// ```
pub fn settled_velocity(m: &Motor, current: f64, tau: f64) -> f64 {
    let g = m.gear_ratio;
    let spare = current.abs().min(m.max_current) - m.igap - m.km * tau.abs() / g;
    if spare <= 0.0 {
        return 0.0;
    }
    spare / (m.kb * g) * current.signum()
}

/// One step of `h` (s) of a velocity `qd` going to `goal` with the first-order time constant
/// `time_constant` (s), exact: returns (distance travelled, velocity at the end).
pub fn bench_step(qd: f64, goal: f64, time_constant: f64, h: f64) -> (f64, f64) {
    let e = (-h / time_constant).exp();
    let v = goal + (qd - goal) * e;
    let dq = goal * h + (qd - goal) * time_constant * (1.0 - e);
    (dq, v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::module_current;
    use crate::Robot;
    use approx::assert_abs_diff_eq;

    fn pr090() -> Motor {
        Robot::powercube6().motor(0).unwrap().clone()
    }

    #[test]
    fn the_settled_velocity_is_the_motor_model_solved_by_hand() {
        let m = pr090();
        // Table V, PR-090: igap 2.7754 A, kb 0.0464 s A / rad, km 10.2280 A / N m, G = 161.
        let (igap, kb, km, g) = (2.7754, 0.0464, 10.2280, 161.0);
        assert_eq!((m.igap, m.kb, m.km, m.gear_ratio), (igap, kb, km, g));
        let want = (5.0 - igap - km * 30.0 / g) / (kb * g);
        assert_abs_diff_eq!(settled_velocity(&m, 5.0, -30.0), want, epsilon = 1e-15);
        assert_abs_diff_eq!(settled_velocity(&m, -5.0, 30.0), -want, epsilon = 1e-15);
        // the model holds there: the current it takes is the commanded one
        assert_abs_diff_eq!(module_current(&m, want, 30.0), 5.0, epsilon = 1e-12);
        // unloaded
        assert_abs_diff_eq!(
            settled_velocity(&m, 5.0, 0.0),
            (5.0 - igap) / (kb * g),
            epsilon = 1e-15
        );
        // below igap, or not enough for the load: no motion
        assert_eq!(settled_velocity(&m, 2.0, 0.0), 0.0);
        assert_eq!(settled_velocity(&m, 5.0, 100.0), 0.0);
        // capped at the module's largest current
        assert_eq!(
            settled_velocity(&m, 1e3, 0.0),
            settled_velocity(&m, m.max_current, 0.0)
        );
    }

    #[test]
    fn the_drive_balances_the_load_at_the_settled_velocity() {
        let m = pr090();
        for (i, load) in [(5.0, 20.0), (-6.0, -15.0), (4.0, 0.0)] {
            let d = CurrentDrive::new(&m, i);
            let v = settled_velocity(&m, i, load);
            assert_abs_diff_eq!(d.torque - d.damping * v, load, epsilon = 1e-9);
        }
        assert_eq!(CurrentDrive::new(&m, 1.0).torque, 0.0);
    }

    #[test]
    fn the_bench_step_is_the_exponential() {
        let (t, goal) = (0.03, 1.2);
        let (mut q, mut v) = (0.0, 0.0);
        for _ in 0..30 {
            let (dq, v2) = bench_step(v, goal, t, 1e-3);
            q += dq;
            v = v2;
        }
        // v(t) = goal (1 - e^{-t/T}), q(t) = goal (t - T (1 - e^{-t/T})) at t = T
        let e = (-1.0f64).exp();
        assert_abs_diff_eq!(v, goal * (1.0 - e), epsilon = 1e-12);
        assert_abs_diff_eq!(q, goal * (0.03 - 0.03 * (1.0 - e)), epsilon = 1e-12);
    }
}
