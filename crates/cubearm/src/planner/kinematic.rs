//! Velocity, acceleration and jerk constraint families `1 - |x| / limit >= 0`.
//!
//! Each family writes its values `g` and its dense row-major Jacobian `dg/dx` over the spline's
//! variables `x = [h, q_free]` (`rows x n_vars`, see [`SplineGradient`], overwritten) into
//! caller-provided slices. Row order is joint-major.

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

/// Rows of [`velocity`]: one per joint and interval, `J * (n - 1)`.
pub fn velocity_rows(spline: &Spline) -> usize {
    spline.joints() * spline.interval_count()
}

/// Velocity family: for joint `j`, interval `i` (row `j * (n - 1) + i`),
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
    let (nh, nx) = (spline.interval_count(), grad.n_vars());
    jac.fill(0.0);
    for j in 0..spline.joints() {
        let vc = limits.joint(j).velocity;
        for i in 0..nh {
            let r = j * nh + i;
            let e = spline.velocity_range(i, j).max_abs();
            g[r] = 1.0 - e.value.abs() / vc;
            let row = &mut jac[r * nx..(r + 1) * nx];
            add_extremum_gradient(spline, grad, j, &e, 1, -sgn(e.value) / vc, row);
        }
    }
}

/// Rows of [`velocity_hull`]: per joint, one per interior knot and one per interval,
/// `J * (2n - 3)`.
pub fn velocity_hull_rows(spline: &Spline) -> usize {
    spline.joints() * (2 * spline.knot_count() - 3)
}

/// Velocity family by the convex hull of the velocity's Bernstein coefficients: on interval
/// `i` the velocity is a quadratic with coefficients `v_i`, `v_i + h_i a_i / 2`, `v_{i+1}`,
/// and it lies within their range. Rows, per joint `j` (block `j * (2n - 3)`): first the
/// interior knots `k = 1..n-2`, `1 - |v_k| / VC_j`, then the intervals `i = 0..n-2`,
/// `1 - |v_i + h_i a_i / 2| / VC_j`.
///
/// Why, beside [`velocity`]: the exact per-interval maximum is a max of three smooth
/// functions, with a kink where two of them tie. A time-optimal trajectory cruises at the
/// limit (`v_i = v_{i+1} = VC`), exactly on that kink, and an SQP zigzags there (measured:
/// the refinement stopped 15-24% above the direct-transcription optimum on long moves). Every
/// row here is smooth where it can bind; the bound is conservative by at most a quarter of
/// `h_i^2 |jerk|`, small on the short intervals of a refined layout.
pub fn velocity_hull(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    g: &mut [f64],
    jac: &mut [f64],
) {
    let (n, nx) = (spline.knot_count(), grad.n_vars());
    let per = 2 * n - 3;
    jac.fill(0.0);
    for j in 0..spline.joints() {
        let vc = limits.joint(j).velocity;
        for k in 1..n - 1 {
            let r = j * per + k - 1;
            let v = spline.value(k, j, 0.0, 1);
            g[r] = 1.0 - v.abs() / vc;
            let row = &mut jac[r * nx..(r + 1) * nx];
            grad.add_partial(spline, k, j, 0.0, [0.0, -sgn(v) / vc, 0.0, 0.0], row);
        }
        for i in 0..n - 1 {
            let r = j * per + n - 2 + i;
            if i == 0 || i == n - 2 {
                // at rest at both ends (v = a = 0): the first and last intervals' middle
                // coefficients are 0 by construction; written exactly, not as rounding noise
                // with a noise gradient
                g[r] = 1.0;
                continue;
            }
            let h = spline.h()[i];
            let a = spline.knot_accelerations()[(i, j)];
            let b = spline.value(i, j, 0.0, 1) + 0.5 * h * a;
            g[r] = 1.0 - b.abs() / vc;
            let row = &mut jac[r * nx..(r + 1) * nx];
            let c = -sgn(b) / vc;
            grad.add_partial(spline, i, j, 0.0, [0.0, c, 0.5 * h * c, 0.0], row);
            row[i] += 0.5 * a * c;
        }
    }
}

/// Rows of [`acceleration`]: one per joint and non-end knot, `J * (n - 2)`.
pub fn acceleration_rows(spline: &Spline) -> usize {
    spline.joints() * (spline.knot_count() - 2)
}

/// Acceleration family: the acceleration is linear on each interval, so its extremes are the
/// knot values: row `j * (n - 2) + k - 1` is `1 - |a_{k,j}| / WC_j` for knots `k = 1..n-2`
/// (the end knots have `a = 0` by construction). Dimensionless.
pub fn acceleration(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    g: &mut [f64],
    jac: &mut [f64],
) {
    let (n, nx) = (spline.knot_count(), grad.n_vars());
    jac.fill(0.0);
    for j in 0..spline.joints() {
        let wc = limits.joint(j).acceleration;
        for k in 1..n - 1 {
            let r = j * (n - 2) + k - 1;
            let a = spline.knot_accelerations()[(k, j)];
            g[r] = 1.0 - a.abs() / wc;
            let row = &mut jac[r * nx..(r + 1) * nx];
            grad.add_local(j, -sgn(a) / wc, grad.d_acceleration(k, j), row);
        }
    }
}

/// Rows of [`jerk`]: one per joint and interval, `J * (n - 1)`.
pub fn jerk_rows(spline: &Spline) -> usize {
    spline.joints() * spline.interval_count()
}

/// Jerk family: row `j * (n - 1) + i` is `1 - |(a_{i+1,j} - a_{i,j}) / h_i| / JC_j` (the jerk is
/// constant on each interval). Dimensionless.
pub fn jerk(
    spline: &Spline,
    grad: &SplineGradient,
    limits: &Limits,
    g: &mut [f64],
    jac: &mut [f64],
) {
    let (nh, nx) = (spline.interval_count(), grad.n_vars());
    jac.fill(0.0);
    for j in 0..spline.joints() {
        let jc = limits.joint(j).jerk;
        for i in 0..nh {
            let r = j * nh + i;
            let x = spline.jerk(i, j);
            g[r] = 1.0 - x.abs() / jc;
            let row = &mut jac[r * nx..(r + 1) * nx];
            grad.add_partial(spline, i, j, 0.0, [0.0, 0.0, 0.0, -sgn(x) / jc], row);
        }
    }
}
