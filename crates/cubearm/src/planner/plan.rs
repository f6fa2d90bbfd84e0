//! [`plan`]: via-points in, a verified time-jerk optimal trajectory out, all in Rust.
//!
//! 1. Checks: via-points inside the position limits, holding every via-point at rest within the
//!    current limit.
//! 2. The paper's class (two virtual knots, `m + 2` interval lengths) from a uniformly slow
//!    start that meets every limit ([`start`](super::start)), solved by the SQP.
//! 3. With [`Method::Knots`], the paper's solution refined with free knots on itself (the same
//!    curve, so a feasible start) and solved again with the interval lengths and the free knot
//!    positions as variables.
//! 4. The dense check at `check_rate_hz` of every limit; a uniform slow-down only as a last
//!    resort, reported in [`PlanStats::repair_scale`].

use super::{
    current::current_of,
    dense_check,
    dynamics::InverseDynamics,
    nlp::row_name,
    sqp::{self, SqpResult, SqpSettings, SqpStatus},
    start::{balanced, initial_h, refine, H_MAX, H_MIN},
    CurrentMode, JointLimits, Limits, Options, PlanError, Problem, VelocityRows, Weights,
};
use crate::spline::{KnotLayout, Spline};
use crate::trajectory::{Metadata, PlannedLimits, Trajectory};
use crate::Robot;
use nalgebra::DMatrix;
use std::time::Instant;

/// The trajectory class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The paper's class: one cubic per via-point gap plus two virtual knots.
    Paper,
    /// `per_segment` free knots inserted between every two via-points (positions and times
    /// free), solved from the paper's solution.
    Knots {
        /// Inserted knots per segment (>= 1; a single segment gets at least 2).
        per_segment: usize,
    },
}

impl Default for Method {
    /// [`Method::Knots`] with 3 knots per segment. How 3 was chosen: minimum-time solves of
    /// the class (CasADi/IPOPT prototype) on 8 random 4-9 point sets against the
    /// direct-transcription optimum (24 pieces per segment): 1 knot per segment up to 17.6%
    /// longer, 2 knots within 2.05%, 3 knots within 1.08%, 4 within 0.35%; 3 keeps a margin
    /// to the 3% target at a third fewer variables than 4.
    fn default() -> Self {
        Self::Knots { per_segment: 3 }
    }
}

/// Options of [`plan`], SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// Objective weights: `kT` (per joint and second, default 10) and `kJ` (per rad^2/s^5,
    /// default 1; 0 is valid: minimum time).
    pub weights: Weights,
    /// Total current limit, A (default `Some(25.0)`, the paper's); `None`: no current rows.
    pub current_limit: Option<f64>,
    /// Per-joint limits replacing the robot's (velocity rad/s, acceleration rad/s^2, jerk
    /// rad/s^3, position rad, and the motor coefficients); `None`: the robot file's.
    pub limits: Option<Vec<JointLimits>>,
    /// The trajectory class (default [`Method::Knots`] with 3 knots per segment).
    pub method: Method,
    /// How the current rows are formed (default [`CurrentMode::Exact`], 3 windows of 4 samples
    /// per interval; [`CurrentMode::Candidates`] is the paper's).
    pub current_mode: CurrentMode,
    /// Torque term `KM/G |tau|` (true, default) or the paper's signed `KM/G tau`.
    pub abs_torque: bool,
    /// SQP settings (iteration limit, tolerances).
    pub sqp: SqpSettings,
    /// Iteration limit of the refinement stage (default 100): it starts feasible from the
    /// paper's solution and keeps its best feasible iterate, so a cap bounds the time (a
    /// minimum-time refinement can stall at kinks for hundreds of iterations) at no risk.
    pub refine_max_iter: usize,
    /// Start interval lengths of the paper stage (`m + 2`, s); `None`: a uniformly slow timing
    /// that meets every limit.
    pub h0: Option<Vec<f64>>,
    /// Rate of the final dense check, Hz (default 1000).
    pub check_rate_hz: f64,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            weights: Weights::default(),
            current_limit: Some(25.0),
            limits: None,
            method: Method::default(),
            current_mode: CurrentMode::Exact {
                windows: 3,
                samples: 4,
            },
            abs_torque: true,
            sqp: SqpSettings::default(),
            refine_max_iter: 100,
            h0: None,
            check_rate_hz: 1000.0,
        }
    }
}

/// How [`plan`] found its trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanStats {
    /// SQP iterations of the paper stage and of the refinement (0 for [`Method::Paper`]).
    pub iterations: [usize; 2],
    /// Problem evaluations of both stages.
    pub evaluations: [usize; 2],
    /// QP active-set changes of both stages.
    pub qp_steps: [usize; 2],
    /// How each stage ended (`None` when not run).
    pub status: [Option<SqpStatus>; 2],
    /// Objective of the paper stage's solution.
    pub paper_objective: f64,
    /// Objective before any repair.
    pub objective_before_repair: f64,
    /// Uniform slow-down applied after the check (1 if none).
    pub repair_scale: f64,
    /// Wall time of the whole call, of the solves, and of the final check, s.
    pub wall_time_s: f64,
    /// Time in the SQP solves, s.
    pub solve_time_s: f64,
    /// Time in the final dense check (and repair), s.
    pub check_time_s: f64,
    /// Largest ratio to any limit in the final dense check (<= 1 + 1e-6 passes).
    pub check_ratio: f64,
}

/// A planned trajectory: the spline (knot times, positions, accelerations; which knots are the
/// via-points), its objective and how it was found.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The trajectory.
    pub spline: Spline,
    /// Objective `kT N T + kJ sum_j int jerk_j^2` of the returned spline.
    pub objective: f64,
    /// The limits it was planned under (the current row's limit only with `current_limit`).
    pub limits: Limits,
    /// The total current limit it was planned under, A (`None`: not limited).
    pub current_limit: Option<f64>,
    /// The objective's weights.
    pub weights: Weights,
    /// How it was found.
    pub stats: PlanStats,
}

/// Largest [`PlanOptions::check_rate_hz`], Hz.
pub const MAX_CHECK_RATE_HZ: f64 = 1e5;
/// Largest number of inserted knots per segment of [`Method::Knots`].
pub const MAX_KNOTS_PER_SEGMENT: usize = 16;

impl Plan {
    /// The planned trajectory: the spline's knots (inserted ones included) with its via knots,
    /// and as metadata the limits it was planned under (the current limit `None` when it was
    /// not limited), the weights (settings `kT`, `kJ`) and the objective: what [`dense_check`](crate::trajectory::dense_check)
    /// checks, `cubearm run` drives and JSON (`cubearm-trajectory-2`) stores.
    ///
    /// # Example
    /// ```
    /// use cubearm::planner::{plan, PlanOptions};
    /// use cubearm::Robot;
    /// use nalgebra::DMatrix;
    /// let via = DMatrix::from_row_slice(2, 6, &[0.0, -1.0, -1.5, 0.0, -0.5, 0.0,
    ///                                           0.5, -1.5, -1.0, 0.5, 0.3, 0.4]);
    /// let opts = PlanOptions { current_limit: None, ..Default::default() };
    /// let t = plan(&Robot::powercube6(), &via, &opts).unwrap().trajectory();
    /// assert_eq!(t.via_knots(), &[0, 4]); // 3 knots inserted (the default), 2 virtual
    /// ```
    pub fn trajectory(&self) -> Trajectory {
        let joints = self.limits.joints();
        let per = |f: fn(&JointLimits) -> f64| joints.iter().map(f).collect::<Vec<_>>();
        let mut settings = serde_json::Map::new();
        settings.insert("kT".into(), self.weights.k_t.into());
        settings.insert("kJ".into(), self.weights.k_j.into());
        let meta = Metadata {
            limits: Some(PlannedLimits {
                velocity: per(|l| l.velocity),
                acceleration: per(|l| l.acceleration),
                jerk: per(|l| l.jerk),
                position_min: per(|l| l.position_min),
                position_max: per(|l| l.position_max),
                current: self.current_limit,
            }),
            objective: Some(self.objective),
            settings,
            ..Metadata::default()
        };
        Trajectory::from(&self.spline).with_metadata(meta)
    }
}

/// The robot file's limits and, where a joint has a motor model, its current coefficients
/// (zero without one: they are only read with a current limit, and [`plan`] then requires
/// every motor, see [`PlanError::MissingMotor`]).
pub fn robot_limits(robot: &Robot) -> Vec<JointLimits> {
    robot
        .joints
        .iter()
        .map(|j| {
            let (i_gap, kb, km, gear) = j
                .motor
                .as_ref()
                .map_or((0.0, 0.0, 0.0, 1.0), |m| (m.igap, m.kb, m.km, m.gear_ratio));
            JointLimits {
                velocity: j.limits.velocity,
                acceleration: j.limits.acceleration,
                jerk: j.limits.jerk,
                position_min: j.limits.q_min,
                position_max: j.limits.q_max,
                i_gap,
                kb,
                km,
                gear,
            }
        })
        .collect()
}

/// Plans the time-jerk optimal trajectory of `robot` through `via` (rows = via-points, cols =
/// joints, rad): checks (via-points within the position limits, holding each at rest within
/// the current limit), the paper's class from a uniformly slow start that meets every limit,
/// then with [`Method::Knots`] the refinement with free knots from its solution (the same
/// curve: a feasible start), then the dense check of every limit at `check_rate_hz`, with a
/// uniform slow-down only as a last resort ([`PlanStats::repair_scale`]).
///
/// # Errors
/// [`PlanError`]: invalid input (joint counts, limits, options, via-points outside the
/// position limits), [`PlanError::HoldCurrent`], [`PlanError::Infeasible`] naming the limit,
/// [`PlanError::PositionRepair`], [`PlanError::Solver`].
///
/// # Example
/// ```
/// use cubearm::planner::{plan, PlanOptions};
/// use cubearm::Robot;
/// use nalgebra::DMatrix;
/// let robot = Robot::powercube6();
/// let via = DMatrix::from_row_slice(3, 6, &[
///     0.0, -1.0, -1.5, 0.0, -0.5, 0.0,
///     0.5, -1.5, -1.0, 0.5, 0.3, 0.4,
///     0.0, -1.0, -1.5, 0.0, -0.5, 0.0,
/// ]);
/// let p = plan(&robot, &via, &PlanOptions { current_limit: None, ..Default::default() }).unwrap();
/// assert!(p.stats.check_ratio <= 1.0 + 1e-6);
/// assert!(p.spline.duration() > 0.5);
/// ```
pub fn plan(robot: &Robot, via: &DMatrix<f64>, opts: &PlanOptions) -> Result<Plan, PlanError> {
    if opts.current_limit.is_some() && opts.limits.is_none() {
        if let Some(j) = robot.joints.iter().position(|j| j.motor.is_none()) {
            return Err(PlanError::MissingMotor { joint: j + 1 });
        }
    }
    plan_with(robot.clone(), robot_limits(robot), via, opts)
}

/// [`plan`] for any dynamics: `joints` are the default limits (replaced by `opts.limits`).
///
/// # Errors
/// As [`plan`].
pub fn plan_with<D: InverseDynamics + Clone + Sync>(
    dynamics: D,
    joints: Vec<JointLimits>,
    via: &DMatrix<f64>,
    opts: &PlanOptions,
) -> Result<Plan, PlanError> {
    let t_start = Instant::now();
    opts.weights.validate()?;
    if opts.weights.k_t == 0.0 && opts.weights.k_j == 0.0 {
        return Err(PlanError::Option {
            name: "k_t and k_j",
            rule: "cannot both be 0",
            value: 0.0,
        });
    }
    if !(opts.check_rate_hz.is_finite() && opts.check_rate_hz > 0.0) {
        return Err(PlanError::Option {
            name: "check_rate_hz",
            rule: "must be finite and > 0 Hz",
            value: opts.check_rate_hz,
        });
    }
    // bounds that keep the work and the memory of one call finite (a typo of 1e300 Hz or
    // 2^63 knots is an input error, not an allocation failure)
    if opts.check_rate_hz > MAX_CHECK_RATE_HZ {
        return Err(PlanError::Option {
            name: "check_rate_hz",
            rule: "must be <= 1e5 Hz",
            value: opts.check_rate_hz,
        });
    }
    if let Method::Knots { per_segment } = opts.method {
        if !(1..=MAX_KNOTS_PER_SEGMENT).contains(&per_segment) {
            return Err(PlanError::Option {
                name: "knots per segment",
                rule: "must be in 1..=16",
                value: per_segment as f64,
            });
        }
    }
    let samples = match opts.current_mode {
        CurrentMode::Dense { samples } => Some(samples),
        CurrentMode::Exact { windows, samples } => {
            if !(1..=16).contains(&windows) {
                return Err(PlanError::Option {
                    name: "current windows per interval",
                    rule: "must be in 1..=16",
                    value: windows as f64,
                });
            }
            Some(samples)
        }
        _ => None,
    };
    if let Some(n) = samples.filter(|n| !(2..=1000).contains(n)) {
        return Err(PlanError::Option {
            name: "current samples",
            rule: "must be in 2..=1000 per interval (window)",
            value: n as f64,
        });
    }
    let joints = opts.limits.clone().unwrap_or(joints);
    let limits = Limits::new(joints, opts.current_limit.unwrap_or(1.0))?;
    let options = Options {
        abs_torque: opts.abs_torque,
        current: if opts.current_limit.is_some() {
            opts.current_mode
        } else {
            CurrentMode::Off
        },
        velocity: VelocityRows::Interval,
    };
    let mut paper = Problem::new(via, limits.clone(), opts.weights, options, dynamics.clone())?;
    if let Some(limit) = opts.current_limit {
        check_hold_current(via, &limits, &dynamics, limit)?;
    }
    let nh = paper.n_vars();
    let mut stats = PlanStats {
        iterations: [0; 2],
        evaluations: [0; 2],
        qp_steps: [0; 2],
        status: [None; 2],
        paper_objective: f64::NAN,
        objective_before_repair: f64::NAN,
        repair_scale: 1.0,
        wall_time_s: 0.0,
        solve_time_s: 0.0,
        check_time_s: 0.0,
        check_ratio: 0.0,
    };
    let h0 = match &opts.h0 {
        Some(h) => {
            if h.len() != nh || h.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(PlanError::Option {
                    name: "h0",
                    rule: "must hold m + 2 finite interval lengths > 0 s",
                    value: h.len() as f64,
                });
            }
            h.clone()
        }
        None => feasible_start(&mut paper, via, &limits, opts)?,
    };
    let t_solve = Instant::now();
    let lo = vec![H_MIN; nh];
    let hi = vec![H_MAX; nh];
    let first = sqp::solve(&mut paper, &h0, &lo, &hi, None, &opts.sqp)?;
    stats.iterations[0] = first.iterations;
    stats.evaluations[0] = first.evaluations;
    stats.qp_steps[0] = first.qp_steps;
    stats.status[0] = Some(first.status);
    let mut best = accept(&mut paper, first, &h0)?;
    stats.paper_objective = best.1;
    let mut spline = {
        paper.evaluate(&best.0)?;
        paper.spline().clone()
    };
    if let Method::Knots { per_segment } = opts.method {
        let m = via.nrows() - 1;
        let k = if m == 1 {
            per_segment.max(2)
        } else {
            per_segment
        };
        let layout = KnotLayout::uniform(m, k)?;
        let rich_options = Options {
            velocity: VelocityRows::Hull,
            ..options
        };
        let mut rich = Problem::with_layout(
            via,
            layout.clone(),
            limits.clone(),
            opts.weights,
            rich_options,
            dynamics.clone(),
        )?;
        let mut x0 = refine(&spline, &layout);
        let nhr = rich.n_intervals();
        // the hull rows are slightly conservative: slow the (same) curve down until they hold
        let vel = rich.layout().velocity.clone();
        let e = rich.evaluate(&x0)?;
        let worst = e.constraints[vel]
            .iter()
            .fold(0.0f64, |m, g| m.max(1.0 - g));
        if worst > 1.0 {
            let c = worst * (1.0 + 1e-9);
            x0[..nhr].iter_mut().for_each(|h| *h *= c);
        }
        let nv = rich.n_vars();
        let (mut lo, mut hi) = (vec![H_MIN; nv], vec![H_MAX; nv]);
        let mut scale = vec![1.0; nv];
        let nf = layout.free_count();
        for j in 0..via.ncols() {
            let l = limits.joint(j);
            for p in 0..nf {
                let c = nhr + j * nf + p;
                lo[c] = l.position_min;
                hi[c] = l.position_max;
            }
        }
        for (c, s) in scale.iter_mut().enumerate().take(nhr) {
            *s = x0[c].max(1e-3);
        }
        // a free position's scale: the change that moves its most sensitive row by 1
        let e = rich.evaluate(&x0)?.clone();
        let rows_n = e.constraints.len();
        for (c, s) in scale.iter_mut().enumerate().skip(nhr) {
            let m = (0..rows_n).fold(0.0f64, |m, r| m.max(e.jacobian[r * nv + c].abs()));
            if m > 0.0 {
                *s = 1.0 / m;
            }
        }
        let settings = SqpSettings {
            max_iter: opts.sqp.max_iter.min(opts.refine_max_iter),
            ..opts.sqp
        };
        let second = sqp::solve(&mut rich, &x0, &lo, &hi, Some(&scale), &settings)?;
        if opts.sqp.trace {
            let (v, r) = second.worst_row();
            rich.evaluate(&second.x)?;
            eprintln!(
                "refinement: {:?}, worst row {} ({v:.2e})",
                second.status,
                row_name(&rich, r)
            );
        }
        stats.iterations[1] = second.iterations;
        stats.evaluations[1] = second.evaluations;
        stats.qp_steps[1] = second.qp_steps;
        stats.status[1] = Some(second.status);
        // the refined start is the paper's solution: keep whichever is better and feasible
        if let Ok(r) = accept(&mut rich, second, &x0) {
            if r.1 <= best.1 {
                rich.evaluate(&r.0)?;
                spline = rich.spline().clone();
                best = r;
            }
        }
    }
    stats.solve_time_s = t_solve.elapsed().as_secs_f64();
    stats.objective_before_repair = best.1;
    let t_check = Instant::now();
    let (spline, scale, ratio) = verify(spline, &limits, &dynamics, opts)?;
    stats.check_time_s = t_check.elapsed().as_secs_f64();
    stats.repair_scale = scale;
    stats.check_ratio = ratio;
    let objective = if scale == 1.0 {
        best.1
    } else {
        objective_of(&spline, &opts.weights)
    };
    stats.wall_time_s = t_start.elapsed().as_secs_f64();
    Ok(Plan {
        spline,
        objective,
        limits,
        current_limit: opts.current_limit,
        weights: opts.weights,
        stats,
    })
}

fn objective_of(spline: &Spline, w: &Weights) -> f64 {
    w.k_t * spline.joints() as f64 * spline.duration()
        + w.k_j
            * (0..spline.joints())
                .map(|j| spline.squared_jerk(j))
                .sum::<f64>()
}

/// Rows `g >= -FEAS` count as met: 100 times the SQP's feasibility tolerance, still 10 times
/// below the dense check's `1 + 1e-6` (the rows are ratios to the limits).
const FEAS: f64 = 1e-7;

/// The solver's point if it is feasible; else the start if that is; else the error naming the
/// most violated limit. Returns `(x, objective)`.
fn accept<D: InverseDynamics>(
    problem: &mut Problem<D>,
    r: SqpResult,
    start: &[f64],
) -> Result<(Vec<f64>, f64), PlanError> {
    let (viol, row) = r.worst_row();
    if viol <= FEAS {
        return Ok((r.x, r.f));
    }
    let e = problem.evaluate(start)?;
    let start_ok = e.constraints.iter().all(|&g| g >= -FEAS);
    if start_ok {
        let f = e.objective;
        if r.status == SqpStatus::Converged {
            return Err(PlanError::Solver {
                status: r.status.describe(),
                iterations: r.iterations,
            });
        }
        return Ok((start.to_vec(), f));
    }
    problem.evaluate(&r.x)?;
    Err(PlanError::Infeasible {
        limit: row_name(problem, row),
        violation: viol,
        solver: r.status.describe(),
    })
}

/// Holding a via-point at rest draws `sum Igap + KM/G |tau_gravity|`: if that already exceeds
/// the limit no timing can help.
fn check_hold_current<D: InverseDynamics>(
    via: &DMatrix<f64>,
    limits: &Limits,
    dynamics: &D,
    limit: f64,
) -> Result<(), PlanError> {
    let nj = via.ncols();
    let zero = vec![0.0; nj];
    let mut tau = vec![0.0; nj];
    for p in 0..via.nrows() {
        let q: Vec<f64> = (0..nj).map(|j| via[(p, j)]).collect();
        dynamics.rnea(&q, &zero, &zero, &mut tau);
        let current = current_of(limits, &zero, &tau, true);
        if current > limit {
            return Err(PlanError::HoldCurrent {
                point: p,
                current,
                limit,
            });
        }
    }
    Ok(())
}

/// The paper stage's start: [`initial_h`] balanced between time and jerk, then slowed down
/// uniformly until every velocity, acceleration, jerk and current row is met (a slower timing
/// of the same path scales velocity by `1/c`, acceleration `1/c^2`, jerk `1/c^3` and brings the
/// current towards its holding value, which [`check_hold_current`] has checked).
fn feasible_start<D: InverseDynamics>(
    problem: &mut Problem<D>,
    via: &DMatrix<f64>,
    limits: &Limits,
    opts: &PlanOptions,
) -> Result<Vec<f64>, PlanError> {
    let mut h = initial_h(via, limits);
    problem.evaluate(&h)?;
    h = balanced(problem.spline(), opts.weights.k_t, opts.weights.k_j);
    let l = problem.layout().clone();
    for _ in 0..60 {
        let e = problem.evaluate(&h)?;
        let ratio = |r: &std::ops::Range<usize>| {
            e.constraints[r.clone()]
                .iter()
                .fold(0.0f64, |m, g| m.max(1.0 - g))
        };
        let c = 1.02
            * ratio(&l.velocity)
                .max(ratio(&l.acceleration).sqrt())
                .max(ratio(&l.jerk).cbrt());
        let current_ok = e.constraints[l.current.clone()].iter().all(|&g| g >= 1e-3);
        if c <= 1.0 && current_ok {
            return Ok(h);
        }
        let c = if c > 1.0 { c } else { 1.1 };
        if h.iter().any(|x| x * c > H_MAX) {
            break;
        }
        h.iter_mut().for_each(|x| *x *= c);
    }
    // no uniformly slow timing within the bounds meets every row: let the solver try
    Ok(h)
}

/// The dense check of every limit at `check_rate_hz`; a uniform slow-down if a limit is
/// exceeded between the solver's rows (last resort). Returns the spline, the scale and the
/// final largest ratio.
fn verify<D: InverseDynamics + Sync>(
    mut spline: Spline,
    limits: &Limits,
    dynamics: &D,
    opts: &PlanOptions,
) -> Result<(Spline, f64, f64), PlanError> {
    let tol = 1.0 + 1e-6;
    let mut scale = 1.0;
    let base = spline.h().to_vec();
    let free = spline.free_positions();
    let no_load = super::NoLoad {
        joints: spline.joints(),
    };
    for _ in 0..40 {
        // without a current limit the torques are not needed: no dynamics in the check
        let rep = match opts.current_limit {
            Some(_) => dense_check(&spline, limits, opts.check_rate_hz, dynamics)?,
            None => dense_check(&spline, limits, opts.check_rate_hz, &no_load)?,
        };
        let pos = rep.position.iter().fold(0.0f64, |m, &x| m.max(x));
        if pos > tol {
            return Err(PlanError::PositionRepair { ratio: pos });
        }
        let kin = rep
            .velocity
            .iter()
            .fold(0.0f64, |m, &x| m.max(x))
            .max(
                rep.acceleration
                    .iter()
                    .fold(0.0f64, |m, &x| m.max(x.sqrt())),
            )
            .max(rep.jerk.iter().fold(0.0f64, |m, &x| m.max(x.cbrt())));
        let cur = if opts.current_limit.is_some() {
            rep.current
        } else {
            0.0
        };
        let worst = kin.max(cur);
        if kin <= tol && cur <= tol {
            return Ok((spline, scale, worst));
        }
        let step = if kin > tol {
            kin
        } else {
            1.0 + (cur - 1.0).max(1e-6)
        };
        scale *= step * (1.0 + 1e-7);
        let h: Vec<f64> = base.iter().map(|x| x * scale).collect();
        spline.rebuild_with(&h, &free)?;
    }
    Err(PlanError::Infeasible {
        limit: "current limit".into(),
        violation: 0.0,
        solver: "the uniform slow-down after the solve did not converge",
    })
}
