//! The simulated PowerCube arm: rigid-body dynamics of the whole arm driven by six modules, each
//! following the extended ramp commands it gets with its own ramp generator and servo.

use super::integrator::{hermite, ArmDynamics, ServoLaw};
use super::ramp::RampLimits;
use super::{
    check_finite, check_joint, current_limited_torque, motor_current, quantise, BusClock,
    CurrentOffset, Measurement, Plant, PowerCubeConfig, RampCommand, RampGenerator, Servo,
};
use crate::dynamics::gravity;
use crate::error::Result;
use crate::model::{Robot, DOF};
use std::collections::VecDeque;

/// A command on its way to a module.
#[derive(Debug, Clone, Copy)]
struct Pending {
    /// When it reaches the module, s.
    t: f64,
    joint: usize,
    command: RampCommand,
}

/// The paper's arm as the host sees it over the bus (see the [module docs](super)).
///
/// Each step (`config.step`) the modules take the commands that have reached them, their ramp
/// generators step, and the rigid-body dynamics of the arm (gravity included) is integrated under
/// their servos' torques. A reading falls between steps and is interpolated, so reading does not
/// disturb the motion.
#[derive(Debug, Clone)]
pub struct PowerCubePlant {
    robot: Robot,
    config: PowerCubeConfig,
    bus: BusClock,
    offset: CurrentOffset,
    /// Steps done; the state below is at `tick * step`.
    tick: u64,
    q: [f64; DOF],
    qd: [f64; DOF],
    /// State one step earlier, for interpolation.
    q_prev: [f64; DOF],
    qd_prev: [f64; DOF],
    /// Servo torques over the last step, N m.
    tau: [f64; DOF],
    ramps: [RampGenerator; DOF],
    servos: [Servo; DOF],
    pending: VecDeque<Pending>,
    /// Dynamics held between refreshes (implicit Euler only).
    dynamics: Option<ArmDynamics>,
    /// The positions the modules last reported: the host aims its ramp targets from them.
    reported: [f64; DOF],
}

impl PowerCubePlant {
    /// The arm at rest at the zero configuration, time 0.
    ///
    /// # Errors
    /// As [`PowerCubeConfig::check`].
    pub fn new(robot: &Robot, config: PowerCubeConfig) -> Result<Self> {
        config.check()?;
        let mut seeds = super::rng::SplitMix64::new(config.seed);
        let bus = BusClock::new(config.bus, seeds.next_u64())?;
        let offset = CurrentOffset::new(
            config.current_error_mean,
            config.current_error_amplitude,
            seeds.next_u64(),
        );
        let ramps =
            std::array::from_fn(|j| RampGenerator::new(0.0, ramp_limits(robot, &config, j)));
        let servos = std::array::from_fn(|j| Servo::new(config.servo[j]));
        let mut plant = PowerCubePlant {
            robot: robot.clone(),
            config,
            bus,
            offset,
            tick: 0,
            q: [0.0; DOF],
            qd: [0.0; DOF],
            q_prev: [0.0; DOF],
            qd_prev: [0.0; DOF],
            tau: [0.0; DOF],
            ramps,
            servos,
            pending: VecDeque::new(),
            dynamics: None,
            reported: [0.0; DOF],
        };
        plant.place(&[0.0; DOF])?;
        Ok(plant)
    }

    /// The robot being simulated.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The settings.
    pub fn config(&self) -> &PowerCubeConfig {
        &self.config
    }

    /// Simulated time of the arm's state, s (a whole number of steps).
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.config.step
    }

    /// True joint positions (rad) and velocities (rad/s) at [`Self::time`].
    pub fn state(&self) -> ([f64; DOF], [f64; DOF]) {
        (self.q, self.qd)
    }

    /// True joint positions (rad) and velocities (rad/s) at `t` (s), between the last two steps.
    fn state_at(&self, t: f64) -> ([f64; DOF], [f64; DOF]) {
        let h = self.config.step;
        let s = 1.0 - (self.time() - t) / h;
        if self.tick == 0 || s >= 1.0 {
            return (self.q, self.qd);
        }
        let mut q = [0.0; DOF];
        let mut qd = [0.0; DOF];
        for j in 0..DOF {
            (q[j], qd[j]) = hermite(self.q_prev[j], self.qd_prev[j], self.q[j], self.qd[j], h, s);
        }
        (q, qd)
    }

    /// Joint torques the servos applied over the last step, N m.
    pub fn torque(&self) -> [f64; DOF] {
        self.tau
    }

    /// The set-points (position rad, velocity rad/s) of the modules' ramp generators.
    pub fn set_points(&self) -> [(f64, f64); DOF] {
        std::array::from_fn(|j| (self.ramps[j].position(), self.ramps[j].velocity()))
    }

    /// Hands module `joint` (0-based) an extended ramp command at once: the entry point of a
    /// simulated CAN module, which receives the ramp itself rather than an acceleration `u`.
    ///
    /// # Errors
    /// [`crate::Error::Input`] for a bad joint or non-finite command values.
    pub fn command_ramp(&mut self, joint: usize, c: RampCommand) -> Result<()> {
        check_joint(joint)?;
        check_finite("ramp command", &[c.target, c.velocity, c.acceleration])?;
        self.ramps[joint].command(c);
        Ok(())
    }

    /// Advances the arm to `t` (s; whole steps, the state between the last two interpolated) and
    /// returns the true joint positions (rad) and velocities (rad/s) at `t`.
    ///
    /// # Errors
    /// Whatever a step returns (a singular mass matrix).
    pub fn advance(&mut self, t: f64) -> Result<([f64; DOF], [f64; DOF])> {
        self.advance_to(t)?;
        Ok(self.state_at(t))
    }

    /// Steps until the state is at or past `t` (s).
    fn advance_to(&mut self, t: f64) -> Result<()> {
        while self.time() < t {
            self.step()?;
        }
        Ok(())
    }

    /// One step: deliver due commands, step the ramps, integrate the arm under the servos.
    fn step(&mut self) -> Result<()> {
        let h = self.config.step;
        let now = self.time();
        while self.pending.front().is_some_and(|p| p.t <= now) {
            let p = self.pending.pop_front().expect("checked above");
            self.ramps[p.joint].command(p.command);
        }
        // The servos aim at the set-points at the end of the step.
        let mut law = ServoLaw {
            c: [0.0; DOF],
            kp: std::array::from_fn(|j| self.servos[j].gains.kp),
            kd: std::array::from_fn(|j| self.servos[j].gains.kd),
            limit: [0.0; DOF],
        };
        for j in 0..DOF {
            self.ramps[j].step(h);
            law.c[j] = self.servos[j].drive(self.ramps[j].position(), self.ramps[j].velocity());
            law.limit[j] = current_limited_torque(&self.robot.joints[j].actuator, self.qd[j]);
        }
        if self.tick % u64::from(self.config.dynamics_refresh) == 0 || self.dynamics.is_none() {
            self.dynamics = Some(ArmDynamics::at(
                &self.robot,
                &self.q,
                &self.qd,
                h,
                &law.kp,
                &law.kd,
            )?);
        }
        self.q_prev = self.q;
        self.qd_prev = self.qd;
        let dynamics = self.dynamics.as_ref().expect("refreshed above");
        self.tau = self.config.integrator.step(
            &self.robot,
            dynamics,
            &law,
            &mut self.q,
            &mut self.qd,
            h,
        )?;
        for j in 0..DOF {
            let p = self.ramps[j].position();
            self.servos[j].integrate(p, self.q[j], self.tau[j], law.limit[j], h);
        }
        self.tick += 1;
        Ok(())
    }
}

/// What module `j` enforces on its ramps: the paper's thresholds, Table II limits, joint limits as
/// soft limits.
fn ramp_limits(robot: &Robot, config: &PowerCubeConfig, j: usize) -> RampLimits {
    let joint = &robot.joints[j];
    RampLimits {
        min_velocity: config.min_velocity,
        min_acceleration: config.min_acceleration,
        max_velocity: joint.actuator.max_velocity,
        max_acceleration: joint.actuator.max_acceleration,
        q_min: joint.q_min,
        q_max: joint.q_max,
    }
}

impl Plant for PowerCubePlant {
    /// At rest at `q`, every servo already holding its joint's gravity load.
    fn place(&mut self, q: &[f64; DOF]) -> Result<()> {
        check_finite("q", q)?;
        let g = gravity(&self.robot, q);
        for j in 0..DOF {
            self.ramps[j] = RampGenerator::new(q[j], ramp_limits(&self.robot, &self.config, j));
            self.servos[j] = Servo::new(self.config.servo[j]);
            self.servos[j].hold(g[j]);
        }
        self.tick = 0;
        (self.q, self.qd, self.q_prev, self.qd_prev) = (*q, [0.0; DOF], *q, [0.0; DOF]);
        self.tau = g;
        self.pending.clear();
        self.dynamics = None;
        self.bus.restart();
        self.reported = *q;
        Ok(())
    }

    fn measure(&mut self, joint: usize) -> Result<Measurement> {
        check_joint(joint)?;
        let t = self.bus.next_slot();
        self.advance_to(t)?;
        let (q, qd) = self.state_at(t);
        let m = Measurement {
            t,
            q: quantise(q[joint], self.config.encoder_step),
            qd: quantise(qd[joint], self.config.velocity_step),
        };
        self.reported[joint] = m.q;
        Ok(m)
    }

    /// The paper's extended ramp command for `u`, aimed from the module's last reported position
    /// at its own velocity limit; it reaches the module `bus.latency` after the latest reading.
    fn command(&mut self, joint: usize, u: f64) -> Result<()> {
        check_joint(joint)?;
        check_finite("u", &[u])?;
        let velocity = self.robot.joints[joint].actuator.max_velocity;
        self.pending.push_back(Pending {
            t: self.bus.last() + self.config.bus.latency,
            joint,
            command: RampCommand::for_acceleration(self.reported[joint], u, velocity),
        });
        Ok(())
    }

    /// The motor model on the true velocities and servo torques, plus the model's error.
    fn supply_current(&mut self) -> Option<f64> {
        let t = self.bus.last();
        let (_, qd) = self.state_at(t);
        Some(motor_current(&self.robot, &qd, &self.tau) + self.offset.at(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// Reads and commands every module with `u` for `seconds`, the loop's pattern.
    fn drive(p: &mut PowerCubePlant, u: [f64; DOF], seconds: f64) -> Vec<Measurement> {
        let mut out = Vec::new();
        while p.bus.last() < seconds {
            for (j, &uj) in u.iter().enumerate() {
                out.push(p.measure(j).unwrap());
                p.command(j, uj).unwrap();
            }
        }
        out
    }

    /// A pose away from the joint limits.
    fn rest() -> [f64; DOF] {
        [0.2, -1.2, -1.0, 0.3, -0.3, -0.5]
    }

    #[test]
    fn holds_still_without_commands_against_gravity() {
        let r = Robot::powercube6();
        let mut p = PowerCubePlant::new(&r, PowerCubeConfig::paper(&r, 1)).unwrap();
        p.place(&rest()).unwrap();
        drive(&mut p, [0.0; DOF], 2.0);
        let (q, qd) = p.state();
        for j in 0..DOF {
            assert_abs_diff_eq!(q[j], rest()[j], epsilon = 1e-9);
            assert_abs_diff_eq!(qd[j], 0.0, epsilon = 1e-9);
        }
    }

    #[test]
    fn commands_below_the_smallest_acceleration_leave_the_joints_at_rest() {
        // Paper V-D: accelerations below 0.04 rad/s^2 are not taken.
        let r = Robot::powercube6();
        let mut p = PowerCubePlant::new(&r, PowerCubeConfig::paper(&r, 2)).unwrap();
        p.place(&rest()).unwrap();
        drive(&mut p, [0.039, -0.039, 0.039, -0.039, 0.039, -0.039], 2.0);
        let (q, _) = p.state();
        for (qj, rj) in q.iter().zip(rest()) {
            assert_abs_diff_eq!(*qj, rj, epsilon = 1e-9);
        }
        // Just above it the joints move by about u t^2 / 2 (0.08 rad after 2 s).
        drive(&mut p, [0.041, -0.041, 0.041, -0.041, 0.041, -0.041], 4.0);
        let (q, _) = p.state();
        for (j, (qj, rj)) in q.iter().zip(rest()).enumerate() {
            let moved = (qj - rj) * if j % 2 == 0 { 1.0 } else { -1.0 };
            assert!((0.07..0.09).contains(&moved), "joint {j}: {moved}");
        }
    }

    #[test]
    fn a_constant_command_gives_that_acceleration() {
        // The paper's premise: the module's ramp makes the joint accelerate at u.
        let r = Robot::powercube6();
        let mut p = PowerCubePlant::new(&r, PowerCubeConfig::clean(&r)).unwrap();
        p.place(&rest()).unwrap();
        let u = [0.5, -0.4, 0.3, -1.0, 1.0, 2.0];
        drive(&mut p, u, 0.5);
        let (q0, v0) = p.state();
        let t0 = p.time();
        drive(&mut p, u, 1.0);
        let (q1, v1) = p.state();
        let dt = p.time() - t0;
        for j in 0..DOF {
            // Servo lag makes the joint trail its set-point a little; the acceleration is u.
            assert_abs_diff_eq!((v1[j] - v0[j]) / dt, u[j], epsilon = 0.02 * u[j].abs());
            assert_abs_diff_eq!(
                q1[j] - q0[j],
                v0[j] * dt + u[j] * dt * dt / 2.0,
                epsilon = 2e-3
            );
        }
    }

    #[test]
    fn readings_are_quantised_and_time_stamped_by_the_bus() {
        let r = Robot::powercube6();
        let c = PowerCubeConfig::paper(&r, 3);
        let (step, vstep, slot, jitter) =
            (c.encoder_step, c.velocity_step, c.bus.slot, c.bus.jitter);
        let mut p = PowerCubePlant::new(&r, c).unwrap();
        p.place(&rest()).unwrap();
        let m = drive(&mut p, [1.0, -1.0, 1.0, -1.0, 1.0, -1.0], 0.5);
        for w in m.windows(2) {
            assert!((w[1].t - w[0].t - slot).abs() <= jitter + 1e-15);
        }
        for x in &m {
            assert_abs_diff_eq!(x.q / step, (x.q / step).round(), epsilon = 1e-6);
            assert_abs_diff_eq!(x.qd / vstep, (x.qd / vstep).round(), epsilon = 1e-6);
        }
    }

    #[test]
    fn the_current_is_the_motor_model_plus_its_error() {
        let r = Robot::powercube6();
        let mut c = PowerCubeConfig::paper(&r, 4);
        c.current_error_amplitude = 0.0;
        c.current_error_mean = 1.5;
        let mut p = PowerCubePlant::new(&r, c).unwrap();
        p.place(&rest()).unwrap();
        p.measure(0).unwrap();
        // At rest holding gravity: sum igap + km |g| / G, plus the 1.5 A offset.
        let g = gravity(&r, &rest());
        let want = motor_current(&r, &[0.0; DOF], &g) + 1.5;
        assert_abs_diff_eq!(p.supply_current().unwrap(), want, epsilon = 1e-9);
    }

    #[test]
    fn the_same_seed_gives_the_same_run() {
        let r = Robot::powercube6();
        let run = |seed| {
            let mut p = PowerCubePlant::new(&r, PowerCubeConfig::paper(&r, seed)).unwrap();
            p.place(&rest()).unwrap();
            let m = drive(&mut p, [0.7, -0.3, 0.2, 1.0, -1.0, 0.5], 1.0);
            (m, p.state(), p.supply_current())
        };
        assert_eq!(run(11), run(11));
        assert_ne!(run(11).0, run(12).0);
    }

    #[test]
    fn rejects_bad_joints_and_commands() {
        let r = Robot::powercube6();
        let mut p = PowerCubePlant::new(&r, PowerCubeConfig::paper(&r, 0)).unwrap();
        assert!(p.measure(DOF).is_err());
        assert!(p.command(DOF, 0.0).is_err());
        assert!(p.command(0, f64::NAN).is_err());
        assert!(p.place(&[f64::NAN; DOF]).is_err());
    }
}
