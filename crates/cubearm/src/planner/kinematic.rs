//! Velocity, acceleration and jerk constraint families `1 - |x| / limit >= 0`.
//!
//! Each family writes its values `g` and its dense row-major Jacobian `dg/dh`
//! (`rows x (m + 2)`, overwritten) into caller-provided slices. Row order is joint-major.

use super::Limits;
use crate::spline::{Extremum, Place, Spline, SplineGradient};

pub(crate) use crate::dynamics::rnea_sign as sgn;

/// Adds `scale * d(value)/dh` of the derivative `order` of joint `j` at an extremum `e`:
/// the partial at fixed offset plus `d^(order+1) Q/dt^(order+1) * ds/dh`, where `ds/dh = e_i`
/// at the interval end, 0 at its start, and the term vanishes at an interior stationary point
/// (envelope rule).
pub(crate) fn add_extremum_gradient(
    spline: &Spline,
    grad: &SplineGradient,
    j: usize,
    e: &Extremum,
    order: usize,
    scale: f64,
    row: &mut [f64],
) {
    let mut c = [0.0; 4];
    c[order] = scale;
    grad.add_partial(spline, e.interval, j, e.s, c, row);
    if e.place == Place::End {
        row[e.interval] += scale * spline.value(e.interval, j, e.s, order + 1);
    }
}

/// Rows of [`velocity`]: one per joint and interval, `J * (m + 2)`.
pub fn velocity_rows(spline: &Spline) -> usize {
    spline.joints() * spline.interval_count()
}

/// Velocity family: for joint `j`, interval `i` (row `j * (m + 2) + i`),
/// `1 - max_{t in [t_i, t_{i+1}]} |qd_j(t)| / VC_j`, the maximum taken exactly over the knots
/// and the interior extremum (see [`Spline::velocity_range`]). This covers every knot and every
/// interior extremum with a row count independent of `h` (a maximum at a shared knot appears in
/// both neighbouring rows). Dimensionless.
pub fn velocity(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    g: &mut [f64],
    jac: &mut [f64],
) {
    let nh = spline.interval_count();
    jac.fill(0.0);
    for j in 0..spline.joints() {
        let vc = limits.joint(j).velocity;
        for i in 0..nh {
            let r = j * nh + i;
            let e = spline.velocity_range(i, j).max_abs();
            g[r] = 1.0 - e.value.abs() / vc;
            let row = &mut jac[r * nh..(r + 1) * nh];
            add_extremum_gradient(spline, grad, j, &e, 1, -sgn(e.value) / vc, row);
        }
    }
}

/// Rows of [`acceleration`]: one per joint and non-end knot, `J * (m + 1)`.
pub fn acceleration_rows(spline: &Spline) -> usize {
    spline.joints() * (spline.knot_count() - 2)
}

/// Acceleration family: the acceleration is linear on each interval, so its extremes are the
/// knot values: row `j * (m + 1) + k - 1` is `1 - |a_{k,j}| / WC_j` for knots `k = 1..n-2`
/// (the end knots have `a = 0` by construction). Dimensionless.
pub fn acceleration(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    g: &mut [f64],
    jac: &mut [f64],
) {
    let (n, nh) = (spline.knot_count(), spline.interval_count());
    jac.fill(0.0);
    for j in 0..spline.joints() {
        let wc = limits.joint(j).acceleration;
        for k in 1..n - 1 {
            let r = j * (n - 2) + k - 1;
            let a = spline.knot_accelerations()[(k, j)];
            g[r] = 1.0 - a.abs() / wc;
            let c = -sgn(a) / wc;
            for (o, d) in jac[r * nh..(r + 1) * nh]
                .iter_mut()
                .zip(grad.d_acceleration(k, j))
            {
                *o = c * d;
            }
        }
    }
}

/// Rows of [`jerk`]: one per joint and interval, `J * (m + 2)`.
pub fn jerk_rows(spline: &Spline) -> usize {
    spline.joints() * spline.interval_count()
}

/// Jerk family: row `j * (m + 2) + i` is `1 - |(a_{i+1,j} - a_{i,j}) / h_i| / JC_j` (the jerk is
/// constant on each interval). Dimensionless.
pub fn jerk(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    g: &mut [f64],
    jac: &mut [f64],
) {
    let nh = spline.interval_count();
    jac.fill(0.0);
    for j in 0..spline.joints() {
        let jc = limits.joint(j).jerk;
        for i in 0..nh {
            let r = j * nh + i;
            let x = spline.jerk(i, j);
            g[r] = 1.0 - x.abs() / jc;
            let row = &mut jac[r * nh..(r + 1) * nh];
            grad.add_partial(spline, i, j, 0.0, [0.0, 0.0, 0.0, -sgn(x) / jc], row);
        }
    }
}
