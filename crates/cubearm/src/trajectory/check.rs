//! The dense check: every limit sampled at a rate, with where the worst ratio happens.
//!
//! Velocity, acceleration, jerk and position of every joint and the total motor current are
//! evaluated at the times of [`sample_times`](super::sample_times) (`k / rate` and the end).
//! Per family and joint the report keeps the largest ratio to the limit and the sample where it
//! occurs (the earliest on a tie), so a caller can say "velocity limit of joint 3 exceeded by
//! 4.1% at t = 2.315 s".
//!
//! Speed: states go through the batch inverse dynamics 64 at a time with no allocation per
//! sample, and long checks are split over threads (see [`dense_check`]).

use super::{
    current::{check_joints, Block, Weights, BLOCK},
    rate::{sample_count, sample_time},
    Trajectory, TrajectoryError,
};
use crate::planner::{InverseDynamics, Limits};
use std::fmt;

/// A family of limits of the dense check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// Joint velocity `|qd| <= VC`, rad/s.
    Velocity,
    /// Joint acceleration `|qdd| <= WC`, rad/s^2.
    Acceleration,
    /// Joint jerk `|qddd| <= JC`, rad/s^3.
    Jerk,
    /// Joint position `PCmin <= q <= PCmax`, rad.
    Position,
    /// Total motor current `I <= Ilim`, A.
    Current,
}

impl Family {
    /// Every family, in report order.
    pub const ALL: [Family; 5] = [
        Family::Velocity,
        Family::Acceleration,
        Family::Jerk,
        Family::Position,
        Family::Current,
    ];

    /// Lower-case name: `"velocity"`, ..., `"current"`.
    pub fn name(self) -> &'static str {
        match self {
            Family::Velocity => "velocity",
            Family::Acceleration => "acceleration",
            Family::Jerk => "jerk",
            Family::Position => "position",
            Family::Current => "current",
        }
    }

    /// SI unit of the values.
    pub fn unit(self) -> &'static str {
        match self {
            Family::Velocity => "rad/s",
            Family::Acceleration => "rad/s^2",
            Family::Jerk => "rad/s^3",
            Family::Position => "rad",
            Family::Current => "A",
        }
    }
}

/// The largest ratio of one quantity to its limit over the samples, and where it occurs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// `|value| / limit` (position: `|q - c| / r` with `c`, `r` the centre and half-width of
    /// `[PCmin, PCmax]`); `<= 1` within the limit.
    pub ratio: f64,
    /// Time of the sample, s (the earliest of equal ratios).
    pub time: f64,
    /// The quantity there, signed: rad/s, rad/s^2, rad/s^3, rad or A.
    pub value: f64,
    /// The limit it is compared with: `VC`, `WC`, `JC`, `Ilim` (> 0), or for position the bound
    /// on the side of the sample (`PCmax` above the centre, else `PCmin`).
    pub limit: f64,
}

/// One family's peak, with its joint: the worst entry of a [`CheckReport`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// Which limit.
    pub family: Family,
    /// Joint index (0-based); `None` for the current, which sums over joints.
    pub joint: Option<usize>,
    /// The peak.
    pub peak: Peak,
}

impl Violation {
    /// Whether the ratio exceeds `1 + tol`.
    pub fn exceeds(&self, tol: f64) -> bool {
        self.peak.ratio > 1.0 + tol
    }
}

/// `"velocity limit of joint 3 exceeded by 4.1% at t = 2.315 s (3.123 rad/s, limit 3 rad/s)"`
/// when the ratio is above 1, else `"largest ratio: velocity of joint 3 at 97.2% of its limit
/// at t = ..."`; joints numbered from 1.
impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = &self.peak;
        let what = match self.joint {
            Some(j) => format!("{} of joint {}", self.family.name(), j + 1),
            None => self.family.name().to_string(),
        };
        let unit = self.family.unit();
        let tail = format!(
            "at t = {:.3} s ({} {unit}, limit {} {unit})",
            p.time,
            short(p.value),
            short(p.limit)
        );
        if p.ratio > 1.0 {
            let what = match self.joint {
                Some(j) => format!("{} limit of joint {}", self.family.name(), j + 1),
                None => format!("{} limit", self.family.name()),
            };
            write!(f, "{what} exceeded by {} {tail}", percent(p.ratio - 1.0))
        } else {
            write!(
                f,
                "largest ratio: {what} at {} of its limit {tail}",
                percent(p.ratio)
            )
        }
    }
}

/// A number with 6 significant digits, trailing zeros removed.
fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (5 - x.abs().log10().floor() as i32).clamp(0, 17) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A fraction as a percentage with 3 significant digits.
fn percent(x: f64) -> String {
    format!("{}%", short(float_round(100.0 * x, 3)))
}

fn float_round(x: f64, sig: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let p = 10f64.powi(sig - 1 - x.abs().log10().floor() as i32);
    (x * p).round() / p
}

/// What [`dense_check`] found: per family and joint the largest ratio to the limit and where.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Per joint, `max |qd| / VC`.
    pub velocity: Vec<Peak>,
    /// Per joint, `max |qdd| / WC`.
    pub acceleration: Vec<Peak>,
    /// Per joint, `max |qddd| / JC` (the jerk is constant on each interval; a sample on a knot
    /// takes the interval that starts there).
    pub jerk: Vec<Peak>,
    /// Per joint, `max |q - c| / r` over `[PCmin, PCmax]` (centre `c`, half-width `r`).
    pub position: Vec<Peak>,
    /// `max I / Ilim`, the full current with the `|tau|` torque term.
    pub current: Peak,
    /// Number of time samples taken.
    pub samples: usize,
    /// The rate, Hz.
    pub rate_hz: f64,
}

impl CheckReport {
    /// The peaks of one family (one per joint; the current has one).
    pub fn family(&self, family: Family) -> &[Peak] {
        match family {
            Family::Velocity => &self.velocity,
            Family::Acceleration => &self.acceleration,
            Family::Jerk => &self.jerk,
            Family::Position => &self.position,
            Family::Current => std::slice::from_ref(&self.current),
        }
    }

    /// Every peak as a [`Violation`] (whether or not it exceeds its limit), families in
    /// [`Family::ALL`] order, joints ascending.
    pub fn entries(&self) -> impl Iterator<Item = Violation> + '_ {
        Family::ALL.into_iter().flat_map(move |family| {
            self.family(family)
                .iter()
                .enumerate()
                .map(move |(j, &peak)| Violation {
                    family,
                    joint: (family != Family::Current).then_some(j),
                    peak,
                })
        })
    }

    /// The entry with the largest ratio (the first in [`CheckReport::entries`] order on a tie).
    pub fn worst(&self) -> Violation {
        self.entries()
            .reduce(|a, b| if b.peak.ratio > a.peak.ratio { b } else { a })
            .expect("a report has at least the current")
    }

    /// The entries whose ratio exceeds `1 + tol`, largest ratio first.
    pub fn violations(&self, tol: f64) -> Vec<Violation> {
        let mut v: Vec<_> = self.entries().filter(|e| e.exceeds(tol)).collect();
        v.sort_by(|a, b| b.peak.ratio.total_cmp(&a.peak.ratio));
        v
    }

    /// Whether every ratio is at most `1 + tol`.
    pub fn passes(&self, tol: f64) -> bool {
        !self.worst().exceeds(tol)
    }
}

/// The running maxima of a range of samples: per joint the largest `|qd|`, `|qdd|`, `|qddd|`
/// as (magnitude, time, value), the largest and smallest `q`, and the largest current.
#[derive(Debug, Clone)]
struct Scan {
    velocity: Vec<(f64, f64, f64)>,
    acceleration: Vec<(f64, f64, f64)>,
    jerk: Vec<(f64, f64, f64)>,
    q_max: Vec<(f64, f64)>,
    q_min: Vec<(f64, f64)>,
    current: (f64, f64),
}

impl Scan {
    fn new(joints: usize) -> Self {
        let mag = vec![(-1.0, 0.0, 0.0); joints];
        Self {
            velocity: mag.clone(),
            acceleration: mag.clone(),
            jerk: mag,
            q_max: vec![(f64::NEG_INFINITY, 0.0); joints],
            q_min: vec![(f64::INFINITY, 0.0); joints],
            current: (f64::NEG_INFINITY, 0.0),
        }
    }

    /// Folds in a later range's maxima: strict comparisons keep the earlier sample on a tie,
    /// so any split into ranges gives the single pass's report.
    fn merge(&mut self, later: &Scan) {
        let mags = [
            (&mut self.velocity, &later.velocity),
            (&mut self.acceleration, &later.acceleration),
            (&mut self.jerk, &later.jerk),
        ];
        for (a, b) in mags {
            for (x, y) in a.iter_mut().zip(b) {
                if y.0 > x.0 {
                    *x = *y;
                }
            }
        }
        for (x, y) in self.q_max.iter_mut().zip(&later.q_max) {
            if y.0 > x.0 {
                *x = *y;
            }
        }
        for (x, y) in self.q_min.iter_mut().zip(&later.q_min) {
            if y.0 < x.0 {
                *x = *y;
            }
        }
        if later.current.0 > self.current.0 {
            self.current = later.current;
        }
    }
}

/// Folds one block's values `x` (row-major `(rows, J)`) of a family into the running maxima:
/// per joint the block's largest magnitude first (branch-free), and only when it beats the
/// running one, the earliest row that has it. Cheaper than a compare-and-branch per sample and
/// joint.
#[inline(always)]
fn fold_magnitudes(
    best: &mut [(f64, f64, f64)],
    x: &[f64],
    times: &[f64],
    nj: usize,
    tmp: &mut [f64],
) {
    tmp.fill(-1.0);
    for row in x.chunks_exact(nj) {
        for (m, v) in tmp.iter_mut().zip(row) {
            *m = m.max(v.abs());
        }
    }
    for (j, (b, &m)) in best.iter_mut().zip(tmp.iter()).enumerate() {
        if m > b.0 {
            let r = (0..times.len())
                .find(|&r| x[r * nj + j].abs() == m)
                .expect("the maximum is a sample");
            *b = (m, times[r], x[r * nj + j]);
        }
    }
}

/// [`fold_magnitudes`] for the largest (`sign = 1`) or smallest (`sign = -1`) signed value.
#[inline(always)]
fn fold_extreme(
    best: &mut [(f64, f64)],
    x: &[f64],
    times: &[f64],
    nj: usize,
    sign: f64,
    tmp: &mut [f64],
) {
    tmp.fill(f64::NEG_INFINITY);
    for row in x.chunks_exact(nj) {
        for (m, v) in tmp.iter_mut().zip(row) {
            *m = m.max(sign * v);
        }
    }
    for (j, (b, &m)) in best.iter_mut().zip(tmp.iter()).enumerate() {
        if m > sign * b.0 {
            let r = (0..times.len())
                .find(|&r| sign * x[r * nj + j] == m)
                .expect("the extreme is a sample");
            *b = (x[r * nj + j], times[r]);
        }
    }
}

/// Scans samples `range` of the `n` sample times.
fn scan<D: InverseDynamics + ?Sized>(
    traj: &Trajectory,
    limits: &Limits,
    dynamics: &D,
    rate_hz: f64,
    n: usize,
    range: std::ops::Range<usize>,
) -> Scan {
    let nj = traj.joints();
    let duration = traj.duration();
    let weights = Weights::new(limits);
    let mut sc = Scan::new(nj);
    let mut block = Block::new(nj);
    let mut times = [0.0; BLOCK];
    let mut tmp = vec![0.0; nj];
    let mut hint = 0;
    let mut k0 = range.start;
    while k0 < range.end {
        let rows = BLOCK.min(range.end - k0);
        let n_rows = rows * nj;
        for (r, t) in times[..rows].iter_mut().enumerate() {
            *t = sample_time(k0 + r, n, rate_hz, duration);
            block.put(traj, r, traj.at_from(*t, &mut hint));
        }
        let times = &times[..rows];
        // the kinematic maxima while the dynamics' inputs are hot in the cache
        fold_magnitudes(&mut sc.velocity, &block.qd[..n_rows], times, nj, &mut tmp);
        fold_magnitudes(
            &mut sc.acceleration,
            &block.qdd[..n_rows],
            times,
            nj,
            &mut tmp,
        );
        fold_magnitudes(&mut sc.jerk, &block.qddd[..n_rows], times, nj, &mut tmp);
        fold_extreme(&mut sc.q_max, &block.q[..n_rows], times, nj, 1.0, &mut tmp);
        fold_extreme(&mut sc.q_min, &block.q[..n_rows], times, nj, -1.0, &mut tmp);
        block.torques(dynamics, rows, nj);
        let (qd, tau) = (
            block.qd[..n_rows].chunks_exact(nj),
            block.tau[..n_rows].chunks_exact(nj),
        );
        for ((&t, qd), tau) in times.iter().zip(qd).zip(tau) {
            let i = weights.total(qd, tau, true);
            if i > sc.current.0 {
                sc.current = (i, t);
            }
        }
        k0 += rows;
    }
    sc
}

/// Samples at or above which [`dense_check`] splits the work over threads: below, spawning
/// costs more than it saves (measured: a thread start is about 20-50 us, 64 samples of the
/// 6-joint arm about 10 us).
const PARALLEL_MIN_SAMPLES: usize = 16_384;

/// Samples `traj` at `rate_hz` (times `k / rate_hz` in `[0, T]`, plus `T`; see
/// [`sample_times`](super::sample_times)) and returns, per limit family and joint, the largest
/// ratio to the limit and where it occurs. The current uses `|tau|` (the physical model: the
/// supply cannot take back current), with torques from `dynamics` (batched, 64 states per call
/// of [`InverseDynamics::rnea_batch`]).
///
/// Long checks (at least 16 384 samples) are split into one contiguous range of samples per
/// available core (`std::thread::available_parallelism`) and merged in time order, so the
/// report is the same as one pass's, bit for bit.
///
/// # Arguments
/// * `limits` - velocity, acceleration, jerk and position limits per joint, the motor model
///   and the current limit `Ilim` (A). The limits to check against: for a run, the robot's.
/// * `dynamics` - inverse dynamics with the trajectory's joints (the arm: [`crate::Robot`]).
/// * `rate_hz` - samples per second, in `[MIN_RATE_HZ, MAX_RATE_HZ]`.
///
/// # Errors
/// [`TrajectoryError::Rate`], [`TrajectoryError::TooManySamples`] (more than
/// [`MAX_JOINT_SAMPLES`](super::MAX_JOINT_SAMPLES) joint-samples),
/// [`TrajectoryError::JointCount`].
///
/// # Example
/// ```
/// use cubearm::planner::{JointLimits, Limits, NoLoad};
/// use cubearm::spline::Spline;
/// use cubearm::trajectory::{dense_check, Family, Trajectory};
/// use nalgebra::DMatrix;
/// let via = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
/// let traj = Trajectory::from(&Spline::new(&via, &[0.5, 1.0, 0.5]).unwrap());
/// let j = JointLimits { velocity: 0.5, acceleration: 10.0, jerk: 100.0, position_min: -3.0,
///                       position_max: 3.0, i_gap: 0.5, kb: 0.01, km: 1.0, gear: 100.0 };
/// let limits = Limits::new(vec![j], 25.0).unwrap();
/// let report = dense_check(&traj, &limits, &NoLoad { joints: 1 }, 1000.0).unwrap();
/// let worst = report.worst();
/// assert_eq!((worst.family, worst.joint), (Family::Velocity, Some(0)));
/// assert!(worst.to_string().starts_with("velocity limit of joint 1 exceeded by"), "{worst}");
/// ```
pub fn dense_check<D: InverseDynamics + Sync + ?Sized>(
    traj: &Trajectory,
    limits: &Limits,
    dynamics: &D,
    rate_hz: f64,
) -> Result<CheckReport, TrajectoryError> {
    let cores = std::thread::available_parallelism().map_or(1, |p| p.get());
    dense_check_threads(traj, limits, dynamics, rate_hz, cores)
}

/// [`dense_check`] on at most `threads` threads (`<= 1`: the calling thread only, e.g. beside
/// a control loop); the report does not depend on the number of threads.
///
/// # Errors
/// As [`dense_check`].
pub fn dense_check_threads<D: InverseDynamics + Sync + ?Sized>(
    traj: &Trajectory,
    limits: &Limits,
    dynamics: &D,
    rate_hz: f64,
    threads: usize,
) -> Result<CheckReport, TrajectoryError> {
    let nj = traj.joints();
    check_joints(nj, limits, dynamics)?;
    let n = sample_count("rate_hz", rate_hz, traj.duration(), nj)?;
    let threads = if n >= PARALLEL_MIN_SAMPLES {
        threads.min(n / (PARALLEL_MIN_SAMPLES / 4))
    } else {
        1
    };
    let sc = if threads <= 1 {
        scan(traj, limits, dynamics, rate_hz, n, 0..n)
    } else {
        // contiguous ranges, whole blocks each, merged in time order
        let per = n.div_ceil(threads).div_ceil(BLOCK) * BLOCK;
        std::thread::scope(|s| {
            let parts: Vec<_> = (0..n)
                .step_by(per)
                .map(|k| {
                    s.spawn(move || scan(traj, limits, dynamics, rate_hz, n, k..(k + per).min(n)))
                })
                .collect();
            let mut it = parts
                .into_iter()
                .map(|p| p.join().expect("a check thread panicked"));
            let mut all = it.next().expect("at least one range");
            it.for_each(|later| all.merge(&later));
            all
        })
    };
    Ok(report(limits, &sc, n, rate_hz))
}

fn report(limits: &Limits, sc: &Scan, samples: usize, rate_hz: f64) -> CheckReport {
    let peaks = |v: &[(f64, f64, f64)], limit: &dyn Fn(usize) -> f64| -> Vec<Peak> {
        v.iter()
            .enumerate()
            .map(|(j, &(mag, time, value))| Peak {
                ratio: mag / limit(j),
                time,
                value,
                limit: limit(j),
            })
            .collect()
    };
    let l = |j: usize| limits.joint(j);
    let position = (0..limits.len())
        .map(|j| {
            let (lo, hi) = (l(j).position_min, l(j).position_max);
            let (c, half) = (0.5 * (hi + lo), 0.5 * (hi - lo));
            let (up, down) = ((sc.q_max[j].0 - c).abs(), (sc.q_min[j].0 - c).abs());
            // the larger distance from the centre; the earlier sample on a tie
            let ((q, t), bound, d) = if up > down || (up == down && sc.q_max[j].1 <= sc.q_min[j].1)
            {
                (sc.q_max[j], if sc.q_max[j].0 >= c { hi } else { lo }, up)
            } else {
                (sc.q_min[j], if sc.q_min[j].0 >= c { hi } else { lo }, down)
            };
            Peak {
                ratio: d / half,
                time: t,
                value: q,
                limit: bound,
            }
        })
        .collect();
    CheckReport {
        velocity: peaks(&sc.velocity, &|j| l(j).velocity),
        acceleration: peaks(&sc.acceleration, &|j| l(j).acceleration),
        jerk: peaks(&sc.jerk, &|j| l(j).jerk),
        position,
        current: Peak {
            ratio: sc.current.0 / limits.current(),
            time: sc.current.1,
            value: sc.current.0,
            limit: limits.current(),
        },
        samples,
        rate_hz,
    }
}
