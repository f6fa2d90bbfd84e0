//! Balls that hold every position a point set can take as joints move (the reach sets behind the
//! pair filter and the trajectory step).

use super::Obb;
use crate::model::MdhRow;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Absolute slack added to every computed radius, m: covers the rounding of the few dozen
/// floating-point operations between two sweeps (their relative error is ~1e-15 on lengths
/// under 10 m).
const SLACK: f64 = 1e-9;

/// A ball: every point within `r` of `c`, m. Used as a sound over-approximation of a set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ball {
    /// Centre, m.
    pub c: Vector3<f64>,
    /// Radius, m.
    pub r: f64,
}

impl Ball {
    /// Balls covering a box: the box is cut into `n_x * n_y * n_z` equal cells, as near cubes as
    /// at most `max_cuts` cuts per axis allow, and each cell is held by the ball through its
    /// corners. The union of the balls contains the box.
    pub fn cover(b: &Obb, max_cuts: usize) -> Vec<Ball> {
        let h = b.half_extents;
        let shortest = h.min().max(h.max() / max_cuts as f64).max(1e-12);
        let n: [usize; 3] =
            std::array::from_fn(|i| ((h[i] / shortest - 1e-9).ceil() as usize).clamp(1, max_cuts));
        let cell = Vector3::new(h.x / n[0] as f64, h.y / n[1] as f64, h.z / n[2] as f64);
        let r = cell.norm() + SLACK;
        let mut out = Vec::with_capacity(n[0] * n[1] * n[2]);
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    let local = Vector3::new(
                        -h.x + (2 * i + 1) as f64 * cell.x,
                        -h.y + (2 * j + 1) as f64 * cell.y,
                        -h.z + (2 * k + 1) as f64 * cell.z,
                    );
                    out.push(Ball {
                        c: b.center + b.rotation * local,
                        r,
                    });
                }
            }
        }
        out
    }

    /// The ball holding every rotation of this ball about the z axis by an angle in `[lo, hi]`
    /// (rad). The centre sweeps an arc of radius `rho` (its distance from the axis) and span
    /// `hi - lo`; for a span of at least pi the arc is held by the circle's ball (centre on the
    /// axis, radius `rho`), below pi by the ball on the chord's midpoint, radius
    /// `rho sin(span / 2)` (every arc point is that close to the midpoint). The swept ball adds
    /// its own radius.
    pub fn sweep_z(&self, lo: f64, hi: f64) -> Ball {
        let rho = self.c.x.hypot(self.c.y);
        let span = hi - lo;
        if span >= PI {
            return Ball {
                c: Vector3::new(0.0, 0.0, self.c.z),
                r: self.r + rho + SLACK,
            };
        }
        let half = 0.5 * span;
        let phi = self.c.y.atan2(self.c.x) + 0.5 * (lo + hi);
        let (s, c) = phi.sin_cos();
        let reach = rho * half.cos();
        Ball {
            c: Vector3::new(reach * c, reach * s, self.c.z),
            r: self.r + rho * half.sin() + SLACK,
        }
    }

    /// The ball holding every translation of this ball along z by an amount in `[lo, hi]` (m):
    /// centre at the middle, radius grown by half the span.
    pub fn slide_z(&self, lo: f64, hi: f64) -> Ball {
        Ball {
            c: self.c + Vector3::new(0.0, 0.0, 0.5 * (lo + hi)),
            r: self.r + 0.5 * (hi - lo) + SLACK,
        }
    }

    /// `RotX(alpha) TransX(a)` of a row applied to the centre: from the pre-rotation frame of
    /// joint `i` (z along its axis, before the joint angle turns it) to frame `i - 1`.
    pub fn fixed_to_parent(&self, row: &MdhRow) -> Ball {
        let p = self.c + Vector3::new(row.a, 0.0, 0.0);
        let (s, c) = (row.sin_alpha, row.cos_alpha);
        Ball {
            c: Vector3::new(p.x, c * p.y - s * p.z, s * p.y + c * p.z),
            r: self.r,
        }
    }

    /// The inverse of [`Ball::fixed_to_parent`]: from frame `i - 1` to joint `i`'s pre-rotation
    /// frame.
    pub fn fixed_to_child(&self, row: &MdhRow) -> Ball {
        let (s, c) = (row.sin_alpha, row.cos_alpha);
        let p = self.c;
        Ball {
            c: Vector3::new(p.x - row.a, c * p.y + s * p.z, -s * p.y + c * p.z),
            r: self.r,
        }
    }

    /// From link frame `i` to the pre-rotation frame of joint `i` (before the sweep):
    /// `TransZ(d)`.
    pub fn lift(&self, row: &MdhRow) -> Ball {
        Ball {
            c: self.c + Vector3::new(0.0, 0.0, row.d),
            r: self.r,
        }
    }

    /// Everywhere this ball (fixed in link frame `i`) can be in frame `i - 1` while joint `i`'s
    /// angle `theta = theta_offset + q` stays in `[lo, hi]` (rad).
    pub fn swept_to_parent(self, row: &MdhRow, lo: f64, hi: f64) -> Ball {
        self.lift(row).sweep_z(lo, hi).fixed_to_parent(row)
    }

    /// Everywhere this ball (fixed in frame `i - 1`) can be in link frame `i` while joint `i`'s
    /// angle stays in `[lo, hi]` (rad): the inverse motion, a rotation by `-theta`.
    pub fn swept_to_child(self, row: &MdhRow, lo: f64, hi: f64) -> Ball {
        let b = self.fixed_to_child(row).sweep_z(-hi, -lo);
        Ball {
            c: b.c - Vector3::new(0.0, 0.0, row.d),
            r: b.r,
        }
    }
}

/// The smallest distance between `u` and `Rz(theta) y` over `theta` in `[lo, hi]` (rad), exact up
/// to rounding: `|Rz(theta) y - u|^2 = |y|^2 + |u|^2 - 2 (y_z u_z + rho_y rho_u cos(theta + phi_y -
/// phi_u))` is smallest where the cosine is largest, i.e. at `theta = phi_u - phi_y (mod 2 pi)` if
/// the interval holds such an angle, else at the end of the interval with the larger cosine (the
/// cosine has no interior maximum between two multiples of 2 pi).
pub(crate) fn min_distance_rotating(y: &Vector3<f64>, u: &Vector3<f64>, lo: f64, hi: f64) -> f64 {
    let base = u.y.atan2(u.x) - y.y.atan2(y.x);
    let k = ((lo - base) / (2.0 * PI)).ceil();
    let aligned = base + 2.0 * PI * k;
    let theta = if hi - lo >= 2.0 * PI || aligned <= hi {
        aligned
    } else if (lo - base).cos() >= (hi - base).cos() {
        lo
    } else {
        hi
    };
    let (s, c) = theta.sin_cos();
    let ry = Vector3::new(c * y.x - s * y.y, s * y.x + c * y.y, y.z);
    ((ry - u).norm() - SLACK).max(0.0)
}

/// The smallest distance between `u` and `y + t z` over `t` in `[lo, hi]` (m), exact up to
/// rounding: the z offset is clamped to the interval.
pub(crate) fn min_distance_sliding(y: &Vector3<f64>, u: &Vector3<f64>, lo: f64, hi: f64) -> f64 {
    let (a, b) = (y.z + lo - u.z, y.z + hi - u.z);
    let dz = if a > 0.0 {
        a
    } else if b < 0.0 {
        b
    } else {
        0.0
    };
    let (dx, dy) = (y.x - u.x, y.y - u.y);
    ((dx * dx + dy * dy + dz * dz).sqrt() - SLACK).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{mdh_transform, rpy_to_matrix};

    fn rows() -> Vec<MdhRow> {
        vec![
            MdhRow::new(0.0, 0.0, 0.27, 0.0),
            MdhRow::new(-PI / 2.0, 0.0, 0.0, 0.0),
            MdhRow::new(PI, 0.29, 0.0, 0.0),
            MdhRow::new(-PI / 2.0, 0.0, 0.5, 0.0),
            MdhRow::new(0.7, 0.1, -0.2, 0.3),
        ]
    }

    #[test]
    fn sweeps_hold_every_sampled_position() {
        let ball = Ball {
            c: Vector3::new(0.12, -0.05, 0.2),
            r: 0.03,
        };
        for row in rows() {
            for (lo, hi) in [(-0.3, 0.4), (1.0, 1.0), (-2.0, 2.5), (-PI, PI)] {
                let up = ball.swept_to_parent(&row, lo, hi);
                let down = ball.swept_to_child(&row, lo, hi);
                for k in 0..=50 {
                    let q = lo + (hi - lo) * k as f64 / 50.0 - row.theta_offset;
                    let f = mdh_transform(&row, crate::model::JointKind::Revolute, q);
                    // a point on the surface of the ball, in several directions
                    for dir in [
                        Vector3::x(),
                        -Vector3::y(),
                        Vector3::new(1.0, 1.0, 1.0).normalize(),
                    ] {
                        let p = ball.c + dir * ball.r;
                        let in_parent = f.r * p + f.p;
                        assert!((in_parent - up.c).norm() <= up.r + 1e-12);
                        let inv = f.inverse();
                        let in_child = inv.r * p + inv.p;
                        assert!((in_child - down.c).norm() <= down.r + 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn min_distance_rotating_matches_dense_sampling() {
        let y = Vector3::new(0.3, 0.1, -0.2);
        let u = Vector3::new(-0.1, 0.25, 0.05);
        for (lo, hi) in [
            (-0.5, 0.5),
            (1.0, 3.0),
            (-4.0, -2.0),
            (-7.0, 7.0),
            (2.0, 2.0),
        ] {
            let exact = min_distance_rotating(&y, &u, lo, hi);
            let sampled = (0..=20000)
                .map(|k| {
                    let t = lo + (hi - lo) * k as f64 / 20000.0;
                    let r = rpy_to_matrix(0.0, 0.0, t);
                    (r * y - u).norm()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(exact <= sampled + 1e-12, "{lo} {hi}: {exact} > {sampled}");
            assert!(sampled - exact < 1e-6, "{lo} {hi}: {exact} << {sampled}");
        }
    }

    #[test]
    fn cover_holds_the_box() {
        let b = Obb::new(
            Vector3::new(0.1, 0.0, -0.2),
            rpy_to_matrix(0.2, 0.4, -1.0),
            Vector3::new(0.25, 0.03, 0.04),
        );
        let balls = Ball::cover(&b, 6);
        assert_eq!(balls.len(), 6);
        for v in b.vertices() {
            assert!(balls.iter().any(|s| (v - s.c).norm() <= s.r));
        }
        // random interior points
        let mut x = 0.37f64;
        for _ in 0..1000 {
            let mut next = || {
                x = (x * 97.13 + 0.31).fract();
                2.0 * x - 1.0
            };
            let p = b.center
                + b.rotation
                    * b.half_extents
                        .component_mul(&Vector3::new(next(), next(), next()));
            assert!(balls.iter().any(|s| (p - s.c).norm() <= s.r));
        }
    }
}
