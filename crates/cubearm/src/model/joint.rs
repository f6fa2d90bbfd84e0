//! One joint of the chain: its MDH row, its kind, its limits, the optional motor model, the link it
//! moves and that link's collision boxes.

use super::Inertial;
use nalgebra::{Matrix3, Vector3};

/// Whether the joint turns or slides along its z axis.
///
/// A **continuous** joint (a revolute joint without position limits, URDF's `continuous`) is a
/// [`JointKind::Revolute`] joint whose limits are `q_min = -inf`, `q_max = +inf`
/// ([`JointLimits::is_continuous`]): kinematics and dynamics treat it as any revolute joint, IK
/// returns its angle in `(-pi, pi]`, and a robot file writes it as `type = "continuous"` without
/// `q_min` / `q_max`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum JointKind {
    /// The joint variable (rad) adds to the MDH `theta`: `RotZ(theta_offset + q)`.
    #[default]
    Revolute,
    /// The joint variable (m) adds to the MDH `d`: `TransZ(d + q)`.
    Prismatic,
}

impl JointKind {
    /// `"revolute"` or `"prismatic"`.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        }
    }

    /// Unit of the joint variable: `"rad"` or `"m"`.
    pub fn unit(self) -> &'static str {
        match self {
            JointKind::Revolute => "rad",
            JointKind::Prismatic => "m",
        }
    }
}

/// One modified Denavit-Hartenberg row (Craig's convention):
/// `T_{i-1,i} = RotX(alpha) TransX(a) RotZ(theta) TransZ(d)`, with `theta = theta_offset + q` for
/// a revolute joint and `d + q` in place of `d` for a prismatic one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MdhRow {
    /// `alpha_{i-1}`, the twist about x_{i-1}, rad.
    pub alpha: f64,
    /// `a_{i-1}`, the distance along x_{i-1}, m.
    pub a: f64,
    /// `d_i`, the offset along z_i, m.
    pub d: f64,
    /// Constant added to the joint angle, rad (the fixed `theta` of a prismatic joint).
    pub theta_offset: f64,
    /// `sin(alpha)`, exact (0, +-1) for multiples of 90 degrees.
    pub sin_alpha: f64,
    /// `cos(alpha)`, exact (0, +-1) for multiples of 90 degrees.
    pub cos_alpha: f64,
}

impl MdhRow {
    /// A row from its four parameters (rad, m, m, rad).
    pub fn new(alpha: f64, a: f64, d: f64, theta_offset: f64) -> Self {
        let (s, c) = exact_sin_cos(alpha);
        MdhRow {
            alpha,
            a,
            d,
            theta_offset,
            sin_alpha: s,
            cos_alpha: c,
        }
    }
}

/// sin and cos, snapped to exact 0 and +-1 within 4 ulp so that right-angle twists given in
/// degrees or radians give exactly orthogonal frames.
pub(crate) fn exact_sin_cos(x: f64) -> (f64, f64) {
    let snap = |v: f64| {
        if v.abs() < 1e-15 {
            0.0
        } else if (v.abs() - 1.0).abs() < 1e-15 {
            v.signum()
        } else {
            v
        }
    };
    let (s, c) = x.sin_cos();
    (snap(s), snap(c))
}

/// The limits every planner needs (Ruckig-style: units in every field; rad for a revolute joint,
/// m for a prismatic one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit, rad (revolute) or m (prismatic); `-inf` for a continuous joint.
    pub q_min: f64,
    /// Upper position limit, rad or m; `+inf` for a continuous joint.
    pub q_max: f64,
    /// Largest |velocity|, rad/s or m/s.
    pub velocity: f64,
    /// Largest |acceleration|, rad/s^2 or m/s^2.
    pub acceleration: f64,
    /// Largest |jerk|, rad/s^3 or m/s^3.
    pub jerk: f64,
    /// Largest |effort|: torque (N m) of a revolute joint, force (N) of a prismatic one.
    pub effort: f64,
}

impl JointLimits {
    /// Whether the joint has no position limits (a continuous revolute joint).
    pub fn is_continuous(&self) -> bool {
        self.q_min == f64::NEG_INFINITY && self.q_max == f64::INFINITY
    }
}

/// The optional motor model of the module that drives a joint (the paper's Table V): only the
/// current limit of the planner, the motor-current functions and the PowerCube plant need it.
///
/// Current model: `I = igap + kb * gear_ratio * |qd| + km * |tau| / gear_ratio` (motor-side
/// velocity and torque, see `shared/paper-notes.md`).
#[derive(Debug, Clone, PartialEq)]
pub struct Motor {
    /// Module type, e.g. `PR-090`.
    pub module: String,
    /// Largest current of the module, A.
    pub max_current: f64,
    /// Gear ratio (motor turns per joint turn), e.g. 161.
    pub gear_ratio: f64,
    /// Current that does not yet move the unloaded motor, A.
    pub igap: f64,
    /// Current per motor-side velocity, s A / rad.
    pub kb: f64,
    /// Current per motor-side torque, A / (N m).
    pub km: f64,
}

/// Joint friction: `tau_f = viscous * qd + coulomb * sign(qd)` (zero in the paper).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Friction {
    /// Viscous coefficient, N m s / rad (N s / m for a prismatic joint).
    pub viscous: f64,
    /// Coulomb friction, N m (N for a prismatic joint).
    pub coulomb: f64,
}

/// An oriented box fixed in a link frame (or the base frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obb {
    /// Centre in the frame it is attached to, m.
    pub center: Vector3<f64>,
    /// Rotation of the box axes in that frame.
    pub rotation: Matrix3<f64>,
    /// Full edge lengths along the box axes, m.
    pub size: Vector3<f64>,
}

/// One joint with the link it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name, e.g. `joint1` (unique within a model).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The MDH row that places this joint's frame.
    pub mdh: MdhRow,
    /// Position, velocity, acceleration, jerk and effort limits.
    pub limits: JointLimits,
    /// The motor model, if known.
    pub motor: Option<Motor>,
    /// Mass properties of the link in the joint's frame.
    pub link: Inertial,
    /// Friction of the joint.
    pub friction: Friction,
    /// Collision boxes fixed in the link frame.
    pub boxes: Vec<Obb>,
}

impl Joint {
    /// A revolute joint with the given row and limits, no motor model, a massless link, no
    /// friction and no boxes: a starting point for models built in code.
    pub fn revolute(name: &str, mdh: MdhRow, limits: JointLimits) -> Joint {
        Joint {
            name: name.to_string(),
            kind: JointKind::Revolute,
            mdh,
            limits,
            motor: None,
            link: Inertial::zero(),
            friction: Friction::default(),
            boxes: Vec::new(),
        }
    }
}
