//! What a trajectory carries besides its knots: the robot, the limits it was planned under, the
//! planner's settings and statistics.

use serde_json::{Map, Value};

/// How a [`Trajectory`](super::Trajectory) was made. Not used by evaluation or the check (a
/// check takes the limits to check against explicitly, so that a file's limits are never
/// trusted for a robot); written to and read from JSON.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Metadata {
    /// Name of the robot it was planned for (`""` when unknown).
    pub robot: String,
    /// The limits it was planned under (`None` when unknown).
    pub limits: Option<PlannedLimits>,
    /// The planner's objective value at the result (`None` when unknown).
    pub objective: Option<f64>,
    /// Planner settings (weights `kT`, `kJ`, method, options): JSON values by name.
    pub settings: Map<String, Value>,
    /// Statistics (iterations, timings, repair factor): JSON values by name.
    pub stats: Map<String, Value>,
    /// The cell it was checked in (`cubearm plan` records the task's environment boxes and
    /// margin), JSON values by name; `None` when not recorded.
    pub environment: Option<Map<String, Value>>,
}

/// Per-joint limits a trajectory was planned under, SI units; the motor model is the robot's.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedLimits {
    /// Velocity limits, rad/s, one per joint (> 0).
    pub velocity: Vec<f64>,
    /// Acceleration limits, rad/s^2 (> 0).
    pub acceleration: Vec<f64>,
    /// Jerk limits, rad/s^3 (> 0).
    pub jerk: Vec<f64>,
    /// Lower position limits, rad.
    pub position_min: Vec<f64>,
    /// Upper position limits, rad (> `position_min`).
    pub position_max: Vec<f64>,
    /// Total current limit, A (> 0), or `None` when the current was not limited.
    pub current: Option<f64>,
}

impl PlannedLimits {
    /// Checks lengths (`joints` each), finiteness and signs; the message names the field and
    /// the joint (1-based), e.g. `"velocity[2] (joint 3): must be finite and > 0 rad/s, got -1"`.
    pub fn validate(&self, joints: usize) -> Result<(), String> {
        let positive = [
            ("velocity", &self.velocity, "rad/s"),
            ("acceleration", &self.acceleration, "rad/s^2"),
            ("jerk", &self.jerk, "rad/s^3"),
        ];
        for (name, v, unit) in positive {
            expect_len(name, v, joints)?;
            if let Some((j, x)) = v
                .iter()
                .enumerate()
                .find(|(_, x)| !(x.is_finite() && **x > 0.0))
            {
                return Err(format!(
                    "{name}[{j}] (joint {}): must be finite and > 0 {unit}, got {x}",
                    j + 1
                ));
            }
        }
        expect_len("position_min", &self.position_min, joints)?;
        expect_len("position_max", &self.position_max, joints)?;
        for j in 0..joints {
            let (lo, hi) = (self.position_min[j], self.position_max[j]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(format!(
                    "position[{j}] (joint {}): needs finite min < max rad, got [{lo}, {hi}]",
                    j + 1
                ));
            }
        }
        match self.current {
            Some(c) if !(c.is_finite() && c > 0.0) => Err(format!(
                "current: must be finite and > 0 A (or null for no limit), got {c}"
            )),
            _ => Ok(()),
        }
    }
}

fn expect_len(name: &str, v: &[f64], joints: usize) -> Result<(), String> {
    if v.len() == joints {
        Ok(())
    } else {
        Err(format!(
            "{name}: expected {joints} values (one per joint), got {}",
            v.len()
        ))
    }
}
