//! The module's ramp motion generator: given an extended ramp command (target, velocity limit,
//! acceleration) it produces a trapezoidal velocity profile, the set-point its servo tracks.
//!
//! The paper (IV) commands an acceleration `u` this way: maximum acceleration `|u|` and a target
//! `pi - 0.1` away in the direction of `u`, far enough that the acceleration phase outlasts the
//! 16.4 ms until the next command. That holds from rest; but a module already moving toward the
//! target at `v` brakes as soon as the target lies within its stopping distance `v^2 / (2 |u|)`,
//! so a small `u` in the direction of motion (`|u| < v^2 / (2 (pi - 0.1))`, 0.18 rad/s^2 at
//! 1 rad/s) gives `-u` instead. The tracking loop corrects it; it shows as a velocity error near
//! the velocity peaks of fast joints.

/// How far beyond the module's position the target of an acceleration command lies, rad
/// (paper IV: "the module's actual position +/-(pi - 0.1)").
pub const REACH: f64 = std::f64::consts::PI - 0.1;

/// Smallest velocity a module takes, rad/s (paper V-D: "minimum possible velocity and acceleration
/// inputs in the range of 1.7e-5 rad/sec and 0.04 rad/sec^2"); set-points below it are zero.
pub const MIN_VELOCITY: f64 = 1.7e-5;

/// Smallest acceleration a module takes, rad/s^2 (paper V-D, as [`MIN_VELOCITY`]); commands below
/// it are zero.
pub const MIN_ACCELERATION: f64 = 0.04;

/// Distance to the target at which a ramp has ended, rad. Chosen: far below the encoder step
/// (3.5e-4 rad), so that the set-point does not creep at the smallest velocity forever.
const ARRIVED: f64 = 1e-9;

/// One extended ramp motion command (M5 `moveRampExtended(pos, vel, acc)`, protocol notes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampCommand {
    /// Target position, rad.
    pub target: f64,
    /// Velocity limit of the ramp, rad/s.
    pub velocity: f64,
    /// Acceleration (and deceleration) of the ramp, rad/s^2, >= 0.
    pub acceleration: f64,
}

impl RampCommand {
    /// The paper's command for acceleration `u` (rad/s^2) to a module at `position` (rad) with the
    /// velocity limit `velocity` (rad/s): target `position + sign(u) REACH`, acceleration `|u|`.
    pub fn for_acceleration(position: f64, u: f64, velocity: f64) -> Self {
        RampCommand {
            target: position + u.signum() * REACH,
            velocity,
            acceleration: u.abs(),
        }
    }
}

/// The limits a module applies to every ramp command it receives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampLimits {
    /// Set-point speeds below this are output as zero, rad/s.
    pub min_velocity: f64,
    /// Ramp accelerations below this are taken as zero, rad/s^2.
    pub min_acceleration: f64,
    /// The module's largest velocity, rad/s (Table II).
    pub max_velocity: f64,
    /// The module's largest acceleration, rad/s^2 (Table II).
    pub max_acceleration: f64,
    /// Lower soft position limit, rad: targets are clamped into `[q_min, q_max]` (chosen: the
    /// joint limits of the robot file, as a module's ACT_FMINPOS / ACT_FMAXPOS).
    pub q_min: f64,
    /// Upper soft position limit, rad.
    pub q_max: f64,
}

/// The set-point generator of one module, stepped at the servo rate.
#[derive(Debug, Clone, PartialEq)]
pub struct RampGenerator {
    limits: RampLimits,
    command: RampCommand,
    p: f64,
    v: f64,
}

impl RampGenerator {
    /// At rest at `position` (rad), holding it.
    pub fn new(position: f64, limits: RampLimits) -> Self {
        RampGenerator {
            limits,
            command: RampCommand {
                target: position,
                velocity: 0.0,
                acceleration: 0.0,
            },
            p: position,
            v: 0.0,
        }
    }

    /// Moving at `velocity` (rad/s) through `position` (rad), as a module that leaves current
    /// mode: until its next command it brakes to rest at its largest acceleration.
    pub fn at(position: f64, velocity: f64, limits: RampLimits) -> Self {
        let a = limits.max_acceleration;
        let mut g = RampGenerator::new(position, limits);
        g.v = velocity;
        g.command(RampCommand {
            target: position + velocity * velocity.abs() / (2.0 * a),
            velocity: velocity.abs(),
            acceleration: a,
        });
        g
    }

    /// Takes a new command. The profile goes on from the present set-point (position and velocity),
    /// so the set-point stays continuous; limits and thresholds are applied here.
    pub fn command(&mut self, c: RampCommand) {
        let l = &self.limits;
        let acceleration = c.acceleration.min(l.max_acceleration);
        let velocity = c.velocity.min(l.max_velocity);
        self.command = RampCommand {
            target: c.target.clamp(l.q_min, l.q_max),
            velocity: if velocity < l.min_velocity {
                0.0
            } else {
                velocity
            },
            acceleration: if acceleration < l.min_acceleration {
                0.0
            } else {
                acceleration
            },
        };
    }

    /// Advances the set-point by `h` (s): accelerate at `a` toward the target up to the velocity
    /// limit, and brake at `a` once the target is within the stopping distance `v^2 / (2 a)`.
    /// With `a = 0` the velocity cannot change. The set-point never passes the target.
    pub fn step(&mut self, h: f64) {
        let c = self.command;
        let d = c.target - self.p;
        let v_new = if c.acceleration > 0.0 {
            let dv = c.acceleration * h;
            // Moving toward the target below the limit and far from braking: full acceleration
            // (tested without the square root below, the common case).
            let ahead = self.v * d.signum() + dv;
            if ahead >= 0.0
                && ahead <= c.velocity
                && ahead * ahead <= 2.0 * c.acceleration * d.abs()
            {
                self.v + dv * d.signum()
            } else {
                // Fastest speed from which the target can still be reached at rest.
                let v_reach = (2.0 * c.acceleration * d.abs()).sqrt().min(c.velocity) * d.signum();
                self.v + (v_reach - self.v).clamp(-dv, dv)
            }
        } else {
            self.v
        };
        let p_new = self.p + 0.5 * (self.output(self.v) + self.output(v_new)) * h;
        let rest = c.target - p_new;
        if rest * d < 0.0 || rest.abs() <= ARRIVED || d == 0.0 && v_new != 0.0 {
            // Ramp end: at the target, at rest.
            self.p = c.target;
            self.v = 0.0;
        } else {
            self.p = p_new;
            self.v = v_new;
        }
    }

    /// The velocity a set-point speed gives: zero below the module's smallest velocity.
    fn output(&self, v: f64) -> f64 {
        if v.abs() < self.limits.min_velocity {
            0.0
        } else {
            v
        }
    }

    /// Position set-point, rad.
    pub fn position(&self) -> f64 {
        self.p
    }

    /// Velocity set-point, rad/s (zero below the smallest velocity).
    pub fn velocity(&self) -> f64 {
        self.output(self.v)
    }

    /// The command being followed, after limits and thresholds.
    pub fn active(&self) -> &RampCommand {
        &self.command
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn limits() -> RampLimits {
        RampLimits {
            min_velocity: MIN_VELOCITY,
            min_acceleration: MIN_ACCELERATION,
            max_velocity: 149f64.to_radians(),
            max_acceleration: 596f64.to_radians(),
            q_min: -4.0,
            q_max: 4.0,
        }
    }

    fn run(g: &mut RampGenerator, seconds: f64, h: f64) {
        for _ in 0..(seconds / h).round() as usize {
            g.step(h);
        }
    }

    #[test]
    fn a_command_accelerates_at_u_in_the_direction_of_u() {
        let mut g = RampGenerator::new(0.3, limits());
        g.command(RampCommand::for_acceleration(0.3, -1.5, 2.6));
        run(&mut g, 0.5, 1e-3);
        // Constant acceleration from rest: v = u t, p = p0 + u t^2 / 2 (trapezoid rule is exact).
        assert_abs_diff_eq!(g.velocity(), -0.75, epsilon = 1e-12);
        assert_abs_diff_eq!(g.position(), 0.3 - 0.75 * 0.25, epsilon = 1e-12);
    }

    #[test]
    fn a_trapezoid_to_a_near_target_reaches_it_at_rest() {
        let mut g = RampGenerator::new(0.0, limits());
        g.command(RampCommand {
            target: 1.0,
            velocity: 0.5,
            acceleration: 2.0,
        });
        // 0.25 s up, 1.75 s at 0.5 rad/s, 0.25 s down: 2.25 s in all.
        run(&mut g, 1.0, 1e-3);
        assert_abs_diff_eq!(g.velocity(), 0.5, epsilon = 1e-12);
        run(&mut g, 1.3, 1e-3);
        assert_eq!((g.position(), g.velocity()), (1.0, 0.0));
    }

    #[test]
    fn braking_against_the_motion_reverses_it() {
        let mut g = RampGenerator::new(0.0, limits());
        g.command(RampCommand::for_acceleration(0.0, 1.0, 2.6));
        run(&mut g, 1.0, 1e-3);
        g.command(RampCommand::for_acceleration(g.position(), -2.0, 2.6));
        run(&mut g, 1.0, 1e-3);
        assert_abs_diff_eq!(g.velocity(), -1.0, epsilon = 1e-9);
    }

    #[test]
    fn accelerations_below_the_threshold_leave_it_at_rest() {
        let mut g = RampGenerator::new(0.2, limits());
        g.command(RampCommand::for_acceleration(0.2, 0.039, 2.6));
        run(&mut g, 2.0, 1e-3);
        assert_eq!((g.position(), g.velocity()), (0.2, 0.0));
        g.command(RampCommand::for_acceleration(0.2, 0.041, 2.6));
        run(&mut g, 1.0, 1e-3);
        assert_abs_diff_eq!(g.velocity(), 0.041, epsilon = 1e-12);
    }

    #[test]
    fn accelerations_below_the_threshold_keep_the_velocity() {
        let mut g = RampGenerator::new(0.0, limits());
        g.command(RampCommand::for_acceleration(0.0, 1.0, 2.6));
        run(&mut g, 0.2, 1e-3);
        g.command(RampCommand::for_acceleration(g.position(), -0.03, 2.6));
        run(&mut g, 0.5, 1e-3);
        assert_abs_diff_eq!(g.velocity(), 0.2, epsilon = 1e-12);
    }

    #[test]
    fn speeds_below_the_threshold_do_not_move_the_set_point() {
        let mut g = RampGenerator::new(0.0, limits());
        g.command(RampCommand::for_acceleration(0.0, 0.05, 2.6));
        // 0.3 ms at 0.05 rad/s^2 is 1.5e-5 rad/s, below 1.7e-5 rad/s.
        for _ in 0..3 {
            g.step(1e-4);
        }
        assert_eq!(g.position(), 0.0);
        assert_eq!(g.velocity(), 0.0);
        run(&mut g, 0.01, 1e-4);
        assert!(g.position() > 0.0);
    }

    #[test]
    fn the_modules_limits_cap_the_command_and_the_target() {
        let l = limits();
        let mut g = RampGenerator::new(3.9, l);
        g.command(RampCommand::for_acceleration(3.9, 1000.0, 100.0));
        assert_eq!(g.active().acceleration, l.max_acceleration);
        assert_eq!(g.active().velocity, l.max_velocity);
        assert_eq!(g.active().target, 4.0);
        run(&mut g, 2.0, 1e-3);
        assert_eq!((g.position(), g.velocity()), (4.0, 0.0));
    }
}
