//! Checking trajectories: the step covers the motion between samples (a 1 mm plate crossed
//! between two coarse samples is found), and the trajectory's bounds are enforced.

#[path = "collision_common/mod.rs"]
mod common;

use cubearm::collision::{
    first_collision_along_trajectory, Body, CollisionError, CollisionModel, CollisionOptions, Obb,
};
const DOF: usize = 6;

/// A trajectory given as a function of time, in the form the check takes.
fn traj(f: impl Fn(f64) -> [f64; DOF]) -> impl FnMut(f64, &mut [f64]) {
    move |t, q| q.copy_from_slice(&f(t))
}
use nalgebra::Vector3;

/// Joint 1 turns from -1.2 to +1.2 rad in 1.2 s (2 rad/s), the arm upright (q = 0 otherwise):
/// the gripper (flange at radius 0.29 m, z = 0.987 m) sweeps across the plane y = 0.
fn sweep(t: f64) -> [f64; DOF] {
    [-1.2 + 2.0 * t, 0.0, 0.0, 0.0, 0.0, 0.0]
}

/// A 1 mm thick plate in the plane y = 0, high enough that only the gripper reaches it.
fn plate() -> Obb {
    Obb::axis_aligned(
        Vector3::new(0.35, 0.0, 1.15),
        Vector3::new(0.15, 0.0005, 0.15),
    )
}

#[test]
fn a_thin_plate_between_two_coarse_samples_is_found() {
    let model = CollisionModel::new(&common::robot(), CollisionOptions::default()).unwrap();
    let mut data = model.data();
    let env = [plate()];
    let margin = 0.005;
    // samples every 0.25 s (0.5 rad, 145 mm at the flange) step over the plate
    for k in 0..=4 {
        let t = 0.25 * k as f64;
        assert!(
            !model.check(&mut data, &sweep(t), &env, margin),
            "coarse sample t = {t}"
        );
    }
    let v = [2.0, 1.0, 1.0, 1.0, 1.0, 1.0];
    let hit =
        first_collision_along_trajectory(&model, &mut data, traj(sweep), 1.2, &v, &env, margin)
            .unwrap()
            .expect("the plate is found");
    assert_eq!(hit.contact.b.body, Body::Environment);
    assert_eq!(hit.contact.a.body, Body::Link(6));
    // the true first contact (margin 0) comes after the hit, and not much after: scanned in
    // 0.1 ms steps (0.07 mm of gripper motion, far below the plate's 1 mm), then in 1 us steps
    let first = |from: f64, to: f64, dt: f64, data: &mut _| {
        (0..=((to - from) / dt).ceil() as usize)
            .map(|i| from + i as f64 * dt)
            .find(|&t| model.check(data, &sweep(t), &env, 0.0))
    };
    let coarse = first(0.0, 1.2, 1e-4, &mut data).expect("the gripper crosses the plate");
    let t_contact = first(coarse - 1e-4, coarse, 1e-6, &mut data).unwrap();
    let step = model.trajectory_step(&v, margin).unwrap();
    assert!(
        hit.t <= t_contact + 1e-6,
        "hit {} after contact {t_contact}",
        hit.t
    );
    // the gripper's corners move at most ~0.7 m/s: reported at most sqrt(3) * 5 mm early
    assert!(
        hit.t >= t_contact - 0.02,
        "hit {} long before contact {t_contact}",
        hit.t
    );
    assert!(step < 0.01, "step {step} s");
    println!(
        "step {:.3} ms, hit at {:.4} s, contact at {:.4} s: {}",
        step * 1e3,
        hit.t,
        t_contact,
        hit.contact
    );
}

/// The forearm folding into the base along a trajectory: joint 3 from 0 to -225 deg in 2 s with
/// the shoulder at 40 deg.
#[test]
fn a_self_collision_along_a_trajectory() {
    let model = CollisionModel::new(&common::robot(), CollisionOptions::default()).unwrap();
    let mut data = model.data();
    let fold = |t: f64| {
        [
            0.0,
            40f64.to_radians(),
            -225f64.to_radians() * t / 2.0,
            0.0,
            0.0,
            0.0,
        ]
    };
    let v = [1.0, 1.0, 2.0, 1.0, 1.0, 1.0];
    let hit = first_collision_along_trajectory(&model, &mut data, traj(fold), 2.0, &v, &[], 0.005)
        .unwrap()
        .expect("folds into the base");
    assert_eq!(hit.contact.a.body, Body::Base);
    assert!(hit.t < 2.0 && hit.t > 1.0, "{}", hit.t);
    assert_eq!(hit.q[..], fold(hit.t));
    // nothing earlier at margin 0, checked densely
    for i in 0..(hit.t * 1e4) as usize {
        assert!(!model.check(&mut data, &fold(i as f64 * 1e-4), &[], 0.0));
    }
    // the free part alone is free
    let free = first_collision_along_trajectory(&model, &mut data, traj(fold), 1.0, &v, &[], 0.005)
        .unwrap();
    assert!(free.is_none());
}

#[test]
fn bad_inputs_are_errors() {
    let model = CollisionModel::new(&common::robot(), CollisionOptions::default()).unwrap();
    let mut data = model.data();
    let v = [2.0, 1.0, 1.0, 1.0, 1.0, 1.0];
    let run =
        |data: &mut _,
         f: &dyn Fn(f64) -> [f64; DOF],
         t: f64,
         v: &[f64; DOF],
         env: &[Obb],
         m: f64| { first_collision_along_trajectory(&model, data, traj(f), t, v, env, m) };
    // the trajectory moves joint 1 at 2 rad/s, above a 1 rad/s bound
    let err = run(&mut data, &sweep, 1.2, &[1.0; DOF], &[], 0.005).unwrap_err();
    assert!(
        matches!(err, CollisionError::VelocityBoundExceeded { joint: 1, .. }),
        "{err}"
    );
    let nan = |_t: f64| [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
    assert!(matches!(
        run(&mut data, &nan, 1.0, &v, &[], 0.005),
        Err(CollisionError::NonFiniteTrajectory { joint: 2, .. })
    ));
    assert!(matches!(
        run(&mut data, &sweep, 1.0, &v, &[], 0.0),
        Err(CollisionError::InvalidMargin(_))
    ));
    assert!(matches!(
        run(&mut data, &sweep, -1.0, &v, &[], 0.01),
        Err(CollisionError::InvalidDuration(_))
    ));
    let mut bad_v = v;
    bad_v[3] = 0.0;
    assert!(matches!(
        run(&mut data, &sweep, 1.0, &bad_v, &[], 0.01),
        Err(CollisionError::InvalidVelocityBound { joint: 4, .. })
    ));
    let bad_box = plate().grown(-0.001);
    assert!(matches!(
        run(&mut data, &sweep, 1.0, &v, &[plate(), bad_box], 0.01),
        Err(CollisionError::InvalidBox { index: 1, .. })
    ));
    assert!(matches!(
        run(&mut data, &sweep, 1e9, &v, &[], 1e-6),
        Err(CollisionError::TooManySamples { .. })
    ));
    // duration 0: the one configuration
    let still = |_t: f64| [0.0; DOF];
    assert_eq!(run(&mut data, &still, 0.0, &v, &[], 0.01), Ok(None));
}

#[test]
fn the_step_follows_the_margin_and_the_padding() {
    let model = CollisionModel::new(&common::robot(), CollisionOptions::default()).unwrap();
    let v = [1.0; DOF];
    let s = model.max_point_speed(&v);
    let step = model.trajectory_step(&v, 0.01).unwrap();
    assert!((step - 0.005 / s).abs() < 1e-15, "{step} vs {}", 0.005 / s);
    // a large margin: the padding (0.05 rad, half of it per step at 1 rad/s) limits the step
    let big = model.trajectory_step(&v, 10.0).unwrap();
    assert!((big - 0.025).abs() < 1e-15, "{big}");
}
