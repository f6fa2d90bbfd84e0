//! The closed loop end to end: the designed poles on the ideal plant, the paper's Fig. 3 and Fig. 4
//! figures, timing, determinism and speed.

use super::*;
use crate::plant::{BusTiming, IdealPlant, Plant, PowerCubeConfig, PowerCubePlant, PAPER_PERIOD};
use crate::Robot;
use std::f64::consts::{FRAC_PI_2, TAU};

/// The paper's arm's joints.
const DOF: usize = 6;

type Triple = ([f64; DOF], [f64; DOF], [f64; DOF]);

/// A reference written as a function returning `(q, qd, qdd)`, in the form [`run`] takes.
fn reference(f: impl Fn(f64) -> Triple) -> impl Fn(f64, &mut [f64], &mut [f64], &mut [f64]) {
    move |t, q, qd, qdd| {
        let (a, b, c) = f(t);
        q.copy_from_slice(&a);
        qd.copy_from_slice(&b);
        qdd.copy_from_slice(&c);
    }
}

fn ideal() -> IdealPlant {
    IdealPlant::new(DOF, BusTiming::exact(PAPER_PERIOD, DOF), 0).unwrap()
}

const C: [f64; DOF] = [0.2, -1.2, -1.0, 0.3, -0.4, 0.1];
const A: [f64; DOF] = [0.22, 0.3, -0.3, 0.25, 0.4, -0.5];
const P: [f64; DOF] = [4.0, 5.0, 4.5, 4.0, 3.5, 3.0];

/// `q_j = c_j + a_j (1 - cos(2 pi t / P_j))`: starts at rest, within the paper's arm's limits: at
/// most 1.05 rad/s and 2.2 rad/s^2 (Table II allows 2.6 rad/s and 10.4 rad/s^2 and more) and a
/// predicted current of at most 25 A (the paper's planning limit).
fn smooth(t: f64) -> ([f64; DOF], [f64; DOF], [f64; DOF]) {
    let mut out = ([0.0; DOF], [0.0; DOF], [0.0; DOF]);
    for j in 0..DOF {
        let w = TAU / P[j];
        let (s, c) = (w * t).sin_cos();
        out.0[j] = C[j] + A[j] * (1.0 - c);
        out.1[j] = A[j] * w * s;
        out.2[j] = A[j] * w * w * c;
    }
    out
}

/// Steady error bound (rad) of the ideal plant on joint `j` of [`smooth`]: `u` is held over a
/// period while the reference acceleration moves on with jerk up to `J = a w^3`, a disturbance of
/// at most `w = (J T^3 / 6, J T^2 / 2)` per period, whose steady error is `(I - A + B Kd)^-1 w`.
fn hold_error(j: usize) -> f64 {
    let g = paper_gains();
    let t = PAPER_PERIOD;
    let jerk = A[j].abs() * (TAU / P[j]).powi(3);
    let w = nalgebra::Vector2::new(jerk * t.powi(3) / 6.0, jerk * t * t / 2.0);
    let e = (nalgebra::Matrix2::identity() - g.closed_loop())
        .try_inverse()
        .unwrap()
        * w;
    e[0].abs()
}

fn paper_gains() -> Gains {
    design_gains(PAPER_PERIOD, [-8.0, -10.0]).unwrap()
}

#[test]
fn ideal_plant_from_minus_90_deg_converges_without_position_overshoot() {
    // Fig. 3: joint 2 started 90 deg off, "no position overshoot", error gone "over the first 5
    // seconds", and "some overshoot" of the velocity.
    let mut plant = ideal();
    let mut offset = vec![0.0; DOF];
    offset[1] = -FRAC_PI_2;
    let options = RunOptions {
        initial_offset: offset,
        ..Default::default()
    };
    let r = run(&mut plant, &reference(smooth), paper_gains(), 8.0, &options).unwrap();
    let e = r.position_error(1);
    let ev = r.velocity_error(1);
    assert!((e[0] + FRAC_PI_2).abs() < 1e-5);
    // Never past the reference beyond the hold's own steady error (below).
    let worst = e.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(worst < hold_error(1), "overshoot {worst}");
    let t = &r.joints[1].t;
    for (k, &tk) in t.iter().enumerate().filter(|(_, &tk)| tk >= 5.0) {
        assert!(e[k].abs() < 1e-3, "{tk}: {}", e[k]);
    }
    // The velocity does overshoot the reference while the error closes.
    assert!(ev.iter().cloned().fold(0.0, f64::max) > 0.5);
    // The other joints started on the reference (at rest, until the bus first serves them) and
    // settle within the hold's error of it, which they reach.
    let (ep, _) = r.max_errors_after(1.0);
    for j in [0, 2, 3, 4, 5] {
        assert!(
            ep[j] < hold_error(j) && ep[j] > 0.8 * hold_error(j),
            "joint {}: {}",
            j + 1,
            ep[j]
        );
    }
}

#[test]
fn ideal_plant_closed_loop_has_the_designed_poles() {
    // Regulation to a constant reference: the error follows e(k+2) = s e(k+1) - p e(k) with
    // s = z1 + z2, p = z1 z2 exactly. Fit s and p by least squares from the run.
    let hold = |_t: f64| ([0.5; DOF], [0.0; DOF], [0.0; DOF]);
    let mut plant = ideal();
    let options = RunOptions {
        initial_offset: vec![0.3, -0.2, 0.1, 0.4, -0.5, 0.25],
        ..Default::default()
    };
    let g = paper_gains();
    let r = run(&mut plant, &reference(hold), g, 1.0, &options).unwrap();
    for j in 0..DOF {
        let e = r.position_error(j);
        let (mut a11, mut a12, mut a22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for w in e.windows(3) {
            a11 += w[1] * w[1];
            a12 -= w[1] * w[0];
            a22 += w[0] * w[0];
            b1 += w[2] * w[1];
            b2 -= w[2] * w[0];
        }
        let det = a11 * a22 - a12 * a12;
        let s = (b1 * a22 - a12 * b2) / det;
        let p = (a11 * b2 - a12 * b1) / det;
        let disc = (s * s / 4.0 - p).sqrt();
        let (z1, z2) = (s / 2.0 + disc, s / 2.0 - disc);
        assert!((z1 - g.poles_discrete[0]).abs() < 1e-6, "joint {j}: {z1}");
        assert!((z2 - g.poles_discrete[1]).abs() < 1e-6, "joint {j}: {z2}");
    }
}

fn powercube_run(seed: u64, seconds: f64) -> Run {
    let robot = Robot::powercube6();
    let mut plant = PowerCubePlant::new(&robot, PowerCubeConfig::paper(&robot, seed)).unwrap();
    let options = RunOptions {
        robot: Some(&robot),
        ..Default::default()
    };
    run(
        &mut plant,
        &reference(smooth),
        paper_gains(),
        seconds,
        &options,
    )
    .unwrap()
}

#[test]
fn powercube_arm_tracks_within_the_papers_fig_4_bounds() {
    // Fig. 4: after a 0.2 s transient the errors stay under 0.02 rad and 0.03 rad/s.
    let r = powercube_run(7, 10.0);
    let (ep, ev) = r.max_errors_after(0.2);
    for j in 0..DOF {
        assert!(ep[j] < 0.02, "joint {} position error {}", j + 1, ep[j]);
        assert!(ev[j] < 0.03, "joint {} velocity error {}", j + 1, ev[j]);
    }
}

#[test]
fn powercube_current_follows_the_prediction_within_the_model_error() {
    // Paper V-D: measured current follows the prediction with a varying shift, at most about 5 A
    // above it.
    let r = powercube_run(7, 6.0);
    assert_eq!(r.current_measured.len(), r.current_predicted.len());
    let d: Vec<f64> = r
        .current_measured
        .iter()
        .zip(&r.current_predicted)
        .zip(&r.current_t)
        .filter(|(_, &t)| t >= 0.2)
        .map(|((m, p), _)| m - p)
        .collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    assert!(lo > -2.0 && hi < 6.0, "{lo} {hi}");
    // At rest: sum of igap (9.8 A) and the gravity load; never above the paper's 25 A.
    let at_rest = r.current_predicted[0];
    assert!(at_rest > 10.0 && at_rest < 13.0, "{at_rest}");
    assert!(r.current_predicted.iter().all(|&i| i <= 25.0));
}

#[test]
fn the_model_current_matches_the_prediction_without_model_error() {
    let robot = Robot::powercube6();
    let mut c = PowerCubeConfig::paper(&robot, 7);
    c.current_error_mean = 0.0;
    c.current_error_amplitude = 0.0;
    let mut plant = PowerCubePlant::new(&robot, c).unwrap();
    let options = RunOptions {
        robot: Some(&robot),
        ..Default::default()
    };
    let r = run(&mut plant, &reference(smooth), paper_gains(), 6.0, &options).unwrap();
    for ((m, p), t) in r
        .current_measured
        .iter()
        .zip(&r.current_predicted)
        .zip(&r.current_t)
    {
        if *t >= 0.2 {
            assert!((m - p).abs() < 1.0, "{t}: {m} vs {p}");
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_run() {
    assert_eq!(powercube_run(3, 2.0), powercube_run(3, 2.0));
    assert_ne!(
        powercube_run(3, 2.0).joints[0].t,
        powercube_run(4, 2.0).joints[0].t
    );
}

#[test]
fn the_bus_serves_the_modules_one_slot_apart() {
    let r = powercube_run(5, 3.0);
    let b = BusTiming::paper();
    let n = r.joints[DOF - 1].t.len();
    for k in 0..n {
        for j in 1..DOF {
            let d = r.joints[j].t[k] - r.joints[j - 1].t[k];
            assert!(
                (d - b.slot).abs() <= b.jitter + 1e-15,
                "cycle {k} joint {j}: {d}"
            );
        }
    }
    for j in 0..DOF {
        let p = r.mean_period(j).unwrap();
        assert!((p - PAPER_PERIOD).abs() < 2e-5, "joint {j}: {p}");
    }
    // Without jitter the offsets are exact: joint j at (6 k + j) slots.
    let mut plant = ideal();
    let r = run(
        &mut plant,
        &reference(smooth),
        paper_gains(),
        1.0,
        &RunOptions::default(),
    )
    .unwrap();
    for j in 0..DOF {
        for (k, t) in r.joints[j].t.iter().enumerate() {
            assert!((t - (DOF * k + j) as f64 * PAPER_PERIOD / DOF as f64).abs() < 1e-12);
        }
    }
}

#[test]
fn gains_adapt_to_the_measured_period() {
    let robot = Robot::powercube6();
    let mut c = PowerCubeConfig::paper(&robot, 2);
    c.bus.slot = 0.018 / DOF as f64;
    let mut plant = PowerCubePlant::new(&robot, c).unwrap();
    let options = RunOptions {
        adapt_to_measured_period: true,
        ..Default::default()
    };
    let r = run(&mut plant, &reference(smooth), paper_gains(), 2.0, &options).unwrap();
    let measured = r.mean_period(0).unwrap();
    assert!((measured - 0.018).abs() < 1e-4);
    // Redesigned each cycle: at the end for the period measured up to the last full cycle.
    assert!((r.gains.period - measured).abs() < 1e-5);
    assert!(r.gains.kd[0] < paper_gains().kd[0]);
}

#[test]
fn saturated_powercube_recovers_from_minus_90_deg_on_joint_2() {
    let robot = Robot::powercube6();
    let mut plant = PowerCubePlant::new(&robot, PowerCubeConfig::paper(&robot, 1)).unwrap();
    let mut offset = vec![0.0; DOF];
    offset[1] = -FRAC_PI_2;
    let options = RunOptions {
        initial_offset: offset,
        saturation: Some(Saturation::from_robot(&robot)),
        ..Default::default()
    };
    let r = run(&mut plant, &reference(smooth), paper_gains(), 8.0, &options).unwrap();
    let (ep, _) = r.max_errors_after(5.0);
    assert!(ep[1] < 0.02, "{}", ep[1]);
    let u_max = r.joints[1].u.iter().fold(0.0f64, |m, u| m.max(u.abs()));
    assert!(u_max <= robot.joints[1].limits.acceleration + 1e-12);
}

#[test]
fn rejects_bad_arguments() {
    let mut plant = ideal();
    let o = RunOptions::default();
    assert!(run(&mut plant, &reference(smooth), paper_gains(), f64::NAN, &o).is_err());
    let bad = |_t: f64| ([f64::NAN; DOF], [0.0; DOF], [0.0; DOF]);
    assert!(run(&mut plant, &reference(bad), paper_gains(), 1.0, &o).is_err());
    assert!(plant.measure(6).is_err());
}

#[test]
#[ignore = "timing: run with cargo test --release -- --ignored --nocapture"]
fn benchmark_a_10_s_run_on_the_powercube_plant() {
    let robot = Robot::powercube6();
    let config = PowerCubeConfig::paper(&robot, 1);
    let options = RunOptions {
        robot: Some(&robot),
        ..Default::default()
    };
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut plant = PowerCubePlant::new(&robot, config.clone()).unwrap();
        let t0 = std::time::Instant::now();
        let r = run(
            &mut plant,
            &reference(smooth),
            paper_gains(),
            10.0,
            &options,
        )
        .unwrap();
        best = best.min(t0.elapsed().as_secs_f64());
        assert_eq!(r.joints[0].t.len(), 610);
    }
    println!(
        "10 s PowerCube run: {:.1} ms, {:.0}x faster than real time",
        best * 1e3,
        10.0 / best
    );
    assert!(10.0 / best > 500.0);
}

/// Joint positions of a 1.5 s run on the clean arm (exact readings) with `edit` applied to the
/// configuration, one entry per reading.
fn clean_run(edit: impl Fn(&mut PowerCubeConfig)) -> Vec<Vec<f64>> {
    let robot = Robot::powercube6();
    let mut c = PowerCubeConfig::clean(&robot);
    edit(&mut c);
    let mut plant = PowerCubePlant::new(&robot, c).unwrap();
    let r = run(
        &mut plant,
        &reference(gentle),
        paper_gains(),
        3.0,
        &RunOptions::default(),
    )
    .unwrap();
    r.joints.iter().map(|s| s.q.clone()).collect()
}

fn max_gap(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(u, v)| (u - v).abs()))
        .fold(0.0, f64::max)
}

/// [`smooth`] at half the amplitude and two thirds of the speed: the ramps' brake-or-accelerate
/// choice (see the module docs of `plant::ramp`) then switches by little, so runs converge as the
/// step shrinks.
fn gentle(t: f64) -> ([f64; DOF], [f64; DOF], [f64; DOF]) {
    let (q, qd, qdd) = smooth(t / 1.5);
    (
        std::array::from_fn(|j| C[j] + 0.5 * (q[j] - C[j])),
        qd.map(|v| 0.5 * v / 1.5),
        qdd.map(|a| 0.5 * a / 2.25),
    )
}

#[test]
fn the_default_step_is_accurate_enough() {
    // Against explicit RK4 at 0.2 ms with the dynamics in every stage (within 7e-6 rad of RK4 at
    // 0.1 ms): the 1 ms implicit step with the dynamics every 2 ms stays within 5e-5 rad (a seventh
    // of the encoder step), and a finer step or refreshing every step changes little.
    use crate::plant::Integrator;
    let default = clean_run(|_| {});
    let fine = clean_run(|c| {
        c.integrator = Integrator::Rk4;
        c.step = 2e-4;
    });
    let every_step = clean_run(|c| c.dynamics_refresh = 1);
    let half = clean_run(|c| c.step = 5e-4);
    let to_fine = max_gap(&default, &fine);
    assert!(to_fine < 5e-5, "{to_fine}");
    assert!(max_gap(&half, &fine) < to_fine);
    assert!(max_gap(&default, &every_step) < 2e-6);
}

/// A plant that notes the true state of joint 2 of the PowerCube arm at each of its readings.
struct Spy {
    inner: PowerCubePlant,
    /// (time s, true velocity rad/s) per reading of joint 2.
    log: Vec<(f64, f64)>,
}

impl Plant for Spy {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn place(&mut self, q: &[f64]) -> crate::Result<()> {
        self.inner.place(q)
    }
    fn measure(&mut self, joint: usize) -> crate::Result<crate::plant::Measurement> {
        let m = self.inner.measure(joint)?;
        if joint == 1 {
            self.log.push((m.t, self.inner.state().1[1]));
        }
        Ok(m)
    }
    fn command(&mut self, joint: usize, u: f64) -> crate::Result<()> {
        self.inner.command(joint, u)
    }
}

/// Joint 2 from rest by 0.5 rad in 4 s along a quintic: its acceleration starts at zero and
/// reaches 0.04 rad/s^2 only after 0.085 s.
fn quintic(t: f64) -> ([f64; DOF], [f64; DOF], [f64; DOF]) {
    let (d, tf) = (0.5, 4.0);
    let s = (t / tf).clamp(0.0, 1.0);
    let mut out = ([0.0; DOF], [0.0; DOF], [0.0; DOF]);
    out.0[1] = -1.2 + d * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5));
    out.1[1] = d / tf * (30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4));
    out.2[1] = d / (tf * tf) * (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3));
    out
}

#[test]
fn the_smallest_acceleration_makes_a_short_stop_at_the_start() {
    // Paper V-D: "a small stop near zero velocity instances", which the smallest accepted
    // acceleration (0.04 rad/s^2) causes: the module ignores the first commands and the joint
    // waits until the error has grown the command above it.
    let robot = Robot::powercube6();
    let start = |config: PowerCubeConfig| {
        let mut spy = Spy {
            inner: PowerCubePlant::new(&robot, config).unwrap(),
            log: Vec::new(),
        };
        run(
            &mut spy,
            &reference(quintic),
            paper_gains(),
            0.35,
            &RunOptions::default(),
        )
        .unwrap();
        spy.log
    };
    let paper = start(PowerCubeConfig::paper(&robot, 1));
    let moves = paper.iter().find(|(_, v)| v.abs() > 1e-9).unwrap().0;
    assert!((0.04..0.1).contains(&moves), "{moves}");
    let at = |log: &[(f64, f64)], t: f64| log.iter().find(|(tk, _)| *tk >= t).unwrap().1;
    // Still for 50 to 70 ms while the reference already moves (0.6 mrad/s at 50 ms).
    assert!(at(&paper, 0.05).abs() < 1e-9, "{}", at(&paper, 0.05));
    assert!(quintic(0.05).1[1] > 5e-4);
    let mut no_threshold = PowerCubeConfig::paper(&robot, 1);
    no_threshold.min_acceleration = 0.0;
    assert!(at(&start(no_threshold), 0.05) > 1e-4);
}
