//! The `Robot`: the constant description every algorithm reads.

use super::Inertial;
use crate::dynamics::RneaModel;
use crate::error::{Error, Result};
use crate::ik::OpwGeometry;
use nalgebra::{Matrix3, Vector3};

/// Number of joints of every arm cubearm handles.
pub const DOF: usize = 6;

/// One modified Denavit-Hartenberg row (Craig's convention):
/// `T_{i-1,i} = RotX(alpha) TransX(a) RotZ(theta_offset + q_i) TransZ(d)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MdhRow {
    /// `alpha_{i-1}`, the twist about x_{i-1}, rad.
    pub alpha: f64,
    /// `a_{i-1}`, the distance along x_{i-1}, m.
    pub a: f64,
    /// `d_i`, the offset along z_i, m.
    pub d: f64,
    /// Constant added to the joint variable, rad.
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
fn exact_sin_cos(x: f64) -> (f64, f64) {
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

/// The limits and motor model of the module that drives one joint (Tables II and V).
#[derive(Debug, Clone, PartialEq)]
pub struct Actuator {
    /// Module type, e.g. `PR-090`.
    pub module: String,
    /// Largest joint velocity, rad/s.
    pub max_velocity: f64,
    /// Largest joint acceleration, rad/s^2.
    pub max_acceleration: f64,
    /// Largest joint jerk, rad/s^3 (not in the paper: a documented default).
    pub max_jerk: f64,
    /// Largest current of the module, A.
    pub max_current: f64,
    /// Largest output torque, N m.
    pub max_torque: f64,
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
    /// Viscous coefficient, N m s / rad.
    pub viscous: f64,
    /// Coulomb friction torque, N m.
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
    /// Name, e.g. `joint1`.
    pub name: String,
    /// The MDH row that places this joint's frame.
    pub mdh: MdhRow,
    /// Lower joint limit, rad.
    pub q_min: f64,
    /// Upper joint limit, rad.
    pub q_max: f64,
    /// The module driving the joint.
    pub actuator: Actuator,
    /// Mass properties of the link in the joint's frame.
    pub link: Inertial,
    /// Friction of the joint.
    pub friction: Friction,
    /// Collision boxes fixed in the link frame.
    pub boxes: Vec<Obb>,
}

/// The constant description of a 6-joint serial arm.
///
/// [`Robot::new`] (and [`Robot::with_payload`]) also derive what the algorithms precompute from
/// the MDH rows and the links (the closed-form IK geometry, link 6 with the payload, the
/// inverse dynamics constants): build a changed arm through them rather than by writing the
/// `joints` or `payload` fields. Gravity and friction are read as they are at each call.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Name, e.g. `powercube6`.
    pub name: String,
    /// One line about the arm.
    pub description: String,
    /// The six joints, base to flange.
    pub joints: [Joint; DOF],
    /// Gravity in the base frame, m/s^2 (e.g. `[0, 0, -9.81]`).
    pub gravity: Vector3<f64>,
    /// A payload fixed to the flange (frame 6), if any.
    pub payload: Option<Inertial>,
    /// Collision boxes fixed in the base frame (the base and its support).
    pub base_boxes: Vec<Obb>,
    /// Closed-form IK geometry derived from the MDH rows.
    pub(crate) opw: OpwGeometry,
    /// Link 6 with the payload merged in (what the dynamics uses).
    pub(crate) link6_with_payload: Inertial,
    /// The constants of the inverse dynamics recursion (MDH rows and links, link 6 with the
    /// payload).
    pub(crate) rnea: RneaModel,
}

impl Robot {
    /// Builds a robot from its parts and validates it.
    ///
    /// # Errors
    /// [`Error::Model`] naming the joint and the field: non-finite numbers, `q_min >= q_max`,
    /// non-positive actuator limits, inconsistent inertia, or a geometry the closed-form IK
    /// cannot solve.
    pub fn new(
        name: String,
        description: String,
        joints: [Joint; DOF],
        gravity: Vector3<f64>,
        payload: Option<Inertial>,
        base_boxes: Vec<Obb>,
        origin: &str,
    ) -> Result<Self> {
        let err = |key: String, message: String| Error::Model {
            origin: origin.to_string(),
            key,
            message,
        };
        for (i, j) in joints.iter().enumerate() {
            let at = |field: &str| format!("joint {} ({}) {field}", i + 1, j.name);
            if j.q_min.partial_cmp(&j.q_max) != Some(std::cmp::Ordering::Less) {
                return Err(err(
                    at("q_min"),
                    format!(
                        "q_min must be < q_max, got {} >= {} deg",
                        j.q_min.to_degrees(),
                        j.q_max.to_degrees()
                    ),
                ));
            }
            let a = &j.actuator;
            for (field, v) in [
                ("actuator.max_velocity", a.max_velocity),
                ("actuator.max_acceleration", a.max_acceleration),
                ("actuator.max_jerk", a.max_jerk),
                ("actuator.max_current", a.max_current),
                ("actuator.max_torque", a.max_torque),
                ("actuator.gear_ratio", a.gear_ratio),
            ] {
                if v.is_nan() || v <= 0.0 {
                    return Err(err(at(field), format!("must be > 0, got {v}")));
                }
            }
            for (field, v) in [
                ("actuator.igap", a.igap),
                ("actuator.kb", a.kb),
                ("actuator.km", a.km),
                ("friction.viscous", j.friction.viscous),
                ("friction.coulomb", j.friction.coulomb),
            ] {
                if v.is_nan() || v < 0.0 {
                    return Err(err(at(field), format!("must be >= 0, got {v}")));
                }
            }
            j.link.check().map_err(|m| err(at("link"), m))?;
        }
        if let Some(p) = &payload {
            p.check().map_err(|m| err("payload".into(), m))?;
        }
        let opw = OpwGeometry::from_joints(&joints).map_err(|(joint, m)| {
            err(
                format!("joint {} ({}) mdh", joint + 1, joints[joint].name),
                m,
            )
        })?;
        let link6 = joints[DOF - 1].link;
        let link6_with_payload = payload.map_or(link6, |p| link6.combine(&p));
        let rnea = RneaModel::new(&joints, &link6_with_payload);
        Ok(Robot {
            name,
            description,
            joints,
            gravity,
            payload,
            base_boxes,
            opw,
            link6_with_payload,
            rnea,
        })
    }

    /// The paper's arm, built in (`robots/powercube6.toml`).
    pub fn powercube6() -> Self {
        Self::builtin("powercube6").expect("the built-in powercube6 file is valid")
    }

    /// The PUMA 560 in Craig's MDH form, built in (`robots/puma560.toml`).
    pub fn puma560() -> Self {
        Self::builtin("puma560").expect("the built-in puma560 file is valid")
    }

    /// A built-in robot by name (see [`super::builtin_names`]).
    pub fn builtin(name: &str) -> Result<Self> {
        let text = super::builtin_toml(name).ok_or_else(|| Error::Model {
            origin: "builtin".into(),
            key: "name".into(),
            message: format!(
                "no built-in robot {name:?}; there are {:?}",
                super::builtin_names()
            ),
        })?;
        Self::from_toml(text, &format!("{name}.toml"))
    }

    /// Lower joint limits, rad.
    pub fn q_min(&self) -> [f64; DOF] {
        std::array::from_fn(|i| self.joints[i].q_min)
    }

    /// Upper joint limits, rad.
    pub fn q_max(&self) -> [f64; DOF] {
        std::array::from_fn(|i| self.joints[i].q_max)
    }

    /// Whether every joint of `q` (rad) is within its limits, with a tolerance `tol` (rad).
    pub fn within_limits(&self, q: &[f64; DOF], tol: f64) -> bool {
        self.joints
            .iter()
            .zip(q)
            .all(|(j, &v)| v >= j.q_min - tol && v <= j.q_max + tol)
    }

    /// A copy of the robot with `payload` fixed to the flange (replaces any earlier one).
    pub fn with_payload(&self, payload: Inertial) -> Result<Self> {
        let mut r = self.clone();
        payload.check().map_err(|m| Error::Model {
            origin: self.name.clone(),
            key: "payload".into(),
            message: m,
        })?;
        r.payload = Some(payload);
        r.link6_with_payload = r.joints[DOF - 1].link.combine(&payload);
        r.rnea = RneaModel::new(&r.joints, &r.link6_with_payload);
        Ok(r)
    }
}
