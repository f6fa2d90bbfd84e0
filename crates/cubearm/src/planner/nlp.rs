//! The planning [`Problem`] as an [`Nlp`] for the SQP solver, and names for its rows.

use super::{dynamics::InverseDynamics, sqp::Nlp, PlanError, Problem};
use crate::spline::{KnotKind, Spline};

impl<D: InverseDynamics> Nlp for Problem<D> {
    type Error = PlanError;

    fn n_vars(&self) -> usize {
        Problem::n_vars(self)
    }

    fn n_rows(&self) -> usize {
        self.layout().len()
    }

    fn eval(
        &mut self,
        x: &[f64],
        grad: &mut [f64],
        g: &mut [f64],
        jac: &mut [f64],
    ) -> Result<f64, PlanError> {
        let e = self.evaluate(x)?;
        grad.copy_from_slice(&e.gradient);
        g.copy_from_slice(&e.constraints);
        jac.copy_from_slice(&e.jacobian);
        Ok(e.objective)
    }

    fn objective_hessian(&mut self, out: &mut [f64]) -> bool {
        Problem::objective_hessian(self, out);
        true
    }

    /// A uniform slow-down `h -> c h` of the same curve: velocity scales by `1/c`,
    /// acceleration `1/c^2`, jerk `1/c^3`, positions not at all; the objective becomes
    /// `kT N c T + kJ S / c^5`. Only without current rows (the current does not scale simply)
    /// and with every position row met.
    fn repair(&mut self, x: &[f64], g: &[f64], out: &mut [f64]) -> Option<f64> {
        let l = self.layout();
        if !l.current.is_empty() || g[l.position.clone()].iter().any(|&v| v < -1e-9) {
            return None;
        }
        let worst = |r: &std::ops::Range<usize>, p: f64| {
            g[r.clone()]
                .iter()
                .fold(1.0f64, |m, v| m.max((1.0 - v).max(0.0).powf(p)))
        };
        let c = worst(&l.velocity, 1.0)
            .max(worst(&l.acceleration, 0.5))
            .max(worst(&l.jerk, 1.0 / 3.0))
            * (1.0 + 1e-12);
        let nh = self.n_intervals();
        out.copy_from_slice(x);
        out[..nh].iter_mut().for_each(|h| *h *= c);
        let (w, s) = (self.weights(), self.spline());
        let jerk: f64 = (0..s.joints()).map(|j| s.squared_jerk(j)).sum();
        let time = w.k_t * s.joints() as f64 * s.duration();
        Some(time * c + w.k_j * jerk / c.powi(5))
    }
}

/// The segment (between via-points `p` and `p + 1`) that interval `i` of `spline` lies in.
pub(crate) fn segment_of(spline: &Spline, i: usize) -> usize {
    (0..=i)
        .rev()
        .find_map(|k| match spline.knot_kind(k) {
            KnotKind::Via(p) => Some(p),
            _ => None,
        })
        .unwrap_or(0)
}

/// What row `row` of `problem`'s constraints limits, in words a user acts on, e.g.
/// `"velocity limit of joint 3 between via-points 1 and 2"`.
pub fn row_name<D: InverseDynamics>(problem: &Problem<D>, row: usize) -> String {
    let l = problem.layout();
    let s = problem.spline();
    let (n, nh) = (s.knot_count(), s.interval_count());
    let between = |i: usize| {
        let p = segment_of(s, i);
        format!("between via-points {p} and {}", p + 1)
    };
    if l.velocity.contains(&row) && l.velocity.len() != s.joints() * nh {
        // hull rows: per joint n - 2 knots, then n - 1 intervals
        let k = row - l.velocity.start;
        let (j, r) = (k / (2 * n - 3), k % (2 * n - 3));
        let at = if r < n - 2 {
            match s.knot_kind(r + 1) {
                KnotKind::Via(p) => format!("at via-point {p}"),
                _ => between(r + 1),
            }
        } else {
            between(r - (n - 2))
        };
        format!("velocity limit of joint {} {at}", j + 1)
    } else if l.velocity.contains(&row) {
        let k = row - l.velocity.start;
        format!("velocity limit of joint {} {}", k / nh + 1, between(k % nh))
    } else if l.acceleration.contains(&row) {
        let k = row - l.acceleration.start;
        let knot = k % (n - 2) + 1;
        let at = match s.knot_kind(knot) {
            KnotKind::Via(p) => format!("at via-point {p}"),
            _ => between(knot),
        };
        format!("acceleration limit of joint {} {at}", k / (n - 2) + 1)
    } else if l.jerk.contains(&row) {
        let k = row - l.jerk.start;
        format!("jerk limit of joint {} {}", k / nh + 1, between(k % nh))
    } else if l.position.contains(&row) {
        let k = row - l.position.start;
        let side = if k % 2 == 0 { "upper" } else { "lower" };
        format!(
            "{side} position limit of joint {} {}",
            k / 2 / nh + 1,
            between(k / 2 % nh)
        )
    } else if l.current.contains(&row) {
        let per = l.current.len() / nh.max(1);
        format!(
            "current limit {}",
            between((row - l.current.start) / per.max(1))
        )
    } else {
        format!("constraint row {row}")
    }
}
