//! The paper's candidate times `t*_i`: where the velocity part of the current peaks.
//!
//! In interval `i`, `t*_i` maximises `S(t) = sum_j KB_j G_j |qd_j(t)|` among the `4N + 3`
//! candidates: the two interval ends, the `<= 2N` zero crossings of each joint velocity (where
//! `S` has a kink), and in each of the `<= 2N + 1` pieces between consecutive crossings the zero
//! of `dS/dt = sum_j KB_j G_j sign(qd_j) qdd_j`, which is linear there because the acceleration
//! is linear on an interval.

use super::{kinematic::sgn, Limits};
use crate::spline::Spline;

/// Which of the `4N + 3` candidates `t*_i` is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CandidateKind {
    /// The interval's start `t_i`.
    Start,
    /// The interval's end `t_{i+1}`.
    End,
    /// A zero crossing of joint `joint`'s velocity (0-based joint index).
    VelocityZero {
        /// 0-based joint index.
        joint: usize,
    },
    /// A zero of the signed weighted acceleration sum (a stationary point of `S`).
    WeightedZero,
    /// Dense mode only: an interior sample (not one of the paper's candidates).
    Sample,
}

/// The time `t*_i` of interval `i` where the velocity part of the current is largest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Interval index `i`.
    pub interval: usize,
    /// Local offset `t* - t_i`, s.
    pub s: f64,
    /// Time `t*`, s.
    pub t: f64,
    /// Which candidate won.
    pub kind: CandidateKind,
    /// `S(t*) = sum_j KB_j G_j |qd_j(t*)|`, A (the `Igap` part is not included).
    pub velocity_sum: f64,
}

/// `S(s) = sum_j KB_j G_j |qd_j|` at offset `s` of interval `i`, A.
pub(crate) fn velocity_sum(spline: &Spline, limits: &Limits, i: usize, s: f64) -> f64 {
    (0..spline.joints())
        .map(|j| limits.joint(j).velocity_weight() * spline.value(i, j, s, 1).abs())
        .sum()
}

/// Finds `t*_i` among the `4N + 3` candidates (see the [module docs](self)); `breaks` is a
/// reusable buffer.
pub(crate) fn t_star_with(
    spline: &Spline,
    limits: &Limits,
    i: usize,
    breaks: &mut Vec<f64>,
) -> Candidate {
    let h = spline.h()[i];
    let t0 = spline.knot_times()[i];
    let mut best = Candidate {
        interval: i,
        s: 0.0,
        t: t0,
        kind: CandidateKind::Start,
        velocity_sum: velocity_sum(spline, limits, i, 0.0),
    };
    let consider = |s: f64, kind: CandidateKind, best: &mut Candidate| {
        let v = velocity_sum(spline, limits, i, s);
        if v > best.velocity_sum {
            *best = Candidate {
                interval: i,
                s,
                t: t0 + s,
                kind,
                velocity_sum: v,
            };
        }
    };
    consider(h, CandidateKind::End, &mut best);
    breaks.clear();
    breaks.push(0.0);
    for j in 0..spline.joints() {
        for &r in spline.velocity_roots(i, j).as_slice() {
            consider(r, CandidateKind::VelocityZero { joint: j }, &mut best);
            breaks.push(r);
        }
    }
    breaks.push(h);
    breaks.sort_unstable_by(f64::total_cmp);
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let mid = 0.5 * (a + b);
        let (mut c0, mut c1) = (0.0, 0.0);
        for j in 0..spline.joints() {
            let ws = limits.joint(j).velocity_weight() * sgn(spline.value(i, j, mid, 1));
            c0 += ws * spline.knot_accelerations()[(i, j)];
            c1 += ws * spline.jerk(i, j);
        }
        if c1 != 0.0 {
            let s = -c0 / c1;
            if s > a && s < b {
                consider(s, CandidateKind::WeightedZero, &mut best);
            }
        }
    }
    best
}

/// `t*_i` of interval `i` (allocates a small buffer; [`super::current_candidates`] does not).
pub fn t_star(spline: &Spline, limits: &Limits, i: usize) -> Candidate {
    t_star_with(spline, limits, i, &mut Vec::new())
}
