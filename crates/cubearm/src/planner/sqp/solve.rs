//! The SQP iteration (see the [module docs](super)).
#![allow(clippy::needless_range_loop)] // index loops mirror the linear algebra

use super::bfgs::damped_bfgs;
use super::qp::{dot, QpError, QpSolution, QpSolver};

/// A problem for [`solve`]: `n_vars` variables, `n_rows` constraint rows `g(x) >= 0`.
pub trait Nlp {
    /// Why an evaluation failed.
    type Error;
    /// Number of variables.
    fn n_vars(&self) -> usize;
    /// Number of constraint rows.
    fn n_rows(&self) -> usize;
    /// Evaluates at `x`: returns `f`, writes `grad` (`n_vars`), `g` (`n_rows`) and the Jacobian
    /// `jac` (row-major `n_rows x n_vars`).
    ///
    /// # Errors
    /// Whatever the problem reports; the solver stops and returns it.
    fn eval(
        &mut self,
        x: &[f64],
        grad: &mut [f64],
        g: &mut [f64],
        jac: &mut [f64],
    ) -> Result<f64, Self::Error>;

    /// A positive semidefinite approximation of the objective's Hessian at the point of the
    /// last [`Nlp::eval`] (column-major `n_vars x n_vars`, unscaled), or false when there is
    /// none. The solver adds a damped-BFGS correction for the remaining curvature.
    fn objective_hessian(&mut self, _out: &mut [f64]) -> bool {
        false
    }

    /// A cheap map from the infeasible point `x` (its rows `g`) to a feasible one, written to
    /// `out`, returning its objective; `None` (the default) when there is none. The solver
    /// keeps the best such point, so that a run stopped early (iteration limit, stall) still
    /// returns its progress; the planner slows the curve down uniformly.
    fn repair(&mut self, _x: &[f64], _g: &[f64], _out: &mut [f64]) -> Option<f64> {
        None
    }
}

/// Settings of [`solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpSettings {
    /// Iteration limit (QP solves), default 300.
    pub max_iter: usize,
    /// Optimality tolerance on the QP's predicted change, relative to `|f|` (default 1e-10).
    pub tol: f64,
    /// Largest constraint violation `max(0, -g_r)` accepted as feasible (default 1e-9; the
    /// planner's rows are dimensionless ratios to the limits).
    pub feas_tol: f64,
    /// Active-set changes allowed per QP (default 2000).
    pub max_qp_steps: usize,
    /// Print one line per iteration to stderr (default false).
    pub trace: bool,
    /// Trust-region radius of the first step, in scaled variables (default 1).
    pub initial_radius: f64,
    /// Largest trust-region radius (default 100).
    pub max_radius: f64,
    /// Diagonal of the first quasi-Newton correction, in scaled variables and objective
    /// (default 1e-3).
    pub initial_curvature: f64,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            max_iter: 300,
            tol: 1e-10,
            feas_tol: 1e-9,
            max_qp_steps: 2000,
            trace: false,
            initial_radius: 1.0,
            max_radius: 100.0,
            initial_curvature: 1e-3,
        }
    }
}

/// How [`solve`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SqpStatus {
    /// A feasible point where the QP predicts no further decrease.
    Converged,
    /// `max_iter` iterations without convergence.
    IterationLimit,
    /// The line search found no decrease of the merit function along the QP step.
    LineSearch,
    /// The linearised constraints stayed inconsistent and the elastic QP could not reduce the
    /// violation: probably locally infeasible.
    Infeasible,
    /// A QP failed (too many active-set changes, or a numerically singular matrix).
    Qp,
    /// Feasible within `100 feas_tol` and no objective progress over 10 iterations (typically
    /// at a kink of a max-type row, where the QP's step is cut to nothing).
    Stalled,
}

impl SqpStatus {
    /// A short description.
    pub fn describe(&self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::IterationLimit => "iteration limit reached",
            Self::LineSearch => "line search failed",
            Self::Infeasible => "the constraints could not be met (locally infeasible)",
            Self::Qp => "a QP subproblem failed",
            Self::Stalled => "no progress over 10 iterations (stalled at a kink)",
        }
    }
}

/// The result of [`solve`]: the last (best) iterate, its values and how it ended.
#[derive(Debug, Clone)]
pub struct SqpResult {
    /// The iterate.
    pub x: Vec<f64>,
    /// Objective at `x`.
    pub f: f64,
    /// Constraint values at `x`.
    pub g: Vec<f64>,
    /// Multipliers of the rows from the last QP.
    pub lambda: Vec<f64>,
    /// Iterations (QP solves).
    pub iterations: usize,
    /// Evaluations of the problem.
    pub evaluations: usize,
    /// Total active-set changes over all QPs.
    pub qp_steps: usize,
    /// How it ended.
    pub status: SqpStatus,
}

impl SqpResult {
    /// Largest violation `max_r max(0, -g_r)` and its row.
    pub fn worst_row(&self) -> (f64, usize) {
        self.g.iter().enumerate().fold(
            (0.0, 0),
            |(w, k), (r, &v)| if -v > w { (-v, r) } else { (w, k) },
        )
    }
}

struct Point {
    x: Vec<f64>,
    f: f64,
    grad: Vec<f64>,
    g: Vec<f64>,
    jac: Vec<f64>,
}

impl Point {
    fn new(n: usize, rows: usize) -> Self {
        Self {
            x: vec![0.0; n],
            f: 0.0,
            grad: vec![0.0; n],
            g: vec![0.0; rows],
            jac: vec![0.0; rows * n],
        }
    }

    fn violation(&self) -> f64 {
        self.g.iter().fold(0.0f64, |w, &v| w.max(-v))
    }
}

/// Minimises `nlp` from `x0` within the bounds `lo <= x <= hi`.
///
/// `scale` gives each variable's typical size (the solver works in `x / scale`; `None`: the
/// start's magnitudes, at least 1e-3). The objective is divided by `|f(x0)|` inside the solver.
///
/// # Errors
/// The problem's own evaluation error.
pub fn solve<P: Nlp>(
    nlp: &mut P,
    x0: &[f64],
    lo: &[f64],
    hi: &[f64],
    scale: Option<&[f64]>,
    settings: &SqpSettings,
) -> Result<SqpResult, P::Error> {
    let (n, rows) = (nlp.n_vars(), nlp.n_rows());
    let sigma: Vec<f64> = match scale {
        Some(s) => s.to_vec(),
        None => x0.iter().map(|x| x.abs().max(1e-3)).collect(),
    };
    let mut evals = 0usize;
    // evaluate in scaled variables y = x / sigma, objective / f_scale
    let mut eval = |nlp: &mut P, y: &[f64], p: &mut Point, fs: f64| -> Result<(), P::Error> {
        let x: Vec<f64> = y.iter().zip(&sigma).map(|(a, s)| a * s).collect();
        p.f = nlp.eval(&x, &mut p.grad, &mut p.g, &mut p.jac)? / fs;
        for (k, gk) in p.grad.iter_mut().enumerate() {
            *gk *= sigma[k] / fs;
        }
        for r in 0..rows {
            let row = &mut p.jac[r * n..(r + 1) * n];
            for (k, v) in row.iter_mut().enumerate() {
                *v *= sigma[k];
            }
        }
        p.x.copy_from_slice(y);
        evals += 1;
        Ok(())
    };
    let ylo: Vec<f64> = lo.iter().zip(&sigma).map(|(a, s)| a / s).collect();
    let yhi: Vec<f64> = hi.iter().zip(&sigma).map(|(a, s)| a / s).collect();
    let y0: Vec<f64> = (0..n)
        .map(|k| (x0[k] / sigma[k]).clamp(ylo[k], yhi[k]))
        .collect();
    let mut cur = Point::new(n, rows);
    eval(nlp, &y0, &mut cur, 1.0)?;
    // an objective that starts at 0 (HS43) is not rescaled
    let fs = if cur.f.abs() >= 1e-6 {
        cur.f.abs()
    } else {
        1.0
    };
    cur.f /= fs;
    cur.grad.iter_mut().for_each(|v| *v /= fs);
    let mut trial = Point::new(n, rows);
    // B = H (the problem's PSD objective Hessian, if any) + Q (damped BFGS correction)
    let mut hint = vec![0.0; n * n];
    let mut q = vec![0.0; n * n];
    let mut b = vec![0.0; n * n];
    let scaled_hint = |nlp: &mut P, hint: &mut [f64]| -> bool {
        if !nlp.objective_hessian(hint) {
            return false;
        }
        for c in 0..n {
            for r in 0..n {
                hint[c * n + r] *= sigma[c] * sigma[r] / fs;
            }
        }
        true
    };
    let has_hint = scaled_hint(nlp, &mut hint);
    let q0 = settings.initial_curvature;
    for k in 0..n {
        q[k * n + k] = q0;
    }
    let mut rho = 0.0f64;
    let mut qp = QpSolver::default();
    let mut skip = vec![false; rows + 2 * n];
    let mut l1 = vec![0.0; rows];
    let mut sol = QpSolution::default();
    let mut lambda = vec![0.0; rows];
    let (mut qp_steps, mut iterations) = (0, 0);
    let mut bs = vec![0.0; n + 1];
    let mut status = SqpStatus::IterationLimit;
    let mut radius = settings.initial_radius;
    let mut fresh_b = true;
    // the best feasible iterate: returned if the last one is infeasible or worse (the merit
    // function may trade a little feasibility for objective on the way)
    let mut best: Option<(Vec<f64>, f64)> = None;
    let mut repaired = vec![0.0; n];
    let near = 100.0 * settings.feas_tol;
    let mut history: Vec<f64> = Vec::new();
    let total = rows + 2 * n;
    let mut a = vec![0.0; total * n];
    let mut rhs = vec![0.0; total];
    let viol1 = |g: &[f64]| g.iter().map(|v| (-v).max(0.0)).sum::<f64>();
    while iterations < settings.max_iter {
        if fresh_b {
            history.push(cur.f);
            if history.len() > 10 {
                let old = history[history.len() - 11];
                if cur.violation() <= near && (old - cur.f).abs() <= 1e-10 * cur.f.abs().max(1e-12)
                {
                    status = SqpStatus::Stalled;
                    break;
                }
            }
            if cur.violation() <= near {
                if best.as_ref().is_none_or(|b| cur.f < b.1) {
                    best = Some((cur.x.clone(), cur.f));
                }
            } else {
                let x: Vec<f64> = cur.x.iter().zip(&sigma).map(|(a, s)| a * s).collect();
                if let Some(f) = nlp.repair(&x, &cur.g, &mut repaired) {
                    let f = f / fs;
                    if best.as_ref().is_none_or(|b| f < b.1) {
                        let y = repaired.iter().zip(&sigma).map(|(a, s)| a / s).collect();
                        best = Some((y, f));
                    }
                }
            }
            for (bk, (hk, qk)) in b.iter_mut().zip(hint.iter().zip(&q)) {
                *bk = if has_hint { hk + qk } else { *qk };
            }
            a[..rows * n].copy_from_slice(&cur.jac);
            for r in 0..rows {
                l1[r] = cur.jac[r * n..(r + 1) * n].iter().map(|v| v.abs()).sum();
            }
            fresh_b = false;
        }
        iterations += 1;
        // the QP: rows J d >= -g, then the bounds and the trust region
        for r in 0..rows {
            rhs[r] = -cur.g[r];
        }
        for k in 0..n {
            a[(rows + 2 * k) * n + k] = 1.0;
            rhs[rows + 2 * k] = (ylo[k] - cur.x[k]).max(-radius);
            a[(rows + 2 * k + 1) * n + k] = -1.0;
            rhs[rows + 2 * k + 1] = -(yhi[k] - cur.x[k]).min(radius);
        }
        // rows that no step within the trust box can violate are left out of the QP (exact:
        // the box is among the QP's rows, so its solution lies inside): g_r - radius |J_r|_1 > 0
        for r in 0..rows {
            skip[r] = -rhs[r] - radius * l1[r] > 0.0;
        }
        qp.skip_rows(&skip);
        // the last QP's active rows (an elastic QP's have other indices: those past the
        // rows are dropped)
        let prev: Vec<usize> = qp.active().iter().copied().filter(|&r| r < total).collect();
        qp.prefer(prev, total);
        let mut res = qp.solve(&b, &cur.grad, &a, &rhs, settings.max_qp_steps, &mut sol);
        if res == Err(QpError::NotConvex) {
            // rounding has eaten the BFGS matrix's definiteness: restart it
            q.fill(0.0);
            for k in 0..n {
                q[k * n + k] = q0;
                b[k * n + k] += q0;
            }
            res = qp.solve(&b, &cur.grad, &a, &rhs, settings.max_qp_steps, &mut sol);
        }
        let mut elastic = false;
        match res {
            Ok(()) => {}
            Err(QpError::Infeasible(_)) => {
                elastic = true;
                if elastic_qp(&mut qp, &b, &cur, &a, &rhs, rows, rho, settings, &mut sol).is_err() {
                    status = SqpStatus::Qp;
                    break;
                }
            }
            Err(e) => {
                if settings.trace {
                    eprintln!("sqp: QP failed: {e:?}");
                }
                status = SqpStatus::Qp;
                break;
            }
        }
        qp_steps += sol.steps;
        let d = sol.d.clone();
        lambda.copy_from_slice(&sol.lambda[..rows]);
        let viol = cur.violation();
        let gd = dot(&cur.grad, &d);
        let compl: f64 = (0..rows).map(|r| lambda[r] * cur.g[r].abs()).sum();
        let dmax = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let at_radius = dmax >= 0.99 * radius;
        if viol <= settings.feas_tol
            && !elastic
            && !at_radius
            && (gd.abs() + compl <= settings.tol * (cur.f.abs() + settings.tol) || dmax < 1e-13)
        {
            status = SqpStatus::Converged;
            break;
        }
        if elastic && dmax < 1e-13 {
            status = SqpStatus::Infeasible;
            break;
        }
        // one penalty for every row, above the largest multiplier (the exact-penalty
        // condition) and never decreasing
        let lmax = lambda.iter().fold(0.0f64, |m, l| m.max(l.abs()));
        rho = rho.max(2.0 * lmax).max(1e-6);
        let merit = |p: &Point| -> f64 { p.f + rho * viol1(&p.g) };
        let phi0 = merit(&cur);
        // predicted decrease of the merit function by the QP model
        let bd: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|k| b[k * n + i] * d[k]).sum())
            .collect();
        let lin_viol: f64 = (0..rows)
            .map(|r| (-(cur.g[r] + dot(&cur.jac[r * n..(r + 1) * n], &d))).max(0.0))
            .sum();
        let pred = -(gd + 0.5 * dot(&d, &bd)) + rho * (viol1(&cur.g) - lin_viol);
        let y: Vec<f64> = (0..n)
            .map(|k| (cur.x[k] + d[k]).clamp(ylo[k], yhi[k]))
            .collect();
        eval(nlp, &y, &mut trial, fs)?;
        let mut ared = phi0 - merit(&trial);
        let mut accepted = pred > 0.0 && ared >= 0.1 * pred;
        if !accepted && pred > 0.0 && !elastic {
            // second-order correction: the QP again with the rows' curvature seen at the
            // full step, g(x + d) - J d in place of g(x); it undoes the Maratos effect near
            // curved active rows
            for r in 0..rows {
                rhs[r] = -(trial.g[r] - dot(&cur.jac[r * n..(r + 1) * n], &d));
                skip[r] = -rhs[r] - radius * l1[r] > 0.0;
            }
            qp.skip_rows(&skip);
            let mut soc = QpSolution::default();
            if qp
                .solve(&b, &cur.grad, &a, &rhs, settings.max_qp_steps, &mut soc)
                .is_ok()
            {
                qp_steps += soc.steps;
                let y: Vec<f64> = (0..n)
                    .map(|k| (cur.x[k] + soc.d[k]).clamp(ylo[k], yhi[k]))
                    .collect();
                eval(nlp, &y, &mut trial, fs)?;
                ared = phi0 - merit(&trial);
                accepted = ared >= 0.1 * pred;
            }
        }
        if settings.trace {
            eprintln!(
                "sqp {iterations:4}: f {:.10e} viol {viol:.2e} (row {}) pred {pred:.2e} ratio {:.3} |d| {dmax:.2e} radius {radius:.2e} qp {} elastic {elastic}",
                cur.f * fs,
                cur.g.iter().enumerate().fold((0, 0.0), |(k, w), (r, &v)| if -v > w { (r, -v) } else { (k, w) }).0,
                ared / pred,
                sol.steps
            );
        }
        if !accepted {
            radius = 0.25 * dmax.min(radius);
            if radius < 1e-12 {
                status = if viol <= settings.feas_tol {
                    SqpStatus::LineSearch
                } else {
                    SqpStatus::Infeasible
                };
                break;
            }
            continue;
        }
        let ratio = ared / pred;
        if ratio > 0.75 && at_radius {
            radius = (2.0 * radius).min(settings.max_radius);
        } else if ratio < 0.25 {
            radius = (0.5 * radius).max(1e-12);
        }
        // BFGS on the Lagrangian gradient grad f - J^T lambda (bounds are linear: no term)
        let mut s = vec![0.0; n];
        let mut yv = vec![0.0; n];
        for k in 0..n {
            s[k] = trial.x[k] - cur.x[k];
            yv[k] = trial.grad[k] - cur.grad[k];
        }
        for r in 0..rows {
            let l = lambda[r];
            if l != 0.0 {
                let (rt, rc) = (&trial.jac[r * n..(r + 1) * n], &cur.jac[r * n..(r + 1) * n]);
                for k in 0..n {
                    yv[k] -= l * (rt[k] - rc[k]);
                }
            }
        }
        if has_hint {
            // the correction sees only what the hint at the new point does not explain
            scaled_hint(nlp, &mut hint);
            for c in 0..n {
                let col = &hint[c * n..(c + 1) * n];
                let sc = s[c];
                for r in 0..n {
                    yv[r] -= col[r] * sc;
                }
            }
        }
        damped_bfgs(&mut q, &s, &yv, &mut bs[..n]);
        std::mem::swap(&mut cur, &mut trial);
        fresh_b = true;
    }
    if let Some((by, bf)) = best.filter(|_| status != SqpStatus::Converged) {
        if cur.violation() > near || bf < cur.f {
            eval(nlp, &by, &mut cur, fs)?;
        }
    }
    let x: Vec<f64> = cur.x.iter().zip(&sigma).map(|(a, s)| a * s).collect();
    Ok(SqpResult {
        x,
        f: cur.f * fs,
        g: cur.g,
        lambda,
        iterations,
        evaluations: evals,
        qp_steps,
        status,
    })
}

/// The elastic QP: one more variable `zeta in [0, 1]` relaxes every row that is violated at
/// the current point, `J_r d + zeta * max(0, -g_r) >= -g_r`, at a cost `M zeta + zeta^2 / 2`
/// (M large): `d = 0, zeta = 1` is feasible, so this QP always has a solution.
#[allow(clippy::too_many_arguments)]
fn elastic_qp(
    qp: &mut QpSolver,
    b: &[f64],
    cur: &Point,
    a: &[f64],
    rhs: &[f64],
    rows: usize,
    rho: f64,
    settings: &SqpSettings,
    sol: &mut QpSolution,
) -> Result<(), QpError> {
    let n = cur.x.len();
    let m = n + 1;
    let total = rhs.len();
    let mut be = vec![0.0; m * m];
    for c in 0..n {
        be[c * m..c * m + n].copy_from_slice(&b[c * n..(c + 1) * n]);
    }
    let big = 1e3 * rho.max(1.0);
    be[n * m + n] = 1.0;
    let mut ce = cur.grad.clone();
    ce.push(big);
    let mut ae = vec![0.0; (total + 2) * m];
    let mut re = rhs.to_vec();
    for r in 0..total {
        ae[r * m..r * m + n].copy_from_slice(&a[r * n..(r + 1) * n]);
        if r < rows {
            ae[r * m + n] = (-cur.g[r]).max(0.0);
        }
    }
    ae[total * m + n] = 1.0; // zeta >= 0
    re.push(0.0);
    ae[(total + 1) * m + n] = -1.0; // zeta <= 1
    re.push(-1.0);
    qp.solve(&be, &ce, &ae, &re, settings.max_qp_steps, sol)?;
    sol.d.truncate(n);
    Ok(())
}
