//! Closed-form IK of six-joint arms whose joints 2, 3 and 4 are parallel (the UR family).
//!
//! Joint 2's axis crosses joint 1's at any non-zero angle, joints 2-4 are parallel, joint 5 is
//! perpendicular to joint 4 and joint 6 perpendicular to joint 5 with the two axes meeting
//! (`a_5 = 0`); the lengths along and across the axes are free. Then the wrist point `o5` (on
//! joint 5's axis) is the flange minus `d_6` along its z axis, its distance from the plane of
//! the parallel joints fixes q1 (two shoulders); the direction of the parallel axes seen from
//! the flange fixes q5 (two wrists) and q6; their sum angle follows from the orientation, and a
//! planar two-link problem gives q2, q3 (two elbows) and q4: up to 8 solutions. The UR
//! derivation (Hawkins 2013), written for Craig's MDH rows and the signs of every twist.
//!
//! Singular poses get a documented choice, never NaN:
//! * wrist singular or nearly so (`|sin q5| <` [`WRIST_NEAR`], axis 6 parallel to axes 2-4 or
//!   nearly): the same rule as the OPW class's, on the other free angle: `q6` is moved towards
//!   the reference's value as far as a tool tilt of [`WRIST_TILT`] (1e-9 rad) allows, fully at
//!   the singularity itself, and q2-q4 carry the rotation about the parallel axes, so repeated
//!   calls with the previous solution as `q_ref` return continuous angles; where the two wrist
//!   branches coincide one is dropped.
//! * shoulder singular (the wrist point on joint 1's axis with no lateral offset): `q1` keeps the
//!   reference's value (and the reference + pi branch).
//! * elbow singular (arm stretched or folded): the two elbows coincide, one is kept.

use super::atan2::atan2;
use super::opw::{wrap, WRIST_NEAR, WRIST_TILT};
use super::opw_geometry::six_revolute_joints;
use super::select::{Filter, Ranges};
use super::{IkSolutions, IkStatus};
use crate::model::{Frame, MdhRow, Model};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// Joints of a three-parallel-axes arm.
const DOF: usize = 6;

/// Exactly singular shoulder or elbow.
const SING: f64 = 1e-12;

/// Tolerance of the class tests on sines and cosines of twists, and on lengths (m).
const TOL: f64 = 1e-9;

/// The constants of the closed form, derived from the six MDH rows (Craig's convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThreeParallel {
    /// Inverse of the fixed part of row 1, `(RotX(alpha_0) TransX(a_0))^-1`.
    base_inv: Frame,
    /// `d_1`, m.
    d1: f64,
    /// `sin(alpha_1)`, `cos(alpha_1)` (any angle but 0 and pi).
    s1: f64,
    c1: f64,
    /// `RotX(alpha_1)`.
    x1: Matrix3<f64>,
    /// `a_1`, `a_2`, `a_3` (the upper arm and forearm), m.
    a1: f64,
    a2: f64,
    a3: f64,
    /// `cos(alpha_2)`, `cos(alpha_2) cos(alpha_3)` (+-1 each).
    c2: f64,
    c23: f64,
    /// Distance of the parallel joints' plane of motion from frame 1 along their axes,
    /// `d_2 + cos(alpha_2) d_3 + cos(alpha_2) cos(alpha_3) d_4`, m.
    lateral: f64,
    /// `sin(alpha_4)`, `sin(alpha_5)` (+-1 each).
    s4: f64,
    s5: f64,
    /// `a_4`, `d_5`, `d_6`, m.
    a4: f64,
    d5: f64,
    d6: f64,
    /// `RotX(alpha_2) RotX(alpha_3) RotX(alpha_4)` and `RotX(alpha_5)`.
    x234: Matrix3<f64>,
    x5: Matrix3<f64>,
    /// Joint angle offsets, rad.
    offsets: [f64; 6],
    /// The joints' position ranges, for the limit filter.
    ranges: Ranges<DOF>,
}

/// Up to 8 raw solutions (rad, wrapped to (-pi, pi]), before the joint limits.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Branches {
    pub q: [[f64; 6]; 8],
    pub len: usize,
    /// Why there are none, when `len == 0`.
    pub unreachable: Option<Unreachable>,
}

/// Why a pose has no solution at all (before the joint limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Unreachable {
    /// The wrist point is closer to joint 1's axis than the lateral offset (m, m).
    InsideOffset { distance: f64, offset: f64 },
    /// Joint 4's axis is farther from (or closer to) joint 2's than the two links reach (m).
    OutOfReach { distance: f64, min: f64, max: f64 },
}

fn rot_x(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn rot_z(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

impl ThreeParallel {
    /// Recognises the class from the geometry (never from a name) and derives the constants,
    /// or says which joint breaks the class and how (its 0-based index, if one does).
    ///
    /// # Example
    /// ```
    /// use cubearm::ik::ThreeParallel;
    /// use cubearm::model::{Joint, JointLimits, MdhRow, Model};
    /// use std::f64::consts::{FRAC_PI_2 as H, PI};
    /// // the UR5's rows (Craig's MDH of its published DH table)
    /// let rows = [
    ///     (0.0, 0.0, 0.089159), (H, 0.0, 0.0), (0.0, -0.425, 0.0),
    ///     (0.0, -0.39225, 0.10915), (H, 0.0, 0.09465), (-H, 0.0, 0.0823),
    /// ];
    /// let arm = |rows: &[(f64, f64, f64)]| {
    ///     let joints = rows.iter().enumerate().map(|(i, &(alpha, a, d))| {
    ///         let limits = JointLimits {
    ///             q_min: -PI, q_max: PI, velocity: 1.0, acceleration: 1.0, jerk: 1.0, effort: 1.0,
    ///         };
    ///         Joint::revolute(&format!("j{}", i + 1), MdhRow::new(alpha, a, d, 0.0), limits)
    ///     });
    ///     Model::new("arm", joints.collect()).unwrap()
    /// };
    /// assert!(ThreeParallel::from_model(&arm(&rows)).is_ok());
    /// let mut bent = rows;
    /// bent[3].0 = H; // joint 4 no longer parallel to joint 3
    /// assert_eq!(ThreeParallel::from_model(&arm(&bent)).unwrap_err().0, Some(3));
    /// ```
    pub fn from_model(model: &Model) -> Result<Self, (Option<usize>, String)> {
        six_revolute_joints(model)?;
        let joints = &model.joints;
        let rows: [MdhRow; DOF] = std::array::from_fn(|i| joints[i].mdh);
        let mut g = Self::from_rows(&rows).map_err(|(i, m)| (Some(i), m))?;
        g.ranges = Ranges::of(model);
        Ok(g)
    }

    /// The constants of six rows; the error names the joint (0-based) whose row breaks the
    /// class. (The ranges are left empty: [`Self::from_model`] sets them.)
    fn from_rows(rows: &[MdhRow; DOF]) -> Result<Self, (usize, String)> {
        let deg = |x: f64| x.to_degrees();
        let fail = |i: usize, what: &str, why: &str, got: String| {
            Err((
                i,
                format!("{what} for the three-parallel-axes closed form ({why}), got {got}"),
            ))
        };
        let m = |i: usize| &rows[i];
        if m(1).sin_alpha.abs() <= TOL {
            return fail(
                1,
                "alpha must not be 0 or 180 deg",
                "joint 2 axis not parallel to joint 1",
                format!("{} deg", deg(m(1).alpha)),
            );
        }
        for (i, why) in [
            (2, "joint 3 axis parallel to joint 2"),
            (3, "joint 4 axis parallel to joint 3"),
        ] {
            if m(i).sin_alpha.abs() > TOL {
                return fail(
                    i,
                    "alpha must be 0 or 180 deg",
                    why,
                    format!("{} deg", deg(m(i).alpha)),
                );
            }
            if m(i).a.abs() <= TOL {
                return fail(
                    i,
                    "a must be non-zero",
                    "a link between parallel axes",
                    format!("{} m", m(i).a),
                );
            }
        }
        for (i, why) in [
            (4, "joint 5 axis perpendicular to joint 4"),
            (5, "joint 6 axis perpendicular to joint 5"),
        ] {
            if m(i).cos_alpha.abs() > TOL {
                return fail(
                    i,
                    "alpha must be +-90 deg",
                    why,
                    format!("{} deg", deg(m(i).alpha)),
                );
            }
        }
        if m(5).a.abs() > TOL {
            return fail(
                5,
                "a must be 0",
                "joint 6 axis meets joint 5's",
                format!("{} m", m(5).a),
            );
        }
        let sgn = |v: f64| v.signum();
        let (c2, c3) = (sgn(m(2).cos_alpha), sgn(m(3).cos_alpha));
        let (s4, s5) = (sgn(m(4).sin_alpha), sgn(m(5).sin_alpha));
        let (sa0, ca0) = (m(0).sin_alpha, m(0).cos_alpha);
        let base = Frame {
            r: rot_x(sa0, ca0),
            p: Vector3::new(m(0).a, 0.0, 0.0),
        };
        Ok(ThreeParallel {
            base_inv: base.inverse(),
            d1: m(0).d,
            s1: m(1).sin_alpha,
            c1: m(1).cos_alpha,
            x1: rot_x(m(1).sin_alpha, m(1).cos_alpha),
            a1: m(1).a,
            a2: m(2).a,
            a3: m(3).a,
            c2,
            c23: c2 * c3,
            lateral: m(1).d + c2 * m(2).d + c2 * c3 * m(3).d,
            s4,
            s5,
            a4: m(4).a,
            d5: m(4).d,
            d6: m(5).d,
            x234: rot_x(0.0, c2 * c3) * rot_x(s4, 0.0),
            x5: rot_x(s5, 0.0),
            offsets: std::array::from_fn(|i| m(i).theta_offset),
            ranges: Ranges::empty(),
        })
    }

    /// Every solution within the joint limits for the flange pose `flange` (frame 6 in the base
    /// frame, MDH frame 0), into `out` (emptied first); every representation `q + 2 pi k` that
    /// fits the limits is listed.
    ///
    /// # Arguments
    /// * `model` - the arm the solver was built for (names the joints in messages).
    /// * `q_ref` - reference joint angles (rad): the free angle at singular poses.
    ///
    /// # Returns
    /// The [`IkStatus`]: the count, or why there is no solution.
    pub(crate) fn solve_into(
        &self,
        model: &Model,
        flange: &Frame,
        q_ref: &[f64],
        out: &mut IkSolutions,
    ) -> IkStatus {
        let b = self.branches(flange, q_ref);
        if b.len == 0 {
            out.clear();
            return IkStatus::OutOfReach(match b.unreachable {
                Some(Unreachable::InsideOffset { distance, offset }) => format!(
                    "the wrist point is {distance:.4} m from the joint 1 axis, inside the lateral offset of {offset:.4} m"
                ),
                Some(Unreachable::OutOfReach { distance, min, max }) => format!(
                    "joint 4's axis would be {distance:.4} m from joint 2's, the two links reach {min:.4} to {max:.4} m"
                ),
                None => "no branch reaches the pose".to_string(),
            });
        }
        let mut f = Filter::new(&self.ranges, out);
        f.add_all(&b.q[..b.len], out);
        f.finish(model, out)
    }

    /// Every closed-form solution for `flange` (frame 6 in frame 0), before the limits.
    pub(crate) fn branches(&self, flange: &Frame, q_ref: &[f64]) -> Branches {
        let mut out = Branches {
            q: [[0.0; 6]; 8],
            len: 0,
            unreachable: None,
        };
        // the wrist point o5, in the frame before joint 1's rotation, from frame 1's origin
        let o5 = flange.p - flange.r.column(2) * self.d6;
        let mut p = self.base_inv.r * o5 + self.base_inv.p;
        p.z -= self.d1;
        // its distance along the parallel axes is the lateral offset:
        // s1 r sin(t1 - psi) = lateral - c1 pz
        let k = (self.lateral - self.c1 * p.z) / self.s1;
        let r = (p.x * p.x + p.y * p.y).sqrt();
        let shoulders: [(f64, f64, f64); 2] = if r < SING && k.abs() < SING {
            let t = q_ref[0] + self.offsets[0];
            let (s, c) = t.sin_cos();
            [(t, s, c), (t + PI, -s, -c)]
        } else {
            if r < k.abs() * (1.0 - 1e-14) {
                out.unreachable = Some(Unreachable::InsideOffset {
                    distance: r,
                    offset: k.abs(),
                });
                return out;
            }
            let psi = atan2(p.y, p.x);
            let sg = (k / r).clamp(-1.0, 1.0);
            let (g, cg) = (sg.asin(), (1.0 - sg * sg).sqrt());
            let (sp, cp) = (p.y / r, p.x / r);
            [
                (psi + g, sp * cg + cp * sg, cp * cg - sp * sg),
                (psi + PI - g, -(sp * cg - cp * sg), -(cp * cg + sp * sg)),
            ]
        };
        for &(t1, s, c) in &shoulders {
            let rz1 = rot_z(s, c);
            // the frame the parallel joints turn in: RotX(a0) Rz(t1) RotX(a1), from frame 1's
            // origin; n = its rotation to the flange's = Rz(phi) X234 Rz(t5) X5 Rz(t6)
            let f = rz1 * self.x1;
            let n = (self.base_inv.r.transpose() * f).transpose() * flange.r;
            let w = f.transpose() * p;
            self.wrists(&n, t1, w.x - self.a1, w.y, q_ref, &mut out);
        }
        if out.len > 0 {
            out.unreachable = None;
        }
        out
    }

    /// The wrist choices for shoulder angle `t1` (MDH angle, rad), each with its elbows; `(wx,
    /// wy)` is the wrist point in the plane of the parallel joints, from joint 2's axis (m).
    fn wrists(
        &self,
        n: &Matrix3<f64>,
        t1: f64,
        wx: f64,
        wy: f64,
        q_ref: &[f64],
        out: &mut Branches,
    ) {
        let c5 = -self.c23 * self.s4 * self.s5 * n[(2, 2)];
        let hyp = (n[(2, 0)] * n[(2, 0)] + n[(2, 1)] * n[(2, 1)]).sqrt();
        let k6 = self.c23 * self.s4;
        // within the near-singular zone q6 is pulled towards the reference's, as the OPW
        // class's q4 (see `opw::WRIST_TILT`): the pose fixes q6 only to (its error) / |sin q5|,
        // and another q6, Delta away, with the sum angle refitted, tilts the tool by at most
        // |sin q5| |sin Delta|
        let pull = if hyp >= WRIST_NEAR {
            0.0
        } else if hyp > 0.0 {
            WRIST_TILT * (1.0 / hyp - 1.0 / WRIST_NEAR)
        } else {
            f64::INFINITY
        };
        let t6_ref = q_ref[5] + self.offsets[5];
        for sign in [1.0, -1.0] {
            let t5 = atan2(sign * hyp, c5);
            let mut t6 = if hyp > 0.0 {
                atan2(-sign * k6 * n[(2, 1)], sign * k6 * n[(2, 0)])
            } else {
                t6_ref
            };
            let phi = if hyp < WRIST_NEAR {
                t6 += wrap(t6_ref - t6).clamp(-pull, pull);
                self.residual_phi(n, t5, t6)
            } else {
                atan2(sign * self.s5 * n[(1, 2)], sign * self.s5 * n[(0, 2)])
            };
            self.elbows(t1, phi, t5, t6, wx, wy, out);
        }
    }

    /// The sum angle `phi` from what is left of the rotation: `Rz(phi) = n (X234 Rz(t5) X5
    /// Rz(t6))^T`.
    fn residual_phi(&self, n: &Matrix3<f64>, t5: f64, t6: f64) -> f64 {
        let (s5, c5) = t5.sin_cos();
        let (s6, c6) = t6.sin_cos();
        let m = self.x234 * rot_z(s5, c5) * self.x5 * rot_z(s6, c6);
        let rest = n * m.transpose();
        atan2(rest[(1, 0)], rest[(0, 0)])
    }

    /// The one or two elbows for the sum angle `phi` (rad), each pushed as a raw solution.
    #[allow(clippy::too_many_arguments)]
    fn elbows(&self, t1: f64, phi: f64, t5: f64, t6: f64, wx: f64, wy: f64, out: &mut Branches) {
        // joint 4's axis: the wrist point minus the offsets of frame 5 in frame 4,
        // Rz(phi) X23 (a4, -s4 d5, 0)
        let (sp, cp) = phi.sin_cos();
        let (ox, oy) = (self.a4, -self.c23 * self.s4 * self.d5);
        let vx = wx - (cp * ox - sp * oy);
        let vy = wy - (sp * ox + cp * oy);
        let (a2, a3) = (self.a2, self.a3);
        let d2 = vx * vx + vy * vy;
        let kappa = (d2 - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
        if kappa.abs() > 1.0 + 1e-12 {
            if out.unreachable.is_none() {
                out.unreachable = Some(Unreachable::OutOfReach {
                    distance: d2.sqrt(),
                    min: (a2.abs() - a3.abs()).abs(),
                    max: a2.abs() + a3.abs(),
                });
            }
            return;
        }
        let kc = kappa.clamp(-1.0, 1.0);
        let ac = kc.acos();
        let sac = (1.0 - kc * kc).sqrt();
        let along = atan2(vy, vx);
        let one = [(0.0, 0.0)];
        let two = [(ac, sac), (-ac, -sac)];
        let choices: &[(f64, f64)] = if ac < SING { &one } else { &two };
        for &(beta, sb) in choices {
            // beta = c2 t3, the angle between the two links in the plane
            let t2 = along - atan2(a3 * sb, a2 + a3 * kc);
            let t3 = self.c2 * beta;
            let t4 = self.c23 * (phi - t2 - beta);
            let o = &self.offsets;
            if out.len < 8 {
                out.q[out.len] = [
                    wrap(t1 - o[0]),
                    wrap(t2 - o[1]),
                    wrap(t3 - o[2]),
                    wrap(t4 - o[3]),
                    wrap(t5 - o[4]),
                    wrap(t6 - o[5]),
                ];
                out.len += 1;
            }
        }
    }
}
