//! The paper's motor current model (section III, Table V), read as paper-notes settle it: `KB` and
//! `KM` act on motor-side quantities, `motor velocity = G qd`, `motor torque = tau / G`.

use crate::error::Result;
use crate::model::{check_len, Model, Motor};

/// Supply current of all modules, A: `sum_j igap_j + kb_j G_j |qd_j| + km_j |tau_j| / G_j` for joint
/// velocities `qd` (rad/s) and joint torques `tau` (N m). `|tau|` because the 24 V supply cannot take
/// current back from a braked joint (paper-notes).
///
/// # Errors
/// [`crate::Error::Model`] naming the first joint without a motor model.
///
/// # Panics
/// If `qd` or `tau` does not have the model's dof.
pub fn motor_current(model: &Model, qd: &[f64], tau: &[f64]) -> Result<f64> {
    check_len("motor_current: qd", model.dof(), qd.len());
    check_len("motor_current: tau", model.dof(), tau.len());
    let mut sum = 0.0;
    for j in 0..model.dof() {
        sum += module_current(model.motor(j)?, qd[j], tau[j]);
    }
    Ok(sum)
}

/// One module's current, A, at joint velocity `qd` (rad/s) and joint torque `tau` (N m).
pub fn module_current(m: &Motor, qd: f64, tau: f64) -> f64 {
    m.igap + m.kb * m.gear_ratio * qd.abs() + m.km * tau.abs() / m.gear_ratio
}

/// Largest |joint torque| (N m) the module gives at joint velocity `qd` (rad/s): its output torque
/// limit `max_torque` (the joint's effort limit), and the torque whose current (by the motor
/// model) reaches its current limit.
pub fn current_limited_torque(m: &Motor, max_torque: f64, qd: f64) -> f64 {
    let spare = m.max_current - m.igap - m.kb * m.gear_ratio * qd.abs();
    let by_current = if m.km > 0.0 {
        spare.max(0.0) * m.gear_ratio / m.km
    } else {
        f64::INFINITY
    };
    max_torque.min(by_current)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Robot;
    use approx::assert_abs_diff_eq;

    #[test]
    fn at_rest_without_load_is_the_sum_of_igap() {
        let r = Robot::powercube6();
        // Table V: 3 x 2.7754 + 1.2514 + 0.4212 + 0.8626.
        let want = 3.0 * 2.7754 + 1.2514 + 0.4212 + 0.8626;
        assert_abs_diff_eq!(
            motor_current(&r, &[0.0; 6], &[0.0; 6]).unwrap(),
            want,
            epsilon = 1e-12
        );
    }

    #[test]
    fn velocity_and_torque_terms_by_hand() {
        let r = Robot::powercube6();
        // Joint 2 at 1 rad/s holding 20 N m (about its static gravity load), braking sign ignored.
        let mut qd = [0.0; 6];
        let mut tau = [0.0; 6];
        qd[1] = -1.0;
        tau[1] = -20.0;
        let igap: f64 = r.motors().unwrap().iter().map(|m| m.igap).sum();
        let want = igap + 0.0464 * 161.0 * 1.0 + 10.2280 * 20.0 / 161.0;
        assert_abs_diff_eq!(motor_current(&r, &qd, &tau).unwrap(), want, epsilon = 1e-12);
    }

    #[test]
    fn the_torque_limit_meets_the_current_limit() {
        let r = Robot::powercube6();
        let (m, max) = (r.motor(3).unwrap(), r.joints[3].limits.effort);
        // At rest the PR-070's 73 N m (Table II) binds; at 2.6 rad/s the 15 A does.
        assert_eq!(current_limited_torque(m, max, 0.0), 73.0);
        let t = current_limited_torque(m, max, 2.6);
        assert!(t < 73.0);
        assert_abs_diff_eq!(module_current(m, 2.6, t), m.max_current, epsilon = 1e-12);
        // Too fast to spare any current: no torque.
        assert_eq!(current_limited_torque(m, max, 100.0), 0.0);
    }

    #[test]
    fn a_missing_motor_model_is_named() {
        let mut m = crate::Model::builtin("powercube6").unwrap();
        m.joints[2].motor = None;
        let e = motor_current(&m, &[0.0; 6], &[0.0; 6])
            .unwrap_err()
            .to_string();
        assert!(e.contains("joint 3 (joint3) motor: missing"), "{e}");
    }
}
