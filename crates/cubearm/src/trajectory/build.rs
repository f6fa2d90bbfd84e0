//! Building a trajectory from knots (validated), from a paper-class spline, and re-timing it.

use super::{Metadata, Trajectory, TrajectoryError};
use crate::spline::{cubic, Spline};

/// Relative tolerance of the smoothness checks of [`Trajectory::new`]: a velocity jump at an
/// interior knot or a velocity at an end may be at most `CONTINUITY_TOL * scale` rad/s, with
/// `scale = max(1 rad/s, largest |velocity| at a knot, largest h_i |a| of an interval)`; an end
/// acceleration at most `CONTINUITY_TOL * max(1, largest |a_k|)` rad/s^2. `1e-9` is far above
/// the rounding of a spline solve (about `1e-15` relative) and of a solver's converged
/// equality constraints, and far below anything an arm can feel.
pub const CONTINUITY_TOL: f64 = 1e-9;

/// The knots of a trajectory, row-major per knot (see the [module docs](super)).
#[derive(Debug, Clone, PartialEq)]
pub struct Knots {
    /// Number of joints `J` (>= 1).
    pub joints: usize,
    /// Knot times, s: `n >= 2`, `times[0] = 0`, strictly increasing, finite.
    pub times: Vec<f64>,
    /// Knot positions, rad, row-major `n x J` (`[k * J + j]`).
    pub positions: Vec<f64>,
    /// Knot accelerations, rad/s^2, row-major `n x J`; zero at the first and last knot.
    pub accelerations: Vec<f64>,
    /// Knot indices of the real via-points: strictly increasing, `0` first, `n - 1` last.
    pub via: Vec<usize>,
}

impl Trajectory {
    /// Builds a trajectory from its knots, with empty [`Metadata`].
    ///
    /// # Errors
    /// [`TrajectoryError`] naming the field: fewer than 2 knots, no joints, a wrong array
    /// length, a non-finite value, times not starting at 0 or not strictly increasing, bad via
    /// indices, or knots that are not rest-to-rest C2 (beyond [`CONTINUITY_TOL`]).
    ///
    /// # Example
    /// ```
    /// use cubearm::trajectory::{Knots, Trajectory, TrajectoryError};
    /// // standing still at 0.5 rad for 2 s: via-points at both ends, one inserted knot
    /// let still = Knots { joints: 1, times: vec![0.0, 1.0, 2.0], positions: vec![0.5; 3],
    ///                     accelerations: vec![0.0; 3], via: vec![0, 2] };
    /// assert!(Trajectory::new(still.clone()).is_ok());
    /// // moving the inserted knot alone breaks the rest-to-rest C2 property
    /// let moved = Knots { positions: vec![0.5, 0.6, 0.5], ..still };
    /// let err = Trajectory::new(moved).unwrap_err();
    /// assert!(matches!(err, TrajectoryError::NotSmooth { knot: 0, joint: 1, .. }), "{err}");
    /// ```
    pub fn new(knots: Knots) -> Result<Self, TrajectoryError> {
        let Knots {
            joints,
            times,
            positions,
            accelerations,
            via,
        } = knots;
        let n = times.len();
        if n < 2 {
            return Err(TrajectoryError::TooFewKnots { got: n });
        }
        if joints == 0 {
            return Err(TrajectoryError::NoJoints);
        }
        for (field, v) in [("positions", &positions), ("accelerations", &accelerations)] {
            if v.len() != n * joints {
                return Err(TrajectoryError::Length {
                    field,
                    expected: n * joints,
                    got: v.len(),
                    rule: "knots x joints",
                });
            }
            if let Some((i, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(TrajectoryError::NonFinite {
                    field,
                    knot: i / joints,
                    joint: i % joints + 1,
                    value,
                });
            }
        }
        check_times(&times)?;
        check_via(&via, n)?;
        let h = times.windows(2).map(|w| w[1] - w[0]).collect();
        let traj = Trajectory {
            joints,
            t: times,
            h,
            q: positions,
            a: accelerations,
            via,
            meta: Metadata::default(),
        };
        traj.check_smooth()?;
        Ok(traj)
    }

    /// Velocity continuity at interior knots, rest at both ends (see [`CONTINUITY_TOL`]).
    fn check_smooth(&self) -> Result<(), TrajectoryError> {
        let (n, nj) = (self.t.len(), self.joints);
        let (mut v_scale, mut a_scale) = (1.0f64, 1.0f64);
        for i in 0..n - 1 {
            for j in 0..nj {
                let (v0, v1) = cubic::raw_end_velocities(self, i, j);
                let (a0, a1) = (self.acc(i, j).abs(), self.acc(i + 1, j).abs());
                v_scale = v_scale
                    .max(v0.abs())
                    .max(v1.abs())
                    .max(self.h[i] * a0.max(a1));
                a_scale = a_scale.max(a0).max(a1);
            }
        }
        let (tol_v, tol_a) = (CONTINUITY_TOL * v_scale, CONTINUITY_TOL * a_scale);
        let fail = |knot, joint, what, value: f64, tol| {
            Err(TrajectoryError::NotSmooth {
                knot,
                joint: joint + 1,
                what,
                value,
                tol,
            })
        };
        for j in 0..nj {
            let v_start = cubic::raw_end_velocities(self, 0, j).0;
            if v_start.abs() > tol_v {
                return fail(0, j, "the start velocity (rad/s)", v_start, tol_v);
            }
            for (k, what) in [
                (0, "the start acceleration (rad/s^2)"),
                (n - 1, "the end acceleration (rad/s^2)"),
            ] {
                if self.acc(k, j).abs() > tol_a {
                    return fail(k, j, what, self.acc(k, j), tol_a);
                }
            }
            for k in 1..n - 1 {
                let jump = cubic::raw_end_velocities(self, k, j).0
                    - cubic::raw_end_velocities(self, k - 1, j).1;
                if jump.abs() > tol_v {
                    return fail(k, j, "the velocity jump (rad/s)", jump, tol_v);
                }
            }
            let v_end = cubic::raw_end_velocities(self, n - 2, j).1;
            if v_end.abs() > tol_v {
                return fail(n - 1, j, "the end velocity (rad/s)", v_end, tol_v);
            }
        }
        Ok(())
    }

    /// The same path `c` times slower: knot times `c t_k`, accelerations `a_k / c^2` (so
    /// velocities scale as `1/c`, accelerations `1/c^2`, jerks `1/c^3`); metadata kept.
    ///
    /// # Errors
    /// [`TrajectoryError::Scale`] unless `c` is finite and > 0.
    pub fn scaled(&self, c: f64) -> Result<Self, TrajectoryError> {
        if !(c.is_finite() && c > 0.0) {
            return Err(TrajectoryError::Scale(c));
        }
        let c2 = c * c;
        let mut out = self.clone();
        out.t.iter_mut().for_each(|t| *t *= c);
        out.h = out.t.windows(2).map(|w| w[1] - w[0]).collect();
        out.a.iter_mut().for_each(|a| *a /= c2);
        if let Some(i) = out.h.iter().position(|&h| !(h > 0.0 && h.is_finite())) {
            return Err(TrajectoryError::Time {
                index: i + 1,
                rule: format!("scaled by {c}, the knot times are no longer strictly increasing"),
                value: out.t[i + 1],
            });
        }
        Ok(out)
    }
}

fn check_times(t: &[f64]) -> Result<(), TrajectoryError> {
    if t[0] != 0.0 {
        return Err(TrajectoryError::Time {
            index: 0,
            rule: "the first knot time must be 0 s".into(),
            value: t[0],
        });
    }
    for (i, w) in t.windows(2).enumerate() {
        if !w[1].is_finite() {
            return Err(TrajectoryError::Time {
                index: i + 1,
                rule: "knot times must be finite".into(),
                value: w[1],
            });
        }
        if w[1] <= w[0] {
            return Err(TrajectoryError::Time {
                index: i + 1,
                rule: format!(
                    "knot times must increase strictly, but times[{i}] = {} s",
                    w[0]
                ),
                value: w[1],
            });
        }
    }
    Ok(())
}

fn check_via(via: &[usize], n: usize) -> Result<(), TrajectoryError> {
    let err = |m: String| Err(TrajectoryError::Via(m));
    if via.len() < 2 {
        return err(format!(
            "a trajectory needs at least 2 via-points (start and end), got {}",
            via.len()
        ));
    }
    if via[0] != 0 {
        return err(format!(
            "the first via-point must be knot 0 (the start), got {}",
            via[0]
        ));
    }
    if via[via.len() - 1] != n - 1 {
        return err(format!(
            "the last via-point must be knot {} (the end), got {}",
            n - 1,
            via[via.len() - 1]
        ));
    }
    if let Some(p) = via.windows(2).position(|w| w[1] <= w[0]) {
        return err(format!(
            "knot indices must increase strictly, but via[{}] = {} follows via[{p}] = {}",
            p + 1,
            via[p + 1],
            via[p]
        ));
    }
    Ok(())
}

/// The paper's class: the spline's knots (virtual knots second and second-to-last) with its
/// knot accelerations; evaluation agrees with the spline's to rounding (the interval lengths
/// are recomputed from the knot times).
impl From<&Spline> for Trajectory {
    fn from(s: &Spline) -> Self {
        let (n, nj) = (s.knot_count(), s.joints());
        let (kq, ka) = (s.knot_positions(), s.knot_accelerations());
        let row_major = |m: &nalgebra::DMatrix<f64>| -> Vec<f64> {
            (0..n)
                .flat_map(|k| (0..nj).map(move |j| m[(k, j)]))
                .collect()
        };
        let t = s.knot_times().to_vec();
        Trajectory {
            joints: nj,
            h: t.windows(2).map(|w| w[1] - w[0]).collect(),
            t,
            q: row_major(kq),
            a: row_major(ka),
            via: (0..s.via().nrows()).map(|p| s.knot_of_point(p)).collect(),
            meta: Metadata::default(),
        }
    }
}
