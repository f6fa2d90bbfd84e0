//! A PowerCube module in current mode, in the simulated plant: on the bench (unloaded) and in an
//! arm (loaded), against the motor model solved by hand and the time constant of a step.

use approx::assert_abs_diff_eq;
use cubearm::model::{Inertial, Joint, JointKind, JointLimits, MdhRow, Model, Motor};
use cubearm::plant::{
    module_current, settled_velocity, Plant, PowerCubeConfig, PowerCubePlant, RampCommand,
    BENCH_TIME_CONSTANT,
};
use cubearm::Robot;
use nalgebra::{Matrix3, Vector3};

const H: f64 = 1e-3;

/// Steps the plant to `k` whole steps of `H`.
fn at_step(p: &mut PowerCubePlant, k: u32) {
    p.advance(f64::from(k) * H).unwrap();
}

/// A vertical lift: one prismatic joint along the world z axis carrying `mass` kg against
/// gravity, driven by a module with a made-up motor model (G = 100).
fn lift(mass: f64) -> Robot {
    let limits = JointLimits {
        q_min: -50.0,
        q_max: 50.0,
        velocity: 2.0,
        acceleration: 20.0,
        jerk: 1e3,
        effort: 1e3,
    };
    let mut j = Joint::revolute("lift", MdhRow::new(0.0, 0.0, 0.0, 0.0), limits);
    j.kind = JointKind::Prismatic;
    j.motor = Some(Motor {
        module: "test".into(),
        max_current: 15.0,
        gear_ratio: 100.0,
        igap: 1.0,
        kb: 0.05,
        km: 8.0,
    });
    j.link = Inertial {
        mass,
        com: Vector3::zeros(),
        inertia: Matrix3::identity() * 1e-3,
    };
    Robot::new(Model::new("lift", vec![j]).unwrap()).unwrap()
}

#[test]
fn on_the_bench_a_module_settles_at_the_motor_model_velocity_with_its_time_constant() {
    let r = Robot::powercube6();
    let mut p = PowerCubePlant::new(&r, PowerCubeConfig::paper(&r, 1)).unwrap();
    let q0 = [0.2, -1.2, -1.0, 0.3, -0.3, -0.5];
    p.place(&q0).unwrap();
    p.set_loaded(false);
    p.command_current(3, -5.0).unwrap();
    // by hand, Table V PR-070 (joint 4): igap 1.2514 A, kb 0.0255 s A / rad, G = 161
    let m = r.motor(3).unwrap();
    assert_eq!((m.igap, m.kb, m.gear_ratio), (1.2514, 0.0255, 161.0));
    let goal = -(5.0 - 1.2514) / (0.0255 * 161.0);
    assert_abs_diff_eq!(settled_velocity(m, -5.0, 0.0), goal, epsilon = 1e-15);
    // the time constant from the step response: v(t) = goal (1 - exp(-t / T))
    for k in [15, 30, 60, 90] {
        at_step(&mut p, k);
        let t = f64::from(k) * H;
        let v = p.state().1[3];
        let measured = -t / (1.0 - v / goal).ln();
        assert_abs_diff_eq!(measured, BENCH_TIME_CONSTANT, epsilon = 1e-9);
    }
    at_step(&mut p, 1000);
    let (q, qd) = p.state();
    assert_abs_diff_eq!(qd[3], goal, epsilon = 1e-9);
    // the position is the integral of the exponential
    let want = q0[3] + goal * (1.0 - BENCH_TIME_CONSTANT * (1.0 - (-1.0f64 / 0.03).exp()));
    assert_abs_diff_eq!(q[3], want, epsilon = 1e-9);
    // the other modules stand still (on the bench no gravity pulls them)
    for j in [0, 1, 2, 4, 5] {
        assert_eq!((q[j], qd[j]), (q0[j], 0.0));
    }
    // the module reports the commanded current
    assert_eq!(p.module_current(3, qd[3], 0.0), -5.0);
    // and a ramp command returns it to position mode: it brakes and holds
    p.command_ramp(
        3,
        RampCommand {
            target: q[3],
            velocity: 1.0,
            acceleration: 5.0,
        },
    )
    .unwrap();
    at_step(&mut p, 2000);
    assert_eq!(p.state().1[3], 0.0);
}

#[test]
fn in_the_arm_a_module_settles_where_the_motor_model_meets_the_load() {
    let mass = 2.0;
    let r = lift(mass);
    let m = r.motor(0).unwrap().clone();
    let mut p = PowerCubePlant::new(&r, PowerCubeConfig::clean(&r)).unwrap();
    p.place(&[0.0]).unwrap();
    let i = 6.0;
    p.command_current(0, i).unwrap();
    // the load is the weight, m g; the motor model solved for the velocity, by hand
    let load = mass * 9.81;
    let want = (i - 1.0 - 8.0 * load / 100.0) / (0.05 * 100.0);
    assert_abs_diff_eq!(settled_velocity(&m, i, load), want, epsilon = 1e-15);
    // the step response: implicit Euler on m qd' = c - kd qd - m g, a geometric sequence
    // toward `want` with the ratio m / (m + h kd) per step, kd = G^2 kb / km
    let kd = 100.0 * 100.0 * 0.05 / 8.0;
    let ratio = mass / (mass + H * kd);
    for k in [10, 32, 64, 128] {
        at_step(&mut p, k);
        let v = p.state().1[0];
        assert_abs_diff_eq!(v, want * (1.0 - ratio.powi(k as i32)), epsilon = 1e-9);
    }
    // its time constant is the continuous m / kd = 32 ms within the step's h / 2
    let t_step = -H / ratio.ln();
    assert!((t_step - mass / kd).abs() < 0.6 * H, "{t_step}");
    at_step(&mut p, 1000);
    let (_, qd) = p.state();
    assert_abs_diff_eq!(qd[0], want, epsilon = 1e-9);
    // the motor model holds at the settled state: the current it takes is the commanded one
    assert_abs_diff_eq!(module_current(&m, qd[0], load), i, epsilon = 1e-9);
    assert_abs_diff_eq!(p.torque()[0], load, epsilon = 1e-9);
    p.measure(0).unwrap();
    assert_abs_diff_eq!(p.supply_current().unwrap(), i, epsilon = 1e-12);
}

#[test]
fn too_little_current_for_the_load_lets_it_sink_and_mounting_holds_it() {
    let r = lift(10.0);
    let mut p = PowerCubePlant::new(&r, PowerCubeConfig::clean(&r)).unwrap();
    p.place(&[0.0]).unwrap();
    // 10 kg takes km m g / G = 7.85 A above igap: 5 A lowers it, damped
    p.command_current(0, 5.0).unwrap();
    at_step(&mut p, 4000); // 25 time constants of m / kd = 0.16 s
    let kd = 100.0 * 100.0 * 0.05 / 8.0;
    let drive = (5.0 - 1.0) * 100.0 / 8.0;
    assert_abs_diff_eq!(p.state().1[0], (drive - 98.1) / kd, epsilon = 1e-9);
    // onto the bench and back: at rest, holding where it is
    p.set_loaded(false);
    p.set_loaded(true);
    let q = p.state().0[0];
    at_step(&mut p, 6000);
    assert_abs_diff_eq!(p.state().0[0], q, epsilon = 1e-9);
}

#[test]
fn bad_current_commands_are_refused() {
    let r = Robot::powercube6();
    let mut p = PowerCubePlant::new(&r, PowerCubeConfig::paper(&r, 0)).unwrap();
    assert!(p.command_current(6, 1.0).is_err());
    assert!(p.command_current(0, f64::NAN).is_err());
    // capped at the module's maximum
    p.command_current(0, 1e3).unwrap();
    let max = r.motor(0).unwrap().max_current;
    assert_eq!(p.module_current(0, 0.0, 0.0), max);
}
