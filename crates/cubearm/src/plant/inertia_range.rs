//! The range of inertia each joint's module sees over the workspace, to tune its servo.

use super::rng::SplitMix64;
use crate::dynamics::mass_matrix_into;
use crate::model::MAX_DOF;
use crate::Robot;

/// Configurations sampled. Chosen: 2000 keep the estimate within a few per cent of the extremes for
/// the paper's arm (20 000 samples move them by less than 3 %) at about a millisecond of work.
const SAMPLES: usize = 2000;

/// Fixed seed, so the tuning does not depend on a plant's seed. Chosen (any value).
const SEED: u64 = 0x5EED_0F1A;

/// `(min, max)` over the joint limits of the diagonal of the mass matrix, `M_jj` (kg m^2, kg for
/// a prismatic joint): the inertia a module drives when the other joints stand still, as their
/// servos hold them. Sampled uniformly within the limits (a continuous joint over one turn),
/// plus the zero configuration.
pub fn joint_inertia_range(robot: &Robot) -> Vec<(f64, f64)> {
    let n = robot.dof();
    let bounds: Vec<(f64, f64)> = robot
        .joints
        .iter()
        .map(|j| {
            if j.limits.is_continuous() {
                (-std::f64::consts::PI, std::f64::consts::PI)
            } else {
                (j.limits.q_min, j.limits.q_max)
            }
        })
        .collect();
    let mut rng = SplitMix64::new(SEED);
    let mut range = vec![(f64::INFINITY, 0.0f64); n];
    let mut m = [0.0; MAX_DOF * MAX_DOF];
    let mut add = |q: &[f64]| {
        mass_matrix_into(robot, q, &mut m);
        for (j, r) in range.iter_mut().enumerate() {
            r.0 = r.0.min(m[j * n + j]);
            r.1 = r.1.max(m[j * n + j]);
        }
    };
    add(&[0.0; MAX_DOF][..n]);
    let mut q = [0.0; MAX_DOF];
    for _ in 0..SAMPLES {
        for (qj, (lo, hi)) in q.iter_mut().zip(&bounds) {
            *qj = rng.uniform(*lo, *hi);
        }
        add(&q[..n]);
    }
    range
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::mass_matrix;

    #[test]
    fn brackets_the_inertia_at_zero_and_spans_joint_1s_reach() {
        let r = Robot::powercube6();
        let range = joint_inertia_range(&r);
        let m0 = mass_matrix(&r, &[0.0; 6]);
        for (j, &(lo, hi)) in range.iter().enumerate() {
            assert!(
                lo > 0.0 && lo <= m0[(j, j)] && m0[(j, j)] <= hi,
                "joint {j}"
            );
        }
        // Joint 1 drives the whole arm folded in (0.036) or stretched out (2.8 kg m^2).
        assert!(range[0].0 < 0.05 && range[0].1 > 2.5, "{:?}", range[0]);
        // Joint 6 turns only the last link about its axis: I_zz of link 6 (1.734 cm^2 kg, Table IV).
        assert!((range[5].0 - 1.734e-4).abs() < 1e-9 && (range[5].1 - 1.734e-4).abs() < 1e-9);
    }
}
