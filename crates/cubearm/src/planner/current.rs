//! Total current constraint family `I(t*_i) <= Ilim`, one row per interval.
//!
//! The current drawn by the arm is (paper, section III, motor-side coefficients)
//! `I(t) = sum_j Igap_j + KB_j G_j |qd_j(t)| + KM_j/G_j |tau_j(t)|`, with `tau` from inverse
//! dynamics (`KM_j/G_j tau_j` without the bars when `abs_torque` is false, as the paper writes).
//!
//! **Candidate method (the paper's).** In interval `i` the time `t*_i` maximises the velocity part
//! `S(t) = sum_j KB_j G_j |qd_j(t)|` among the `4N + 3` candidates: the two interval ends, the
//! `<= 2N` zero crossings of each joint velocity, and in each of the `<= 2N + 1` pieces between
//! consecutive crossings the zero of `dS/dt = sum_j KB_j G_j sign(qd_j) qdd_j` (linear there,
//! as the acceleration is linear on an interval). The row is `1 - I(t*_i)/Ilim`, the torque term
//! evaluated at `t*_i`.
//!
//! **Gradient.** `dI/dh = sum_k (dI/dq_k) dq_k/dh + (dI/dqd_k) dqd_k/dh + (dI/dqdd_k) dqdd_k/dh`
//! with `d tau/d(q, qd, qdd)` from [`InverseDynamics::rnea_partials`], and each state derivative
//! the partial at fixed local offset plus `(next derivative) * ds*/dh`: `ds*/dh = 0` at the
//! interval start, `e_i` at its end (`t_{i+1} = t_i + h_i`), and by the implicit-function rule
//! `-(d qd_p/dh)/qdd_p` at a velocity zero of joint `p` and `-(dW/dh)/(dW/ds)` at a zero of
//! `W = dS/dt`. (`S` itself is stationary at the latter, but the torque term is not, so the
//! motion of `t*` matters.)
//!
//! **Dense mode.** The maximum of the full current over `samples` equally spaced points of each
//! interval; its gradient holds the argmax at a fixed fraction `f` of the interval
//! (`ds/dh = f e_i`). It measures the gap to the candidate method.

use super::{
    candidates::{t_star_with, velocity_sum, Candidate, CandidateKind},
    dynamics::{InverseDynamics, TorquePartials},
    kinematic::sgn,
    Limits,
};
use crate::spline::{Spline, SplineGradient};

/// How the evaluation point moves with `h`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Motion {
    Candidate(CandidateKind),
    Fraction(f64),
}

/// Reusable buffers of the current family (no allocation per evaluation).
#[derive(Debug, Clone)]
pub struct CurrentScratch {
    partials: TorquePartials,
    state: [Vec<f64>; 4],
    torque: [Vec<f64>; 2],
    beta: Vec<[f64; 3]>,
    breaks: Vec<f64>,
    tmp: Vec<f64>,
    pub(crate) t_star: Vec<Candidate>,
    pub(crate) current: Vec<f64>,
}

impl CurrentScratch {
    /// Buffers for `joints` joints and `intervals` intervals (`m + 2`).
    pub fn new(joints: usize, intervals: usize) -> Self {
        Self {
            partials: TorquePartials::new(joints),
            state: [(); 4].map(|_| vec![0.0; joints]),
            torque: [(); 2].map(|_| vec![0.0; joints]),
            beta: vec![[0.0; 3]; joints],
            breaks: Vec::with_capacity(2 * joints + 2),
            tmp: vec![0.0; intervals],
            t_star: Vec::with_capacity(intervals),
            current: vec![0.0; intervals],
        }
    }

    /// The evaluation point of every interval after the last [`current_candidates`] call
    /// (for [`current_dense`], the argmax sample: `Start`, `End` or `Sample`).
    pub fn t_star(&self) -> &[Candidate] {
        &self.t_star
    }

    /// The current `I` (A) at each interval's evaluation point after the last call.
    pub fn currents(&self) -> &[f64] {
        &self.current
    }

    pub(crate) fn fit(&mut self, joints: usize, intervals: usize, vars: usize) {
        if self.partials.joints() != joints || self.current.len() != intervals {
            *self = Self::new(joints, intervals);
        }
        self.tmp.resize(vars, 0.0);
    }
}

/// Rows of the current family: one per interval, `m + 2`.
pub fn current_rows(spline: &Spline) -> usize {
    spline.interval_count()
}

/// Total current (A) at time `t` (s), outside `[0, T]` at rest (torque of the holding
/// position). `abs_torque` selects `|tau|` (true) or the signed `tau` of the paper's formula.
///
/// # Panics
/// If the dynamics' joint count differs from the spline's.
pub fn total_current<D: InverseDynamics + ?Sized>(
    spline: &Spline,
    limits: &Limits,
    dynamics: &D,
    abs_torque: bool,
    t: f64,
) -> f64 {
    let nj = spline.joints();
    let mut x = [(); 4].map(|_| vec![0.0; nj]);
    for (o, v) in x.iter_mut().enumerate().take(3) {
        spline.derivative_at(o, t, v);
    }
    let [q, qd, qdd, tau] = &mut x;
    dynamics.rnea(q, qd, qdd, tau);
    current_of(limits, qd, tau, abs_torque)
}

pub(crate) fn current_of(limits: &Limits, qd: &[f64], tau: &[f64], abs_torque: bool) -> f64 {
    limits
        .joints()
        .iter()
        .zip(qd.iter().zip(tau))
        .map(|(l, (v, t))| {
            let torque = if abs_torque { t.abs() } else { *t };
            l.i_gap + l.velocity_weight() * v.abs() + l.torque_weight() * torque
        })
        .sum()
}

/// Current at offset `s` of interval `i` (A), with `rnea` only.
pub(crate) fn current_at<D: InverseDynamics + ?Sized>(
    spline: &Spline,
    limits: &Limits,
    dynamics: &D,
    abs_torque: bool,
    i: usize,
    s: f64,
    sc: &mut CurrentScratch,
) -> f64 {
    let [q, qd, qdd, tau] = &mut sc.state;
    for j in 0..spline.joints() {
        q[j] = spline.value(i, j, s, 0);
        qd[j] = spline.value(i, j, s, 1);
        qdd[j] = spline.value(i, j, s, 2);
    }
    dynamics.rnea(q, qd, qdd, tau);
    current_of(limits, qd, tau, abs_torque)
}

/// Current `I` (A) at offset `s` of interval `i` and its gradient `dI/dh` added into `row`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn current_gradient<D: InverseDynamics + ?Sized>(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    dynamics: &D,
    abs_torque: bool,
    i: usize,
    s: f64,
    motion: Motion,
    sc: &mut CurrentScratch,
    row: &mut [f64],
) -> f64 {
    let nj = spline.joints();
    let [q, qd, qdd, jerk] = &mut sc.state;
    for j in 0..nj {
        q[j] = spline.value(i, j, s, 0);
        qd[j] = spline.value(i, j, s, 1);
        qdd[j] = spline.value(i, j, s, 2);
        jerk[j] = spline.jerk(i, j);
    }
    let [tau, weight] = &mut sc.torque;
    dynamics.rnea(q, qd, qdd, tau);
    let current = current_of(limits, qd, tau, abs_torque);
    // beta_k = (dI/dq_k, dI/dqd_k, dI/dqdd_k): the torque term's weighted gradient, plus the
    // velocity term's KB G sign(qd_k)
    for (r, l) in limits.joints().iter().enumerate() {
        weight[r] = l.torque_weight() * if abs_torque { sgn(tau[r]) } else { 1.0 };
    }
    dynamics.weighted_partials(q, qd, qdd, weight, &mut sc.partials, &mut sc.beta);
    for (k, b) in sc.beta.iter_mut().enumerate() {
        b[1] += limits.joint(k).velocity_weight() * sgn(qd[k]);
    }
    // partials at fixed s, and gamma = dI/ds along the spline
    let mut gamma = 0.0;
    for (k, b) in sc.beta.iter().enumerate() {
        grad.add_partial(spline, i, k, s, [b[0], b[1], b[2], 0.0], row);
        gamma += b[0] * qd[k] + b[1] * qdd[k] + b[2] * jerk[k];
    }
    // + gamma * ds/dh
    let tmp = &mut sc.tmp;
    match motion {
        Motion::Candidate(CandidateKind::Start | CandidateKind::Sample) => {}
        Motion::Candidate(CandidateKind::End) => row[i] += gamma,
        Motion::Fraction(f) => row[i] += gamma * f,
        Motion::Candidate(CandidateKind::VelocityZero { joint }) => {
            // qd_p(s*(h), h) = 0  =>  ds*/dh = -(d qd_p/dh)|_s / qdd_p
            if qdd[joint] != 0.0 {
                tmp.fill(0.0);
                grad.add_partial(spline, i, joint, s, [0.0, 1.0, 0.0, 0.0], tmp);
                let c = -gamma / qdd[joint];
                row.iter_mut()
                    .zip(tmp.iter())
                    .for_each(|(o, t)| *o += c * t);
            }
        }
        Motion::Candidate(CandidateKind::WeightedZero) => {
            // W = sum_k w_k sign(qd_k) qdd_k = 0  =>  ds*/dh = -(dW/dh)|_s / (dW/ds)
            tmp.fill(0.0);
            let mut w_s = 0.0;
            for k in 0..nj {
                let w = limits.joint(k).velocity_weight() * sgn(qd[k]);
                w_s += w * jerk[k];
                grad.add_partial(spline, i, k, s, [0.0, 0.0, w, 0.0], tmp);
            }
            if w_s != 0.0 {
                let c = -gamma / w_s;
                row.iter_mut()
                    .zip(tmp.iter())
                    .for_each(|(o, t)| *o += c * t);
            }
        }
    }
    current
}

/// Current family by the paper's candidate method: row `i` is `1 - I(t*_i) / Ilim`, its
/// Jacobian row (row-major `(m + 2) x (m + 2)`, overwritten) includes `dt*_i/dh`. The chosen
/// `t*_i` are kept in `sc` ([`CurrentScratch::t_star`]).
///
/// # Panics
/// If the dynamics' or the limits' joint count differs from the spline's.
#[allow(clippy::too_many_arguments)]
pub fn current_candidates<D: InverseDynamics + ?Sized>(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    dynamics: &D,
    abs_torque: bool,
    sc: &mut CurrentScratch,
    g: &mut [f64],
    jac: &mut [f64],
) {
    let (nh, nx) = (spline.interval_count(), grad.n_vars());
    sc.fit(spline.joints(), nh, nx);
    jac.fill(0.0);
    sc.t_star.clear();
    let ilim = limits.current();
    for i in 0..nh {
        let c = t_star_with(spline, limits, i, &mut sc.breaks);
        sc.t_star.push(c);
        let row = &mut jac[i * nx..(i + 1) * nx];
        let m = Motion::Candidate(c.kind);
        let cur = current_gradient(
            spline, grad, limits, dynamics, abs_torque, i, c.s, m, sc, row,
        );
        sc.current[i] = cur;
        g[i] = 1.0 - cur / ilim;
        row.iter_mut().for_each(|x| *x /= -ilim);
    }
}

/// Current family, dense mode: row `i` is `1 - max_k I(t_i + f_k h_i) / Ilim` over `samples`
/// (>= 2) fractions `f_k = k / (samples - 1)`; gradient with the argmax at fixed fraction.
///
/// # Panics
/// If `samples < 2` or the joint counts differ.
#[allow(clippy::too_many_arguments)]
pub fn current_dense<D: InverseDynamics + ?Sized>(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    dynamics: &D,
    abs_torque: bool,
    samples: usize,
    sc: &mut CurrentScratch,
    g: &mut [f64],
    jac: &mut [f64],
) {
    assert!(
        samples >= 2,
        "dense current mode needs at least 2 samples per interval"
    );
    let (nh, nx) = (spline.interval_count(), grad.n_vars());
    sc.fit(spline.joints(), nh, nx);
    jac.fill(0.0);
    sc.t_star.clear();
    let ilim = limits.current();
    for i in 0..nh {
        let h = spline.h()[i];
        let (mut best_k, mut best) = (0, f64::NEG_INFINITY);
        for k in 0..samples {
            let f = k as f64 / (samples - 1) as f64;
            let cur = current_at(spline, limits, dynamics, abs_torque, i, f * h, sc);
            if cur > best {
                (best_k, best) = (k, cur);
            }
        }
        let f = best_k as f64 / (samples - 1) as f64;
        let s = f * h;
        let kind = match best_k {
            0 => CandidateKind::Start,
            k if k + 1 == samples => CandidateKind::End,
            _ => CandidateKind::Sample,
        };
        sc.t_star.push(Candidate {
            interval: i,
            s,
            t: spline.knot_times()[i] + s,
            kind,
            velocity_sum: velocity_sum(spline, limits, i, s),
        });
        let row = &mut jac[i * nx..(i + 1) * nx];
        let m = Motion::Fraction(f);
        let cur = current_gradient(spline, grad, limits, dynamics, abs_torque, i, s, m, sc, row);
        sc.current[i] = cur;
        g[i] = 1.0 - cur / ilim;
        row.iter_mut().for_each(|x| *x /= -ilim);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::JointLimits;
    use nalgebra::DMatrix;

    /// tau_j = (1 + q_j^2) qdd_j + 0.5 qd_j^2 + sin(q_{1-j}) (two joints)
    struct Dyn2;
    impl InverseDynamics for Dyn2 {
        fn joints(&self) -> usize {
            2
        }
        fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
            for j in 0..2 {
                tau[j] = (1.0 + q[j] * q[j]) * qdd[j] + 0.5 * qd[j] * qd[j] + q[1 - j].sin();
            }
        }
    }

    fn limits() -> Limits {
        let j = JointLimits {
            velocity: 1.0,
            acceleration: 1.0,
            jerk: 1.0,
            position_min: -9.0,
            position_max: 9.0,
            i_gap: 0.5,
            kb: 0.1,
            km: 3.0,
            gear: 4.0,
        };
        Limits::new(vec![j, JointLimits { kb: 0.07, ..j }], 20.0).unwrap()
    }

    /// The implicit-function rule at a velocity zero of joint 0 (a candidate that never wins
    /// the maximum in practice, so it is tested directly): the gradient of `I(s*(h))` with
    /// `s*` tracking the root matches central differences.
    #[test]
    fn velocity_zero_motion() {
        let via = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 1.0, 0.3, -0.5, 1.0, 0.7, 0.2]);
        let h = [0.4, 1.1, 0.9, 1.3, 0.5];
        let lim = limits();
        let s0 = Spline::new(&via, &h).unwrap();
        let (i, root) = (0..5)
            .find_map(|i| s0.velocity_roots(i, 0).as_slice().first().map(|&r| (i, r)))
            .expect("a velocity root of joint 0");
        let g = SplineGradient::new(&s0);
        let mut sc = CurrentScratch::new(2, 5);
        let mut row = vec![0.0; 5];
        let kind = CandidateKind::VelocityZero { joint: 0 };
        current_gradient(
            &s0,
            &g,
            &lim,
            &Dyn2,
            true,
            i,
            root,
            Motion::Candidate(kind),
            &mut sc,
            &mut row,
        );
        for l in 0..5 {
            let e = 1e-6;
            let mut f = [0.0; 2];
            for (k, d) in [e, -e].into_iter().enumerate() {
                let mut hh = h;
                hh[l] += d;
                let s = Spline::new(&via, &hh).unwrap();
                let r = *s
                    .velocity_roots(i, 0)
                    .as_slice()
                    .iter()
                    .min_by(|a, b| (*a - root).abs().total_cmp(&(*b - root).abs()))
                    .unwrap();
                f[k] = current_at(&s, &lim, &Dyn2, true, i, r, &mut sc);
            }
            let fd = (f[0] - f[1]) / (2.0 * e);
            assert!(
                (row[l] - fd).abs() < 1e-6 * fd.abs().max(1.0),
                "l={l}: {} vs {fd}",
                row[l]
            );
        }
    }
}
