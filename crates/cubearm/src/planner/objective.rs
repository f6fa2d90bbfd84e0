//! The time-jerk objective `J(h) = kT * N * sum(h) + kJ * sum_j int (jerk_j)^2 dt`.

use super::PlanError;
use crate::spline::{Spline, SplineGradient};

/// Weights of the objective; the paper's run uses `k_t = 10`, `k_j = 1` (the default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Time weight `kT`, per joint and second (>= 0).
    pub k_t: f64,
    /// Jerk weight `kJ`, per rad^2/s^5 (>= 0).
    pub k_j: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            k_t: 10.0,
            k_j: 1.0,
        }
    }
}

impl Weights {
    /// Checks both weights are finite and >= 0.
    ///
    /// # Errors
    /// [`PlanError::Option`] naming `k_t` or `k_j`.
    pub fn validate(&self) -> Result<(), PlanError> {
        for (name, value) in [("k_t", self.k_t), ("k_j", self.k_j)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(PlanError::Option {
                    name,
                    rule: "must be finite and >= 0",
                    value,
                });
            }
        }
        Ok(())
    }
}

/// Objective `kT * J * sum(h) + kJ * sum_j sum_i (a_{i+1,j} - a_{i,j})^2 / h_i` (the integral
/// of the squared piecewise-constant jerk, exactly), with its gradient w.r.t. `h` written
/// into `gradient` (length `m + 2`).
///
/// ```
/// use cubearm::planner::{objective, Weights};
/// use cubearm::spline::{Spline, SplineGradient};
/// use nalgebra::DMatrix;
/// let via = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
/// let s = Spline::new(&via, &[0.5, 1.0, 0.5]).unwrap();
/// let mut g = [0.0; 3];
/// let w = Weights { k_t: 1.0, k_j: 0.0 };
/// assert_eq!(objective(&s, &SplineGradient::new(&s), &w, &mut g), 2.0);
/// assert_eq!(g, [1.0; 3]);
/// ```
pub fn objective(spline: &Spline, grad: &SplineGradient, w: &Weights, gradient: &mut [f64]) -> f64 {
    let nj = spline.joints() as f64;
    gradient.fill(w.k_t * nj);
    let mut f = w.k_t * nj * spline.duration();
    for j in 0..spline.joints() {
        f += w.k_j * spline.squared_jerk(j);
        for (g, d) in gradient.iter_mut().zip(grad.d_squared_jerk(j)) {
            *g += w.k_j * d;
        }
    }
    f
}
