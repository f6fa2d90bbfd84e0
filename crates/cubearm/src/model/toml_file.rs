//! Reading a robot file: TOML, every key checked, paper units converted to SI.
//!
//! The format is described in `robots/powercube6.toml` and the README's "Robot files" section.
//! Per joint: the MDH row and position limits at the joint's top level, `[joint.limits]`
//! (velocity, acceleration, jerk, effort), the optional `[joint.motor]`, `[joint.link]`,
//! `[joint.friction]` and `[[joint.box]]`. `[[collision.skip]]` lists body pairs the
//! self-collision check never tests. The older `[joint.actuator]` table (limits and motor
//! in one) is still read.

use super::toml_section::{Section, Units};
use super::{
    parse_body_name, rpy_to_matrix, Frame, Friction, Inertial, Joint, JointKind, JointLimits,
    MdhRow, Model, Motor, Obb, SkipPair,
};
use crate::error::{Error, Result};
use nalgebra::{Matrix3, Vector3};
use toml::{Table, Value};

const DEG: f64 = std::f64::consts::PI / 180.0;
const ANGLE: Units = &[("", 1.0), ("_deg", DEG)];
const LENGTH: Units = &[("", 1.0), ("_cm", 0.01), ("_mm", 0.001)];
const INERTIA: Units = &[("", 1.0), ("_cm2kg", 1e-4)];
const PLAIN: Units = &[("", 1.0)];

/// Units of a joint variable and its derivatives: position, velocity, acceleration, jerk.
fn joint_units(kind: JointKind) -> [Units; 4] {
    match kind {
        JointKind::Revolute => [
            ANGLE,
            &[("", 1.0), ("_deg_s", DEG)],
            &[("", 1.0), ("_deg_s2", DEG)],
            &[("", 1.0), ("_deg_s3", DEG)],
        ],
        JointKind::Prismatic => [
            &[("", 1.0), ("_mm", 1e-3)],
            &[("", 1.0), ("_mm_s", 1e-3)],
            &[("", 1.0), ("_mm_s2", 1e-3)],
            &[("", 1.0), ("_mm_s3", 1e-3)],
        ],
    }
}

fn inertia_table(s: &mut Section, base: &str) -> Result<Matrix3<f64>> {
    let Some((key, value, factor)) = s.pick(base, INERTIA)? else {
        return Err(s.missing(base, INERTIA));
    };
    let Value::Table(t) = value else {
        return Err(s.err(&key, "expected a table { xx, yy, zz, xy, xz, yz }"));
    };
    let mut it = Section {
        origin: s.origin,
        path: format!("{}.{key}", s.path),
        table: t,
    };
    let mut get = |k: &str| it.quantity(k, PLAIN).map(|v| v * factor);
    let (xx, yy, zz) = (get("xx")?, get("yy")?, get("zz")?);
    let (xy, xz, yz) = (get("xy")?, get("xz")?, get("yz")?);
    it.finish(&["xx", "yy", "zz", "xy", "xz", "yz"])?;
    Ok(Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz))
}

fn inertial(s: &mut Section) -> Result<Inertial> {
    let mass = s.quantity("mass", PLAIN)?;
    let com = s.vec3("com", LENGTH)?;
    let inertia = inertia_table(s, "inertia")?;
    Ok(Inertial { mass, com, inertia })
}

fn obb(mut s: Section) -> Result<Obb> {
    let center = s.vec3("center", LENGTH)?;
    let size = s.vec3("size", LENGTH)?;
    let rpy = s.opt_vec3("rpy", ANGLE)?.unwrap_or_else(Vector3::zeros);
    if let Some(i) = size.iter().position(|v| v.is_nan() || *v <= 0.0) {
        return Err(s.err(
            "size",
            format!("every edge must be > 0, got {} at [{i}]", size[i]),
        ));
    }
    s.finish(&["center(_cm|_mm)", "size(_cm|_mm)", "rpy(_deg)"])?;
    Ok(Obb {
        center,
        rotation: rpy_to_matrix(rpy.x, rpy.y, rpy.z),
        size,
    })
}

/// A `[base]` or `[tool]` table: `xyz` (m, or `_cm`, `_mm`) and `rpy` (rad, or `_deg`, URDF's
/// roll-pitch-yaw), both optional (zero).
fn frame(mut s: Section) -> Result<Frame> {
    let p = s.opt_vec3("xyz", LENGTH)?.unwrap_or_else(Vector3::zeros);
    let rpy = s.opt_vec3("rpy", ANGLE)?.unwrap_or_else(Vector3::zeros);
    s.finish(&["xyz(_cm|_mm)", "rpy(_deg)"])?;
    Ok(Frame {
        r: rpy_to_matrix(rpy.x, rpy.y, rpy.z),
        p,
    })
}

/// `[joint.limits]`, or the limit keys of the older `[joint.actuator]` (same names).
fn limits(s: &mut Section, kind: JointKind, q: (f64, f64)) -> Result<JointLimits> {
    let [_, vel, acc, jerk] = joint_units(kind);
    let effort = match kind {
        JointKind::Revolute => "max_torque",
        JointKind::Prismatic => "max_force",
    };
    Ok(JointLimits {
        q_min: q.0,
        q_max: q.1,
        velocity: s.quantity("max_velocity", vel)?,
        acceleration: s.quantity("max_acceleration", acc)?,
        jerk: s.quantity("max_jerk", jerk)?,
        effort: s.quantity(effort, PLAIN)?,
    })
}

/// `[joint.motor]`, or the motor keys of the older `[joint.actuator]` (same names).
fn motor(s: &mut Section) -> Result<Motor> {
    Ok(Motor {
        module: s.string("module")?,
        max_current: s.quantity("max_current", PLAIN)?,
        gear_ratio: s.quantity("gear_ratio", PLAIN)?,
        igap: s.quantity("igap", PLAIN)?,
        kb: s.quantity("kb", PLAIN)?,
        km: s.quantity("km", PLAIN)?,
    })
}

const MOTOR_KEYS: [&str; 6] = ["module", "max_current", "gear_ratio", "igap", "kb", "km"];

fn limit_keys(kind: JointKind) -> [&'static str; 4] {
    match kind {
        JointKind::Revolute => [
            "max_velocity(_deg_s)",
            "max_acceleration(_deg_s2)",
            "max_jerk(_deg_s3)",
            "max_torque",
        ],
        JointKind::Prismatic => [
            "max_velocity(_mm_s)",
            "max_acceleration(_mm_s2)",
            "max_jerk(_mm_s3)",
            "max_force",
        ],
    }
}

/// The joint's `type`: revolute (default), prismatic, or continuous (revolute without position
/// limits).
fn joint_type(s: &mut Section) -> Result<(JointKind, bool)> {
    match s.opt_string("type")?.as_deref() {
        None | Some("revolute") => Ok((JointKind::Revolute, false)),
        Some("prismatic") => Ok((JointKind::Prismatic, false)),
        Some("continuous") => Ok((JointKind::Revolute, true)),
        Some(other) => Err(s.err(
            "type",
            format!("expected \"revolute\", \"prismatic\" or \"continuous\", got {other:?}"),
        )),
    }
}

fn joint(mut s: Section, index: usize) -> Result<Joint> {
    let name = s
        .opt_string("name")?
        .unwrap_or_else(|| format!("joint{}", index + 1));
    s.path = format!("joint {} ({name})", index + 1);
    let (kind, continuous) = joint_type(&mut s)?;
    let alpha = s.quantity("alpha", ANGLE)?;
    let a = s.quantity("a", LENGTH)?;
    let d = s.quantity("d", LENGTH)?;
    let theta_offset = s.opt_quantity("theta_offset", ANGLE)?.unwrap_or(0.0);
    let [position, ..] = joint_units(kind);
    let q = if continuous {
        for k in ["q_min", "q_max"] {
            if s.has(k, position) {
                return Err(s.err(k, "a continuous joint has no position limits: remove it"));
            }
        }
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (
            s.quantity("q_min", position)?,
            s.quantity("q_max", position)?,
        )
    };
    let path = s.path.clone();
    let lim_keys = limit_keys(kind);
    let (limits, motor) = match s.sub("actuator", format!("{path} actuator"))? {
        Some(mut act) => {
            for k in ["limits", "motor"] {
                if s.table.contains_key(k) {
                    return Err(s.err(
                        k,
                        "give [joint.limits] and [joint.motor], or the older [joint.actuator], not both",
                    ));
                }
            }
            let l = limits(&mut act, kind, q)?;
            let m = motor(&mut act)?;
            let known: Vec<&str> = MOTOR_KEYS.iter().chain(&lim_keys).copied().collect();
            act.finish(&known)?;
            (l, Some(m))
        }
        None => {
            let mut ls = s
                .sub("limits", format!("{path} limits"))?
                .ok_or_else(|| s.err("limits", "missing table [joint.limits]"))?;
            let l = limits(&mut ls, kind, q)?;
            ls.finish(&lim_keys)?;
            let m = match s.sub("motor", format!("{path} motor"))? {
                None => None,
                Some(mut ms) => {
                    let m = motor(&mut ms)?;
                    ms.finish(&MOTOR_KEYS)?;
                    Some(m)
                }
            };
            (l, m)
        }
    };
    let mut link_s = s
        .sub("link", format!("{path} link"))?
        .ok_or_else(|| s.err("link", "missing table [joint.link]"))?;
    let link = inertial(&mut link_s)?;
    link_s.finish(&["mass", "com(_cm|_mm)", "inertia(_cm2kg)"])?;
    let friction = match s.sub("friction", format!("{path} friction"))? {
        None => Friction::default(),
        Some(mut f) => {
            let fr = Friction {
                viscous: f.opt_quantity("viscous", PLAIN)?.unwrap_or(0.0),
                coulomb: f.opt_quantity("coulomb", PLAIN)?.unwrap_or(0.0),
            };
            f.finish(&["viscous", "coulomb"])?;
            fr
        }
    };
    let boxes = s
        .tables("box", |i| format!("{path} box {}", i + 1))?
        .into_iter()
        .map(obb)
        .collect::<Result<Vec<_>>>()?;
    let q_keys = match kind {
        JointKind::Revolute => ["q_min(_deg)", "q_max(_deg)"],
        JointKind::Prismatic => ["q_min(_mm)", "q_max(_mm)"],
    };
    s.finish(&[
        "name",
        "type",
        "alpha(_deg)",
        "a(_cm|_mm)",
        "d(_cm|_mm)",
        "theta_offset(_deg)",
        q_keys[0],
        q_keys[1],
        "limits",
        "motor",
        "link",
        "friction",
        "box",
    ])?;
    Ok(Joint {
        name,
        kind,
        mdh: MdhRow::new(alpha, a, d, theta_offset),
        limits,
        motor,
        link,
        friction,
        boxes,
    })
}

/// `[collision]`: its `[[collision.skip]]` tables, `bodies = ["base", "link2"]` and `reason`.
fn skip_pairs(mut c: Section, dof: usize) -> Result<Vec<SkipPair>> {
    let items = c.tables("skip", |i| format!("collision.skip {}", i + 1))?;
    c.finish(&["skip"])?;
    items
        .into_iter()
        .map(|mut s| {
            let bodies = match s.table.remove("bodies") {
                Some(Value::Array(a)) if a.len() == 2 => a,
                Some(Value::Array(a)) => {
                    return Err(s.err("bodies", format!("expected 2 body names, got {}", a.len())))
                }
                Some(other) => {
                    return Err(s.err(
                        "bodies",
                        format!("expected 2 body names, got {}", other.type_str()),
                    ))
                }
                None => {
                    return Err(s.err("bodies", "missing (e.g. bodies = [\"base\", \"link2\"])"))
                }
            };
            let mut pair = [0; 2];
            for (k, v) in bodies.iter().enumerate() {
                let Value::String(name) = v else {
                    return Err(s.err(
                        &format!("bodies[{k}]"),
                        format!("expected a string, got {}", v.type_str()),
                    ));
                };
                pair[k] =
                    parse_body_name(name, dof).map_err(|m| s.err(&format!("bodies[{k}]"), m))?;
            }
            let reason = s.string("reason")?;
            s.finish(&["bodies", "reason"])?;
            Ok(SkipPair {
                bodies: pair,
                reason,
            })
        })
        .collect()
}

impl Model {
    /// Reads a model from the text of a robot file and validates it ([`Model::validate`]).
    ///
    /// # Arguments
    /// * `text` - the TOML text (see `robots/powercube6.toml` for the format).
    /// * `origin` - a name for error messages, usually the file name.
    ///
    /// # Errors
    /// [`Error::Model`] naming the origin, the key and the joint: syntax, unknown, missing or
    /// doubled keys, wrong types, non-finite numbers, and everything [`Model::validate`]
    /// refuses.
    ///
    /// # Example
    /// ```
    /// let m = cubearm::Model::from_toml(cubearm::model::builtin_toml("powercube6").unwrap(), "pc6").unwrap();
    /// assert_eq!(m.joints[2].mdh.a, 0.29);
    /// ```
    pub fn from_toml(text: &str, origin: &str) -> Result<Model> {
        let table: Table = text.parse().map_err(|e: toml::de::Error| Error::Model {
            origin: origin.to_string(),
            key: "(syntax)".into(),
            message: e.to_string().trim().replace('\n', " "),
        })?;
        let mut top = Section {
            origin,
            path: String::new(),
            table,
        };
        let mut head = top
            .sub("robot", "robot".into())?
            .ok_or_else(|| top.err("robot", "missing table [robot]"))?;
        let name = head.string("name")?;
        let description = head.opt_string("description")?.unwrap_or_default();
        let gravity = head
            .opt_vec3("gravity", PLAIN)?
            .unwrap_or_else(|| Vector3::from(super::STANDARD_GRAVITY));
        head.finish(&["name", "description", "gravity"])?;
        let sections = top.tables("joint", |i| format!("joint {}", i + 1))?;
        if !(1..=super::MAX_DOF).contains(&sections.len()) {
            return Err(top.err(
                "joint",
                format!(
                    "expected 1 to {} [[joint]] tables, got {}",
                    super::MAX_DOF,
                    sections.len()
                ),
            ));
        }
        let joints: Vec<Joint> = sections
            .into_iter()
            .enumerate()
            .map(|(i, s)| joint(s, i))
            .collect::<Result<_>>()?;
        let payload = match top.sub("payload", "payload".into())? {
            None => None,
            Some(mut p) => {
                let b = inertial(&mut p)?;
                p.finish(&["mass", "com(_cm|_mm)", "inertia(_cm2kg)"])?;
                Some(b)
            }
        };
        let base = match top.sub("base", "base".into())? {
            None => Frame::identity(),
            Some(s) => frame(s)?,
        };
        let tool = match top.sub("tool", "tool".into())? {
            None => Frame::identity(),
            Some(s) => frame(s)?,
        };
        let base_boxes = top
            .tables("base_box", |i| format!("base_box {}", i + 1))?
            .into_iter()
            .map(obb)
            .collect::<Result<Vec<_>>>()?;
        let skip_pairs = match top.sub("collision", "collision".into())? {
            None => Vec::new(),
            Some(c) => skip_pairs(c, joints.len())?,
        };
        top.finish(&[
            "robot",
            "joint",
            "base",
            "tool",
            "payload",
            "base_box",
            "collision",
        ])?;
        let model = Model {
            name,
            description,
            joints,
            base,
            tool,
            gravity,
            payload,
            base_boxes,
            skip_pairs,
        };
        model.validate(origin)?;
        Ok(model)
    }
}
