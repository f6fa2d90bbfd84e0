//! The damped BFGS update (Powell 1978), dense, column-major.
#![allow(clippy::needless_range_loop)] // index loops mirror the linear algebra

/// Updates `b` (`n x n`, symmetric positive definite) with the step `s` and the gradient change
/// `y`; when `s^T y < 0.2 s^T B s` the update uses `theta y + (1 - theta) B s` instead of `y`,
/// which keeps `b` positive definite. `bs` is a scratch vector. Returns false (and leaves `b`)
/// for a zero step.
pub(crate) fn damped_bfgs(b: &mut [f64], s: &[f64], y: &[f64], bs: &mut [f64]) -> bool {
    let n = s.len();
    for i in 0..n {
        bs[i] = (0..n).map(|k| b[k * n + i] * s[k]).sum();
    }
    let sbs: f64 = s.iter().zip(bs.iter()).map(|(a, c)| a * c).sum();
    if sbs.is_nan() || sbs <= 0.0 {
        return false;
    }
    let sy: f64 = s.iter().zip(y).map(|(a, c)| a * c).sum();
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r: Vec<f64> = (0..n)
        .map(|i| theta * y[i] + (1.0 - theta) * bs[i])
        .collect();
    let sr = theta * sy + (1.0 - theta) * sbs;
    if sr.is_nan() || sr <= 0.0 {
        return false;
    }
    for c in 0..n {
        for i in 0..n {
            b[c * n + i] += r[i] * r[c] / sr - bs[i] * bs[c] / sbs;
        }
    }
    true
}
