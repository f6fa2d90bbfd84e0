//! The evaluator handed to the optimizer: objective, gradient, all constraints, Jacobian.

use super::{
    current::{current_candidates, current_dense, current_rows, CurrentScratch},
    current_exact::current_exact,
    dynamics::InverseDynamics,
    kinematic::{
        acceleration, acceleration_rows, jerk, jerk_rows, velocity, velocity_hull,
        velocity_hull_rows, velocity_rows,
    },
    objective::{objective, objective_gauss_newton, Weights},
    position::{position, position_rows},
    Limits, PlanError,
};
use crate::spline::{KnotLayout, Spline, SplineGradient};
use nalgebra::DMatrix;
use std::ops::Range;

/// How the total-current constraint is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CurrentMode {
    /// No current rows.
    Off,
    /// The paper's candidate method: one row per interval at `t*_i` (the default).
    #[default]
    Candidates,
    /// Maximum over `samples` (>= 2) equally spaced points per interval.
    Dense {
        /// Samples per interval, ends included.
        samples: usize,
    },
    /// The exact maximum over `windows` (>= 1) equal windows of each interval: `samples`
    /// (>= 3) equally spaced points per window, every local maximum refined (see
    /// [`super::current_exact`]).
    Exact {
        /// Windows per interval (one row each).
        windows: usize,
        /// Samples per window, ends included.
        samples: usize,
    },
}

/// How the velocity limit is written as rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VelocityRows {
    /// The exact maximum of `|qd|` over each interval, one row per joint and interval (the
    /// paper's; [`super::velocity`]).
    #[default]
    Interval,
    /// The knot velocities and each interval's middle Bernstein coefficient
    /// ([`super::velocity_hull`]): smooth where they bind, slightly conservative.
    Hull,
}

/// Options of the constraint set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// Torque term `KM/G * |tau|` (true, the default: the supply cannot take back current) or
    /// the signed `KM/G * tau` the paper writes (false).
    pub abs_torque: bool,
    /// Current constraint mode.
    pub current: CurrentMode,
    /// Velocity rows (default [`VelocityRows::Interval`]).
    pub velocity: VelocityRows,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            abs_torque: true,
            current: CurrentMode::Candidates,
            velocity: VelocityRows::Interval,
        }
    }
}

/// Row ranges of each constraint family in [`Evaluation::constraints`], in this order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// [`super::velocity`] rows, `J (m + 2)` (or [`super::velocity_hull`] rows).
    pub velocity: Range<usize>,
    /// [`super::acceleration`] rows, `J (m + 1)`.
    pub acceleration: Range<usize>,
    /// [`super::jerk`] rows, `J (m + 2)`.
    pub jerk: Range<usize>,
    /// [`super::position()`] rows, `2 J (m + 2)`.
    pub position: Range<usize>,
    /// Current rows, `m + 2` (empty for [`CurrentMode::Off`]).
    pub current: Range<usize>,
}

impl Layout {
    /// Total number of constraint rows.
    pub fn len(&self) -> usize {
        self.current.end
    }

    /// True when there are no rows (never for a valid problem).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One evaluation at `h`: everything the NLP solver needs. Constraints are `g(h) >= 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Objective value `J(h)`.
    pub objective: f64,
    /// `dJ/dh`, length `m + 2`.
    pub gradient: Vec<f64>,
    /// All constraint values stacked as in [`Layout`], dimensionless, `>= 0` when feasible.
    pub constraints: Vec<f64>,
    /// `dg/dh`, **row-major** `constraints.len() x (m + 2)`.
    pub jacobian: Vec<f64>,
    n_vars: usize,
}

impl Evaluation {
    /// Number of variables `m + 2`.
    pub fn n_vars(&self) -> usize {
        self.n_vars
    }

    /// Jacobian row `r` (gradient of constraint `r`), length `m + 2`.
    pub fn jacobian_row(&self, r: usize) -> &[f64] {
        &self.jacobian[r * self.n_vars..(r + 1) * self.n_vars]
    }

    /// The Jacobian as an nalgebra matrix (copies).
    pub fn jacobian_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.constraints.len(), self.n_vars, &self.jacobian)
    }
}

/// The planning problem for fixed via-points: evaluates objective and constraints with their
/// derivatives for any `h`, reusing the spline, its derivatives and every buffer between
/// calls (no allocation after the first call).
///
/// ```
/// use cubearm::planner::{JointLimits, Limits, NoLoad, Options, Problem, Weights};
/// use nalgebra::DMatrix;
/// let j = JointLimits {
///     velocity: 2.6, acceleration: 10.4, jerk: 50.0, position_min: -3.1, position_max: 3.1,
///     i_gap: 2.7754, kb: 0.0464, km: 10.228, gear: 161.0,
/// };
/// let via = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 0.5, -0.5, 1.0, 0.2]);
/// let limits = Limits::new(vec![j; 2], 25.0).unwrap();
/// let mut p = Problem::new(&via, limits, Weights::default(), Options::default(), NoLoad { joints: 2 })
///     .unwrap();
/// let rows = p.layout().len(); // 4 families x 2 joints x intervals + 4 current rows
/// let e = p.evaluate(&[0.5, 1.5, 1.5, 0.5]).unwrap();
/// assert_eq!(e.constraints.len(), rows);
/// assert_eq!(e.jacobian.len(), e.constraints.len() * 4);
/// assert!(e.objective > 10.0 * 2.0 * 4.0); // kT * N * T plus the jerk term
/// ```
#[derive(Debug, Clone)]
pub struct Problem<D> {
    spline: Spline,
    grad: SplineGradient,
    limits: Limits,
    weights: Weights,
    options: Options,
    dynamics: D,
    layout: Layout,
    eval: Evaluation,
    scratch: CurrentScratch,
}

impl<D: InverseDynamics> Problem<D> {
    /// Sets up the problem of the paper's class for the real via-points `via` (rows = points,
    /// cols = joints, rad): the variables are the `m + 2` interval lengths.
    ///
    /// # Errors
    /// [`PlanError`]: joint counts of `limits` or `dynamics` differ from `via`'s columns, a
    /// via-point outside its joint's position limits, invalid weights or dense sample count,
    /// invalid via-points ([`PlanError::Spline`]).
    pub fn new(
        via: &DMatrix<f64>,
        limits: Limits,
        weights: Weights,
        options: Options,
        dynamics: D,
    ) -> Result<Self, PlanError> {
        if via.nrows() < 2 {
            return Err(crate::spline::SplineError::TooFewPoints { got: via.nrows() }.into());
        }
        let layout = KnotLayout::paper(via.nrows() - 1);
        Self::with_layout(via, layout, limits, weights, options, dynamics)
    }

    /// Sets up the problem with the knots of `layout`: the variables are
    /// `x = [h, q_free]` (the interval lengths, s, then the free knot positions joint-major,
    /// rad; see [`SplineGradient`]).
    ///
    /// # Errors
    /// As [`Problem::new`], and [`PlanError::Spline`] for a layout that does not fit `via`.
    pub fn with_layout(
        via: &DMatrix<f64>,
        layout: KnotLayout,
        limits: Limits,
        weights: Weights,
        options: Options,
        dynamics: D,
    ) -> Result<Self, PlanError> {
        let nj = via.ncols();
        if limits.len() != nj {
            return Err(PlanError::JointCount {
                what: "limits",
                expected: nj,
                got: limits.len(),
            });
        }
        if dynamics.joints() != nj {
            return Err(PlanError::JointCount {
                what: "dynamics",
                expected: nj,
                got: dynamics.joints(),
            });
        }
        weights.validate()?;
        if let CurrentMode::Exact { windows, samples } = options.current {
            if samples < 3 {
                return Err(PlanError::Option {
                    name: "current exact samples",
                    rule: "must be >= 3",
                    value: samples as f64,
                });
            }
            if windows < 1 {
                return Err(PlanError::Option {
                    name: "current exact windows",
                    rule: "must be >= 1",
                    value: windows as f64,
                });
            }
        }
        if let CurrentMode::Dense { samples } = options.current {
            if samples < 2 {
                return Err(PlanError::Option {
                    name: "current dense samples",
                    rule: "must be >= 2",
                    value: samples as f64,
                });
            }
        }
        if via.nrows() < 2 {
            return Err(crate::spline::SplineError::TooFewPoints { got: via.nrows() }.into());
        }
        let h0 = vec![1.0; layout.knot_count() - 1];
        let nj = via.ncols();
        // free knots start on the straight line between their via-points (any value will do)
        let free = vec![0.0; layout.free_count() * nj];
        let spline = Spline::with_layout(via, layout, &h0, &free)?;
        for j in 0..nj {
            let l = limits.joint(j);
            for p in 0..via.nrows() {
                let value = via[(p, j)];
                if value < l.position_min || value > l.position_max {
                    return Err(PlanError::ViaOutOfRange {
                        point: p,
                        joint: j + 1,
                        value,
                        min: l.position_min,
                        max: l.position_max,
                    });
                }
            }
        }
        let mut at = 0;
        let mut next = |len: usize| {
            at += len;
            at - len..at
        };
        let layout = Layout {
            velocity: next(match options.velocity {
                VelocityRows::Interval => velocity_rows(&spline),
                VelocityRows::Hull => velocity_hull_rows(&spline),
            }),
            acceleration: next(acceleration_rows(&spline)),
            jerk: next(jerk_rows(&spline)),
            position: next(position_rows(&spline)),
            current: next(match options.current {
                CurrentMode::Off => 0,
                CurrentMode::Exact { windows, .. } => windows * current_rows(&spline),
                _ => current_rows(&spline),
            }),
        };
        let grad = SplineGradient::new(&spline);
        let nh = grad.n_vars();
        let eval = Evaluation {
            objective: 0.0,
            gradient: vec![0.0; nh],
            constraints: vec![0.0; layout.len()],
            jacobian: vec![0.0; layout.len() * nh],
            n_vars: nh,
        };
        Ok(Self {
            grad,
            scratch: CurrentScratch::new(nj, spline.interval_count()),
            spline,
            limits,
            weights,
            options,
            dynamics,
            layout,
            eval,
        })
    }

    /// Number of variables: `m + 2` interval lengths in the paper's class; in general the
    /// `n - 1` interval lengths plus `joints * free` free knot positions.
    pub fn n_vars(&self) -> usize {
        self.eval.n_vars
    }

    /// Number of interval lengths among the variables (they come first).
    pub fn n_intervals(&self) -> usize {
        self.spline.interval_count()
    }

    /// Row ranges of the constraint families.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The spline of the last evaluated `h` (initially all `h = 1 s`).
    pub fn spline(&self) -> &Spline {
        &self.spline
    }

    /// The objective weights.
    pub fn weights(&self) -> &Weights {
        &self.weights
    }

    /// The limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The dynamics.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// The result of the last [`Problem::evaluate`] (zeros before the first call).
    pub fn evaluation(&self) -> &Evaluation {
        &self.eval
    }

    /// The Gauss-Newton part of the objective's Hessian at the last evaluated point (see
    /// [`super::objective_gauss_newton`]), column-major `n_vars x n_vars`.
    pub fn objective_hessian(&self, out: &mut [f64]) {
        objective_gauss_newton(&self.spline, &self.grad, &self.weights, out);
    }

    /// The current family's buffers: `t*_i` and `I(t*_i)` of the last evaluation.
    pub fn current_scratch(&self) -> &CurrentScratch {
        &self.scratch
    }

    /// Builds the spline for the variables `x` (`[h, q_free]`; just `h`, s, in the paper's
    /// class) once and evaluates objective, gradient, every constraint and the Jacobian.
    ///
    /// # Errors
    /// [`PlanError::Spline`] for a wrong length, a non-positive / non-finite `h` or a
    /// non-finite free position.
    pub fn evaluate(&mut self, x: &[f64]) -> Result<&Evaluation, PlanError> {
        let nh = self.spline.interval_count();
        if x.len() != self.eval.n_vars {
            return Err(crate::spline::SplineError::WrongIntervalCount {
                expected: self.eval.n_vars,
                got: x.len(),
            }
            .into());
        }
        self.spline.rebuild_with(&x[..nh], &x[nh..])?;
        self.grad.update(&self.spline);
        let (s, gr, lim, nh) = (&self.spline, &self.grad, &self.limits, self.eval.n_vars);
        let e = &mut self.eval;
        e.objective = objective(s, gr, &self.weights, &mut e.gradient);
        let l = &self.layout;
        let rows = |r: &Range<usize>| r.start * nh..r.end * nh;
        let (g, jac) = (&mut e.constraints, &mut e.jacobian);
        let (gv, jv) = (&mut g[l.velocity.clone()], &mut jac[rows(&l.velocity)]);
        match self.options.velocity {
            VelocityRows::Interval => velocity(s, gr, lim, gv, jv),
            VelocityRows::Hull => velocity_hull(s, gr, lim, gv, jv),
        }
        acceleration(
            s,
            gr,
            lim,
            &mut g[l.acceleration.clone()],
            &mut jac[rows(&l.acceleration)],
        );
        jerk(s, gr, lim, &mut g[l.jerk.clone()], &mut jac[rows(&l.jerk)]);
        position(
            s,
            gr,
            lim,
            &mut g[l.position.clone()],
            &mut jac[rows(&l.position)],
        );
        let (gc, jc) = (&mut g[l.current.clone()], &mut jac[rows(&l.current)]);
        let (dy, abs, sc) = (&self.dynamics, self.options.abs_torque, &mut self.scratch);
        match self.options.current {
            CurrentMode::Off => {}
            CurrentMode::Candidates => current_candidates(s, gr, lim, dy, abs, sc, gc, jc),
            CurrentMode::Dense { samples } => {
                current_dense(s, gr, lim, dy, abs, samples, sc, gc, jc)
            }
            CurrentMode::Exact { windows, samples } => {
                current_exact(s, gr, lim, dy, abs, windows, samples, sc, gc, jc)
            }
        }
        Ok(&self.eval)
    }
}
