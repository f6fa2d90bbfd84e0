//! Per-joint limits and current-model coefficients, validated.

use super::PlanError;

/// Limits and current-model coefficients of one joint (SI units, joint side unless noted).
///
/// The current model (paper, section III; `shared/paper-notes.md`) acts on **motor-side**
/// quantities: motor velocity = `gear * qd`, motor torque = `tau / gear`, so joint `j` draws
/// `Igap + KB * gear * |qd| + KM * |tau| / gear` amperes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Velocity limit `VC`, rad/s (> 0).
    pub velocity: f64,
    /// Acceleration limit `WC`, rad/s^2 (> 0).
    pub acceleration: f64,
    /// Jerk limit `JC`, rad/s^3 (> 0).
    pub jerk: f64,
    /// Lower position limit `PCmin`, rad.
    pub position_min: f64,
    /// Upper position limit `PCmax`, rad (> `position_min`).
    pub position_max: f64,
    /// Standstill current `Igap`, A (>= 0).
    pub i_gap: f64,
    /// Velocity coefficient `KB`, A s/rad of **motor** velocity (>= 0).
    pub kb: f64,
    /// Torque coefficient `KM`, A/(N m) of **motor** torque (>= 0).
    pub km: f64,
    /// Gear ratio `G` = motor velocity / joint velocity (> 0; 161 for the PowerCubes).
    pub gear: f64,
}

impl JointLimits {
    /// Joint-side velocity weight `KB * G`, A s/rad.
    pub fn velocity_weight(&self) -> f64 {
        self.kb * self.gear
    }

    /// Joint-side torque weight `KM / G`, A/(N m).
    pub fn torque_weight(&self) -> f64 {
        self.km / self.gear
    }

    fn validate(&self, joint: usize) -> Result<(), PlanError> {
        let positive: [(&'static str, &'static str, f64); 4] = [
            (
                "velocity limit VC",
                "must be finite and > 0 rad/s",
                self.velocity,
            ),
            (
                "acceleration limit WC",
                "must be finite and > 0 rad/s^2",
                self.acceleration,
            ),
            ("jerk limit JC", "must be finite and > 0 rad/s^3", self.jerk),
            ("gear ratio", "must be finite and > 0", self.gear),
        ];
        for (limit, rule, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(PlanError::Limit {
                    joint,
                    limit,
                    rule,
                    value,
                });
            }
        }
        let non_negative: [(&'static str, &'static str, f64); 3] = [
            ("current Igap", "must be finite and >= 0 A", self.i_gap),
            (
                "current coefficient KB",
                "must be finite and >= 0 A s/rad",
                self.kb,
            ),
            (
                "current coefficient KM",
                "must be finite and >= 0 A/(N m)",
                self.km,
            ),
        ];
        for (limit, rule, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(PlanError::Limit {
                    joint,
                    limit,
                    rule,
                    value,
                });
            }
        }
        for (limit, value) in [
            ("position limit PCmin", self.position_min),
            ("position limit PCmax", self.position_max),
        ] {
            if !value.is_finite() {
                return Err(PlanError::Limit {
                    joint,
                    limit,
                    rule: "must be finite rad",
                    value,
                });
            }
        }
        if self.position_min >= self.position_max {
            return Err(PlanError::PositionOrder {
                joint,
                min: self.position_min,
                max: self.position_max,
            });
        }
        Ok(())
    }
}

/// Validated limits of every joint plus the total current limit `Ilim` (A).
///
/// ```
/// use cubearm::planner::{JointLimits, Limits};
/// let j = JointLimits {
///     velocity: 2.6, acceleration: 10.4, jerk: 50.0,
///     position_min: -3.1, position_max: 3.1,
///     i_gap: 2.7754, kb: 0.0464, km: 10.228, gear: 161.0,
/// };
/// assert!(Limits::new(vec![j; 6], 25.0).is_ok());
/// let bad = JointLimits { velocity: -1.0, ..j };
/// let err = Limits::new(vec![j, j, bad], 25.0).unwrap_err();
/// assert_eq!(err.to_string(), "joint 3: velocity limit VC must be finite and > 0 rad/s, got -1");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    joints: Vec<JointLimits>,
    current: f64,
}

impl Limits {
    /// Validates and stores the per-joint limits and the current limit `current` (A).
    ///
    /// # Errors
    /// [`PlanError::Limit`], [`PlanError::PositionOrder`] naming the joint (1-based) and the
    /// limit, [`PlanError::CurrentLimit`]; [`PlanError::JointCount`] for an empty list.
    pub fn new(joints: Vec<JointLimits>, current: f64) -> Result<Self, PlanError> {
        if joints.is_empty() {
            return Err(PlanError::JointCount {
                what: "limits",
                expected: 1,
                got: 0,
            });
        }
        for (j, l) in joints.iter().enumerate() {
            l.validate(j + 1)?;
        }
        if !(current.is_finite() && current > 0.0) {
            return Err(PlanError::CurrentLimit { value: current });
        }
        Ok(Self { joints, current })
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always false (validation rejects an empty list).
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Limits of joint index `j` (0-based).
    pub fn joint(&self, j: usize) -> &JointLimits {
        &self.joints[j]
    }

    /// All joints' limits.
    pub fn joints(&self) -> &[JointLimits] {
        &self.joints
    }

    /// Total current limit `Ilim`, A.
    pub fn current(&self) -> f64 {
        self.current
    }
}
