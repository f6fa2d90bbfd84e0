//! The plant the controller was designed for: every joint a double integrator whose acceleration
//! is the last command, held (zero-order hold), integrated exactly.

use super::{check_finite, check_joint, check_place, BusClock, BusTiming, Measurement, Plant};
use crate::error::{Error, Result};

/// Independent exact double integrators on a bus, one per joint (see the [module docs](super)).
#[derive(Debug, Clone)]
pub struct IdealPlant {
    bus: BusClock,
    /// Per joint: position (rad), velocity (rad/s) at time `t` (s), and the held acceleration.
    q: Vec<f64>,
    qd: Vec<f64>,
    t: Vec<f64>,
    u: Vec<f64>,
    /// Per joint: commands not yet in effect, (time s, acceleration rad/s^2), in time order.
    pending: Vec<Vec<(f64, f64)>>,
}

impl IdealPlant {
    /// `dof` joints at rest at zero on the bus `timing` (use [`BusTiming::exact`] for the
    /// designed poles); `seed` fixes the jitter, if any.
    ///
    /// # Errors
    /// As [`BusTiming::check`]; [`Error::Input`] for `dof == 0`.
    pub fn new(dof: usize, timing: BusTiming, seed: u64) -> Result<Self> {
        if dof == 0 {
            return Err(Error::Input("a plant needs at least one joint".into()));
        }
        Ok(IdealPlant {
            bus: BusClock::new(timing, seed)?,
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            t: vec![0.0; dof],
            u: vec![0.0; dof],
            pending: vec![Vec::new(); dof],
        })
    }

    /// Moves joint `j` exactly to time `t` (s), switching the held acceleration when a command
    /// takes effect.
    fn advance(&mut self, j: usize, t: f64) {
        let go = |s: &mut Self, until: f64| {
            let dt = until - s.t[j];
            s.q[j] += s.qd[j] * dt + 0.5 * s.u[j] * dt * dt;
            s.qd[j] += s.u[j] * dt;
            s.t[j] = until;
        };
        while let Some(&(tc, u)) = self.pending[j].first().filter(|(tc, _)| *tc <= t) {
            go(self, tc);
            self.u[j] = u;
            self.pending[j].remove(0);
        }
        go(self, t);
    }
}

impl Plant for IdealPlant {
    fn dof(&self) -> usize {
        self.q.len()
    }

    fn place(&mut self, q: &[f64]) -> Result<()> {
        check_place(q, self.dof())?;
        self.q.copy_from_slice(q);
        for v in [&mut self.qd, &mut self.t, &mut self.u] {
            v.fill(0.0);
        }
        self.pending.iter_mut().for_each(Vec::clear);
        self.bus.restart();
        Ok(())
    }

    fn measure(&mut self, joint: usize) -> Result<Measurement> {
        check_joint(joint, self.dof())?;
        let t = self.bus.next_slot();
        self.advance(joint, t);
        Ok(Measurement {
            t,
            q: self.q[joint],
            qd: self.qd[joint],
        })
    }

    fn command(&mut self, joint: usize, u: f64) -> Result<()> {
        check_joint(joint, self.dof())?;
        check_finite("u", &[u])?;
        let t = self.bus.last() + self.bus.timing().latency;
        self.pending[joint].push((t, u));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    const DOF: usize = 6;

    #[test]
    fn is_the_zoh_double_integrator() {
        // One joint commanded u_k at t_k = k T: q_{k+1} = q_k + T qd_k + T^2/2 u_k, qd_{k+1} = qd_k + T u_k.
        let t = 0.0164;
        let mut p = IdealPlant::new(DOF, BusTiming::exact(t, DOF), 0).unwrap();
        p.place(&[0.1; DOF]).unwrap();
        let (mut q, mut qd) = (0.1, 0.0);
        for k in 0..200 {
            let u = (k as f64 * 0.1).sin();
            for j in 0..DOF {
                let m = p.measure(j).unwrap();
                assert_abs_diff_eq!(m.t, (k * DOF + j) as f64 * t / DOF as f64, epsilon = 1e-12);
                if j == 2 {
                    assert_abs_diff_eq!(m.q, q, epsilon = 1e-12);
                    assert_abs_diff_eq!(m.qd, qd, epsilon = 1e-12);
                }
                p.command(j, u).unwrap();
            }
            q += t * qd + t * t / 2.0 * u;
            qd += t * u;
        }
    }

    #[test]
    fn a_late_command_takes_effect_after_the_latency() {
        let mut timing = BusTiming::exact(0.006, DOF);
        timing.latency = 0.0005;
        let mut p = IdealPlant::new(DOF, timing, 0).unwrap();
        p.place(&[0.0; DOF]).unwrap();
        p.measure(0).unwrap();
        p.command(0, 2.0).unwrap();
        for j in 1..DOF {
            p.measure(j).unwrap();
        }
        let m = p.measure(0).unwrap();
        // Accelerating from 0.5 ms to 6 ms.
        assert_abs_diff_eq!(m.qd, 2.0 * 0.0055, epsilon = 1e-15);
        assert_abs_diff_eq!(m.q, 0.5 * 2.0 * 0.0055 * 0.0055, epsilon = 1e-15);
    }
}
