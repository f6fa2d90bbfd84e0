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
/// into `gradient` (length [`SplineGradient::n_vars`]: `h` then the free knot positions).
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
    let nh = spline.interval_count();
    gradient.fill(0.0);
    gradient[..nh].fill(w.k_t * nj);
    let mut f = w.k_t * nj * spline.duration();
    for j in 0..spline.joints() {
        f += w.k_j * spline.squared_jerk(j);
        grad.add_local(j, w.k_j, grad.d_squared_jerk(j), gradient);
    }
    f
}

/// The Gauss-Newton part of the objective's Hessian over the variables (column-major
/// `n_vars x n_vars`, overwritten): the jerk term is `kJ sum r^2` with residuals
/// `r_ij = (a_{i+1,j} - a_{i,j}) / sqrt(h_i)`, so `2 kJ sum grad r grad r^T` is positive
/// semidefinite and exact in the free knot positions at fixed `h` (where `r` is linear). The
/// SQP adds a damped-BFGS correction for the rest of the curvature.
pub fn objective_gauss_newton(
    spline: &Spline,
    grad: &SplineGradient,
    w: &Weights,
    out: &mut [f64],
) {
    let nx = grad.n_vars();
    out.fill(0.0);
    if w.k_j == 0.0 {
        return;
    }
    let (h, a) = (spline.h(), spline.knot_accelerations());
    let width = grad.width();
    let mut local = vec![0.0; width];
    let mut row = vec![0.0; nx];
    let mut nz: Vec<usize> = Vec::with_capacity(width);
    for j in 0..spline.joints() {
        for (i, &hi) in h.iter().enumerate() {
            let sq = hi.sqrt();
            let (d1, d0) = (grad.d_acceleration(i + 1, j), grad.d_acceleration(i, j));
            for l in 0..width {
                local[l] = (d1[l] - d0[l]) / sq;
            }
            local[i] -= 0.5 * (a[(i + 1, j)] - a[(i, j)]) / (hi * sq);
            row.fill(0.0);
            grad.add_local(j, 1.0, &local, &mut row);
            nz.clear();
            nz.extend((0..nx).filter(|&c| row[c] != 0.0));
            let c2 = 2.0 * w.k_j;
            for &c in &nz {
                let rc = c2 * row[c];
                let col = &mut out[c * nx..(c + 1) * nx];
                for &r in &nz {
                    col[r] += rc * row[r];
                }
            }
        }
    }
}
