//! `Model::from_urdf` and the URDF export: import(export(m)) == m for the built-in arms and the
//! test arms (every field, boxes included, to 1e-12); the robot file written for an imported
//! arm reads back to the same model; defaults and base boxes of an imported arm.

mod urdf_common;

use cubearm::model::{builtin_names, Inertial, Model, Obb};
use cubearm::urdf::import::{import_urdf_file, UrdfOptions};
use cubearm::urdf::robot_file::imported_robot_file;
use cubearm::urdf::to_model::{ACCELERATION_PER_VELOCITY, JERK_PER_ACCELERATION};
use cubearm::urdf::to_urdf;
use cubearm::{Frame, Robot};
use std::path::{Path, PathBuf};
use urdf_common::example_robot_data;

const TOL: f64 = 1e-12;

fn test_arms() -> Vec<(String, Model)> {
    let mut out: Vec<(String, Model)> = builtin_names()
        .iter()
        .map(|n| (n.to_string(), Model::builtin(n).unwrap()))
        .collect();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/robots");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    for f in files {
        let m = Model::from_file(&f).unwrap();
        // the test arms have no boxes: a copy with an oriented box on every link and the base
        let mut boxed = m.clone();
        let obb = |k: f64| Obb {
            center: nalgebra::Vector3::new(0.01 * k, -0.02, 0.03 + 0.001 * k),
            rotation: cubearm::model::rpy_to_matrix(0.3 * k, -0.2, 1.1 + 0.1 * k),
            size: nalgebra::Vector3::new(0.05, 0.07 + 0.01 * k, 0.11),
        };
        boxed.base_boxes = vec![obb(0.0), obb(0.5)];
        for (k, j) in boxed.joints.iter_mut().enumerate() {
            j.boxes = vec![obb(k as f64 + 1.0)];
        }
        out.push((f.display().to_string(), m));
        out.push((format!("{} with boxes", f.display()), boxed));
    }
    assert!(out.len() >= 14, "{} arms", out.len());
    out
}

/// The largest difference between two numbers, or infinity when they differ in kind (one is
/// infinite) or a structural field differs.
fn d(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs()
    }
}

fn frame_diff(a: &Frame, b: &Frame) -> f64 {
    (a.r - b.r).amax().max((a.p - b.p).amax())
}

fn inertial_diff(a: &Inertial, b: &Inertial) -> f64 {
    d(a.mass, b.mass)
        .max((a.com - b.com).amax())
        .max((a.inertia - b.inertia).amax())
}

fn boxes_diff(a: &[Obb], b: &[Obb]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            (x.center - y.center)
                .amax()
                .max((x.rotation - y.rotation).amax())
                .max((x.size - y.size).amax())
        })
        .fold(0.0, f64::max)
}

/// Every field of two models: the largest numeric difference; structural differences (names,
/// kinds, counts, motor modules, continuity) panic with the field.
fn model_diff(a: &Model, b: &Model, what: &str) -> f64 {
    assert_eq!(a.name, b.name, "{what}: name");
    assert_eq!(a.description, b.description, "{what}: description");
    assert_eq!(a.dof(), b.dof(), "{what}: dof");
    assert_eq!(a.payload.is_some(), b.payload.is_some(), "{what}: payload");
    let mut w = (a.gravity - b.gravity)
        .amax()
        .max(frame_diff(&a.base, &b.base))
        .max(frame_diff(&a.tool, &b.tool))
        .max(boxes_diff(&a.base_boxes, &b.base_boxes));
    if let (Some(p), Some(q)) = (&a.payload, &b.payload) {
        w = w.max(inertial_diff(p, q));
    }
    for (i, (x, y)) in a.joints.iter().zip(&b.joints).enumerate() {
        let at = format!("{what}: joint {}", i + 1);
        assert_eq!(x.name, y.name, "{at} name");
        assert_eq!(x.kind, y.kind, "{at} kind");
        assert_eq!(x.motor, y.motor, "{at} motor");
        let (l, m) = (&x.limits, &y.limits);
        assert_eq!(l.is_continuous(), m.is_continuous(), "{at} continuous");
        if !l.is_continuous() {
            w = w.max(d(l.q_min, m.q_min)).max(d(l.q_max, m.q_max));
        }
        let r = (&x.mdh, &y.mdh);
        w = w
            .max(d(r.0.alpha, r.1.alpha))
            .max(d(r.0.a, r.1.a))
            .max(d(r.0.d, r.1.d))
            .max(d(r.0.theta_offset, r.1.theta_offset))
            .max(d(r.0.sin_alpha, r.1.sin_alpha))
            .max(d(r.0.cos_alpha, r.1.cos_alpha))
            .max(d(l.velocity, m.velocity))
            .max(d(l.acceleration, m.acceleration))
            .max(d(l.jerk, m.jerk))
            .max(d(l.effort, m.effort))
            .max(d(x.friction.viscous, y.friction.viscous))
            .max(d(x.friction.coulomb, y.friction.coulomb))
            .max(inertial_diff(&x.link, &y.link))
            .max(boxes_diff(&x.boxes, &y.boxes));
    }
    w
}

fn reimport(m: &Model, what: &str) -> Model {
    let text = to_urdf(m);
    Model::from_urdf_str(&text, &format!("{what}.urdf"), &UrdfOptions::default())
        .unwrap_or_else(|e| panic!("{what}: {e}\n{text}"))
}

#[test]
fn import_of_export_is_the_model() {
    for (name, m) in test_arms() {
        let back = reimport(&m, &name);
        let w = model_diff(&m, &back, &name);
        assert!(w <= TOL, "{name}: import(export(m)) differs by {w:e}");
        println!("{name}: {} joints, {} boxes, worst {w:.1e}", m.dof(), {
            m.base_boxes.len() + m.joints.iter().map(|j| j.boxes.len()).sum::<usize>()
        });
    }
}

#[test]
fn export_writes_every_box_as_collision_and_visual() {
    let m = Model::builtin("powercube6").unwrap();
    let n = m.base_boxes.len() + m.joints.iter().map(|j| j.boxes.len()).sum::<usize>();
    assert!(n >= 20, "powercube6 has {n} boxes");
    let text = to_urdf(&m);
    assert_eq!(text.matches("<collision>").count(), n);
    assert_eq!(text.matches("<visual>").count(), n);
    assert_eq!(text.matches("<box size=").count(), 2 * n);
}

#[test]
fn a_payload_comes_back_merged_into_the_last_link() {
    let m = Model::builtin("powercube6").unwrap();
    let p = Inertial {
        mass: 1.5,
        com: nalgebra::Vector3::new(0.01, -0.02, 0.05),
        inertia: nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(2e-3, 3e-3, 4e-3)),
    };
    let with = m.with_payload(p).unwrap();
    let back = Model::from_urdf_str(
        &to_urdf(&with),
        "payload.urdf",
        &UrdfOptions {
            tip_link: Some("tool".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let mut expected = with.clone();
    let n = expected.dof() - 1;
    expected.joints[n].link = with.last_body();
    expected.payload = None;
    let w = model_diff(&expected, &back, "payload");
    assert!(w <= TOL, "{w:e}");
}

fn erd(rel: &str) -> PathBuf {
    example_robot_data().join(rel)
}

#[test]
fn the_robot_file_of_an_imported_arm_reads_back_to_its_model() {
    for (rel, tip) in [
        ("ur_description/urdf/ur5_robot.urdf", "tool0"),
        ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
        ("xarm_description/urdf/xarm7.urdf", "link_eef"),
        (
            "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
            "link2",
        ),
    ] {
        let opts = UrdfOptions {
            tip_link: Some(tip.into()),
            ..Default::default()
        };
        let arm = import_urdf_file(&erd(rel), &opts).unwrap();
        let (model, text) = imported_robot_file(&arm).unwrap();
        let back = Model::from_toml(&text, rel).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let w = model_diff(&model, &back, rel);
        assert!(w <= TOL, "{rel}: robot file differs by {w:e}");
        assert!(text.contains(&format!("Source URDF: {}", erd(rel).display())));
        assert!(text.contains("# DEFAULT: "), "{rel}: no limit marked");
        assert!(text.contains("# [joint.motor]"), "{rel}: motor keys");
        // the same model as Model::from_urdf
        let direct = Model::from_urdf(&erd(rel), &opts).unwrap();
        assert_eq!(model_diff(&model, &direct, rel), 0.0);
    }
}

#[test]
fn imported_limits_motor_and_base_boxes() {
    let path = erd("panda_description/urdf/panda.urdf");
    let opts = UrdfOptions {
        tip_link: Some("panda_hand_tcp".into()),
        ..Default::default()
    };
    let arm = import_urdf_file(&path, &opts).unwrap();
    let r = Robot::from_urdf(&path, &opts).unwrap();
    assert_eq!(r.dof(), 7);
    assert!(!r.has_motor_model());
    let e = r.motor(2).unwrap_err().to_string();
    assert!(e.contains("joint 3 (panda_joint3) motor"), "{e}");
    for (j, ij) in r.joints.iter().zip(&arm.joints) {
        // velocity and effort from the URDF, acceleration and jerk by the documented rule
        assert_eq!(Some(j.limits.velocity), ij.max_velocity);
        assert_eq!(Some(j.limits.effort), ij.max_effort);
        assert_eq!(
            j.limits.acceleration,
            ACCELERATION_PER_VELOCITY * j.limits.velocity
        );
        assert_eq!(j.limits.jerk, JERK_PER_ACCELERATION * j.limits.acceleration);
        assert_eq!(
            [j.limits.q_min, j.limits.q_max],
            ij.position_limits.unwrap()
        );
    }
    // base boxes: the import gives them in the world, the model in MDH frame 0
    assert!(!arm.base_boxes.is_empty());
    for (w, b) in arm.base_boxes.iter().zip(&r.base_boxes) {
        let c = r.base.apply(&b.center);
        let rot = r.base.r * b.rotation;
        assert!((c - w.center).amax() < TOL && (rot - w.rotation).amax() < TOL);
        assert_eq!(b.size, w.size);
    }
}

#[test]
fn a_continuous_joint_has_no_position_limits() {
    let path = erd("double_pendulum_description/urdf/double_pendulum_continuous.urdf");
    let m = Model::from_urdf(&path, &UrdfOptions::default()).unwrap();
    assert!(m.joints.iter().all(|j| j.limits.is_continuous()));
}

#[test]
fn a_missing_file_names_it() {
    let e = Model::from_urdf(Path::new("/no/such/arm.urdf"), &UrdfOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("/no/such/arm.urdf: (file):"), "{e}");
}

/// Every arm the import test reads (example-robot-data) also becomes a valid model and robot,
/// and its robot file reads back to it.
#[test]
fn every_example_robot_data_arm_is_a_model() {
    let cases: &[(&str, Option<&str>, &str, usize)] = &[
        ("ur_description/urdf/ur3_robot.urdf", None, "tool0", 6),
        ("ur_description/urdf/ur3_gripper.urdf", None, "tool0", 6),
        ("ur_description/urdf/ur5_gripper.urdf", None, "tool0", 6),
        ("ur_description/urdf/ur10_robot.urdf", None, "tool0", 6),
        (
            "panda_description/urdf/panda_collision.urdf",
            None,
            "panda_hand_tcp",
            7,
        ),
        (
            "kinova_description/robots/kinova.urdf",
            None,
            "j2s6s200_end_effector",
            6,
        ),
        ("z1_description/urdf/z1.urdf", None, "gripperMover", 7),
        ("so_arm_description/urdf/so100.urdf", None, "jaw", 6),
        (
            "so_arm_description/urdf/so101.urdf",
            None,
            "gripper_frame_link",
            5,
        ),
        (
            "talos_data/robots/talos_left_arm.urdf",
            None,
            "gripper_left_base_link",
            6,
        ),
        (
            "double_pendulum_description/urdf/double_pendulum_simple.urdf",
            None,
            "link3",
            2,
        ),
        (
            "finger_edu_description/robots/finger_edu.urdf",
            None,
            "finger_tip_link",
            3,
        ),
        ("asr_twodof_description/urdf/TwoDofs.urdf", None, "Tip", 2),
        (
            "b1_description/urdf/b1-z1.urdf",
            Some("link00"),
            "gripperMover",
            7,
        ),
        (
            "baxter_description/urdf/baxter.urdf",
            Some("left_arm_mount"),
            "left_gripper_base_link",
            7,
        ),
        (
            "tiago_description/robots/tiago.urdf",
            Some("torso_lift_link"),
            "arm_tool_link",
            7,
        ),
    ];
    for &(rel, base, tip, dof) in cases {
        let opts = UrdfOptions {
            base_link: base.map(str::to_string),
            tip_link: Some(tip.into()),
            ..Default::default()
        };
        let arm = import_urdf_file(&erd(rel), &opts).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let (model, text) = imported_robot_file(&arm).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert_eq!(model.dof(), dof, "{rel}");
        let back = Model::from_toml(&text, rel).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let w = model_diff(&model, &back, rel);
        assert!(w <= TOL, "{rel}: robot file differs by {w:e}");
        Robot::new(model).unwrap_or_else(|e| panic!("{rel}: {e}"));
    }
}
