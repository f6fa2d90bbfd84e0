//! The predicted total motor current along a trajectory, and the blocks of states both it and
//! the dense check push through the batch inverse dynamics.

use super::{Trajectory, TrajectoryError, MAX_JOINT_SAMPLES};
use crate::planner::{InverseDynamics, Limits};
use crate::spline::cubic::At;

/// States per block: a multiple of the four lanes of the batch RNEA, and small enough that a
/// block's buffers (5 x 64 x J doubles, 15 KB for 6 joints) stay in the L1 cache.
pub(crate) const BLOCK: usize = 64;

/// Reusable buffers for [`BLOCK`] states, row-major `(BLOCK, J)`: allocated once per call.
pub(crate) struct Block {
    pub(crate) q: Vec<f64>,
    pub(crate) qd: Vec<f64>,
    pub(crate) qdd: Vec<f64>,
    pub(crate) qddd: Vec<f64>,
    pub(crate) tau: Vec<f64>,
}

impl Block {
    pub(crate) fn new(joints: usize) -> Self {
        let z = || vec![0.0; BLOCK * joints];
        Self {
            q: z(),
            qd: z(),
            qdd: z(),
            qddd: z(),
            tau: z(),
        }
    }

    /// Evaluates row `r` at the located time `at`.
    #[inline(always)]
    pub(crate) fn put(&mut self, traj: &Trajectory, r: usize, at: At) {
        let nj = traj.joints();
        let rows = r * nj..(r + 1) * nj;
        traj.state(
            at,
            [
                &mut self.q[rows.clone()],
                &mut self.qd[rows.clone()],
                &mut self.qdd[rows.clone()],
                &mut self.qddd[rows],
            ],
        );
    }

    /// Torques (N m) of the first `rows` states.
    #[inline(always)]
    pub(crate) fn torques<D: InverseDynamics + ?Sized>(
        &mut self,
        dynamics: &D,
        rows: usize,
        joints: usize,
    ) {
        let n = rows * joints;
        dynamics.rnea_batch(
            &self.q[..n],
            &self.qd[..n],
            &self.qdd[..n],
            &mut self.tau[..n],
        );
    }
}

/// The current model's per-joint weights, computed once: `Igap_j`, `KB_j G_j`, `KM_j / G_j`.
///
/// The planner's current formula (`planner::current::current_of`) with these precomputed gives
/// the same sum in the same order, bit for bit
/// (a test checks it); it saves `2 J` operations (`J` divisions) per sample, which measured
/// about 8% of the whole dense check of the 6-joint arm.
pub(crate) struct Weights {
    igap: Vec<f64>,
    velocity: Vec<f64>,
    torque: Vec<f64>,
}

impl Weights {
    pub(crate) fn new(limits: &Limits) -> Self {
        let j = limits.joints();
        Self {
            igap: j.iter().map(|l| l.i_gap).collect(),
            velocity: j.iter().map(|l| l.velocity_weight()).collect(),
            torque: j.iter().map(|l| l.torque_weight()).collect(),
        }
    }

    /// `sum_j Igap_j + KB_j G_j |qd_j| + KM_j / G_j |tau_j|` (signed `tau_j` unless
    /// `abs_torque`), A.
    #[inline(always)]
    pub(crate) fn total(&self, qd: &[f64], tau: &[f64], abs_torque: bool) -> f64 {
        let n = self.igap.len();
        let (qd, tau) = (&qd[..n], &tau[..n]);
        let mut sum = -0.0; // Iterator::sum's start, as in `current_of`
        for j in 0..n {
            let torque = if abs_torque { tau[j].abs() } else { tau[j] };
            sum += self.igap[j] + self.velocity[j] * qd[j].abs() + self.torque[j] * torque;
        }
        sum
    }

    /// `sum_j Igap_j + KB_j G_j |qd_j|`, A.
    pub(crate) fn velocity_part(&self, qd: &[f64]) -> f64 {
        let mut sum = -0.0;
        for (j, v) in qd[..self.igap.len()].iter().enumerate() {
            sum += self.igap[j] + self.velocity[j] * v.abs();
        }
        sum
    }
}

/// The predicted total current at sample times, A: the `Igap` and velocity part (the paper's
/// dash-dot line in Fig. 2) and the total with the torque term (the dashed line).
#[derive(Debug, Clone, PartialEq)]
pub struct Currents {
    /// `sum_j Igap_j + KB_j G_j |qd_j|` at each time, A.
    pub velocity_part: Vec<f64>,
    /// The velocity part plus `sum_j KM_j / G_j |tau_j|` (or signed `tau_j`), A.
    pub total: Vec<f64>,
}

/// The total motor current `I(t) = sum_j Igap_j + KB_j G_j |qd_j| + KM_j/G_j |tau_j|` (paper,
/// section III, motor-side coefficients) at `times` (s), with `tau` from `dynamics` (one
/// batched inverse-dynamics pass per 64 times). Outside `[0, T]` the arm holds its end
/// position (the gravity torque of it).
///
/// # Arguments
/// * `limits` - the motor coefficients (`Igap`, `KB`, `KM`, gear) per joint.
/// * `abs_torque` - `|tau|` (true: the supply cannot take current back) or the paper's signed
///   `tau`.
///
/// # Errors
/// [`TrajectoryError::JointCount`] when `limits` or `dynamics` have another number of joints,
/// [`TrajectoryError::SampleTime`] for a non-finite time, [`TrajectoryError::TooManySamples`]
/// for more than [`MAX_JOINT_SAMPLES`] joint-samples.
pub fn currents<D: InverseDynamics + ?Sized>(
    traj: &Trajectory,
    limits: &Limits,
    dynamics: &D,
    abs_torque: bool,
    times: &[f64],
) -> Result<Currents, TrajectoryError> {
    let nj = traj.joints();
    check_joints(nj, limits, dynamics)?;
    if let Some((index, &value)) = times.iter().enumerate().find(|(_, t)| !t.is_finite()) {
        return Err(TrajectoryError::SampleTime { index, value });
    }
    if times.len().saturating_mul(nj) > MAX_JOINT_SAMPLES {
        return Err(TrajectoryError::TooManySamples {
            what: "times".into(),
            samples: times.len(),
            joints: nj,
            cap: MAX_JOINT_SAMPLES,
            hint: String::new(),
        });
    }
    let mut out = Currents {
        velocity_part: Vec::with_capacity(times.len()),
        total: Vec::with_capacity(times.len()),
    };
    let weights = Weights::new(limits);
    let mut block = Block::new(nj);
    let mut hint = 0;
    for chunk in times.chunks(BLOCK) {
        for (r, &t) in chunk.iter().enumerate() {
            block.put(traj, r, traj.at_from(t, &mut hint));
        }
        block.torques(dynamics, chunk.len(), nj);
        for r in 0..chunk.len() {
            let rows = r * nj..(r + 1) * nj;
            let qd = &block.qd[rows.clone()];
            out.velocity_part.push(weights.velocity_part(qd));
            out.total
                .push(weights.total(qd, &block.tau[rows], abs_torque));
        }
    }
    Ok(out)
}

/// `limits` and `dynamics` must have the trajectory's joints.
pub(crate) fn check_joints<D: InverseDynamics + ?Sized>(
    joints: usize,
    limits: &Limits,
    dynamics: &D,
) -> Result<(), TrajectoryError> {
    for (what, got) in [("limits", limits.len()), ("dynamics", dynamics.joints())] {
        if got != joints {
            return Err(TrajectoryError::JointCount {
                what,
                expected: joints,
                got,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::{current_of, JointLimits};

    #[test]
    fn weights_give_current_of_bit_for_bit() {
        let j = |k: f64| JointLimits {
            velocity: 1.0,
            acceleration: 1.0,
            jerk: 1.0,
            position_min: -1.0,
            position_max: 1.0,
            i_gap: 0.1 + 0.37 * k,
            kb: 0.0464 + 0.01 * k,
            km: 10.228 - 1.3 * k,
            gear: 161.0 - 7.0 * k,
        };
        let lim = Limits::new((0..5).map(|k| j(k as f64)).collect(), 25.0).unwrap();
        let w = Weights::new(&lim);
        let qd = [0.3, -1.7, 0.0, 2.9, -0.01];
        let tau = [12.5, -3.25, 0.7, -40.0, 1e-3];
        for abs in [true, false] {
            assert_eq!(
                w.total(&qd, &tau, abs).to_bits(),
                current_of(&lim, &qd, &tau, abs).to_bits()
            );
        }
        assert_eq!(
            w.velocity_part(&qd).to_bits(),
            current_of(&lim, &qd, &[0.0; 5], true).to_bits()
        );
    }
}
