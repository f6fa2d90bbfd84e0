//! Bounds over the whole joint range: the clearance of a pair of boxes (for the pair filter) and
//! the distance of a link's boxes from a joint axis (for the trajectory step).
//!
//! Every bound here is built from [`Ball`] sweeps, each of which holds every position its points
//! can take, so the bounds are sound (never optimistic) up to the documented slack.

use super::ball::{min_distance_rotating, min_distance_sliding, Ball};
use crate::model::{JointKind, MdhRow};

/// A joint's MDH row with the range of its variable: for a revolute joint the angle
/// `theta = theta_offset + q` (rad), for a prismatic one the offset `d + q` (m), over `[lo, hi]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct JointRange {
    pub(crate) row: MdhRow,
    pub(crate) kind: JointKind,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

impl JointRange {
    /// The range of a joint whose variable `q` spans `[q_lo, q_hi]`.
    pub(crate) fn new(row: MdhRow, kind: JointKind, q_lo: f64, q_hi: f64) -> Self {
        let base = match kind {
            JointKind::Revolute => row.theta_offset,
            JointKind::Prismatic => row.d,
        };
        JointRange {
            row,
            kind,
            lo: base + q_lo,
            hi: base + q_hi,
        }
    }

    /// Everywhere a ball fixed in link frame `i` can be in frame `i - 1` over the range.
    pub(crate) fn up(&self, b: Ball) -> Ball {
        match self.kind {
            JointKind::Revolute => b.swept_to_parent(&self.row, self.lo, self.hi),
            JointKind::Prismatic => b
                .slide_z(self.lo, self.hi)
                .sweep_z(self.row.theta_offset, self.row.theta_offset)
                .fixed_to_parent(&self.row),
        }
    }

    /// Everywhere a ball fixed in frame `i - 1` can be in link frame `i` over the range.
    pub(crate) fn down(&self, b: Ball) -> Ball {
        match self.kind {
            JointKind::Revolute => b.swept_to_child(&self.row, self.lo, self.hi),
            JointKind::Prismatic => {
                let t = -self.row.theta_offset;
                b.fixed_to_child(&self.row)
                    .sweep_z(t, t)
                    .slide_z(-self.hi, -self.lo)
            }
        }
    }

    /// A lower bound of the distance between a ball `y` fixed in link frame `i` and a ball `u`
    /// fixed in frame `i - 1`, over the range (exact up to rounding for the centres).
    pub(crate) fn min_distance(&self, y: &Ball, u: &Ball) -> f64 {
        let u = u.fixed_to_child(&self.row);
        let d = match self.kind {
            JointKind::Revolute => {
                min_distance_rotating(&y.lift(&self.row).c, &u.c, self.lo, self.hi)
            }
            JointKind::Prismatic => {
                // the slide's pre-rotation frame: Rz(theta_offset) y, moved along z by d + q
                let t = self.row.theta_offset;
                min_distance_sliding(&y.sweep_z(t, t).c, &u.c, self.lo, self.hi)
            }
        };
        d - u.r - y.r
    }
}

/// A lower bound of the distance between two sets, each covered by balls fixed in a body of the
/// chain, over every configuration of the joints between them.
///
/// # Arguments
/// * `joints` - every joint with its (widened) range.
/// * `body_a`, `body_b` - chain numbers, `body_a < body_b` (0 = base, k = link k).
/// * `balls_a`, `balls_b` - covers of the two boxes in their body frames.
///
/// # Returns
/// The smallest, over all ball pairs, of the best bound over the meeting joint `j`
/// (`body_a < j <= body_b`). For one meeting joint: `balls_a`' ball is swept forward to frame
/// `j - 1` through joints `body_a + 1 .. j - 1` (a ball `U` holding every position),
/// `balls_b`' ball is swept back to link frame `j` through joints `body_b .. j + 1` (a ball
/// `Y`), and the distance between their centres is minimised exactly over joint `j`'s range
/// (its angle: [`min_distance_rotating`]; its slide: [`min_distance_sliding`]); the bound is
/// that minimum less both radii. Each such number is a valid lower bound, so their maximum is,
/// and so is the minimum of those over the cells (the box is the union of its cells). May be
/// negative (no proof).
pub(crate) fn pair_clearance(
    joints: &[JointRange],
    body_a: usize,
    balls_a: &[Ball],
    body_b: usize,
    balls_b: &[Ball],
) -> f64 {
    assert!(body_a < body_b && body_b <= joints.len());
    // forward sweeps of a's balls: fwd[m - body_a] in frame m, m = body_a ..= body_b - 1
    let fwd: Vec<Vec<Ball>> = balls_a
        .iter()
        .map(|b| {
            let mut out = vec![*b];
            for m in body_a + 1..body_b {
                out.push(joints[m - 1].down(out[out.len() - 1]));
            }
            out
        })
        .collect();
    // backward sweeps of b's balls: bwd[m - body_a - 1] in frame m, m = body_a + 1 ..= body_b
    let bwd: Vec<Vec<Ball>> = balls_b
        .iter()
        .map(|b| {
            let mut out = vec![*b];
            for m in (body_a + 2..=body_b).rev() {
                let next = joints[m - 1].up(out[out.len() - 1]);
                out.push(next);
            }
            out.reverse();
            out
        })
        .collect();
    let mut worst = f64::INFINITY;
    for fa in &fwd {
        for fb in &bwd {
            let mut best = f64::NEG_INFINITY;
            for j in body_a + 1..=body_b {
                let d = joints[j - 1].min_distance(&fb[j - 1 - body_a], &fa[j - 1 - body_a]);
                best = best.max(d);
            }
            worst = worst.min(best);
        }
    }
    worst
}

/// An upper bound of the distance from joint `j`'s axis to any point covered by `balls` (fixed
/// in link frame `k >= j`), over every configuration: the balls are swept back to link frame `j`
/// through joints `k .. j + 1`; joint `j`'s axis is that frame's z axis, so a swept ball is at
/// most `hypot(c_x, c_y) + r` from it. Joint `j`'s own value does not change the distance.
pub(crate) fn axis_distance_bound(
    joints: &[JointRange],
    j: usize,
    k: usize,
    balls: &[Ball],
) -> f64 {
    assert!(1 <= j && j <= k && k <= joints.len());
    balls
        .iter()
        .map(|b| {
            let mut s = *b;
            for m in (j + 1..=k).rev() {
                s = joints[m - 1].up(s);
            }
            s.c.x.hypot(s.c.y) + s.r
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::Obb;
    use crate::kinematics::link_poses;
    use crate::Robot;
    use nalgebra::Vector3;

    fn ranges(robot: &Robot, pad: f64) -> Vec<JointRange> {
        robot
            .joints
            .iter()
            .map(|j| JointRange::new(j.mdh, j.kind, j.limits.q_min - pad, j.limits.q_max + pad))
            .collect()
    }

    /// A small deterministic generator for the sampled checks.
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn clearance_and_axis_bounds_hold_on_samples() {
        let robot = Robot::powercube6();
        let joints = ranges(&robot, 0.0);
        let a = Obb::axis_aligned(Vector3::new(0.0, 0.0, -0.3), Vector3::new(0.1, 0.1, 0.2));
        let b = Obb::axis_aligned(Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.04, 0.04, 0.06));
        let (ba, bb) = (Ball::cover(&a, 6), Ball::cover(&b, 6));
        let mut seed = 7;
        let dof = robot.dof();
        for body_b in 1..=dof {
            let c = pair_clearance(&joints, 0, &ba, body_b, &bb);
            let rs: Vec<f64> = (1..=body_b)
                .map(|j| axis_distance_bound(&joints, j, body_b, &bb))
                .collect();
            for _ in 0..3000 {
                let q: Vec<f64> = robot
                    .joints
                    .iter()
                    .map(|j| j.limits.q_min + (j.limits.q_max - j.limits.q_min) * lcg(&mut seed))
                    .collect();
                let poses = link_poses(&robot, &q);
                let f = poses[body_b - 1];
                for v in b.vertices() {
                    let w = f.r * v + f.p;
                    // distance of a point of b from box a is at least the clearance bound
                    let local = w - a.center;
                    let out =
                        Vector3::from_fn(|m, _| (local[m].abs() - a.half_extents[m]).max(0.0));
                    assert!(
                        out.norm() >= c - 1e-12,
                        "body {body_b}: {} < {c}",
                        out.norm()
                    );
                    for j in 1..=body_b {
                        let fj = if j == 0 {
                            crate::Frame::identity()
                        } else {
                            poses[j - 1]
                        };
                        let rel = fj.r.transpose() * (w - fj.p);
                        assert!(rel.x.hypot(rel.y) <= rs[j - 1] + 1e-12);
                    }
                }
            }
        }
    }
}
