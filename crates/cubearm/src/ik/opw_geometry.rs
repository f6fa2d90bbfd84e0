//! The OPW class (Pieper's three-axis wrist on an arm whose joints 2 and 3 are parallel): its
//! recogniser and the closed form's constants, derived from the MDH rows.

use super::select::Ranges;
use crate::model::{Frame, JointKind, Model};
use nalgebra::{Matrix3, Vector3};

/// Joints of an OPW arm.
pub(crate) const OPW_DOF: usize = 6;

/// Constants of the closed-form solution, derived from the six MDH rows (Craig's convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpwGeometry {
    /// The fixed part of row 1, `RotX(alpha_0) TransX(a_0)`.
    pub base: Frame,
    /// `d_1`, m.
    pub d1: f64,
    /// `a_1`, m.
    pub a1: f64,
    /// `sin(alpha_1)` (+-1).
    pub s1: f64,
    /// Offset of the wrist centre along the joint 2 axis, `d_2 + cos(alpha_2) d_3`, m.
    pub lateral: f64,
    /// `a_2`, the upper arm, m.
    pub a2: f64,
    /// `cos(alpha_2)` (+-1).
    pub c2: f64,
    /// Elbow-to-wrist distance in the arm plane, `hypot(a_3, d_4)`, m.
    pub forearm: f64,
    /// Angle of the forearm in frame 3, `atan2(sin(alpha_3) d_4, a_3)`, rad.
    pub forearm_angle: f64,
    /// `sin(forearm_angle)`, `cos(forearm_angle)`.
    pub sin_forearm: f64,
    /// See `sin_forearm`.
    pub cos_forearm: f64,
    /// `sin(alpha_3)`, `sin(alpha_4)`, `sin(alpha_5)` (+-1 each).
    pub s_wrist: [f64; 3],
    /// `d_6`, wrist centre to flange along z_6, m.
    pub d6: f64,
    /// Joint angle offsets, rad.
    pub offsets: [f64; OPW_DOF],
    /// `RotX(alpha_1)`.
    pub x1: Matrix3<f64>,
    /// `RotX(alpha_2) RotX(alpha_3)`: with joint 2 and 3 axes parallel, `RotX(alpha_2) Rz(t3) =
    /// Rz(cos(alpha_2) t3) RotX(alpha_2)`, so R_03 RotX(alpha_3) needs one rotation about z.
    pub x23: Matrix3<f64>,
    /// `a_3`, m.
    pub a3: f64,
    /// `sin(alpha_3) d_4`, m.
    pub sd4: f64,
    /// The joints' position ranges, for the limit filter.
    pub(crate) ranges: Ranges<OPW_DOF>,
}

const TOL: f64 = 1e-9;

fn rot_x(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// The first test of both 6-joint closed forms: six joints, all revolute; else which joint
/// (0-based, if one) breaks it and how.
pub(crate) fn six_revolute_joints(model: &Model) -> Result<(), (Option<usize>, String)> {
    let joints = &model.joints;
    if joints.len() != OPW_DOF {
        return Err((
            None,
            format!(
                "the closed form is for 6 joints, the arm has {}",
                joints.len()
            ),
        ));
    }
    if let Some(i) = joints.iter().position(|j| j.kind != JointKind::Revolute) {
        return Err((
            Some(i),
            "the closed form needs revolute joints, this one is prismatic".into(),
        ));
    }
    Ok(())
}

impl OpwGeometry {
    /// Recognises the class from the geometry (never from a name) and derives the constants,
    /// or says which joint breaks the class and how (its 0-based index, if one does).
    pub fn from_model(model: &Model) -> Result<Self, (Option<usize>, String)> {
        six_revolute_joints(model)?;
        Self::from_rows(model).map_err(|(i, m)| (Some(i), m))
    }

    /// The constants of six revolute rows; the error names the joint (0-based) whose row breaks
    /// the class.
    fn from_rows(model: &Model) -> Result<Self, (usize, String)> {
        let joints = &model.joints;
        let m = |i: usize| &joints[i].mdh;
        let deg = |x: f64| x.to_degrees();
        let right = |i: usize, why: &str| -> Result<f64, (usize, String)> {
            if m(i).cos_alpha.abs() > TOL {
                return Err((
                    i,
                    format!(
                        "alpha must be +-90 deg for the closed-form IK ({why}), got {} deg",
                        deg(m(i).alpha)
                    ),
                ));
            }
            Ok(m(i).sin_alpha.signum())
        };
        let s1 = right(1, "joint 2 axis perpendicular to joint 1")?;
        if m(2).sin_alpha.abs() > TOL {
            return Err((
                2,
                format!(
                    "alpha must be 0 or 180 deg for the closed-form IK (joint 3 axis parallel to joint 2), got {} deg",
                    deg(m(2).alpha)
                ),
            ));
        }
        let s3 = right(3, "spherical wrist")?;
        let s4 = right(4, "spherical wrist")?;
        let s5 = right(5, "spherical wrist")?;
        for (i, name, v) in [(4, "a", m(4).a), (4, "d", m(4).d), (5, "a", m(5).a)] {
            if v.abs() > TOL {
                return Err((
                    i,
                    format!("{name} must be 0 for a spherical wrist (closed-form IK), got {v} m"),
                ));
            }
        }
        let a2 = m(2).a;
        if a2.abs() <= TOL {
            return Err((
                2,
                "a (the upper arm a_2) must be non-zero for the closed-form IK".into(),
            ));
        }
        let (a3, d4) = (m(3).a, m(3).d);
        let forearm = a3.hypot(d4);
        if forearm <= TOL {
            return Err((
                3,
                "a_3 and d_4 are both zero: the wrist centre is on the elbow axis".into(),
            ));
        }
        let (sa0, ca0) = (m(0).sin_alpha, m(0).cos_alpha);
        Ok(OpwGeometry {
            base: Frame {
                r: Matrix3::new(1.0, 0.0, 0.0, 0.0, ca0, -sa0, 0.0, sa0, ca0),
                p: Vector3::new(m(0).a, 0.0, 0.0),
            },
            d1: m(0).d,
            a1: m(1).a,
            s1,
            lateral: m(1).d + m(2).cos_alpha.signum() * m(2).d,
            a2,
            c2: m(2).cos_alpha.signum(),
            forearm,
            forearm_angle: (s3 * d4).atan2(a3),
            sin_forearm: (s3 * d4).atan2(a3).sin(),
            cos_forearm: (s3 * d4).atan2(a3).cos(),
            s_wrist: [s3, s4, s5],
            d6: m(5).d,
            offsets: std::array::from_fn(|i| m(i).theta_offset),
            x1: rot_x(m(1).sin_alpha, m(1).cos_alpha),
            x23: rot_x(m(2).sin_alpha, m(2).cos_alpha) * rot_x(m(3).sin_alpha, m(3).cos_alpha),
            a3,
            sd4: s3 * d4,
            ranges: Ranges::of(model),
        })
    }
}
