//! Evaluating the trajectory and its derivatives at times: one interval search per time.

use super::Trajectory;
use crate::spline::cubic::{self, At};
use crate::spline::{basis, Samples};
use nalgebra::DMatrix;

impl Trajectory {
    /// The interval containing time `t` (s) and the local offset `t - t_i` (s): intervals are
    /// half-open `[t_i, t_{i+1})` except the last, which includes `T`. `None` outside `[0, T]`
    /// or for NaN.
    pub fn locate(&self, t: f64) -> Option<(usize, f64)> {
        match self.at(t) {
            At::Inside(i, s) => Some((i, s)),
            _ => None,
        }
    }

    /// Binary search for `t`.
    pub(crate) fn at(&self, t: f64) -> At {
        cubic::locate(&self.t, t)
    }

    /// [`Trajectory::at`] starting from the interval `hint` of the previous time: for times
    /// in increasing order (a check's samples) this is one or two comparisons instead of a
    /// binary search; any other order falls back to the search. Same result as `at`.
    #[inline]
    pub(crate) fn at_from(&self, t: f64, hint: &mut usize) -> At {
        let last = self.t.len() - 2;
        let i = *hint;
        let found = if t.is_nan() || t < self.t[i] || t > self.t[last + 1] {
            None // before the hint, NaN, or after the end
        } else if i == last || t < self.t[i + 1] {
            Some(i)
        } else if i + 1 == last || t < self.t[i + 2] {
            Some(i + 1)
        } else {
            None
        };
        match found {
            Some(i) => {
                *hint = i;
                At::Inside(i, t - self.t[i])
            }
            None => {
                let at = self.at(t);
                if let At::Inside(i, _) = at {
                    *hint = i;
                }
                at
            }
        }
    }

    /// `d^order/dt^order` of joint `j` on interval `i` at local offset `s` (s): the cubic of
    /// the [module docs](super) (`order` 0..=3 gives rad, rad/s, rad/s^2, rad/s^3; higher is 0).
    /// `s` is not clamped: values outside `[0, h_i]` extrapolate the cubic.
    ///
    /// # Panics
    /// If `i >= n - 1` or `j >= J`.
    pub fn value(&self, i: usize, j: usize, s: f64, order: usize) -> f64 {
        cubic::value(self, i, j, s, order)
    }

    /// Writes `d^order/dt^order` of every joint at time `t` (s) into `out` (length `J`).
    /// Outside `[0, T]` the arm is at rest at the end positions: position clamps to the first
    /// or last knot and every derivative is 0. NaN gives NaN.
    ///
    /// # Panics
    /// If `out.len()` differs from the joint count.
    pub fn derivative_at(&self, order: usize, t: f64, out: &mut [f64]) {
        assert_eq!(out.len(), self.joints, "out must have one entry per joint");
        match self.at(t) {
            At::Nan => out.fill(f64::NAN),
            At::Rest(k) => {
                if order == 0 {
                    out.copy_from_slice(self.knot_position(k));
                } else {
                    out.fill(0.0);
                }
            }
            At::Inside(i, s) => {
                let b = basis(order, s, self.h[i]);
                for (j, o) in out.iter_mut().enumerate() {
                    *o = cubic::combine(self, &b, i, j);
                }
            }
        }
    }

    /// Positions (rad) of every joint at time `t` (s), held at the ends outside `[0, T]`.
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
    /// [`Trajectory::locate`]); 0 outside `[0, T]`.
    pub fn jerk_at(&self, t: f64, out: &mut [f64]) {
        self.derivative_at(3, t, out)
    }

    /// Position (rad), velocity (rad/s), acceleration (rad/s^2) and jerk (rad/s^3) of every
    /// joint at a located time, into the four slices (length `J` each).
    #[inline(always)]
    pub(crate) fn state(&self, at: At, out: [&mut [f64]; 4]) {
        let [q, qd, qdd, qddd] = out;
        match at {
            At::Nan => [q, qd, qdd, qddd]
                .into_iter()
                .for_each(|o| o.fill(f64::NAN)),
            At::Rest(k) => {
                q.copy_from_slice(self.knot_position(k));
                qd.fill(0.0);
                qdd.fill(0.0);
                qddd.fill(0.0);
            }
            At::Inside(i, s) => {
                let (nj, h) = (self.joints, self.h[i]);
                let (b0, b1, b2, b3) = (
                    basis(0, s, h),
                    basis(1, s, h),
                    basis(2, s, h),
                    basis(3, s, h),
                );
                // whole rows sliced once: the loop below has no bounds checks
                let (qa, qb) = (
                    &self.q[i * nj..(i + 1) * nj],
                    &self.q[(i + 1) * nj..(i + 2) * nj],
                );
                let (aa, ab) = (
                    &self.a[i * nj..(i + 1) * nj],
                    &self.a[(i + 1) * nj..(i + 2) * nj],
                );
                let (q, qd, qdd, qddd) =
                    (&mut q[..nj], &mut qd[..nj], &mut qdd[..nj], &mut qddd[..nj]);
                for j in 0..nj {
                    // the order of operations of `cubic::combine`
                    let (a0, a1) = (aa[j], ab[j]);
                    q[j] = b0[0] * a0 + b0[1] * a1 + b0[2] * qb[j] + b0[3] * qa[j];
                    qd[j] = b1[0] * a0 + b1[1] * a1 + b1[2] * qb[j] + b1[3] * qa[j];
                    // orders 2 and 3 have no position terms (their basis entries are 0)
                    qdd[j] = b2[0] * a0 + b2[1] * a1;
                    qddd[j] = b3[0] * a0 + b3[1] * a1;
                }
            }
        }
    }

    /// Position, velocity, acceleration and jerk of every joint at time `t` (s) into `q`
    /// (rad), `qd` (rad/s), `qdd` (rad/s^2), `qddd` (rad/s^3), one interval search for all.
    ///
    /// # Panics
    /// If a slice's length differs from the joint count.
    pub fn state_at(
        &self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
        qddd: &mut [f64],
    ) {
        for o in [&*q, &*qd, &*qdd, &*qddd] {
            assert_eq!(
                o.len(),
                self.joints,
                "each output needs one entry per joint"
            );
        }
        self.state(self.at(t), [q, qd, qdd, qddd]);
    }

    /// Samples every joint at `times` (s) into row-major `(times.len(), J)` slices (`[r * J +
    /// j]`): positions `q` (rad), velocities `qd` (rad/s), accelerations `qdd` (rad/s^2),
    /// jerks `qddd` (rad/s^3), with the rest-at-the-ends rule of [`Trajectory::derivative_at`].
    /// One interval search per time (one or two comparisons for increasing times); no
    /// allocation.
    ///
    /// # Panics
    /// If a slice's length is not `times.len() * J`.
    pub fn sample_into(
        &self,
        times: &[f64],
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
        qddd: &mut [f64],
    ) {
        let nj = self.joints;
        for o in [&*q, &*qd, &*qdd, &*qddd] {
            assert_eq!(
                o.len(),
                times.len() * nj,
                "each output needs times x joints entries"
            );
        }
        let mut hint = 0;
        let rows = q
            .chunks_exact_mut(nj)
            .zip(qd.chunks_exact_mut(nj))
            .zip(qdd.chunks_exact_mut(nj))
            .zip(qddd.chunks_exact_mut(nj));
        for (&t, (((q, qd), qdd), qddd)) in times.iter().zip(rows) {
            self.state(self.at_from(t, &mut hint), [q, qd, qdd, qddd]);
        }
    }

    /// Samples position, velocity, acceleration and jerk of every joint at `times` (s), as
    /// matrices (rows = times), with the rest-at-the-ends rule of [`Trajectory::derivative_at`].
    ///
    /// ```
    /// use cubearm::{spline::Spline, trajectory::Trajectory};
    /// use nalgebra::DMatrix;
    /// let via = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    /// let traj = Trajectory::from(&Spline::new(&via, &[0.5, 1.0, 0.5]).unwrap());
    /// let out = traj.sample(&[-1.0, 0.0, 2.0, 5.0]);
    /// assert_eq!(out.position[(0, 0)], 0.0);
    /// assert!((out.position[(2, 0)] - 1.0).abs() < 1e-12); // t = T = 2 s
    /// assert_eq!((out.position[(3, 0)], out.velocity[(3, 0)]), (1.0, 0.0));
    /// ```
    pub fn sample(&self, times: &[f64]) -> Samples {
        let (nt, nj) = (times.len(), self.joints);
        let mut flat = [(); 4].map(|_| vec![0.0; nt * nj]);
        let [q, qd, qdd, qddd] = &mut flat;
        self.sample_into(times, q, qd, qdd, qddd);
        let [position, velocity, acceleration, jerk] =
            flat.map(|v| DMatrix::from_row_slice(nt, nj, &v));
        Samples {
            times: times.to_vec(),
            position,
            velocity,
            acceleration,
            jerk,
        }
    }
}
