//! Exact extremes of position, velocity and acceleration of each joint on each interval.

use super::Trajectory;
use crate::spline::{ordered, quadratic_roots, widen, Extremum, Place, Range, Roots};

impl Trajectory {
    /// Velocities (rad/s) of joint `j` at the start and end of interval `i` from the cubic
    /// (no rounding to the rest at the ends).
    pub(crate) fn raw_end_velocities(&self, i: usize, j: usize) -> (f64, f64) {
        let h = self.h[i];
        let (a0, a1) = (self.acc(i, j), self.acc(i + 1, j));
        let slope = (self.pos(i + 1, j) - self.pos(i, j)) / h;
        (
            slope - h * (2.0 * a0 + a1) / 6.0,
            slope + h * (a0 + 2.0 * a1) / 6.0,
        )
    }

    /// Velocities (rad/s) of joint `j` at the start and end of interval `i`; exactly 0 at the
    /// first and last knot, where the trajectory is at rest.
    ///
    /// # Panics
    /// If `i >= n - 1` or `j >= J`.
    pub fn end_velocities(&self, i: usize, j: usize) -> (f64, f64) {
        let (v0, v1) = self.raw_end_velocities(i, j);
        let v0 = if i == 0 { 0.0 } else { v0 };
        let v1 = if i + 1 == self.h.len() { 0.0 } else { v1 };
        (v0, v1)
    }

    /// Constant jerk (rad/s^3) of joint `j` on interval `i`: `(a_{i+1} - a_i) / h_i`.
    pub fn jerk(&self, i: usize, j: usize) -> f64 {
        (self.acc(i + 1, j) - self.acc(i, j)) / self.h[i]
    }

    /// Local offsets (s) strictly inside interval `i` where joint `j`'s velocity changes sign:
    /// the roots of the quadratic `v(s)`, expanded about the end with the smaller `|v|` so that
    /// the zero velocity at the first and last knot gives no spurious root.
    pub fn velocity_roots(&self, i: usize, j: usize) -> Roots {
        let h = self.h[i];
        let (v0, v1) = self.end_velocities(i, j);
        let half_jerk = 0.5 * self.jerk(i, j);
        if v1.abs() < v0.abs() {
            // v = v1 - a_{i+1} u + jerk u^2 / 2 with u = h - s
            let r = quadratic_roots(half_jerk, -self.acc(i + 1, j), v1, 0.0, h);
            let mut out = Roots::default();
            for &u in r.as_slice().iter().rev() {
                out.push(h - u);
            }
            out
        } else {
            quadratic_roots(half_jerk, self.acc(i, j), v0, 0.0, h)
        }
    }

    fn extremum(&self, i: usize, s: f64, value: f64, place: Place) -> Extremum {
        Extremum {
            interval: i,
            s,
            t: self.t[i] + s,
            value,
            place,
        }
    }

    /// Exact minimum and maximum of joint `j`'s position (rad) on interval `i`: the interval
    /// ends and the interior zeros of the velocity.
    pub fn position_range(&self, i: usize, j: usize) -> Range {
        let start = self.extremum(i, 0.0, self.pos(i, j), Place::Start);
        let end = self.extremum(i, self.h[i], self.pos(i + 1, j), Place::End);
        let mut r = ordered(start, end);
        for &s in self.velocity_roots(i, j).as_slice() {
            r = widen(
                r,
                self.extremum(i, s, self.value(i, j, s, 0), Place::Interior),
            );
        }
        r
    }

    /// Exact minimum and maximum of joint `j`'s velocity (rad/s) on interval `i`: the interval
    /// ends and the interior point where the (linear) acceleration crosses zero.
    pub fn velocity_range(&self, i: usize, j: usize) -> Range {
        let h = self.h[i];
        let (v0, v1) = self.end_velocities(i, j);
        let mut r = ordered(
            self.extremum(i, 0.0, v0, Place::Start),
            self.extremum(i, h, v1, Place::End),
        );
        let (a0, a1) = (self.acc(i, j), self.acc(i + 1, j));
        if (a0 < 0.0 && a1 > 0.0) || (a0 > 0.0 && a1 < 0.0) {
            let s = (h * a0 / (a0 - a1)).clamp(0.0, h);
            r = widen(
                r,
                self.extremum(i, s, self.value(i, j, s, 1), Place::Interior),
            );
        }
        r
    }

    /// Minimum and maximum of joint `j`'s acceleration (rad/s^2) on interval `i`: it is
    /// linear, so these are the knot accelerations at the ends.
    pub fn acceleration_range(&self, i: usize, j: usize) -> Range {
        ordered(
            self.extremum(i, 0.0, self.acc(i, j), Place::Start),
            self.extremum(i, self.h[i], self.acc(i + 1, j), Place::End),
        )
    }

    /// The largest `|velocity|` (rad/s) of joint `j` over the whole trajectory, exactly (the
    /// maximum of [`Trajectory::velocity_range`] over the intervals).
    pub fn peak_speed(&self, j: usize) -> f64 {
        (0..self.h.len())
            .map(|i| self.velocity_range(i, j).max_abs().value.abs())
            .fold(0.0, f64::max)
    }
}
