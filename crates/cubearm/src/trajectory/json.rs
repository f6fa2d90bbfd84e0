//! The trajectory file: JSON format `cubearm-trajectory-2`, and reading `cubearm-trajectory-1`.
//!
//! The format is specified in the [module docs](super#file-format).

use super::{Knots, Metadata, PlannedLimits, Trajectory, TrajectoryError};
use crate::spline::Spline;
use nalgebra::DMatrix;
use serde_json::{Map, Value};
use std::fmt::Write;

/// The format tag this module writes.
pub const FORMAT: &str = "cubearm-trajectory-2";

/// The earlier, paper-class format tag, still read.
pub const FORMAT_V1: &str = "cubearm-trajectory-1";

/// The most joints a file may declare (far above any serial arm; bounds the work of a read).
const MAX_DOF: u64 = 64;

impl Trajectory {
    /// The trajectory and its metadata as `cubearm-trajectory-2` JSON (see the
    /// [format](super#file-format)); [`Trajectory::from_json`] reads it back
    /// exactly. Non-finite metadata numbers are written as null.
    pub fn to_json(&self) -> String {
        let nj = self.joints;
        let mut o = String::with_capacity(64 + 48 * self.q.len());
        let rows = |o: &mut String, v: &[f64]| {
            o.push('[');
            for (k, row) in v.chunks_exact(nj).enumerate() {
                o.push_str(if k == 0 { "\n      " } else { ",\n      " });
                numbers(o, row);
            }
            o.push_str("\n    ]");
        };
        o.push_str("{\n  \"format\": ");
        string(&mut o, FORMAT);
        o.push_str(",\n  \"robot\": ");
        string(&mut o, &self.meta.robot);
        let _ = write!(o, ",\n  \"dof\": {nj},\n  \"duration\": ");
        number(&mut o, self.duration());
        o.push_str(",\n  \"knots\": {\n    \"times\": ");
        numbers(&mut o, &self.t);
        o.push_str(",\n    \"positions\": ");
        rows(&mut o, &self.q);
        o.push_str(",\n    \"accelerations\": ");
        rows(&mut o, &self.a);
        o.push_str(",\n    \"via\": [");
        for (p, k) in self.via.iter().enumerate() {
            let _ = write!(o, "{}{k}", if p == 0 { "" } else { ", " });
        }
        o.push_str("]\n  },\n  \"limits\": ");
        match &self.meta.limits {
            None => o.push_str("null"),
            Some(l) => {
                o.push_str("{\n    \"velocity\": ");
                numbers(&mut o, &l.velocity);
                o.push_str(",\n    \"acceleration\": ");
                numbers(&mut o, &l.acceleration);
                o.push_str(",\n    \"jerk\": ");
                numbers(&mut o, &l.jerk);
                o.push_str(",\n    \"position\": [");
                for j in 0..l.position_min.len() {
                    o.push_str(if j == 0 { "" } else { ", " });
                    numbers(&mut o, &[l.position_min[j], l.position_max[j]]);
                }
                o.push_str("],\n    \"current\": ");
                number(&mut o, l.current.unwrap_or(f64::NAN));
                o.push_str("\n  }");
            }
        }
        o.push_str(",\n  \"objective\": ");
        number(&mut o, self.meta.objective.unwrap_or(f64::NAN));
        o.push_str(",\n  \"settings\": ");
        value(&mut o, &Value::Object(self.meta.settings.clone()), 1);
        o.push_str(",\n  \"stats\": ");
        value(&mut o, &Value::Object(self.meta.stats.clone()), 1);
        if let Some(env) = &self.meta.environment {
            o.push_str(",\n  \"environment\": ");
            value(&mut o, &Value::Object(env.clone()), 1);
        }
        o.push_str("\n}\n");
        o
    }

    /// Reads a trajectory written by [`Trajectory::to_json`] (`cubearm-trajectory-2`) or the
    /// earlier `cubearm-trajectory-1` paper-class format.
    ///
    /// # Errors
    /// [`TrajectoryError::Json`] naming the field (path from the top) for malformed JSON, a
    /// wrong type, a missing or unknown key, a wrong length, a non-finite value or an
    /// inconsistent duration; knot errors of [`Trajectory::new`] under `knots`;
    /// [`TrajectoryError::Spline`] when a version-1 spline cannot be built.
    ///
    /// # Example
    /// ```
    /// use cubearm::trajectory::Trajectory;
    /// let err = Trajectory::from_json("[1]").unwrap_err();
    /// assert_eq!(err.to_string(), "trajectory JSON: (top level): expected an object, got an array");
    /// ```
    pub fn from_json(text: &str) -> Result<Self, TrajectoryError> {
        let (doc, sanitized) = match serde_json::from_str::<Value>(text) {
            Ok(v) => (v, false),
            Err(e) => {
                let clean = null_for_nonfinite(text);
                match serde_json::from_str::<Value>(&clean) {
                    Ok(v) if clean != text => (v, true),
                    _ => return Err(json_err("(top level)", format!("not valid JSON: {e}"))),
                }
            }
        };
        let top = At::top(&doc);
        let format = top.get("format")?.string()?;
        match format {
            FORMAT if sanitized => Err(json_err(
                "(top level)",
                "not valid JSON: NaN and Infinity are not JSON numbers".into(),
            )),
            FORMAT => read_v2(&top),
            FORMAT_V1 => read_v1(&top),
            other => Err(json_err(
                "format",
                format!("expected {FORMAT:?} (or the older {FORMAT_V1:?}), got {other:?}"),
            )),
        }
    }
}

fn read_v2(top: &At<'_>) -> Result<Trajectory, TrajectoryError> {
    top.only(&[
        "format",
        "robot",
        "dof",
        "duration",
        "knots",
        "limits",
        "objective",
        "settings",
        "stats",
        "environment",
    ])?;
    let robot = top.get("robot")?.string()?.to_string();
    let dof = top.get("dof")?.count(1, MAX_DOF)? as usize;
    let knots = top.get("knots")?;
    knots.only(&["times", "positions", "accelerations", "via"])?;
    let times = knots.get("times")?.numbers(None)?;
    let n = times.len();
    let positions = knots.get("positions")?.rows(n, dof, "one per knot time")?;
    let accelerations = knots
        .get("accelerations")?
        .rows(n, dof, "one per knot time")?;
    let via = knots.get("via")?;
    let via = via
        .array()?
        .iter()
        .enumerate()
        .map(|(p, v)| {
            via.item(p, v)
                .count(0, n.max(1) as u64 - 1)
                .map(|k| k as usize)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let traj = Trajectory::new(Knots {
        joints: dof,
        times,
        positions,
        accelerations,
        via,
    })
    .map_err(|e| json_err("knots", e.to_string()))?;
    if let Some(d) = top.opt("duration") {
        let d = d.number()?;
        if d != traj.duration() {
            return Err(json_err(
                "duration",
                format!(
                    "{d} s differs from the last knot time {} s",
                    traj.duration()
                ),
            ));
        }
    }
    let limits = match top.non_null("limits") {
        None => None,
        Some(l) => Some(read_limits(&l, dof, true)?),
    };
    let meta = Metadata {
        robot,
        limits,
        objective: top.optional_number("objective")?,
        settings: top.optional_object("settings")?,
        stats: top.optional_object("stats")?,
        environment: top
            .non_null("environment")
            .map(|e| e.object().cloned())
            .transpose()?,
    };
    Ok(traj.with_metadata(meta))
}

fn read_v1(top: &At<'_>) -> Result<Trajectory, TrajectoryError> {
    top.only(&[
        "format",
        "robot",
        "via_points",
        "h",
        "knot_times",
        "knot_positions",
        "duration",
        "objective",
        "settings",
        "limits",
        "stats",
    ])?;
    let robot = top.get("robot")?.string()?.to_string();
    let via_at = top.get("via_points")?;
    let points = via_at.array()?.len();
    let dof = match via_at.array()?.first() {
        Some(row) => via_at.item(0, row).array()?.len(),
        None => 0,
    };
    if points < 2 || dof == 0 || dof as u64 > MAX_DOF {
        return Err(json_err(
            "via_points",
            format!("expected at least 2 rows of 1 to {MAX_DOF} joint positions, got {points} rows of {dof}"),
        ));
    }
    let via = via_at.rows(points, dof, "one per via-point")?;
    let h = top.get("h")?.numbers(Some(points + 1))?;
    let spline = Spline::new(&DMatrix::from_row_slice(points, dof, &via), &h)?;
    let mut settings = Map::new();
    let mut current = None;
    if let Some(s) = top.opt("settings") {
        for (k, v) in s.object()? {
            if k == "current_limit" {
                current = s.get(k)?.number_or_null()?;
            } else {
                settings.insert(k.clone(), v.clone());
            }
        }
    }
    let limits = match top.non_null("limits") {
        None => None,
        Some(l) => {
            let mut lim = read_limits(&l, dof, false)?;
            lim.current = current;
            // the other limits passed in read_limits: only the current can fail here
            lim.validate(dof)
                .map_err(|m| json_err("settings.current_limit", rest(&m)))?;
            Some(lim)
        }
    };
    let meta = Metadata {
        robot,
        limits,
        objective: top.optional_number("objective")?,
        settings,
        stats: top.optional_object("stats")?,
        environment: None,
    };
    Ok(Trajectory::from(&spline).with_metadata(meta))
}

/// The `limits` object; `with_current`: version 2 has a `current` key (version 1 keeps it in
/// the settings).
fn read_limits(
    l: &At<'_>,
    dof: usize,
    with_current: bool,
) -> Result<PlannedLimits, TrajectoryError> {
    let keys: &[&str] = if with_current {
        &["velocity", "acceleration", "jerk", "position", "current"]
    } else {
        &["velocity", "acceleration", "jerk", "position"]
    };
    l.only(keys)?;
    let position = l.get("position")?.rows(dof, 2, "[min, max] per joint")?;
    let lim = PlannedLimits {
        velocity: l.get("velocity")?.numbers(Some(dof))?,
        acceleration: l.get("acceleration")?.numbers(Some(dof))?,
        jerk: l.get("jerk")?.numbers(Some(dof))?,
        position_min: position.iter().step_by(2).copied().collect(),
        position_max: position.iter().skip(1).step_by(2).copied().collect(),
        current: if with_current {
            l.get("current")?.number_or_null()?
        } else {
            None
        },
    };
    lim.validate(dof)
        .map_err(|m| json_err(&l.child(m.split(':').next().unwrap_or("")).path, rest(&m)))?;
    Ok(lim)
}

/// The part of a validation message after its `"field: "` prefix.
fn rest(m: &str) -> String {
    m.split_once(": ").map_or(m, |(_, r)| r).to_string()
}

fn json_err(path: &str, message: String) -> TrajectoryError {
    TrajectoryError::Json {
        path: path.to_string(),
        message,
    }
}

/// A JSON value and the path that reached it, for messages.
struct At<'a> {
    v: &'a Value,
    path: String,
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

impl<'a> At<'a> {
    fn top(v: &'a Value) -> Self {
        At {
            v,
            path: String::new(),
        }
    }

    fn child(&self, key: &str) -> At<'a> {
        At {
            v: self.v,
            path: if self.path.is_empty() {
                key.to_string()
            } else {
                format!("{}.{key}", self.path)
            },
        }
    }

    fn item(&self, i: usize, v: &'a Value) -> At<'a> {
        At {
            v,
            path: format!("{}[{i}]", self.path),
        }
    }

    fn err(&self, message: String) -> TrajectoryError {
        json_err(
            if self.path.is_empty() {
                "(top level)"
            } else {
                &self.path
            },
            message,
        )
    }

    fn expected(&self, what: &str) -> TrajectoryError {
        self.err(format!("expected {what}, got {}", kind(self.v)))
    }

    fn object(&self) -> Result<&'a Map<String, Value>, TrajectoryError> {
        self.v.as_object().ok_or_else(|| self.expected("an object"))
    }

    fn array(&self) -> Result<&'a Vec<Value>, TrajectoryError> {
        self.v.as_array().ok_or_else(|| self.expected("an array"))
    }

    fn get(&self, key: &str) -> Result<At<'a>, TrajectoryError> {
        self.opt_checked(key)?
            .ok_or_else(|| json_err(&self.child(key).path, "missing".into()))
    }

    fn opt(&self, key: &str) -> Option<At<'a>> {
        self.opt_checked(key).ok().flatten()
    }

    fn opt_checked(&self, key: &str) -> Result<Option<At<'a>>, TrajectoryError> {
        Ok(self.object()?.get(key).map(|v| At {
            v,
            path: self.child(key).path,
        }))
    }

    /// Refuses keys outside `known` (a typo would otherwise be ignored).
    fn only(&self, known: &[&str]) -> Result<(), TrajectoryError> {
        match self.object()?.keys().find(|k| !known.contains(&k.as_str())) {
            None => Ok(()),
            Some(k) => Err(json_err(
                &self.child(k).path,
                format!("unknown key; known keys here: {}", known.join(", ")),
            )),
        }
    }

    /// The value at `key` unless it is missing or null.
    fn non_null(&self, key: &str) -> Option<At<'a>> {
        self.opt(key).filter(|v| !v.v.is_null())
    }

    /// The number at `key`; `None` when missing or null.
    fn optional_number(&self, key: &str) -> Result<Option<f64>, TrajectoryError> {
        Ok(self
            .opt(key)
            .map(|o| o.number_or_null())
            .transpose()?
            .flatten())
    }

    /// The object at `key`; empty when missing.
    fn optional_object(&self, key: &str) -> Result<Map<String, Value>, TrajectoryError> {
        Ok(self
            .opt(key)
            .map(|o| o.object().cloned())
            .transpose()?
            .unwrap_or_default())
    }

    fn string(&self) -> Result<&'a str, TrajectoryError> {
        self.v.as_str().ok_or_else(|| self.expected("a string"))
    }

    fn number(&self) -> Result<f64, TrajectoryError> {
        match self.v.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.expected("a number")),
        }
    }

    fn number_or_null(&self) -> Result<Option<f64>, TrajectoryError> {
        if self.v.is_null() {
            Ok(None)
        } else {
            self.number()
                .map(Some)
                .map_err(|_| self.expected("a number or null"))
        }
    }

    /// A non-negative integer in `[lo, hi]`.
    fn count(&self, lo: u64, hi: u64) -> Result<u64, TrajectoryError> {
        match self.v.as_u64() {
            Some(k) if (lo..=hi).contains(&k) => Ok(k),
            Some(k) => Err(self.err(format!("expected an integer in [{lo}, {hi}], got {k}"))),
            None => Err(self.expected(&format!("an integer in [{lo}, {hi}]"))),
        }
    }

    /// An array of numbers (of length `len` when given).
    fn numbers(&self, len: Option<usize>) -> Result<Vec<f64>, TrajectoryError> {
        let a = self.array()?;
        if let Some(n) = len {
            if a.len() != n {
                return Err(self.err(format!("expected {n} numbers, got {}", a.len())));
            }
        }
        a.iter()
            .enumerate()
            .map(|(i, v)| self.item(i, v).number())
            .collect()
    }

    /// `rows` arrays of `width` numbers, flattened row-major.
    fn rows(&self, rows: usize, width: usize, why: &str) -> Result<Vec<f64>, TrajectoryError> {
        let a = self.array()?;
        if a.len() != rows {
            return Err(self.err(format!("expected {rows} rows ({why}), got {}", a.len())));
        }
        let mut out = Vec::with_capacity(rows * width);
        for (i, row) in a.iter().enumerate() {
            out.extend(self.item(i, row).numbers(Some(width))?);
        }
        Ok(out)
    }
}

/// `text` with the `NaN`, `Infinity` and `-Infinity` tokens outside strings replaced by `null`
/// (what Python's `json.dumps` writes for non-finite floats).
fn null_for_nonfinite(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let (mut in_string, mut escaped) = (false, false);
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if in_string {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
        } else if c == '"' {
            in_string = true;
        } else if let Some(tok) = ["-Infinity", "Infinity", "NaN"]
            .iter()
            .find(|t| rest.starts_with(*t))
        {
            out.push_str("null");
            rest = &rest[tok.len()..];
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

fn number(o: &mut String, x: f64) {
    // serde_json writes the shortest digits that read back to the same f64 (ryu), null for
    // NaN and infinities
    o.push_str(&serde_json::to_string(&x).expect("f64 always serialises"));
}

fn numbers(o: &mut String, v: &[f64]) {
    o.push('[');
    for (i, &x) in v.iter().enumerate() {
        if i > 0 {
            o.push_str(", ");
        }
        number(o, x);
    }
    o.push(']');
}

fn string(o: &mut String, s: &str) {
    o.push_str(&serde_json::to_string(s).expect("a str always serialises"));
}

/// Any JSON value, objects one key per line, arrays of scalars on one line.
fn value(o: &mut String, v: &Value, depth: usize) {
    let pad = |o: &mut String, d: usize| (0..d).for_each(|_| o.push_str("  "));
    match v {
        Value::Object(m) if !m.is_empty() => {
            o.push('{');
            for (i, (k, x)) in m.iter().enumerate() {
                o.push_str(if i == 0 { "\n" } else { ",\n" });
                pad(o, depth + 1);
                string(o, k);
                o.push_str(": ");
                value(o, x, depth + 1);
            }
            o.push('\n');
            pad(o, depth);
            o.push('}');
        }
        Value::Array(a) if a.iter().any(|x| x.is_array() || x.is_object()) => {
            o.push('[');
            for (i, x) in a.iter().enumerate() {
                o.push_str(if i == 0 { "\n" } else { ",\n" });
                pad(o, depth + 1);
                value(o, x, depth + 1);
            }
            o.push('\n');
            pad(o, depth);
            o.push(']');
        }
        Value::Array(a) => {
            o.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    o.push_str(", ");
                }
                value(o, x, depth);
            }
            o.push(']');
        }
        _ => o.push_str(&serde_json::to_string(v).expect("a JSON value always serialises")),
    }
}
