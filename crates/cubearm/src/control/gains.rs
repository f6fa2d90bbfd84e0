//! Discrete pole placement for one joint (paper section IV): the double integrator with zero-order
//! hold, continuous poles mapped by `z = exp(s T)`, gains by Ackermann's formula.

use crate::error::{Error, Result};
use nalgebra::{Matrix2, Vector2};

/// The discrete feedback of one joint, `v(k) = -kd[0] e1(k) - kd[1] e2(k)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// `[kd1, kd2]`: 1/s^2 on the position error (rad) and 1/s on the velocity error (rad/s),
    /// giving an acceleration in rad/s^2.
    pub kd: [f64; 2],
    /// Poles of the closed-loop discrete error dynamics, `exp(s_i T)` (dimensionless).
    pub poles_discrete: [f64; 2],
    /// Continuous poles the design started from, 1/s.
    pub poles_continuous: [f64; 2],
    /// Sampling period the design assumed, s.
    pub period: f64,
}

impl Gains {
    /// The same continuous poles placed for another sampling period `period` (s), e.g. the mean
    /// period measured on the bus (paper IV: "computed ... according to the average interaction
    /// interval").
    ///
    /// # Errors
    /// As [`design_gains`].
    pub fn redesign(&self, period: f64) -> Result<Gains> {
        design_gains(period, self.poles_continuous)
    }

    /// `A - B Kd`, the closed-loop discrete error dynamics of the double integrator.
    pub fn closed_loop(&self) -> Matrix2<f64> {
        let (a, b) = zoh_double_integrator(self.period);
        a - b * nalgebra::RowVector2::new(self.kd[0], self.kd[1])
    }
}

/// The double integrator `z1' = z2, z2' = u` sampled with zero-order hold at period `t` (s):
/// `A = [[1, T], [0, 1]]`, `B = [T^2/2, T]`.
pub fn zoh_double_integrator(t: f64) -> (Matrix2<f64>, Vector2<f64>) {
    (Matrix2::new(1.0, t, 0.0, 1.0), Vector2::new(t * t / 2.0, t))
}

/// Gains that place the discrete poles at `exp(s_i T)` for the continuous poles `s_i` (1/s) and the
/// sampling period `period` (s). With 16.4 ms and `[-8, -10]` this gives the paper's
/// `Kd = [69.149, 16.153]` and poles `0.877, 0.8487`.
///
/// # Errors
/// [`Error::Input`] when `period` is not finite and positive or a pole is not finite.
pub fn design_gains(period: f64, poles_continuous: [f64; 2]) -> Result<Gains> {
    if !(period.is_finite() && period > 0.0) {
        return Err(Error::Input(format!(
            "the sampling period must be finite and > 0 s, got {period}"
        )));
    }
    if let Some(p) = poles_continuous.iter().find(|p| !p.is_finite()) {
        return Err(Error::Input(format!(
            "continuous poles must be finite, got {p}"
        )));
    }
    let poles_discrete = poles_continuous.map(|s| (s * period).exp());
    let (a, b) = zoh_double_integrator(period);
    let kd = ackermann(&a, &b, poles_discrete)?;
    Ok(Gains {
        kd,
        poles_discrete,
        poles_continuous,
        period,
    })
}

/// Ackermann's formula for a 2-state, 1-input system: `K = [0 1] C^-1 phi(A)`, with the
/// controllability matrix `C = [B, AB]` and `phi(z) = (z - p1)(z - p2)`.
fn ackermann(a: &Matrix2<f64>, b: &Vector2<f64>, poles: [f64; 2]) -> Result<[f64; 2]> {
    let c = Matrix2::from_columns(&[*b, a * b]);
    let c_inv = c
        .try_inverse()
        .ok_or_else(|| Error::Input("the sampled system is not controllable".into()))?;
    let (sum, product) = (poles[0] + poles[1], poles[0] * poles[1]);
    let phi = a * a - a * sum + Matrix2::identity() * product;
    let k = c_inv.row(1) * phi;
    Ok([k[0], k[1]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    #[test]
    fn reproduces_the_papers_gains_and_poles() {
        // Paper IV: T = 16.4 ms, "Kd = [69.149 16.153] with the closed loop poles pd1 = 0.877 and
        // pd2 = 0.8487"; the continuous poles -8 and -10 are from paper-notes.
        let g = design_gains(0.0164, [-8.0, -10.0]).unwrap();
        assert_abs_diff_eq!(g.kd[0], 69.149, epsilon = 5e-4);
        assert_abs_diff_eq!(g.kd[1], 16.153, epsilon = 5e-4);
        assert_abs_diff_eq!(g.poles_discrete[0], 0.877, epsilon = 5e-4);
        assert_abs_diff_eq!(g.poles_discrete[1], 0.8487, epsilon = 5e-5);
    }

    /// Eigenvalues of a real 2x2 matrix from its trace and determinant, sorted descending (real
    /// parts; the imaginary part is returned too).
    fn eigenvalues(m: &Matrix2<f64>) -> ([f64; 2], f64) {
        let (tr, det) = (m.trace(), m.determinant());
        let disc = tr * tr / 4.0 - det;
        if disc >= 0.0 {
            let r = disc.sqrt();
            ([tr / 2.0 + r, tr / 2.0 - r], 0.0)
        } else {
            ([tr / 2.0, tr / 2.0], (-disc).sqrt())
        }
    }

    proptest! {
        #[test]
        fn ackermann_matches_the_hand_derived_closed_form(
            t in 1e-3f64..0.1, s1 in -50.0f64..-0.5, s2 in -50.0f64..-0.5,
        ) {
            // By hand for the ZOH double integrator: trace(A - BK) = 2 - k1 T^2/2 - k2 T and
            // det(A - BK) = 1 - k2 T + k1 T^2/2, so with z1 + z2 = s and z1 z2 = p:
            // k1 = (1 - s + p) / T^2, k2 = (3 - s - p) / (2 T).
            let g = design_gains(t, [s1, s2]).unwrap();
            let (z1, z2) = ((s1 * t).exp(), (s2 * t).exp());
            let (s, p) = (z1 + z2, z1 * z2);
            let k1 = (1.0 - s + p) / (t * t);
            let k2 = (3.0 - s - p) / (2.0 * t);
            prop_assert!((g.kd[0] - k1).abs() <= 1e-7 * k1.abs().max(1.0));
            prop_assert!((g.kd[1] - k2).abs() <= 1e-7 * k2.abs().max(1.0));
        }

        #[test]
        fn the_closed_loop_has_the_designed_poles(
            t in 1e-3f64..0.1, s1 in -50.0f64..-0.5, ds in 0.5f64..20.0,
        ) {
            let g = design_gains(t, [s1, s1 - ds]).unwrap();
            let (ev, im) = eigenvalues(&g.closed_loop());
            // A root's rounding error grows as 1 / (distance between the roots).
            let sep = g.poles_discrete[0] - g.poles_discrete[1];
            let tol = 1e-13 / sep + 1e-12;
            prop_assert_eq!(im, 0.0);
            prop_assert!((ev[0] - g.poles_discrete[0]).abs() <= tol);
            prop_assert!((ev[1] - g.poles_discrete[1]).abs() <= tol);
        }
    }

    #[test]
    fn the_papers_closed_loop_eigenvalues() {
        let g = design_gains(0.0164, [-8.0, -10.0]).unwrap();
        let (ev, im) = eigenvalues(&g.closed_loop());
        assert_eq!(im, 0.0);
        assert_abs_diff_eq!(ev[0], (-8.0f64 * 0.0164).exp(), epsilon = 1e-12);
        assert_abs_diff_eq!(ev[1], (-10.0f64 * 0.0164).exp(), epsilon = 1e-12);
    }

    #[test]
    fn redesign_from_a_measured_period() {
        let g = design_gains(0.0164, [-8.0, -10.0]).unwrap();
        let h = g.redesign(0.0170).unwrap();
        assert_eq!(h, design_gains(0.0170, [-8.0, -10.0]).unwrap());
        // A longer period needs smaller gains for the same continuous poles.
        assert!(h.kd[0] < g.kd[0] && h.kd[1] < g.kd[1]);
    }

    #[test]
    fn rejects_bad_periods_and_poles() {
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                design_gains(t, [-8.0, -10.0]),
                Err(Error::Input(_))
            ));
        }
        assert!(matches!(
            design_gains(0.01, [f64::NAN, -10.0]),
            Err(Error::Input(_))
        ));
    }
}
