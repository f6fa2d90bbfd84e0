//! Evaluating the spline and its derivatives at arbitrary times.

use super::{
    basis::basis,
    cubic::{self, At},
    Spline,
};
use nalgebra::DMatrix;

/// Position, velocity, acceleration and jerk sampled at given times (rows = times,
/// cols = joints); rad, rad/s, rad/s^2, rad/s^3.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Sample times, s.
    pub times: Vec<f64>,
    /// Positions, rad.
    pub position: DMatrix<f64>,
    /// Velocities, rad/s.
    pub velocity: DMatrix<f64>,
    /// Accelerations, rad/s^2.
    pub acceleration: DMatrix<f64>,
    /// Jerks, rad/s^3.
    pub jerk: DMatrix<f64>,
}

impl Spline {
    /// The interval containing time `t` (s) and the local offset `t - t_i` (s): intervals are
    /// half-open `[t_i, t_{i+1})` except the last, which includes `T`. `None` outside `[0, T]`
    /// or for NaN.
    pub fn locate(&self, t: f64) -> Option<(usize, f64)> {
        match self.at(t) {
            At::Inside(i, s) => Some((i, s)),
            _ => None,
        }
    }

    fn at(&self, t: f64) -> At {
        cubic::locate(&self.t, t)
    }

    /// `d^order/dt^order` of joint `j` on interval `i` at local offset `s` (s), evaluated with
    /// the piecewise formula (`order` 0..=3 gives rad, rad/s, rad/s^2, rad/s^3; higher is 0):
    ///
    /// `Q(t) = a_i (t_{i+1}-t)^3/(6h) + a_{i+1} (t-t_i)^3/(6h) + (q_{i+1}/h - a_{i+1} h/6)(t-t_i)
    ///        + (q_i/h - a_i h/6)(t_{i+1}-t)`, `h = h_i`, `a` = knot accelerations.
    ///
    /// `s` is not clamped: values outside `[0, h_i]` extrapolate the cubic.
    pub fn value(&self, i: usize, j: usize, s: f64, order: usize) -> f64 {
        cubic::value(self, i, j, s, order)
    }

    /// Writes `d^order/dt^order` of every joint at time `t` (s) into `out` (length `J`).
    /// Outside `[0, T]` the arm is at rest at the end positions: position clamps to the first
    /// or last via-point and every derivative is 0. NaN gives NaN.
    ///
    /// # Panics
    /// If `out.len()` differs from the joint count.
    pub fn derivative_at(&self, order: usize, t: f64, out: &mut [f64]) {
        assert_eq!(
            out.len(),
            self.joints(),
            "out must have one entry per joint"
        );
        self.each_joint(self.at(t), order, |j, v| out[j] = v);
    }

    /// `put(j, d^order/dt^order of joint j)` for every joint at the located time `at`: NaN for
    /// NaN, at rest outside `[0, T]`, the cubic inside (its basis computed once for all joints).
    #[inline]
    fn each_joint(&self, at: At, order: usize, mut put: impl FnMut(usize, f64)) {
        match at {
            At::Nan => (0..self.joints()).for_each(|j| put(j, f64::NAN)),
            At::Rest(k) => {
                for j in 0..self.joints() {
                    put(j, if order == 0 { self.q[(k, j)] } else { 0.0 });
                }
            }
            At::Inside(i, s) => {
                let b = basis(order, s, self.h[i]);
                for j in 0..self.joints() {
                    put(j, cubic::combine(self, &b, i, j));
                }
            }
        }
    }

    /// Positions (rad) of every joint at time `t` (s); see [`Spline::derivative_at`] for the
    /// clamping outside `[0, T]`.
    pub fn position_at(&self, t: f64, out: &mut [f64]) {
        self.derivative_at(0, t, out)
    }

    /// Velocities (rad/s) at time `t` (s); 0 outside `[0, T]`.
    pub fn velocity_at(&self, t: f64, out: &mut [f64]) {
        self.derivative_at(1, t, out)
    }

    /// Accelerations (rad/s^2) at time `t` (s); 0 outside `[0, T]`.
    pub fn acceleration_at(&self, t: f64, out: &mut [f64]) {
        self.derivative_at(2, t, out)
    }

    /// Jerks (rad/s^3) at time `t` (s), piecewise constant (the interval containing `t`, see
    /// [`Spline::locate`]); 0 outside `[0, T]`.
    pub fn jerk_at(&self, t: f64, out: &mut [f64]) {
        self.derivative_at(3, t, out)
    }

    /// Samples position, velocity, acceleration and jerk of every joint at `times` (s), with the
    /// rest-at-the-ends clamping of [`Spline::derivative_at`].
    ///
    /// ```
    /// use cubearm::spline::Spline;
    /// use nalgebra::DMatrix;
    /// let via = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    /// let s = Spline::new(&via, &[0.5, 1.0, 0.5]).unwrap();
    /// let out = s.sample(&[-1.0, 0.0, 2.0, 5.0]);
    /// assert_eq!(out.position[(0, 0)], 0.0);
    /// assert!((out.position[(2, 0)] - 1.0).abs() < 1e-12); // t = T = 2 s
    /// assert_eq!((out.position[(3, 0)], out.velocity[(3, 0)]), (1.0, 0.0));
    /// ```
    pub fn sample(&self, times: &[f64]) -> Samples {
        let (nt, nj) = (times.len(), self.joints());
        let mut mats = [(); 4].map(|_| DMatrix::zeros(nt, nj));
        for (r, &t) in times.iter().enumerate() {
            // one interval search per time for all four orders
            let at = self.at(t);
            for (order, m) in mats.iter_mut().enumerate() {
                self.each_joint(at, order, |j, v| m[(r, j)] = v);
            }
        }
        let [position, velocity, acceleration, jerk] = mats;
        Samples {
            times: times.to_vec(),
            position,
            velocity,
            acceleration,
            jerk,
        }
    }
}
