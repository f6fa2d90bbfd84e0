//! Reading a robot file: TOML, every key checked, paper units converted to SI.

use super::{Actuator, Friction, Inertial, Joint, MdhRow, Obb, Robot, DOF};
use crate::error::{Error, Result};
use crate::kinematics::rpy_to_matrix;
use nalgebra::{Matrix3, Vector3};
use toml::{Table, Value};

const DEG: f64 = std::f64::consts::PI / 180.0;
const ANGLE: &[(&str, f64)] = &[("", 1.0), ("_deg", DEG)];
const LENGTH: &[(&str, f64)] = &[("", 1.0), ("_cm", 0.01), ("_mm", 0.001)];
const VELOCITY: &[(&str, f64)] = &[("", 1.0), ("_deg_s", DEG)];
const ACCELERATION: &[(&str, f64)] = &[("", 1.0), ("_deg_s2", DEG)];
const JERK: &[(&str, f64)] = &[("", 1.0), ("_deg_s3", DEG)];
const INERTIA: &[(&str, f64)] = &[("", 1.0), ("_cm2kg", 1e-4)];
const PLAIN: &[(&str, f64)] = &[("", 1.0)];

/// One table of the file being read: keys are removed as they are read, so that whatever is
/// left at the end is unknown.
struct Section<'o> {
    origin: &'o str,
    path: String,
    table: Table,
}

impl<'o> Section<'o> {
    fn err(&self, key: &str, message: impl Into<String>) -> Error {
        let key = if self.path.is_empty() {
            key.to_string()
        } else if key.is_empty() {
            self.path.clone()
        } else if self.path.ends_with(')') {
            // a joint's own keys read "joint 4 (joint4) d", its tables' "joint 4 (joint4) link.mass"
            format!("{} {key}", self.path)
        } else {
            format!("{}.{key}", self.path)
        };
        Error::Model {
            origin: self.origin.to_string(),
            key,
            message: message.into(),
        }
    }

    fn number_value(&self, key: &str, v: &Value) -> Result<f64> {
        let x = match v {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            other => {
                return Err(self.err(key, format!("expected a number, got {}", other.type_str())))
            }
        };
        if !x.is_finite() {
            return Err(self.err(key, format!("must be finite, got {x}")));
        }
        Ok(x)
    }

    /// The key among `base + suffix` for the given units; converted to SI.
    fn pick(&mut self, base: &str, units: &[(&str, f64)]) -> Result<Option<(String, Value, f64)>> {
        let present: Vec<(String, f64)> = units
            .iter()
            .map(|(s, f)| (format!("{base}{s}"), *f))
            .filter(|(k, _)| self.table.contains_key(k))
            .collect();
        match present.len() {
            0 => Ok(None),
            1 => {
                let (k, f) = present.into_iter().next().expect("one key");
                let v = self.table.remove(&k).expect("present");
                Ok(Some((k, v, f)))
            }
            _ => {
                let names: Vec<&str> = present.iter().map(|(k, _)| k.as_str()).collect();
                Err(self.err(base, format!("give one of {names:?}, not several")))
            }
        }
    }

    fn missing(&self, base: &str, units: &[(&str, f64)]) -> Error {
        let names: Vec<String> = units.iter().map(|(s, _)| format!("{base}{s}")).collect();
        if names.len() == 1 {
            self.err(base, "missing")
        } else {
            self.err(base, format!("missing (give one of {names:?})"))
        }
    }

    fn opt_quantity(&mut self, base: &str, units: &[(&str, f64)]) -> Result<Option<f64>> {
        match self.pick(base, units)? {
            None => Ok(None),
            Some((k, v, f)) => Ok(Some(self.number_value(&k, &v)? * f)),
        }
    }

    fn quantity(&mut self, base: &str, units: &[(&str, f64)]) -> Result<f64> {
        self.opt_quantity(base, units)?
            .ok_or_else(|| self.missing(base, units))
    }

    fn opt_vec3(&mut self, base: &str, units: &[(&str, f64)]) -> Result<Option<Vector3<f64>>> {
        let Some((k, v, f)) = self.pick(base, units)? else {
            return Ok(None);
        };
        let arr = match &v {
            Value::Array(a) if a.len() == 3 => a,
            Value::Array(a) => {
                return Err(self.err(&k, format!("expected 3 numbers, got {}", a.len())))
            }
            other => {
                return Err(self.err(&k, format!("expected 3 numbers, got {}", other.type_str())))
            }
        };
        let mut out = Vector3::zeros();
        for (i, x) in arr.iter().enumerate() {
            out[i] = self.number_value(&format!("{k}[{i}]"), x)? * f;
        }
        Ok(Some(out))
    }

    fn vec3(&mut self, base: &str, units: &[(&str, f64)]) -> Result<Vector3<f64>> {
        self.opt_vec3(base, units)?
            .ok_or_else(|| self.missing(base, units))
    }

    fn opt_string(&mut self, key: &str) -> Result<Option<String>> {
        match self.table.remove(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(other) => {
                Err(self.err(key, format!("expected a string, got {}", other.type_str())))
            }
        }
    }

    fn string(&mut self, key: &str) -> Result<String> {
        self.opt_string(key)?
            .ok_or_else(|| self.err(key, "missing"))
    }

    fn sub(&mut self, key: &str, path: String) -> Result<Option<Section<'o>>> {
        match self.table.remove(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(Section {
                origin: self.origin,
                path,
                table: t,
            })),
            Some(other) => {
                Err(self.err(key, format!("expected a table, got {}", other.type_str())))
            }
        }
    }

    fn tables(&mut self, key: &str, path: impl Fn(usize) -> String) -> Result<Vec<Section<'o>>> {
        match self.table.remove(key) {
            None => Ok(Vec::new()),
            Some(Value::Array(items)) => items
                .into_iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::Table(t) => Ok(Section {
                        origin: self.origin,
                        path: path(i),
                        table: t,
                    }),
                    other => Err(self.err(
                        key,
                        format!("item {} must be a table, got {}", i + 1, other.type_str()),
                    )),
                })
                .collect(),
            Some(other) => Err(self.err(
                key,
                format!(
                    "expected an array of tables ([[{key}]]), got {}",
                    other.type_str()
                ),
            )),
        }
    }

    /// Fails on any key that was not read.
    fn finish(self, known: &[&str]) -> Result<()> {
        if let Some(k) = self.table.keys().next() {
            return Err(self.err(
                k,
                format!("unknown key; known keys here: {}", known.join(", ")),
            ));
        }
        Ok(())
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

fn joint(mut s: Section, index: usize) -> Result<Joint> {
    let name = s
        .opt_string("name")?
        .unwrap_or_else(|| format!("joint{}", index + 1));
    s.path = format!("joint {} ({name})", index + 1);
    let alpha = s.quantity("alpha", ANGLE)?;
    let a = s.quantity("a", LENGTH)?;
    let d = s.quantity("d", LENGTH)?;
    let theta_offset = s.opt_quantity("theta_offset", ANGLE)?.unwrap_or(0.0);
    let q_min = s.quantity("q_min", ANGLE)?;
    let q_max = s.quantity("q_max", ANGLE)?;
    let path = s.path.clone();
    let mut act = s
        .sub("actuator", format!("{path} actuator"))?
        .ok_or_else(|| s.err("actuator", "missing table [joint.actuator]"))?;
    let actuator = Actuator {
        module: act.string("module")?,
        max_velocity: act.quantity("max_velocity", VELOCITY)?,
        max_acceleration: act.quantity("max_acceleration", ACCELERATION)?,
        max_jerk: act.quantity("max_jerk", JERK)?,
        max_current: act.quantity("max_current", PLAIN)?,
        max_torque: act.quantity("max_torque", PLAIN)?,
        gear_ratio: act.quantity("gear_ratio", PLAIN)?,
        igap: act.quantity("igap", PLAIN)?,
        kb: act.quantity("kb", PLAIN)?,
        km: act.quantity("km", PLAIN)?,
    };
    act.finish(&[
        "module",
        "max_velocity(_deg_s)",
        "max_acceleration(_deg_s2)",
        "max_jerk(_deg_s3)",
        "max_current",
        "max_torque",
        "gear_ratio",
        "igap",
        "kb",
        "km",
    ])?;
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
    s.finish(&[
        "name",
        "alpha(_deg)",
        "a(_cm|_mm)",
        "d(_cm|_mm)",
        "theta_offset(_deg)",
        "q_min(_deg)",
        "q_max(_deg)",
        "actuator",
        "link",
        "friction",
        "box",
    ])?;
    Ok(Joint {
        name,
        mdh: MdhRow::new(alpha, a, d, theta_offset),
        q_min,
        q_max,
        actuator,
        link,
        friction,
        boxes,
    })
}

impl Robot {
    /// Reads a robot from the text of a robot file.
    ///
    /// # Arguments
    /// * `text` - the TOML text (see `robots/powercube6.toml` for the format).
    /// * `origin` - a name for error messages, usually the file name.
    ///
    /// # Errors
    /// [`Error::Model`] naming the origin, the key and the joint.
    ///
    /// # Example
    /// ```
    /// let r = cubearm::Robot::from_toml(cubearm::model::builtin_toml("powercube6").unwrap(), "pc6").unwrap();
    /// assert_eq!(r.joints[2].mdh.a, 0.29);
    /// ```
    pub fn from_toml(text: &str, origin: &str) -> Result<Robot> {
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
            .unwrap_or_else(|| Vector3::new(0.0, 0.0, -9.81));
        head.finish(&["name", "description", "gravity"])?;
        let sections = top.tables("joint", |i| format!("joint {}", i + 1))?;
        if sections.len() != DOF {
            return Err(top.err(
                "joint",
                format!("expected {DOF} [[joint]] tables, got {}", sections.len()),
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
        let base_boxes = top
            .tables("base_box", |i| format!("base_box {}", i + 1))?
            .into_iter()
            .map(obb)
            .collect::<Result<Vec<_>>>()?;
        top.finish(&["robot", "joint", "payload", "base_box"])?;
        let joints: [Joint; DOF] = joints.try_into().expect("checked count");
        Robot::new(
            name,
            description,
            joints,
            gravity,
            payload,
            base_boxes,
            origin,
        )
    }

    /// Reads a robot file from disk; errors name the file.
    pub fn from_file(path: &std::path::Path) -> Result<Robot> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::Model {
            origin: origin.clone(),
            key: "(file)".into(),
            message: e.to_string(),
        })?;
        Robot::from_toml(&text, &origin)
    }
}
