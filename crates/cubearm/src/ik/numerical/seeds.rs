//! Deterministic quasi-random restart points in the joint box.
//!
//! Roberts' R_d sequence (the additive recurrence on the generalised golden ratio): point k is
//! `frac(0.5 + k alpha)`, `alpha_j = phi_d^-(j+1)`, `phi_d` the positive root of
//! `x^(d+1) = x + 1`. It covers the box evenly for every k (unlike a grid) in any dimension
//! (unlike Halton's, whose high bases correlate) and costs one add per joint.

use crate::model::MAX_DOF;
use std::f64::consts::PI;

/// The sequence for `dof` joints.
pub(super) struct Seeds {
    alpha: [f64; MAX_DOF],
    dof: usize,
}

impl Seeds {
    pub(super) fn new(dof: usize) -> Self {
        // Newton on x^(d+1) - x - 1 from 2 (the root is in (1, 2), the function convex there)
        let d = dof as i32;
        let mut x = 2.0f64;
        for _ in 0..30 {
            let f = x.powi(d + 1) - x - 1.0;
            let df = f64::from(d + 1) * x.powi(d) - 1.0;
            x -= f / df;
        }
        let mut alpha = [0.0; MAX_DOF];
        let mut a = 1.0;
        for v in alpha.iter_mut().take(dof) {
            a /= x;
            *v = a.fract();
        }
        Seeds { alpha, dof }
    }

    /// Point `k` (k >= 1) mapped into `[lo, hi]`; a joint with an infinite range takes
    /// `q_ref +- pi`.
    pub(super) fn point(&self, k: usize, lo: &[f64], hi: &[f64], q_ref: &[f64], q: &mut [f64]) {
        for j in 0..self.dof {
            let u = (0.5 + k as f64 * self.alpha[j]).fract();
            q[j] = if (hi[j] - lo[j]).is_finite() {
                lo[j] + u * (hi[j] - lo[j])
            } else {
                q_ref[j] - PI + 2.0 * PI * u
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_fill_the_box_evenly() {
        // 1000 points of the 7-D unit box: every joint's eight bins get 125 +- 10 of them
        let s = Seeds::new(7);
        let (lo, hi, r) = ([0.0; 7], [1.0; 7], [0.0; 7]);
        let mut bins = [[0u32; 8]; 7];
        let mut q = [0.0; 7];
        for k in 1..=1000 {
            s.point(k, &lo, &hi, &r, &mut q);
            for j in 0..7 {
                assert!((0.0..1.0).contains(&q[j]));
                bins[j][(q[j] * 8.0) as usize] += 1;
            }
        }
        for (j, b) in bins.iter().enumerate() {
            assert!(b.iter().all(|&n| n.abs_diff(125) <= 10), "joint {j}: {b:?}");
        }
        // the golden ratio for d = 1: x^2 = x + 1
        let one = Seeds::new(1);
        assert!((1.0 / one.alpha[0] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-12);
    }
}
