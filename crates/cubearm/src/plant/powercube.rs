//! The simulated PowerCube arm: rigid-body dynamics of the whole arm driven by one module per
//! joint, each following the extended ramp commands it gets with its own ramp generator and servo,
//! or driving a commanded current ([`super::current_mode`]).

use super::integrator::{hermite, ArmDynamics, ServoLaw};
use super::ramp::RampLimits;
use super::{
    bench_step, check_finite, check_joint, check_place, current_limited_torque, module_current,
    quantise, settled_velocity, BusClock, CurrentDrive, CurrentOffset, Measurement, ModuleMode,
    Plant, PowerCubeConfig, RampCommand, RampGenerator, Servo,
};
use crate::dynamics::gravity;
use crate::error::{Error, Result};
use crate::model::Motor;
use crate::Robot;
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
///
/// A module in current mode ([`Self::command_current`]) drives its joint with the torque of
/// [`CurrentDrive`] instead of its servo; any ramp command returns it to position mode. Taken
/// off the arm ([`Self::set_loaded`] `false`, the paper's bench test) the modules carry no joint
/// torque: each follows its ramp set-point exactly, or in current mode goes to its
/// [`settled_velocity`] at zero torque with the time constant `config.bench_time_constant`.
#[derive(Debug, Clone)]
pub struct PowerCubePlant {
    robot: Robot,
    /// Every joint's motor model (a PowerCube module's current limit shapes its torque).
    motors: Vec<Motor>,
    config: PowerCubeConfig,
    bus: BusClock,
    offset: CurrentOffset,
    /// Steps done; the state below is at `tick * step`.
    tick: u64,
    q: Vec<f64>,
    qd: Vec<f64>,
    /// State one step earlier, for interpolation.
    q_prev: Vec<f64>,
    qd_prev: Vec<f64>,
    /// Servo torques over the last step, N m.
    tau: Vec<f64>,
    ramps: Vec<RampGenerator>,
    servos: Vec<Servo>,
    pending: VecDeque<Pending>,
    /// Dynamics held between refreshes (implicit Euler only).
    dynamics: Option<ArmDynamics>,
    /// The positions the modules last reported: the host aims its ramp targets from them.
    reported: Vec<f64>,
    /// What each module is told to do.
    modes: Vec<ModuleMode>,
    /// The modules are in the arm (false: on the bench, no joint torque).
    loaded: bool,
}

impl PowerCubePlant {
    /// The arm at rest at the zero configuration, time 0.
    ///
    /// # Errors
    /// As [`PowerCubeConfig::check`]; [`Error::Model`] naming the first joint without a motor
    /// model; [`Error::Input`] for a servo list of another length than the joints.
    pub fn new(robot: &Robot, config: PowerCubeConfig) -> Result<Self> {
        config.check()?;
        let n = robot.dof();
        let motors: Vec<Motor> = robot.motors()?.into_iter().cloned().collect();
        if config.servo.len() != n {
            return Err(Error::Input(format!(
                "servo: expected {n} gains (one per joint), got {}",
                config.servo.len()
            )));
        }
        let mut seeds = super::rng::SplitMix64::new(config.seed);
        let bus = BusClock::new(config.bus, seeds.next_u64())?;
        let offset = CurrentOffset::new(
            config.current_error_mean,
            config.current_error_amplitude,
            seeds.next_u64(),
        );
        let ramps = (0..n)
            .map(|j| RampGenerator::new(0.0, ramp_limits(robot, &config, j)))
            .collect();
        let servos = config.servo.iter().map(|g| Servo::new(*g)).collect();
        let mut plant = PowerCubePlant {
            robot: robot.clone(),
            motors,
            config,
            bus,
            offset,
            tick: 0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            q_prev: vec![0.0; n],
            qd_prev: vec![0.0; n],
            tau: vec![0.0; n],
            ramps,
            servos,
            pending: VecDeque::new(),
            dynamics: None,
            reported: vec![0.0; n],
            modes: vec![ModuleMode::Position; n],
            loaded: true,
        };
        plant.place(&vec![0.0; n])?;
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
    pub fn state(&self) -> (&[f64], &[f64]) {
        (&self.q, &self.qd)
    }

    /// True position (rad) and velocity (rad/s) of joint `j` at `t` (s), between the last two
    /// steps.
    fn joint_at(&self, j: usize, t: f64) -> (f64, f64) {
        let h = self.config.step;
        let s = 1.0 - (self.time() - t) / h;
        if self.tick == 0 || s >= 1.0 {
            return (self.q[j], self.qd[j]);
        }
        hermite(self.q_prev[j], self.qd_prev[j], self.q[j], self.qd[j], h, s)
    }

    /// True joint positions (rad) and velocities (rad/s) at `t` (s), between the last two steps.
    fn state_at(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        (0..self.q.len()).map(|j| self.joint_at(j, t)).unzip()
    }

    /// Joint torques the servos applied over the last step, N m.
    pub fn torque(&self) -> &[f64] {
        &self.tau
    }

    /// The set-points (position rad, velocity rad/s) of the modules' ramp generators; a module
    /// in current mode has none and gives its joint's state.
    pub fn set_points(&self) -> Vec<(f64, f64)> {
        (0..self.q.len())
            .map(|j| match self.modes[j] {
                ModuleMode::Position => (self.ramps[j].position(), self.ramps[j].velocity()),
                ModuleMode::Current(_) => (self.q[j], self.qd[j]),
            })
            .collect()
    }

    /// The current of module `j` (A): in current mode the commanded current (signed, capped at
    /// the module's maximum; the module regulates it), else the motor model at joint velocity
    /// `qd` (rad/s) and torque `tau` (N m).
    pub fn module_current(&self, j: usize, qd: f64, tau: f64) -> f64 {
        let m = &self.motors[j];
        match self.modes[j] {
            ModuleMode::Current(i) => i.clamp(-m.max_current, m.max_current),
            ModuleMode::Position => module_current(m, qd, tau),
        }
    }

    /// The motor models of the simulated modules (the robot's unless replaced).
    pub fn motors(&self) -> &[Motor] {
        &self.motors
    }

    /// Replaces the motor model of module `joint` (0-based): the "true" parameters of simulated
    /// modules that an identification is to find.
    ///
    /// # Errors
    /// [`crate::Error::Input`] for a bad joint, or values that are not finite, negative, or a
    /// gear ratio or current limit that is not positive.
    pub fn set_motor(&mut self, joint: usize, m: Motor) -> Result<()> {
        check_joint(joint, self.q.len())?;
        check_finite("motor", &[m.igap, m.kb, m.km, m.gear_ratio, m.max_current])?;
        if m.igap < 0.0 || m.kb < 0.0 || m.km < 0.0 || m.gear_ratio <= 0.0 || m.max_current <= 0.0 {
            return Err(Error::Input(format!(
                "joint {} motor: igap, kb, km must be >= 0 and gear_ratio, max_current > 0, got                  igap {}, kb {}, km {}, gear_ratio {}, max_current {}",
                joint + 1,
                m.igap,
                m.kb,
                m.km,
                m.gear_ratio,
                m.max_current
            )));
        }
        self.motors[joint] = m;
        self.dynamics = None;
        Ok(())
    }

    /// What each module is told to do.
    pub fn modes(&self) -> &[ModuleMode] {
        &self.modes
    }

    /// Whether the modules are in the arm (true) or on the bench.
    pub fn loaded(&self) -> bool {
        self.loaded
    }

    /// Mounts the modules in the arm (`true`) or takes them onto the bench (`false`, no joint
    /// torque), at rest where they are: velocities zero, every module in position mode holding
    /// its position (in the arm, its servo holding the gravity load). The clock runs on.
    pub fn set_loaded(&mut self, loaded: bool) {
        self.loaded = loaded;
        let q = self.q.clone();
        let g = if loaded {
            gravity(&self.robot, &q).to_vec()
        } else {
            vec![0.0; q.len()]
        };
        for j in 0..q.len() {
            self.ramps[j] = RampGenerator::new(q[j], ramp_limits(&self.robot, &self.config, j));
            self.servos[j] = Servo::new(self.config.servo[j]);
            self.servos[j].hold(g[j]);
        }
        self.modes.fill(ModuleMode::Position);
        self.qd.fill(0.0);
        self.q_prev.copy_from_slice(&q);
        self.qd_prev.fill(0.0);
        self.tau.copy_from_slice(&g);
        self.dynamics = None;
    }

    /// Hands module `joint` (0-based) an extended ramp command at once: the entry point of a
    /// simulated CAN module, which receives the ramp itself rather than an acceleration `u`. A
    /// module in current mode returns to position mode.
    ///
    /// # Errors
    /// [`crate::Error::Input`] for a bad joint or non-finite command values.
    pub fn command_ramp(&mut self, joint: usize, c: RampCommand) -> Result<()> {
        check_joint(joint, self.q.len())?;
        check_finite("ramp command", &[c.target, c.velocity, c.acceleration])?;
        self.position_mode(joint);
        self.ramps[joint].command(c);
        Ok(())
    }

    /// Puts module `joint` (0-based) in current mode at `current` (A, signed; capped at the
    /// module's `max_current`) at once: the joint is driven by [`CurrentDrive`] (in the arm) or
    /// goes to its [`settled_velocity`] (on the bench) until the next ramp command.
    ///
    /// # Errors
    /// [`crate::Error::Input`] for a bad joint or a non-finite current.
    pub fn command_current(&mut self, joint: usize, current: f64) -> Result<()> {
        check_joint(joint, self.q.len())?;
        check_finite("current", &[current])?;
        let m = self.motors[joint].max_current;
        self.modes[joint] = ModuleMode::Current(current.clamp(-m, m));
        // the joint's damping changes: the implicit step's factor must follow
        self.dynamics = None;
        Ok(())
    }

    /// Returns module `joint` from current mode to position mode without a jump: its ramp
    /// generator starts from the joint's state (braking to rest until commanded), its servo
    /// holding the torque the joint has now.
    fn position_mode(&mut self, joint: usize) {
        if self.modes[joint] == ModuleMode::Position {
            return;
        }
        self.modes[joint] = ModuleMode::Position;
        let limits = ramp_limits(&self.robot, &self.config, joint);
        self.ramps[joint] = RampGenerator::at(self.q[joint], self.qd[joint], limits);
        self.servos[joint] = Servo::new(self.config.servo[joint]);
        self.servos[joint].hold(self.tau[joint]);
        self.dynamics = None;
    }

    /// Advances the arm to `t` (s; whole steps, the state between the last two interpolated) and
    /// returns the true joint positions (rad) and velocities (rad/s) at `t`.
    ///
    /// # Errors
    /// Whatever a step returns (a singular mass matrix).
    pub fn advance(&mut self, t: f64) -> Result<(Vec<f64>, Vec<f64>)> {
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

    /// One step: deliver due commands, step the ramps, integrate the arm under the servos (or
    /// the modules on the bench).
    fn step(&mut self) -> Result<()> {
        let h = self.config.step;
        let now = self.time();
        while self.pending.front().is_some_and(|p| p.t <= now) {
            let p = self.pending.pop_front().expect("checked above");
            self.position_mode(p.joint);
            self.ramps[p.joint].command(p.command);
        }
        if !self.loaded {
            self.bench_step(h);
            self.tick += 1;
            return Ok(());
        }
        // The servos aim at the set-points at the end of the step; a module in current mode
        // is a torque source with viscous damping (no position gain).
        let n = self.q.len();
        let mut law = ServoLaw::zero(n);
        for j in 0..n {
            let max = self.robot.joints[j].limits.effort;
            if let ModuleMode::Current(i) = self.modes[j] {
                let d = CurrentDrive::new(&self.motors[j], i);
                law.c[j] = d.torque;
                law.kd[j] = d.damping;
                law.limit[j] = max;
                continue;
            }
            law.kp[j] = self.servos[j].gains.kp;
            law.kd[j] = self.servos[j].gains.kd;
            self.ramps[j].step(h);
            law.c[j] = self.servos[j].drive(self.ramps[j].position(), self.ramps[j].velocity());
            law.limit[j] = current_limited_torque(&self.motors[j], max, self.qd[j]);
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
        self.q_prev.copy_from_slice(&self.q);
        self.qd_prev.copy_from_slice(&self.qd);
        let dynamics = self.dynamics.as_ref().expect("refreshed above");
        let tau = self.config.integrator.step(
            &self.robot,
            dynamics,
            &law,
            &mut self.q,
            &mut self.qd,
            h,
        )?;
        self.tau.copy_from_slice(&tau[..n]);
        for j in 0..n {
            if self.modes[j] == ModuleMode::Position {
                let p = self.ramps[j].position();
                self.servos[j].integrate(p, self.q[j], self.tau[j], law.limit[j], h);
            }
        }
        self.tick += 1;
        Ok(())
    }

    /// One step of `h` (s) of the modules on the bench: no joint torque; in position mode the
    /// joint is where its ramp set-point is, in current mode its velocity goes to the settled
    /// velocity at zero torque (capped at the joint's velocity limit).
    fn bench_step(&mut self, h: f64) {
        self.q_prev.copy_from_slice(&self.q);
        self.qd_prev.copy_from_slice(&self.qd);
        self.tau.fill(0.0);
        for j in 0..self.q.len() {
            match self.modes[j] {
                ModuleMode::Position => {
                    self.ramps[j].step(h);
                    self.q[j] = self.ramps[j].position();
                    self.qd[j] = self.ramps[j].velocity();
                }
                ModuleMode::Current(i) => {
                    let vmax = self.robot.joints[j].limits.velocity;
                    let goal = settled_velocity(&self.motors[j], i, 0.0).clamp(-vmax, vmax);
                    let (dq, v) = bench_step(self.qd[j], goal, self.config.bench_time_constant, h);
                    self.q[j] += dq;
                    self.qd[j] = v;
                }
            }
        }
    }
}

/// What module `j` enforces on its ramps: the paper's thresholds, Table II limits, joint limits as
/// soft limits.
fn ramp_limits(robot: &Robot, config: &PowerCubeConfig, j: usize) -> RampLimits {
    let joint = &robot.joints[j];
    RampLimits {
        min_velocity: config.min_velocity,
        min_acceleration: config.min_acceleration,
        max_velocity: joint.limits.velocity,
        max_acceleration: joint.limits.acceleration,
        q_min: joint.limits.q_min,
        q_max: joint.limits.q_max,
    }
}

impl Plant for PowerCubePlant {
    fn dof(&self) -> usize {
        self.q.len()
    }

    /// At rest at `q`, every module in position mode, every servo already holding its joint's
    /// gravity load (none on the bench).
    fn place(&mut self, q: &[f64]) -> Result<()> {
        check_place(q, self.q.len())?;
        let mut g = gravity(&self.robot, q);
        if !self.loaded {
            g.fill(0.0);
        }
        self.modes.fill(ModuleMode::Position);
        for j in 0..q.len() {
            self.ramps[j] = RampGenerator::new(q[j], ramp_limits(&self.robot, &self.config, j));
            self.servos[j] = Servo::new(self.config.servo[j]);
            self.servos[j].hold(g[j]);
        }
        self.tick = 0;
        self.q.copy_from_slice(q);
        self.q_prev.copy_from_slice(q);
        self.qd.fill(0.0);
        self.qd_prev.fill(0.0);
        self.tau.copy_from_slice(&g);
        self.pending.clear();
        self.dynamics = None;
        self.bus.restart();
        self.reported.copy_from_slice(q);
        Ok(())
    }

    fn measure(&mut self, joint: usize) -> Result<Measurement> {
        check_joint(joint, self.q.len())?;
        let t = self.bus.next_slot();
        self.advance_to(t)?;
        let (q, qd) = self.joint_at(joint, t);
        let m = Measurement {
            t,
            q: quantise(q, self.config.encoder_step),
            qd: quantise(qd, self.config.velocity_step),
        };
        self.reported[joint] = m.q;
        Ok(m)
    }

    /// The paper's extended ramp command for `u`, aimed from the module's last reported position
    /// at its own velocity limit; it reaches the module `bus.latency` after the latest reading.
    fn command(&mut self, joint: usize, u: f64) -> Result<()> {
        check_joint(joint, self.q.len())?;
        check_finite("u", &[u])?;
        let velocity = self.robot.joints[joint].limits.velocity;
        self.pending.push_back(Pending {
            t: self.bus.last() + self.config.bus.latency,
            joint,
            command: RampCommand::for_acceleration(self.reported[joint], u, velocity),
        });
        Ok(())
    }

    /// The motor model on the true velocities and servo torques (the commanded current of a
    /// module in current mode), plus the model's error.
    fn supply_current(&mut self) -> Option<f64> {
        let t = self.bus.last();
        let i: f64 = (0..self.q.len())
            .map(|j| {
                self.module_current(j, self.joint_at(j, t).1, self.tau[j])
                    .abs()
            })
            .sum();
        Some(i + self.offset.at(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::motor_current;
    use approx::assert_abs_diff_eq;

    const DOF: usize = 6;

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
        let (q0, v0) = (p.state().0.to_vec(), p.state().1.to_vec());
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
        let want = motor_current(&r, &[0.0; DOF], &g).unwrap() + 1.5;
        assert_abs_diff_eq!(p.supply_current().unwrap(), want, epsilon = 1e-9);
    }

    #[test]
    fn the_same_seed_gives_the_same_run() {
        let r = Robot::powercube6();
        let run = |seed| {
            let mut p = PowerCubePlant::new(&r, PowerCubeConfig::paper(&r, seed)).unwrap();
            p.place(&rest()).unwrap();
            let m = drive(&mut p, [0.7, -0.3, 0.2, 1.0, -1.0, 0.5], 1.0);
            let (q, qd) = p.state();
            (m, (q.to_vec(), qd.to_vec()), p.supply_current())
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
