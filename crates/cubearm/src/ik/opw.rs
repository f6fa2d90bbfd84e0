//! The OPW closed form's branches: shoulder x elbow x wrist.

use super::atan2::atan2;
use super::opw_geometry::{OpwGeometry, OPW_DOF};
use crate::kinematics::mdh_transform;
use crate::model::{Frame, JointKind, Model};
use nalgebra::Matrix3;

const DOF: usize = OPW_DOF;

/// Up to 8 raw solutions (joint angles in rad, wrapped to (-pi, pi]), before the joint limits.
#[derive(Debug, Clone, Copy)]
pub struct Branches {
    /// The solutions; only the first `len` are set.
    pub q: [[f64; OPW_DOF]; 8],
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

/// Wraps an angle to (-pi, pi]. Branch angles are sums of a few atan2 values, so a couple of
/// subtractions replace a (much slower) `fmod`.
#[inline]
pub(crate) fn wrap(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut y = x;
    while y > PI {
        y -= TAU;
    }
    while y <= -PI {
        y += TAU;
    }
    y
}

/// The near-singular wrist zone: below this `|sin(q5)|` the closed form's q6 loses digits (q6
/// then comes from the residual rotation) and `q4` is pulled towards the reference.
pub const WRIST_NEAR: f64 = 1e-6;

/// The largest tilt of the tool (rad) that the pull towards the reference may cost in the
/// near-singular zone: 1e-9 rad, the accuracy every IK solution otherwise meets.
///
/// Why a pull, and why this much: at `|sin(q5)| = s` the pose fixes `q4 + q6` (or `q4 - q6`) as
/// well as ever, but `q4` alone only to `delta / s`, `delta` the pose's own error (1e-16 for an
/// exact FK pose, 1e-12 and more for poses composed or read from files): it is the angle of a
/// vector of length `s`. Another `q4`, `Delta` away, with `q5` and `q6` refitted, tilts the tool
/// by `s |sin(Delta)|` at most. So within the zone `q4` is the exact branch's moved towards
/// `q_ref[3]` by up to `WRIST_TILT (1/s - 1/WRIST_NEAR)` (zero at the zone's edge, so nothing
/// jumps there; `1` rad at `s = 1e-9`, every angle below `s = 3e-10` and at the singularity
/// itself): the pose is met to `WRIST_TILT` rad, and repeated calls with the previous solution
/// as `q_ref` return continuous angles along any path through or near the singularity.
pub const WRIST_TILT: f64 = 1e-9;

/// Every closed-form solution for the flange pose `target` (base frame, MDH frame 0).
///
/// `q_ref` (rad) chooses the free angle at singular poses (see the module documentation).
pub fn solve_branches(g: &OpwGeometry, model: &Model, target: &Frame, q_ref: &[f64]) -> Branches {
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
    // sqrt of squares rather than hypot: the scales are metres, no overflow, and glibc's
    // hypot costs as much as a libm atan2
    let r = (px * px + py * py).sqrt();
    // each theta1 with its (sin, cos): angle-sum identities on px/r, py/r and k/r instead of
    // sin_cos calls (the sines and cosines of every branch angle come this way, 10 libm calls
    // fewer per pose)
    let theta1: [(f64, f64, f64); 2] = if r < SING && k.abs() < SING {
        let t = q_ref[0] + g.offsets[0];
        let (s, c) = t.sin_cos();
        [(t, s, c), (t + std::f64::consts::PI, -s, -c)]
    } else {
        if r < k.abs() * (1.0 - 1e-14) {
            out.unreachable = Some(Unreachable::InsideShoulderOffset {
                distance: r,
                offset: k.abs(),
            });
            return out;
        }
        let phi = atan2(py, px);
        let sg = (k / r).clamp(-1.0, 1.0);
        let gamma = sg.asin();
        let cg = (1.0 - sg * sg).sqrt();
        let (sp, cp) = (py / r, px / r);
        [
            (phi - gamma, sp * cg - cp * sg, cp * cg + sp * sg),
            (
                phi - std::f64::consts::PI + gamma,
                -(sp * cg + cp * sg),
                -(cp * cg - sp * sg),
            ),
        ]
    };
    let (l, a2) = (g.forearm, g.a2);
    let (dmin, dmax) = ((a2.abs() - l).abs(), a2.abs() + l);
    let (sfa, cfa) = (g.sin_forearm, g.cos_forearm);
    for &(t1, s, co) in &theta1 {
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
        // (RotX(alpha_0) Rz(t1) RotX(alpha_1))^T R_06, shared by both elbows
        let rz1 = Matrix3::new(co, -s, 0.0, s, co, 0.0, 0.0, 0.0, 1.0);
        let n = (g.base.r * rz1 * g.x1).transpose() * target.r;
        let kc = kappa.clamp(-1.0, 1.0);
        let ac = kc.acos();
        let sac = (1.0 - kc * kc).sqrt();
        let shoulder = atan2(v, u); // shared by both elbows
        let rho = dist2.sqrt();
        let (ssh, csh) = if rho > 0.0 {
            (v / rho, u / rho)
        } else {
            (0.0, 1.0)
        };
        let elbows: &[(f64, f64)] = if ac < SING {
            &[(0.0, 0.0)]
        } else {
            &[(ac, sac), (-ac, -sac)]
        };
        for &(e, se) in elbows {
            let t3 = g.forearm_angle + e;
            let (s3t, c3t) = (sfa * kc + cfa * se, cfa * kc - sfa * se);
            let px2 = a2 + c3t * g.a3 + s3t * g.sd4;
            let py2 = g.c2 * (s3t * g.a3 - c3t * g.sd4);
            let t2 = shoulder - atan2(py2, px2);
            let q123 = [t1 - g.offsets[0], t2 - g.offsets[1], t3 - g.offsets[2]];
            // R_03 RotX(alpha_3) = [RotX(a0) Rz(t1) RotX(a1)] Rz(t2 + c2 t3) [RotX(a2) RotX(a3)]
            // sin/cos of t2 + c2 t3 = shoulder - beta + c2 t3, beta = atan2(py2, px2)
            let sigma = (px2 * px2 + py2 * py2).sqrt();
            let (sb, cb) = if sigma > 0.0 {
                (py2 / sigma, px2 / sigma)
            } else {
                (0.0, 1.0)
            };
            let (s2, c2) = (ssh * cb - csh * sb, csh * cb + ssh * sb);
            let (s3c, c3c) = (g.c2 * s3t, c3t);
            let (sp, cp) = (s2 * c3c + c2 * s3c, c2 * c3c - s2 * s3c);
            let rzt = Matrix3::new(cp, sp, 0.0, -sp, cp, 0.0, 0.0, 0.0, 1.0);
            let m = g.x23.transpose() * (rzt * n);
            wrist(g, model, &m, q123, q_ref, &mut out);
        }
    }
    if out.len > 0 {
        out.unreachable = None;
    }
    out
}

/// Adds the one or two wrist solutions for the arm joints `q123` (rad), given
/// `m = (R_03 RotX(alpha_3))^T R_06 = Rz(t4) RotX(alpha_4) Rz(t5) RotX(alpha_5) Rz(t6)`.
#[inline]
fn wrist(
    g: &OpwGeometry,
    model: &Model,
    m: &Matrix3<f64>,
    q123: [f64; 3],
    q_ref: &[f64],
    out: &mut Branches,
) {
    let j = &model.joints;
    let rev = JointKind::Revolute;
    let [_, s4, s5] = g.s_wrist;
    let c5 = -s4 * s5 * m[(2, 2)];
    let hyp = (m[(0, 2)] * m[(0, 2)] + m[(1, 2)] * m[(1, 2)]).sqrt();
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
            * mdh_transform(&j[4].mdh, rev, t5 - g.offsets[4]).r
            * mdh_transform(&j[5].mdh, rev, -g.offsets[5]).r;
        let rest = r45.transpose() * *m;
        let t6 = atan2(rest[(1, 0)], rest[(0, 0)]);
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
    if hyp < WRIST_NEAR {
        // each wrist branch's exact q4, moved towards the reference's as far as a tilt of
        // WRIST_TILT allows (no limit at hyp = 0, where q4 is free); then q5 the tilt that best
        // points z6 (N = (Rz(t4) RotX(a4))^T M = Rz(t5) RotX(a5) Rz(t6), whose third column is
        // (s5 sin t5, -s5 cos t5, 0)) and q6 the rest
        let pull = if hyp > 0.0 {
            WRIST_TILT * (1.0 / hyp - 1.0 / WRIST_NEAR)
        } else {
            f64::INFINITY
        };
        let t4_ref = q_ref[3] + g.offsets[3];
        let x4 = &j[4].mdh; // RotX(alpha_4): row 5
        for sign in [1.0, -1.0] {
            let k = s5 * sign;
            let t4e = atan2(k * m[(1, 2)], k * m[(0, 2)]);
            let t4 = t4e + wrap(t4_ref - t4e).clamp(-pull, pull);
            let (s4t, c4t) = t4.sin_cos();
            // third column of Rz(t4)^T M, then RotX(a4)^T of it
            let u = [
                c4t * m[(0, 2)] + s4t * m[(1, 2)],
                -s4t * m[(0, 2)] + c4t * m[(1, 2)],
                m[(2, 2)],
            ];
            let n02 = u[0];
            let n12 = x4.cos_alpha * u[1] + x4.sin_alpha * u[2];
            push(t4, atan2(s5 * n02, -s5 * n12));
        }
    } else {
        // closed form: M[2][0] = s4 sin(t5) cos(t6), M[2][1] = -s4 sin(t5) sin(t6); the flipped
        // wrist is (t4 + pi, -t5, t6 + pi)
        let t5 = atan2(hyp, c5);
        let t4 = atan2(s5 * m[(1, 2)], s5 * m[(0, 2)]);
        let t6 = atan2(-s4 * m[(2, 1)], s4 * m[(2, 0)]);
        let pi = std::f64::consts::PI;
        for (a, b, c) in [(t4, t5, t6), (t4 + pi, -t5, t6 + pi)] {
            if out.len < 8 {
                out.q[out.len] = [
                    wrap(q123[0]),
                    wrap(q123[1]),
                    wrap(q123[2]),
                    wrap(a - g.offsets[3]),
                    wrap(b - g.offsets[4]),
                    wrap(c - g.offsets[5]),
                ];
                out.len += 1;
            }
        }
    }
}
