//! The paper's motor current model (section III, Table V), read as paper-notes settle it: `KB` and
//! `KM` act on motor-side quantities, `motor velocity = G qd`, `motor torque = tau / G`.

use crate::model::{Actuator, Robot, DOF};

/// Supply current of all modules, A: `sum_j igap_j + kb_j G_j |qd_j| + km_j |tau_j| / G_j` for joint
/// velocities `qd` (rad/s) and joint torques `tau` (N m). `|tau|` because the 24 V supply cannot take
/// current back from a braked joint (paper-notes).
pub fn motor_current(robot: &Robot, qd: &[f64; DOF], tau: &[f64; DOF]) -> f64 {
    robot
        .joints
        .iter()
        .zip(qd.iter().zip(tau))
        .map(|(j, (&v, &t))| module_current(&j.actuator, v, t))
        .sum()
}

/// One module's current, A, at joint velocity `qd` (rad/s) and joint torque `tau` (N m).
pub fn module_current(a: &Actuator, qd: f64, tau: f64) -> f64 {
    a.igap + a.kb * a.gear_ratio * qd.abs() + a.km * tau.abs() / a.gear_ratio
}

/// Largest |joint torque| (N m) the module gives at joint velocity `qd` (rad/s): its output torque
/// limit, and the torque whose current (by the motor model) reaches its current limit.
pub fn current_limited_torque(a: &Actuator, qd: f64) -> f64 {
    let spare = a.max_current - a.igap - a.kb * a.gear_ratio * qd.abs();
    let by_current = if a.km > 0.0 {
        spare.max(0.0) * a.gear_ratio / a.km
    } else {
        f64::INFINITY
    };
    a.max_torque.min(by_current)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn at_rest_without_load_is_the_sum_of_igap() {
        let r = Robot::powercube6();
        // Table V: 3 x 2.7754 + 1.2514 + 0.4212 + 0.8626.
        let want = 3.0 * 2.7754 + 1.2514 + 0.4212 + 0.8626;
        assert_abs_diff_eq!(
            motor_current(&r, &[0.0; DOF], &[0.0; DOF]),
            want,
            epsilon = 1e-12
        );
    }

    #[test]
    fn velocity_and_torque_terms_by_hand() {
        let r = Robot::powercube6();
        // Joint 2 at 1 rad/s holding 20 N m (about its static gravity load), braking sign ignored.
        let mut qd = [0.0; DOF];
        let mut tau = [0.0; DOF];
        qd[1] = -1.0;
        tau[1] = -20.0;
        let igap: f64 = r.joints.iter().map(|j| j.actuator.igap).sum();
        let want = igap + 0.0464 * 161.0 * 1.0 + 10.2280 * 20.0 / 161.0;
        assert_abs_diff_eq!(motor_current(&r, &qd, &tau), want, epsilon = 1e-12);
    }

    #[test]
    fn the_torque_limit_meets_the_current_limit() {
        let r = Robot::powercube6();
        let a = &r.joints[3].actuator;
        // At rest the PR-070's 73 N m (Table II) binds; at 2.6 rad/s the 15 A does.
        assert_eq!(current_limited_torque(a, 0.0), 73.0);
        let t = current_limited_torque(a, 2.6);
        assert!(t < 73.0);
        assert_abs_diff_eq!(module_current(a, 2.6, t), a.max_current, epsilon = 1e-12);
        // Too fast to spare any current: no torque.
        assert_eq!(current_limited_torque(a, 100.0), 0.0);
    }
}
