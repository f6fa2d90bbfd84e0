//! Bounds over the whole joint range: the clearance of a pair of boxes (for the pair filter) and
//! the distance of a link's boxes from a joint axis (for the trajectory step).
//!
//! Every bound here is built from [`Ball`] sweeps, each of which holds every position its points
//! can take, so the bounds are sound (never optimistic) up to the documented slack.

use super::ball::{min_distance_rotating, Ball};
use crate::model::{MdhRow, DOF};

/// A joint's MDH row with the range of its angle `theta = theta_offset + q`, rad.
pub(crate) type JointRange = (MdhRow, f64, f64);

/// A lower bound of the distance between two sets, each covered by balls fixed in a body of the
/// chain, over every configuration of the joints between them.
///
/// # Arguments
/// * `joints` - the six joints with their (widened) angle ranges.
/// * `body_a`, `body_b` - chain numbers, `body_a < body_b` (0 = base, k = link k).
/// * `balls_a`, `balls_b` - covers of the two boxes in their body frames.
///
/// # Returns
/// The smallest, over all ball pairs, of the best bound over the meeting joint `j`
/// (`body_a < j <= body_b`). For one meeting joint: `balls_a`' ball is swept forward to the
/// pre-rotation frame of joint `j` through joints `body_a + 1 .. j - 1` (a ball `U` holding
/// every position), `balls_b`' ball is swept back to link frame `j` through joints
/// `body_b .. j + 1` (a ball `Y`), and the distance between their centres is minimised exactly
/// over joint `j`'s angle ([`min_distance_rotating`]); the bound is that minimum less both
/// radii. Each such number is a valid lower bound, so their maximum is, and so is the minimum of
/// those over the cells (the box is the union of its cells). May be negative (no proof).
pub(crate) fn pair_clearance(
    joints: &[JointRange; DOF],
    body_a: usize,
    balls_a: &[Ball],
    body_b: usize,
    balls_b: &[Ball],
) -> f64 {
    assert!(body_a < body_b && body_b <= DOF);
    // forward sweeps of a's balls: fwd[m - body_a] in frame m, m = body_a ..= body_b - 1
    let fwd: Vec<Vec<Ball>> = balls_a
        .iter()
        .map(|b| {
            let mut out = vec![*b];
            for m in body_a + 1..body_b {
                let (row, lo, hi) = &joints[m - 1];
                out.push(out[out.len() - 1].swept_to_child(row, *lo, *hi));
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
                let (row, lo, hi) = &joints[m - 1];
                let next = out[out.len() - 1].swept_to_parent(row, *lo, *hi);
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
                let (row, lo, hi) = &joints[j - 1];
                let u = fa[j - 1 - body_a].fixed_to_child(row);
                let y = fb[j - 1 - body_a].lift(row);
                let d = min_distance_rotating(&y.c, &u.c, *lo, *hi) - u.r - y.r;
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
/// most `hypot(c_x, c_y) + r` from it. Joint `j`'s own angle does not change the distance.
pub(crate) fn axis_distance_bound(
    joints: &[JointRange; DOF],
    j: usize,
    k: usize,
    balls: &[Ball],
) -> f64 {
    assert!(1 <= j && j <= k && k <= DOF);
    balls
        .iter()
        .map(|b| {
            let mut s = *b;
            for m in (j + 1..=k).rev() {
                let (row, lo, hi) = &joints[m - 1];
                s = s.swept_to_parent(row, *lo, *hi);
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

    fn ranges(robot: &Robot, pad: f64) -> [JointRange; DOF] {
        std::array::from_fn(|i| {
            let j = &robot.joints[i];
            (
                j.mdh,
                j.mdh.theta_offset + j.q_min - pad,
                j.mdh.theta_offset + j.q_max + pad,
            )
        })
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
        for body_b in 1..=DOF {
            let c = pair_clearance(&joints, 0, &ba, body_b, &bb);
            let rs: Vec<f64> = (1..=body_b)
                .map(|j| axis_distance_bound(&joints, j, body_b, &bb))
                .collect();
            for _ in 0..3000 {
                let q: [f64; DOF] = std::array::from_fn(|i| {
                    let j = &robot.joints[i];
                    j.q_min + (j.q_max - j.q_min) * lcg(&mut seed)
                });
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
