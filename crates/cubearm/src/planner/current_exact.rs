//! Current family by exact maximisation over windows: each interval `i` is cut into `windows`
//! equal windows `W`, and row `(i, w)` is `1 - max_{s in W} I / Ilim`.
//!
//! On each window the full current `I(s)` (velocity and torque terms, inverse dynamics) is
//! sampled on `samples` equally spaced points, ends included; every local maximum of the
//! samples (ends included) is refined by Brent's parabolic/golden search on its bracket to `1e-10 h_i`,
//! and the largest of the refined maxima and the two ends is the row. Several windows per
//! interval keep two peaks of one interval in two rows: one row holding the larger of two
//! peaks has a kink where they swap, which stalls an SQP (measured: the refinement of the
//! paper's task stopped 0.2% above the limit on such a kink with one row per interval). The row is the true
//! maximum over the interval unless a peak narrower than the sample spacing hides between two
//! samples (the final dense check would see it), and it is continuous in the variables (a
//! maximum over a fixed interval of a continuous function), unlike the paper's candidates,
//! whose row jumps when `t*` switches candidate.
//!
//! **Gradient (envelope theorem).** At an interior maximum `dI/ds = 0`, so the row's gradient
//! is the partial at fixed offset (the motion of the maximiser does not count to first order);
//! at the interval's end the end moves with `h_i` (`ds/dh_i = 1`), at its start not at all.
//! The `|qd|` and `|tau|` kinks are convex (V-shaped), so they never make an interior maximum.

use super::{
    candidates::{velocity_sum, Candidate, CandidateKind},
    current::{current_at, current_gradient, CurrentScratch, Motion},
    dynamics::InverseDynamics,
    Limits,
};
use crate::spline::{Spline, SplineGradient};

/// Maximises `f` on `[a, b]` by Brent's method (parabolic steps with golden-section fallback),
/// starting from the best sample `x` with value `fx`; `tol` absolute. Returns `(s, f(s))`.
pub(crate) fn brent_max(
    mut f: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    x0: f64,
    fx0: f64,
    tol: f64,
) -> (f64, f64) {
    const GOLD: f64 = 0.381_966_011_250_105_1;
    let (mut x, mut w, mut v) = (x0, x0, x0);
    let (mut fx, mut fw, mut fv) = (-fx0, -fx0, -fx0); // minimise -f
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        let tol1 = tol + 1e-12 * x.abs();
        let tol2 = 2.0 * tol1;
        if (x - m).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            e = d;
            if p.abs() < (0.5 * q * etemp).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(m - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= m { a - x } else { b - x };
            d = GOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = -f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, -fx)
}

/// The current family by exact maximisation over `windows` windows per interval: each
/// window's current sampled at `samples` points, every local maximum refined by Brent's
/// method, the largest is the row `1 - max_W I / Ilim` (row `i * windows + w`); gradient by
/// the envelope theorem (partials at the maximiser; a window end moves with `h_i` by its
/// fraction). Jacobian row-major
/// `(windows (n - 1)) x n_vars` (overwritten). The maximisers are kept in `sc`
/// ([`CurrentScratch::t_star`], kind `Start`, `End` or `Sample`).
///
/// # Panics
/// If `windows < 1`, `samples < 3` or the joint counts differ.
#[allow(clippy::too_many_arguments)]
pub fn current_exact<D: InverseDynamics + ?Sized>(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    dynamics: &D,
    abs_torque: bool,
    windows: usize,
    samples: usize,
    sc: &mut CurrentScratch,
    g: &mut [f64],
    jac: &mut [f64],
) {
    assert!(
        windows >= 1 && samples >= 3,
        "exact current mode needs >= 1 window, >= 3 samples"
    );
    let (nh, nx) = (spline.interval_count(), grad.n_vars());
    sc.fit(spline.joints(), nh * windows, nx);
    jac.fill(0.0);
    sc.t_star.clear();
    let ilim = limits.current();
    let mut vals = vec![0.0; samples];
    for row_index in 0..nh * windows {
        let (i, w) = (row_index / windows, row_index % windows);
        let h = spline.h()[i];
        let (f0, f1) = (w as f64 / windows as f64, (w + 1) as f64 / windows as f64);
        let (s0, s1) = (f0 * h, if w + 1 == windows { h } else { f1 * h });
        let step = (s1 - s0) / (samples - 1) as f64;
        let at = |k: usize| {
            if k + 1 == samples {
                s1
            } else {
                s0 + k as f64 * step
            }
        };
        for (k, v) in vals.iter_mut().enumerate() {
            *v = current_at(spline, limits, dynamics, abs_torque, i, at(k), sc);
        }
        let (mut best_s, mut best) = (s0, vals[0]);
        let mut kind = CandidateKind::Start;
        let mut frac = f0;
        if vals[samples - 1] > best {
            (best_s, best, kind, frac) = (s1, vals[samples - 1], CandidateKind::End, f1);
        }
        // every sample that is a local maximum of the samples is refined on its bracket; an
        // end sample too (the peak may lie between it and its neighbour)
        for k in 0..samples {
            let left = k == 0 || vals[k] >= vals[k - 1];
            let right = k + 1 == samples || vals[k] >= vals[k + 1];
            if left && right {
                let (a, b) = (at(k.saturating_sub(1)), at((k + 1).min(samples - 1)));
                let (s, v) = brent_max(
                    |s| current_at(spline, limits, dynamics, abs_torque, i, s, sc),
                    a,
                    b,
                    at(k),
                    vals[k],
                    1e-10 * h,
                );
                // a maximum at the window's end stays an end (its motion counts)
                let interior = s > s0 + 1e-9 * h && s < s1 - 1e-9 * h;
                if v > best && interior {
                    (best_s, best, kind) = (s, v, CandidateKind::Sample);
                }
            }
        }
        sc.t_star.push(Candidate {
            interval: i,
            s: best_s,
            t: spline.knot_times()[i] + best_s,
            kind,
            velocity_sum: velocity_sum(spline, limits, i, best_s),
        });
        let row = &mut jac[row_index * nx..(row_index + 1) * nx];
        // a window end moves with h_i by its fraction; a stationary maximum does not count
        let motion = match kind {
            CandidateKind::Sample => Motion::Fraction(0.0),
            _ => Motion::Fraction(frac),
        };
        let cur = current_gradient(
            spline, grad, limits, dynamics, abs_torque, i, best_s, motion, sc, row,
        );
        sc.current[row_index] = cur;
        g[row_index] = 1.0 - cur / ilim;
        row.iter_mut().for_each(|x| *x /= -ilim);
    }
}

#[cfg(test)]
mod tests {
    use super::brent_max;

    #[test]
    fn brent_finds_the_maximum() {
        let f = |x: f64| -(x - 0.3).powi(2) + 0.1 * (5.0 * x).sin();
        let (s, v) = brent_max(f, 0.0, 1.0, 0.5, f(0.5), 1e-12);
        // f'(s) = -2 (s - 0.3) + 0.5 cos(5 s) = 0
        assert!(
            (-2.0 * (s - 0.3) + 0.5 * (5.0 * s).cos()).abs() < 1e-9,
            "{s}"
        );
        assert!((v - f(s)).abs() < 1e-15);
    }
}
