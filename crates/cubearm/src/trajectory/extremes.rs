//! Exact extremes of position, velocity and acceleration of each joint on each interval.

use super::Trajectory;
use crate::spline::cubic;
use crate::spline::{Range, Roots};

impl Trajectory {
    /// Velocities (rad/s) of joint `j` at the start and end of interval `i`; exactly 0 at the
    /// first and last knot, where the trajectory is at rest.
    ///
    /// # Panics
    /// If `i >= n - 1` or `j >= J`.
    pub fn end_velocities(&self, i: usize, j: usize) -> (f64, f64) {
        cubic::end_velocities(self, i, j)
    }

    /// Constant jerk (rad/s^3) of joint `j` on interval `i`: `(a_{i+1} - a_i) / h_i`.
    pub fn jerk(&self, i: usize, j: usize) -> f64 {
        cubic::jerk(self, i, j)
    }

    /// Local offsets (s) strictly inside interval `i` where joint `j`'s velocity changes sign
    /// (see [`Spline::velocity_roots`](crate::spline::Spline::velocity_roots)).
    pub fn velocity_roots(&self, i: usize, j: usize) -> Roots {
        cubic::velocity_roots(self, i, j)
    }

    /// Exact minimum and maximum of joint `j`'s position (rad) on interval `i`: the interval
    /// ends and the interior zeros of the velocity.
    pub fn position_range(&self, i: usize, j: usize) -> Range {
        cubic::position_range(self, i, j)
    }

    /// Exact minimum and maximum of joint `j`'s velocity (rad/s) on interval `i`: the interval
    /// ends and the interior point where the (linear) acceleration crosses zero.
    pub fn velocity_range(&self, i: usize, j: usize) -> Range {
        cubic::velocity_range(self, i, j)
    }

    /// Minimum and maximum of joint `j`'s acceleration (rad/s^2) on interval `i`: it is
    /// linear, so these are the knot accelerations at the ends.
    pub fn acceleration_range(&self, i: usize, j: usize) -> Range {
        cubic::acceleration_range(self, i, j)
    }

    /// The largest `|velocity|` (rad/s) of joint `j` over the whole trajectory, exactly (the
    /// maximum of [`Trajectory::velocity_range`] over the intervals).
    pub fn peak_speed(&self, j: usize) -> f64 {
        (0..self.h.len())
            .map(|i| self.velocity_range(i, j).max_abs().value.abs())
            .fold(0.0, f64::max)
    }
}
