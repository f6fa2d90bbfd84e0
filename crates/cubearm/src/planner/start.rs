//! Starting points: the paper class's interval lengths from the slowest joint per segment, the
//! balanced scaling, and the refinement of a solved spline into a layout with more knots.

use super::Limits;
use crate::spline::{KnotKind, KnotLayout, Spline};
use nalgebra::DMatrix;

/// Bounds of every interval length, s (the paper's `[0.001, 20]`).
pub const H_MIN: f64 = 1e-3;
/// Upper bound of every interval length, s.
pub const H_MAX: f64 = 20.0;

/// Per segment, the time the slowest joint needs for a rest-to-rest cubic-like move (peak
/// velocity `1.5 d/T`, acceleration `6 d/T^2`, jerk `32 d/T^3`) with 50% margin, s.
pub fn segment_times(via: &DMatrix<f64>, limits: &Limits) -> Vec<f64> {
    (0..via.nrows() - 1)
        .map(|s| {
            let mut t: f64 = 0.0;
            for j in 0..via.ncols() {
                let d = (via[(s + 1, j)] - via[(s, j)]).abs();
                let l = limits.joint(j);
                t = t
                    .max(1.5 * d / l.velocity)
                    .max((6.0 * d / l.acceleration).sqrt())
                    .max((32.0 * d / l.jerk).cbrt());
            }
            (1.5 * t).clamp(0.05, 0.75 * H_MAX)
        })
        .collect()
}

/// The paper class's start: [`segment_times`], the first and last segments split in two
/// around their virtual knot (a single segment in three).
pub fn initial_h(via: &DMatrix<f64>, limits: &Limits) -> Vec<f64> {
    let seg = segment_times(via, limits);
    let m = seg.len();
    if m == 1 {
        return vec![seg[0] / 3.0; 3];
    }
    let mut h = vec![seg[0] / 2.0, seg[0] / 2.0];
    h.extend_from_slice(&seg[1..m - 1]);
    h.extend([seg[m - 1] / 2.0, seg[m - 1] / 2.0]);
    h
}

/// `h` scaled by the `c` that minimises `kT N sum(c h) + kJ S / c^5` (the jerk integral scales
/// as `c^-5`): `c = (5 kJ S / (kT N T))^(1/6)`, clipped to the bounds. A start that balances
/// the two terms as the optimum does saves iterations; `h` unchanged if either term is 0.
pub fn balanced(spline: &Spline, k_t: f64, k_j: f64) -> Vec<f64> {
    let time = k_t * spline.joints() as f64 * spline.duration();
    let jerk: f64 = k_j
        * (0..spline.joints())
            .map(|j| spline.squared_jerk(j))
            .sum::<f64>();
    let h = spline.h();
    if !(time > 0.0 && jerk > 0.0) {
        return h.to_vec();
    }
    let c = (5.0 * jerk / time).powf(1.0 / 6.0);
    h.iter().map(|x| (x * c).clamp(H_MIN, H_MAX)).collect()
}

/// The variables `[h, q_free]` of `layout` that reproduce `paper` (a spline of the paper's
/// class through the same via-points) exactly: its virtual knots are kept at their times, the
/// rest of every segment is cut into equal intervals, and each free knot sits on the curve.
///
/// # Panics
/// If `paper` is not of the paper's class or `layout` has another segment count.
pub fn refine(paper: &Spline, layout: &KnotLayout) -> Vec<f64> {
    assert!(paper.layout().is_paper() && paper.layout().segments() == layout.segments());
    let m = layout.segments();
    let tp = paper.knot_times();
    let n = tp.len();
    let mut times = vec![0.0];
    for (s, &k) in layout.inserted().iter().enumerate() {
        let end = tp[paper.knot_of_point(s + 1)];
        let lo = if s == 0 {
            tp[1]
        } else {
            tp[paper.knot_of_point(s)]
        };
        let hi = if s + 1 == m { tp[n - 2] } else { end };
        let first = usize::from(s == 0);
        let last = usize::from(s + 1 == m);
        if first == 1 {
            times.push(tp[1]);
        }
        let mid = k - first - last;
        for c in 1..=mid {
            times.push(lo + (hi - lo) * c as f64 / (mid + 1) as f64);
        }
        if last == 1 {
            times.push(tp[n - 2]);
        }
        times.push(end);
    }
    let mut x: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let kinds = layout.kinds();
    let (nf, nj) = (layout.free_count(), paper.joints());
    let mut free = vec![0.0; nf * nj];
    let mut q = vec![0.0; nj];
    for (k, kind) in kinds.iter().enumerate() {
        if let KnotKind::Free(p) = kind {
            paper.position_at(times[k], &mut q);
            for j in 0..nj {
                free[j * nf + p] = q[j];
            }
        }
    }
    x.extend(free);
    x
}
