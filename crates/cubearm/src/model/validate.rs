//! Validation of a [`Model`]: structure, physical consistency and the physical ranges of
//! [`super::ranges`], each error naming the key as the robot file spells it.

use super::ranges::{self, Range};
use super::{body_name, Frame, Inertial, Joint, JointKind, Model, Obb, SkipPair, MAX_DOF};
use crate::error::{Error, Result};
use nalgebra::{Matrix3, Vector3};

/// Collects the first error with the origin filled in.
struct Checker<'a> {
    origin: &'a str,
}

impl Checker<'_> {
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> Error {
        Error::Model {
            origin: self.origin.to_string(),
            key: key.into(),
            message: message.into(),
        }
    }

    fn value(&self, key: &str, x: f64, r: Range) -> Result<()> {
        r.check(x).map_err(|m| self.err(key, m))
    }

    fn vec3(&self, key: &str, v: &Vector3<f64>, r: Range) -> Result<()> {
        for (i, x) in v.iter().enumerate() {
            r.check(*x)
                .map_err(|m| self.err(format!("{key}[{i}]"), m))?;
        }
        Ok(())
    }

    fn rotation(&self, key: &str, r: &Matrix3<f64>) -> Result<()> {
        let err = (r.transpose() * r - Matrix3::identity()).amax();
        let det = r.determinant();
        if !(err <= 1e-9 && det > 0.0) {
            return Err(self.err(
                key,
                format!("must be a rotation (orthonormal, det +1): |R^T R - I| = {err:.2e}, det = {det}"),
            ));
        }
        Ok(())
    }

    fn frame(&self, key: &str, f: &Frame) -> Result<()> {
        self.vec3(&format!("{key}.xyz"), &f.p, ranges::LENGTH)?;
        self.rotation(&format!("{key}.rpy"), &f.r)
    }

    fn inertial(&self, key: &str, b: &Inertial) -> Result<()> {
        self.value(&format!("{key}.mass"), b.mass, ranges::MASS)?;
        self.vec3(&format!("{key}.com"), &b.com, ranges::LENGTH)?;
        for (i, x) in b.inertia.iter().enumerate() {
            ranges::INERTIA
                .check(*x)
                .map_err(|m| self.err(format!("{key}.inertia[{}, {}]", i % 3, i / 3), m))?;
        }
        if (b.inertia - b.inertia.transpose()).amax() > 1e-12 * b.inertia.amax() {
            return Err(self.err(format!("{key}.inertia"), "must be symmetric"));
        }
        b.check().map_err(|m| self.err(key, m))
    }

    fn obb(&self, key: &str, b: &Obb) -> Result<()> {
        self.vec3(&format!("{key}.center"), &b.center, ranges::LENGTH)?;
        for (i, x) in b.size.iter().enumerate() {
            ranges::BOX_EDGE
                .check(*x)
                .map_err(|m| self.err(format!("{key}.size"), format!("every edge {m} at [{i}]")))?;
        }
        self.rotation(&format!("{key}.rpy"), &b.rotation)
    }

    /// `[[collision.skip]]`: known bodies, two different ones, a reason, no pair twice.
    fn skip_pairs(&self, pairs: &[SkipPair], dof: usize) -> Result<()> {
        for (i, p) in pairs.iter().enumerate() {
            let at = |field: &str| format!("collision.skip {} {field}", i + 1);
            if let Some(&k) = p.bodies.iter().find(|&&k| k > dof) {
                return Err(self.err(
                    at("bodies"),
                    format!(
                        "unknown body {:?}: the arm has links 1 to {dof}",
                        body_name(k)
                    ),
                ));
            }
            let [a, b] = p.ordered();
            if a == b {
                return Err(self.err(
                    at("bodies"),
                    format!(
                        "a pair of {:?} with itself (boxes on one body are never tested)",
                        body_name(a)
                    ),
                ));
            }
            if p.reason.trim().is_empty() {
                return Err(self.err(
                    at("reason"),
                    "must not be empty: say why the pair never needs testing",
                ));
            }
            if let Some(k) = pairs[..i].iter().position(|o| o.ordered() == [a, b]) {
                return Err(self.err(
                    at("bodies"),
                    format!(
                        "{:?} and {:?} are already collision.skip {}",
                        body_name(a),
                        body_name(b),
                        k + 1
                    ),
                ));
            }
        }
        Ok(())
    }

    fn joint(&self, i: usize, j: &Joint) -> Result<()> {
        let at = |field: &str| format!("joint {} ({}) {field}", i + 1, j.name);
        if j.name.is_empty() {
            return Err(self.err(format!("joint {} name", i + 1), "must not be empty"));
        }
        let m = &j.mdh;
        self.value(&at("alpha"), m.alpha, ranges::ANGLE)?;
        self.value(&at("a"), m.a, ranges::LENGTH)?;
        self.value(&at("d"), m.d, ranges::LENGTH)?;
        self.value(&at("theta_offset"), m.theta_offset, ranges::ANGLE)?;
        let (s, c) = super::joint::exact_sin_cos(m.alpha);
        if (s, c) != (m.sin_alpha, m.cos_alpha) {
            return Err(self.err(
                at("alpha"),
                "sin_alpha and cos_alpha do not match alpha (build rows with MdhRow::new)",
            ));
        }
        let l = &j.limits;
        if l.is_continuous() {
            if j.kind == JointKind::Prismatic {
                return Err(self.err(
                    at("q_min"),
                    "a prismatic joint needs finite position limits",
                ));
            }
        } else {
            let pos = match j.kind {
                JointKind::Revolute => ranges::REVOLUTE_POSITION,
                JointKind::Prismatic => ranges::PRISMATIC_POSITION,
            };
            self.value(&at("q_min"), l.q_min, pos)?;
            self.value(&at("q_max"), l.q_max, pos)?;
            if l.q_min >= l.q_max {
                let (a, b, unit) = match j.kind {
                    JointKind::Revolute => (l.q_min.to_degrees(), l.q_max.to_degrees(), "deg"),
                    JointKind::Prismatic => (l.q_min, l.q_max, "m"),
                };
                return Err(self.err(
                    at("q_min"),
                    format!("q_min must be < q_max, got {a} >= {b} {unit}"),
                ));
            }
        }
        let [v, a, jk, e, visc, coul] = ranges::joint_ranges(j.kind == JointKind::Prismatic);
        let effort = match j.kind {
            JointKind::Revolute => "limits.max_torque",
            JointKind::Prismatic => "limits.max_force",
        };
        self.value(&at("limits.max_velocity"), l.velocity, v)?;
        self.value(&at("limits.max_acceleration"), l.acceleration, a)?;
        self.value(&at("limits.max_jerk"), l.jerk, jk)?;
        self.value(&at(effort), l.effort, e)?;
        if let Some(mo) = &j.motor {
            self.value(&at("motor.max_current"), mo.max_current, ranges::CURRENT)?;
            self.value(&at("motor.gear_ratio"), mo.gear_ratio, ranges::GEAR_RATIO)?;
            self.value(&at("motor.igap"), mo.igap, ranges::IGAP)?;
            self.value(&at("motor.kb"), mo.kb, ranges::KB)?;
            self.value(&at("motor.km"), mo.km, ranges::KM)?;
        }
        self.value(&at("friction.viscous"), j.friction.viscous, visc)?;
        self.value(&at("friction.coulomb"), j.friction.coulomb, coul)?;
        self.inertial(&at("link"), &j.link)?;
        for (k, b) in j.boxes.iter().enumerate() {
            self.obb(&at(&format!("box {}", k + 1)), b)?;
        }
        Ok(())
    }
}

impl Model {
    /// Checks the whole model: 1 to [`MAX_DOF`] joints with unique, non-empty names; every
    /// number finite and within its physical range ([`super::ranges`]); `q_min < q_max` (or
    /// both infinite for a continuous revolute joint); consistent inertias (positive
    /// definite, triangle inequality); rigid base and tool frames; skipped body pairs of known,
    /// distinct bodies, each with a reason and listed once.
    ///
    /// # Arguments
    /// * `origin` - names the model in errors, usually the robot file.
    ///
    /// # Errors
    /// [`Error::Model`] naming the origin, the key (with its joint, as the robot file spells
    /// it, e.g. `joint 3 (joint3) limits.max_velocity`) and the rule.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let c = Checker { origin };
        let n = self.joints.len();
        if !(1..=MAX_DOF).contains(&n) {
            return Err(c.err(
                "joint",
                format!("expected 1 to {MAX_DOF} [[joint]] tables, got {n}"),
            ));
        }
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(k) = self.joints[..i].iter().position(|o| o.name == j.name) {
                return Err(c.err(
                    format!("joint {} name", i + 1),
                    format!("{:?} is already the name of joint {}", j.name, k + 1),
                ));
            }
            c.joint(i, j)?;
        }
        c.vec3("robot.gravity", &self.gravity, ranges::GRAVITY)?;
        c.frame("base", &self.base)?;
        c.frame("tool", &self.tool)?;
        if let Some(p) = &self.payload {
            c.inertial("payload", p)?;
        }
        for (k, b) in self.base_boxes.iter().enumerate() {
            c.obb(&format!("base_box {}", k + 1), b)?;
        }
        c.skip_pairs(&self.skip_pairs, n)
    }
}
