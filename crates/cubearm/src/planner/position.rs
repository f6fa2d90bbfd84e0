//! Position constraint family `PCmin <= q(t) <= PCmax`, scaled by the joint's range.

use super::{kinematic::add_extremum_gradient, Limits};
use crate::spline::{Spline, SplineGradient};

/// Rows of [`position`]: two per joint and interval, `2 J (n - 1)`.
pub fn position_rows(spline: &Spline) -> usize {
    2 * spline.joints() * spline.interval_count()
}

/// Position family: for joint `j` and interval `i`, rows `2 (j (n - 1) + i)` and `+1` are
/// `(PCmax_j - max q_j) / (PCmax_j - PCmin_j)` and `(min q_j - PCmin_j) / (PCmax_j - PCmin_j)`,
/// extremes taken exactly over the interval ends (virtual knots included: they can leave the
/// range) and the interior zeros of the velocity ([`Spline::position_range`]). Dimensionless;
/// Jacobian row-major `rows x n_vars`, overwritten.
pub fn position(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    g: &mut [f64],
    jac: &mut [f64],
) {
    let (nh, nx) = (spline.interval_count(), grad.n_vars());
    jac.fill(0.0);
    for j in 0..spline.joints() {
        let l = limits.joint(j);
        let range = l.position_max - l.position_min;
        for i in 0..nh {
            let r = 2 * (j * nh + i);
            let pr = spline.position_range(i, j);
            g[r] = (l.position_max - pr.max.value) / range;
            g[r + 1] = (pr.min.value - l.position_min) / range;
            let (upper, lower) = jac[r * nx..(r + 2) * nx].split_at_mut(nx);
            add_extremum_gradient(spline, grad, j, &pr.max, 0, -1.0 / range, upper);
            add_extremum_gradient(spline, grad, j, &pr.min, 0, 1.0 / range, lower);
        }
    }
}
