//! Exact extremes of position, velocity, acceleration and jerk on each interval.

use super::{cubic, Spline};

/// Where on its interval an [`Extremum`] lies; the planner needs it for `d t / d h`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// At the interval's start `t_i` (local offset 0).
    Start,
    /// At the interval's end `t_{i+1}` (local offset `h_i`).
    End,
    /// At an interior stationary point (the next derivative is zero there).
    Interior,
}

/// An extreme value of one joint's position or derivative on one interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    /// Interval index `i` (0-based, `0..m+2`).
    pub interval: usize,
    /// Local offset `t - t_i`, s.
    pub s: f64,
    /// Time `t`, s.
    pub t: f64,
    /// The value: rad, rad/s or rad/s^2 depending on the query.
    pub value: f64,
    /// Start, end or interior point.
    pub place: Place,
}

/// Minimum and maximum of a quantity on one interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// The smallest value and where it is attained.
    pub min: Extremum,
    /// The largest value and where it is attained.
    pub max: Extremum,
}

impl Range {
    /// The extremum of larger magnitude (`max` on a tie), for `|x| <= limit` checks.
    pub fn max_abs(&self) -> Extremum {
        if self.min.value.abs() > self.max.value.abs() {
            self.min
        } else {
            self.max
        }
    }
}

/// Up to two roots, ascending, strictly inside an interval (local offsets, s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Roots {
    len: usize,
    s: [f64; 2],
}

impl Roots {
    /// The roots as a slice (0, 1 or 2 entries, ascending).
    pub fn as_slice(&self) -> &[f64] {
        &self.s[..self.len]
    }

    pub(crate) fn push(&mut self, r: f64) {
        self.s[self.len] = r;
        self.len += 1;
    }
}

/// Real roots of `a x^2 + b x + c` strictly inside `(lo, hi)`, ascending, computed without
/// cancellation (`q = -(b + sign(b) sqrt(disc))/2`, roots `q/a` and `c/q`), which also covers
/// the linear case `a = 0` (root `c/q = -c/b`) and tiny `a`. A double root (`disc <= 0`) is
/// not reported: the polynomial does not change sign there.
pub(crate) fn quadratic_roots(a: f64, b: f64, c: f64, lo: f64, hi: f64) -> Roots {
    let mut out = Roots::default();
    let disc = b * b - 4.0 * a * c;
    if disc <= 0.0 && a != 0.0 {
        return out;
    }
    let q = -0.5 * (b + disc.max(0.0).sqrt().copysign(b));
    let mut cand = [f64::NAN; 2];
    if a != 0.0 {
        cand[0] = q / a;
    }
    if q != 0.0 {
        cand[1] = c / q;
    }
    if cand[0] > cand[1] {
        cand.swap(0, 1);
    }
    for r in cand {
        if r > lo && r < hi && r.is_finite() {
            out.push(r);
        }
    }
    out
}

impl Spline {
    /// Velocities (rad/s) of joint `j` at the start and end of interval `i`; exactly 0 at the
    /// first and last knot.
    pub fn end_velocities(&self, i: usize, j: usize) -> (f64, f64) {
        cubic::end_velocities(self, i, j)
    }

    /// Constant jerk (rad/s^3) of joint `j` on interval `i`: `(a_{i+1} - a_i) / h_i`.
    pub fn jerk(&self, i: usize, j: usize) -> f64 {
        cubic::jerk(self, i, j)
    }

    /// Local offsets (s) strictly inside interval `i` where joint `j`'s velocity changes sign:
    /// the roots of the quadratic `v(s)`, expanded about the end with the smaller `|v|` so that
    /// the exact zero velocity at the first and last knot gives no spurious root.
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

    /// Minimum and maximum of joint `j`'s acceleration (rad/s^2) on interval `i`: it is linear,
    /// so these are the knot accelerations at the ends.
    pub fn acceleration_range(&self, i: usize, j: usize) -> Range {
        cubic::acceleration_range(self, i, j)
    }
}

#[cfg(test)]
mod tests {
    use super::quadratic_roots;

    #[test]
    fn quadratic_cases() {
        // (x - 1)(x - 3) = x^2 - 4x + 3
        assert_eq!(
            quadratic_roots(1.0, -4.0, 3.0, 0.0, 5.0).as_slice(),
            &[1.0, 3.0]
        );
        assert_eq!(quadratic_roots(1.0, -4.0, 3.0, 0.0, 2.0).as_slice(), &[1.0]);
        // linear 2x - 1
        assert_eq!(quadratic_roots(0.0, 2.0, -1.0, 0.0, 1.0).as_slice(), &[0.5]);
        // nearly linear: tiny a, root near -c/b without cancellation
        let r = quadratic_roots(1e-20, 2.0, -1.0, 0.0, 1.0);
        assert_eq!(r.as_slice().len(), 1);
        assert!((r.as_slice()[0] - 0.5).abs() < 1e-15);
        // no real roots, constant, double root
        assert!(quadratic_roots(1.0, 0.0, 1.0, -9.0, 9.0)
            .as_slice()
            .is_empty());
        assert!(quadratic_roots(0.0, 0.0, 1.0, -9.0, 9.0)
            .as_slice()
            .is_empty());
        assert!(quadratic_roots(1.0, -2.0, 1.0, -9.0, 9.0)
            .as_slice()
            .is_empty());
        // badly scaled: roots 1e-8 and 1e8
        let r = quadratic_roots(1.0, -(1e8 + 1e-8), 1.0, 0.0, 1.0);
        assert!((r.as_slice()[0] - 1e-8).abs() < 1e-22);
    }
}
