//! The algorithms shared by every piecewise cubic through knots with knot accelerations (the
//! planner's [`Spline`](super::Spline) and the product's
//! [`Trajectory`](crate::trajectory::Trajectory)): locating a time, the cubic's value and
//! derivatives on an interval, and the exact per-interval extremes. Each type says where its
//! knot data are ([`PiecewiseCubic`]); the math is written once, here.

use super::{basis, quadratic_roots, Extremum, Place, Range, Roots};

/// Read access to a piecewise cubic's knots: times `t_k` (s), interval lengths `h_i` (s),
/// positions `q_k` (rad) and accelerations `a_k` (rad/s^2) per joint.
pub(crate) trait PiecewiseCubic {
    /// Knot times, `n`.
    fn times(&self) -> &[f64];
    /// Length of interval `i`, s (the type's own: given, or the knot times' difference).
    fn length(&self, i: usize) -> f64;
    /// Position of joint `j` at knot `k`, rad.
    fn q(&self, k: usize, j: usize) -> f64;
    /// Acceleration of joint `j` at knot `k`, rad/s^2.
    fn a(&self, k: usize, j: usize) -> f64;
}

/// Where a time falls: on interval `i` at local offset `s` (s), at rest at knot `k` (before 0
/// or after `T`), or NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum At {
    Rest(usize),
    Inside(usize, f64),
    Nan,
}

/// Locates `x` among the knot times `t` by binary search: intervals are half-open `[t_i,
/// t_{i+1})` except the last, which includes `T`.
pub(crate) fn locate(t: &[f64], x: f64) -> At {
    let n = t.len();
    if x.is_nan() {
        At::Nan
    } else if x < 0.0 {
        At::Rest(0)
    } else if x > t[n - 1] {
        At::Rest(n - 1)
    } else {
        // first knot strictly greater than x, minus one
        let i = t.partition_point(|&tk| tk <= x).clamp(1, n - 1) - 1;
        At::Inside(i, x - t[i])
    }
}

/// The basis values `b` (see [`basis`]) of interval `i` applied to joint `j`'s knot data.
#[inline(always)]
pub(crate) fn combine<C: PiecewiseCubic + ?Sized>(c: &C, b: &[f64; 4], i: usize, j: usize) -> f64 {
    b[0] * c.a(i, j) + b[1] * c.a(i + 1, j) + b[2] * c.q(i + 1, j) + b[3] * c.q(i, j)
}

/// `d^order/dt^order` of joint `j` on interval `i` at local offset `s` (not clamped).
#[inline]
pub(crate) fn value<C: PiecewiseCubic + ?Sized>(
    c: &C,
    i: usize,
    j: usize,
    s: f64,
    order: usize,
) -> f64 {
    combine(c, &basis(order, s, c.length(i)), i, j)
}

/// Velocities (rad/s) of joint `j` at the start and end of interval `i` from the cubic.
pub(crate) fn raw_end_velocities<C: PiecewiseCubic + ?Sized>(
    c: &C,
    i: usize,
    j: usize,
) -> (f64, f64) {
    let h = c.length(i);
    let (a0, a1) = (c.a(i, j), c.a(i + 1, j));
    let slope = (c.q(i + 1, j) - c.q(i, j)) / h;
    (
        slope - h * (2.0 * a0 + a1) / 6.0,
        slope + h * (a0 + 2.0 * a1) / 6.0,
    )
}

/// [`raw_end_velocities`], exactly 0 at the first and last knot (at rest there).
pub(crate) fn end_velocities<C: PiecewiseCubic + ?Sized>(c: &C, i: usize, j: usize) -> (f64, f64) {
    let (v0, v1) = raw_end_velocities(c, i, j);
    let last = c.times().len() - 2;
    (
        if i == 0 { 0.0 } else { v0 },
        if i == last { 0.0 } else { v1 },
    )
}

/// Constant jerk (rad/s^3) of joint `j` on interval `i`: `(a_{i+1} - a_i) / h_i`.
pub(crate) fn jerk<C: PiecewiseCubic + ?Sized>(c: &C, i: usize, j: usize) -> f64 {
    (c.a(i + 1, j) - c.a(i, j)) / c.length(i)
}

/// Local offsets strictly inside interval `i` where joint `j`'s velocity changes sign: the
/// roots of the quadratic `v(s)`, expanded about the end with the smaller `|v|` so that the
/// exact zero velocity at the first and last knot gives no spurious root.
pub(crate) fn velocity_roots<C: PiecewiseCubic + ?Sized>(c: &C, i: usize, j: usize) -> Roots {
    let h = c.length(i);
    let (v0, v1) = end_velocities(c, i, j);
    let half_jerk = 0.5 * jerk(c, i, j);
    if v1.abs() < v0.abs() {
        // v = v1 - a_{i+1} u + jerk u^2 / 2 with u = h - s
        let r = quadratic_roots(half_jerk, -c.a(i + 1, j), v1, 0.0, h);
        let mut out = Roots::default();
        for &u in r.as_slice().iter().rev() {
            out.push(h - u);
        }
        out
    } else {
        quadratic_roots(half_jerk, c.a(i, j), v0, 0.0, h)
    }
}

fn extremum<C: PiecewiseCubic + ?Sized>(
    c: &C,
    i: usize,
    s: f64,
    value: f64,
    place: Place,
) -> Extremum {
    Extremum {
        interval: i,
        s,
        t: c.times()[i] + s,
        value,
        place,
    }
}

/// Exact minimum and maximum of joint `j`'s position on interval `i`: the ends and the
/// interior zeros of the velocity.
pub(crate) fn position_range<C: PiecewiseCubic + ?Sized>(c: &C, i: usize, j: usize) -> Range {
    let start = extremum(c, i, 0.0, c.q(i, j), Place::Start);
    let end = extremum(c, i, c.length(i), c.q(i + 1, j), Place::End);
    let mut r = ordered(start, end);
    for &s in velocity_roots(c, i, j).as_slice() {
        r = widen(r, extremum(c, i, s, value(c, i, j, s, 0), Place::Interior));
    }
    r
}

/// Exact minimum and maximum of joint `j`'s velocity on interval `i`: the ends and the
/// interior point where the (linear) acceleration crosses zero.
pub(crate) fn velocity_range<C: PiecewiseCubic + ?Sized>(c: &C, i: usize, j: usize) -> Range {
    let h = c.length(i);
    let (v0, v1) = end_velocities(c, i, j);
    let mut r = ordered(
        extremum(c, i, 0.0, v0, Place::Start),
        extremum(c, i, h, v1, Place::End),
    );
    let (a0, a1) = (c.a(i, j), c.a(i + 1, j));
    if (a0 < 0.0 && a1 > 0.0) || (a0 > 0.0 && a1 < 0.0) {
        let s = (h * a0 / (a0 - a1)).clamp(0.0, h);
        r = widen(r, extremum(c, i, s, value(c, i, j, s, 1), Place::Interior));
    }
    r
}

/// Minimum and maximum of joint `j`'s acceleration on interval `i`: it is linear, so these are
/// the knot accelerations at the ends.
pub(crate) fn acceleration_range<C: PiecewiseCubic + ?Sized>(c: &C, i: usize, j: usize) -> Range {
    ordered(
        extremum(c, i, 0.0, c.a(i, j), Place::Start),
        extremum(c, i, c.length(i), c.a(i + 1, j), Place::End),
    )
}

fn ordered(a: Extremum, b: Extremum) -> Range {
    if b.value < a.value {
        Range { min: b, max: a }
    } else {
        Range { min: a, max: b }
    }
}

fn widen(mut r: Range, e: Extremum) -> Range {
    if e.value < r.min.value {
        r.min = e;
    }
    if e.value > r.max.value {
        r.max = e;
    }
    r
}
