//! The closed-form branches: shoulder x elbow x wrist.

use crate::kinematics::{mdh_transform, Frame};
use crate::model::{Robot, DOF};
use nalgebra::Matrix3;

/// Up to 8 raw solutions (joint angles in rad, wrapped to (-pi, pi]), before the joint limits.
#[derive(Debug, Clone, Copy)]
pub struct Branches {
    /// The solutions; only the first `len` are set.
    pub q: [[f64; DOF]; 8],
    /// How many solutions were found.
    pub len: usize,
    /// Why there are none, when `len == 0`.
    pub unreachable: Option<Unreachable>,
}

/// Why a pose has no solution at all (before the joint limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unreachable {
    /// The wrist centre is closer to the joint 1 axis than the arm's lateral offset (m, m).
    InsideShoulderOffset {
        /// Distance of the wrist centre from the joint 1 axis, m.
        distance: f64,
        /// The lateral offset it must at least reach, m.
        offset: f64,
    },
    /// The wrist centre is farther from (or closer to) the shoulder than the arm reaches (m).
    OutOfReach {
        /// Distance from the joint 2 axis to the wrist centre in the arm plane, m.
        distance: f64,
        /// Smallest reachable distance, m.
        min: f64,
        /// Largest reachable distance, m.
        max: f64,
    },
}

const SING: f64 = 1e-12;

/// `atan2` wrapped to (-pi, pi] after subtracting an offset.
#[inline]
fn wrap(x: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let mut y = x % (2.0 * pi);
    if y <= -pi {
        y += 2.0 * pi;
    } else if y > pi {
        y -= 2.0 * pi;
    }
    y
}

/// Every closed-form solution for the flange pose `target` (base frame).
///
/// `q_ref` (rad) chooses the free angle at singular poses (see the module documentation).
pub fn solve_branches(robot: &Robot, target: &Frame, q_ref: &[f64; DOF]) -> Branches {
    let g = &robot.opw;
    let mut out = Branches {
        q: [[0.0; DOF]; 8],
        len: 0,
        unreachable: None,
    };
    // wrist centre, in the frame before joint 1's rotation
    let c = target.p - target.r.column(2) * g.d6;
    let pb = g.base.inverse();
    let p = pb.r * c + pb.p;
    let (px, py, pz) = (p.x, p.y, p.z - g.d1);
    let k = -g.s1 * g.lateral;
    let r = px.hypot(py);
    let theta1: [f64; 2] = if r < SING && k.abs() < SING {
        let t = q_ref[0] + g.offsets[0];
        [t, t + std::f64::consts::PI]
    } else {
        if r < k.abs() * (1.0 - 1e-14) {
            out.unreachable = Some(Unreachable::InsideShoulderOffset {
                distance: r,
                offset: k.abs(),
            });
            return out;
        }
        let phi = py.atan2(px);
        let gamma = (k / r).clamp(-1.0, 1.0).asin();
        [phi - gamma, phi - std::f64::consts::PI + gamma]
    };
    let (l, a2) = (g.forearm, g.a2);
    let (dmin, dmax) = ((a2.abs() - l).abs(), a2.abs() + l);
    for &t1 in &theta1 {
        let (s, co) = t1.sin_cos();
        let p1x = co * px + s * py;
        let (u, v) = (p1x - g.a1, g.s1 * pz);
        let dist2 = u * u + v * v;
        let kappa = (dist2 - a2 * a2 - l * l) / (2.0 * a2 * l);
        if kappa.abs() > 1.0 + 1e-12 {
            if out.unreachable.is_none() {
                out.unreachable = Some(Unreachable::OutOfReach {
                    distance: dist2.sqrt(),
                    min: dmin,
                    max: dmax,
                });
            }
            continue;
        }
        let ac = kappa.clamp(-1.0, 1.0).acos();
        let elbows: &[f64] = if ac < SING { &[0.0] } else { &[ac, -ac] };
        for &e in elbows {
            let t3 = g.forearm_angle + e;
            let (s3t, c3t) = t3.sin_cos();
            let (a3, sd4) = (l * g.forearm_angle.cos(), l * g.forearm_angle.sin());
            let px2 = a2 + c3t * a3 + s3t * sd4;
            let py2 = g.c2 * (s3t * a3 - c3t * sd4);
            let t2 = v.atan2(u) - py2.atan2(px2);
            let q123 = [t1 - g.offsets[0], t2 - g.offsets[1], t3 - g.offsets[2]];
            wrist(robot, target, q123, q_ref, &mut out);
        }
    }
    if out.len > 0 {
        out.unreachable = None;
    }
    out
}

/// Adds the one or two wrist solutions for the arm joints `q123` (rad).
fn wrist(robot: &Robot, target: &Frame, q123: [f64; 3], q_ref: &[f64; DOF], out: &mut Branches) {
    let g = &robot.opw;
    let j = &robot.joints;
    let mut r = g.base.r;
    for (i, &q) in q123.iter().enumerate() {
        let t = mdh_transform(&j[i].mdh, q);
        r = if i == 0 { t.r } else { r * t.r };
    }
    // frame 4 at q4 = -offset: R_03 RotX(alpha_3)
    let r_pre4 = r * mdh_transform(&j[3].mdh, -g.offsets[3]).r;
    let m = r_pre4.transpose() * target.r;
    let [_, s4, s5] = g.s_wrist;
    let c5 = -s4 * s5 * m[(2, 2)];
    let hyp = m[(0, 2)].hypot(m[(1, 2)]);
    let mut push = |t4: f64, t5: f64| {
        // q6 from what is left of the rotation: Rz(t6) = (Rz(t4) RotX(a4) Rz(t5) RotX(a5))^T M
        let rz4 = Matrix3::new(
            t4.cos(),
            -t4.sin(),
            0.0,
            t4.sin(),
            t4.cos(),
            0.0,
            0.0,
            0.0,
            1.0,
        );
        let r45 = rz4
            * mdh_transform(&j[4].mdh, t5 - g.offsets[4]).r
            * mdh_transform(&j[5].mdh, -g.offsets[5]).r;
        let rest = r45.transpose() * m;
        let t6 = rest[(1, 0)].atan2(rest[(0, 0)]);
        let q = [
            wrap(q123[0]),
            wrap(q123[1]),
            wrap(q123[2]),
            wrap(t4 - g.offsets[3]),
            wrap(t5 - g.offsets[4]),
            wrap(t6 - g.offsets[5]),
        ];
        if out.len < 8 {
            out.q[out.len] = q;
            out.len += 1;
        }
    };
    if hyp < SING {
        let t4 = q_ref[3] + g.offsets[3];
        push(t4, if c5 >= 0.0 { 0.0 } else { std::f64::consts::PI });
    } else {
        for sign in [1.0, -1.0] {
            let t5 = (sign * hyp).atan2(c5);
            let k = s5 * sign;
            let t4 = (k * m[(1, 2)]).atan2(k * m[(0, 2)]);
            push(t4, t5);
        }
    }
}
