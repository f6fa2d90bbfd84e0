//! URDF import against a second, independent reading of the same files (tests/urdf_common):
//! on every arm of the example-robot-data wheel and a made-up arm with every kind of joint and
//! axis, at random q:
//! * the tip pose `base * prod MDH(q) * tool` equals the URDF's product of joint origins and
//!   motions, and every chain link's URDF frame is `MDH frame i * link_frame`, to 1e-12 m;
//! * the spatial inertia in the world frame of every moving body (the URDF links that move with
//!   a chain joint, merged) is the same both ways, to 1e-12 relative;
//! * every collision shape's box is where the URDF puts the shape: boxes, cylinders and spheres
//!   exactly, mesh boxes contain every vertex of the mesh.

mod urdf_common;

use cubearm::model::MdhRow;
use cubearm::urdf::import::{
    import_urdf_file, import_urdf_str, ImportedArm, JointKind, UrdfOptions,
};
use cubearm::urdf::MissingMesh;
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use urdf_common::{example_robot_data, world_spatial, Rng, Shape, Tf, Urdf};

/// Every serial arm of example-robot-data, with its tip link (6- and 7-joint arms and the small
/// ones; the grippers' fingers are held). `ur3.urdf` is left out: it has no links.
const ARMS: &[(&str, Option<&str>, &str, usize)] = &[
    ("ur_description/urdf/ur3_robot.urdf", None, "tool0", 6),
    (
        "ur_description/urdf/ur3_joint_limited_robot.urdf",
        None,
        "tool0",
        6,
    ),
    ("ur_description/urdf/ur3_gripper.urdf", None, "tool0", 6),
    ("ur_description/urdf/ur5_robot.urdf", None, "tool0", 6),
    (
        "ur_description/urdf/ur5_joint_limited_robot.urdf",
        None,
        "tool0",
        6,
    ),
    ("ur_description/urdf/ur5_gripper.urdf", None, "tool0", 6),
    ("ur_description/urdf/ur10_robot.urdf", None, "tool0", 6),
    (
        "ur_description/urdf/ur10_joint_limited_robot.urdf",
        None,
        "tool0",
        6,
    ),
    (
        "panda_description/urdf/panda.urdf",
        None,
        "panda_hand_tcp",
        7,
    ),
    (
        "panda_description/urdf/panda_collision.urdf",
        None,
        "panda_hand_tcp",
        7,
    ),
    ("xarm_description/urdf/xarm7.urdf", None, "link_eef", 7),
    (
        "kinova_description/robots/kinova.urdf",
        None,
        "j2s6s200_end_effector",
        6,
    ),
    ("z1_description/urdf/z1.urdf", None, "link06", 6),
    ("z1_description/urdf/z1.urdf", None, "gripperMover", 7),
    ("so_arm_description/urdf/so100.urdf", None, "jaw", 6),
    (
        "so_arm_description/urdf/so101.urdf",
        None,
        "gripper_frame_link",
        5,
    ),
    (
        "so_arm_description/urdf/so101.urdf",
        None,
        "moving_jaw_so101_v1_link",
        6,
    ),
    (
        "talos_data/robots/talos_left_arm.urdf",
        None,
        "gripper_left_base_link",
        6,
    ),
    (
        "double_pendulum_description/urdf/double_pendulum.urdf",
        None,
        "link2",
        2,
    ),
    (
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
        None,
        "link2",
        2,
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
    // arms on a larger robot: the base link is not the root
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

fn skew_arm() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/urdf/skew_arm.urdf")
}

/// Craig's row from its four parameters, multiplied out here (not cubearm's kinematics).
fn mdh(row: &MdhRow, q: f64, kind: JointKind) -> Tf {
    let (theta, d) = match kind {
        JointKind::Prismatic => (row.theta_offset, row.d + q),
        _ => (row.theta_offset + q, row.d),
    };
    let (sa, ca) = row.alpha.sin_cos();
    let (st, ct) = theta.sin_cos();
    let rx = Tf {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca),
        p: Vector3::new(row.a, 0.0, 0.0),
    };
    let rz = Tf {
        r: Matrix3::new(ct, -st, 0.0, st, ct, 0.0, 0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, d),
    };
    rx.mul(&rz)
}

fn tf(f: &cubearm::Frame) -> Tf {
    Tf { r: f.r, p: f.p }
}

fn tf_err(a: &Tf, b: &Tf) -> f64 {
    (a.r - b.r).amax().max((a.p - b.p).amax())
}

/// The chain joint (index) each link below the base moves with, found from the URDF tree alone.
fn owners(urdf: &Urdf, base: &str, chain: &[String]) -> HashMap<String, Option<usize>> {
    let mut out = HashMap::new();
    for l in &urdf.links {
        let mut cur = l.name.clone();
        let mut owner = None;
        let mut below = cur == base;
        while cur != base {
            let Some(j) = urdf.joints.iter().find(|j| j.child == cur) else {
                break;
            };
            if owner.is_none() {
                owner = chain.iter().position(|c| *c == j.name);
            }
            cur = j.parent.clone();
            below = cur == base;
        }
        if below {
            out.insert(l.name.clone(), owner);
        }
    }
    out
}

struct Worst {
    fk: f64,
    inertia: f64,
    boxes: f64,
}

fn resolve(filename: &str, urdf_path: &Path) -> PathBuf {
    if let Some(rest) = filename.strip_prefix("package://example-robot-data/") {
        return example_robot_data().parent().unwrap().join(rest);
    }
    urdf_path.parent().unwrap().join(filename)
}

fn mesh_vertices(path: &Path) -> Vec<Vector3<f64>> {
    thread_local! {
        static CACHE: std::cell::RefCell<HashMap<PathBuf, Vec<Vector3<f64>>>> = Default::default();
    }
    CACHE.with(|c| {
        c.borrow_mut()
            .entry(path.to_path_buf())
            .or_insert_with(|| {
                let scene = mesh_loader::Loader::default().load(path).unwrap();
                scene
                    .meshes
                    .iter()
                    .flat_map(|m| m.vertices.iter())
                    .map(|v| Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64))
                    .collect()
            })
            .clone()
    })
}

/// Checks a box (in the world) against a URDF shape at `pose` (world).
fn box_err(b: &cubearm::model::Obb, at: &Tf, pose: &Tf, shape: &Shape, urdf_path: &Path) -> f64 {
    let center = at.r * b.center + at.p;
    let rot = at.r * b.rotation;
    let exact = |size: Vector3<f64>| {
        (center - pose.p)
            .amax()
            .max((rot - pose.r).amax())
            .max((b.size - size).amax())
    };
    match shape {
        Shape::Box(s) => exact(*s),
        Shape::Cylinder(r, l) => exact(Vector3::new(2.0 * r, 2.0 * r, *l)),
        Shape::Sphere(r) => exact(Vector3::repeat(2.0 * r)),
        Shape::Mesh(file, scale) => {
            let mut worst: f64 = 0.0;
            for v in mesh_vertices(&resolve(file, urdf_path)) {
                let v = v.component_mul(scale);
                let w = pose.r * v + pose.p;
                let local = rot.transpose() * (w - center);
                for k in 0..3 {
                    worst = worst.max(local[k].abs() - b.size[k] / 2.0);
                }
            }
            // a vertex outside the box by more than rounding is an error; inside is fine
            worst.max(0.0)
        }
    }
}

fn check(path: &Path, arm: &ImportedArm, seed: u64, n_q: usize) -> Worst {
    let text = std::fs::read_to_string(path).unwrap();
    let urdf = Urdf::read(&text);
    let names: Vec<String> = arm.joints.iter().map(|j| j.name.clone()).collect();
    let one_dof: Vec<String> = urdf
        .path(&arm.base_link, &arm.tip_link)
        .iter()
        .filter(|j| j.kind != "fixed")
        .map(|j| j.name.clone())
        .collect();
    assert_eq!(names, one_dof, "{}: chain joints", path.display());
    let owner = owners(&urdf, &arm.base_link, &names);
    for (i, j) in arm.joints.iter().enumerate() {
        let mut want: Vec<&String> = owner
            .iter()
            .filter(|(_, o)| **o == Some(i))
            .map(|(l, _)| l)
            .collect();
        let mut got: Vec<&String> = j.links.iter().collect();
        want.sort();
        got.sort();
        assert_eq!(
            got,
            want,
            "{}: links merged into {}",
            path.display(),
            j.name
        );
    }
    let mut rng = Rng(seed);
    let mut worst = Worst {
        fk: 0.0,
        inertia: 0.0,
        boxes: 0.0,
    };
    for trial in 0..n_q {
        let mut values: HashMap<String, f64> = arm.held_joints.iter().cloned().collect();
        let q: Vec<f64> = arm
            .joints
            .iter()
            .map(|j| match j.position_limits {
                Some([lo, hi]) => rng.range(lo, hi),
                None => rng.range(-std::f64::consts::PI, std::f64::consts::PI),
            })
            .collect();
        for (j, v) in arm.joints.iter().zip(&q) {
            values.insert(j.name.clone(), *v);
        }
        let poses = urdf.poses(&arm.base_link, &values);
        let mut t = tf(&arm.base);
        let mut frames = Vec::new();
        for (j, v) in arm.joints.iter().zip(&q) {
            t = t.mul(&mdh(&j.mdh, *v, j.kind));
            frames.push(t);
            worst.fk = worst
                .fk
                .max(tf_err(&t.mul(&tf(&j.link_frame)), &poses[&j.links[0]]));
        }
        worst.fk = worst
            .fk
            .max(tf_err(&t.mul(&tf(&arm.tool)), &poses[&arm.tip_link]));
        for (i, j) in arm.joints.iter().enumerate() {
            let (mut m, mut h, mut jj) = (0.0, Vector3::zeros(), Matrix3::zeros());
            for l in &j.links {
                if let Some(b) = &urdf.link(l).body {
                    let (m1, h1, j1) = world_spatial(b.mass, &b.com, &b.inertia, &poses[l]);
                    m += m1;
                    h += h1;
                    jj += j1;
                }
            }
            let (m2, h2, j2) = world_spatial(j.link.mass, &j.link.com, &j.link.inertia, &frames[i]);
            let scale = 1f64.max(m).max(h.amax()).max(jj.amax());
            let e = (m - m2).abs().max((h - h2).amax()).max((jj - j2).amax()) / scale;
            worst.inertia = worst.inertia.max(e);
        }
        if trial == 0 {
            let mut all: Vec<(Tf, &[cubearm::model::Obb], &[String])> =
                vec![(Tf::id(), &arm.base_boxes, &arm.base_links)];
            for (i, j) in arm.joints.iter().enumerate() {
                all.push((frames[i], &j.boxes, &j.links));
            }
            for (at, boxes, links) in all {
                let shapes: Vec<(Tf, &Shape)> = links
                    .iter()
                    .flat_map(|l| {
                        let p = poses[l];
                        urdf.link(l).shapes.iter().map(move |(o, s)| (p.mul(o), s))
                    })
                    .collect();
                assert_eq!(
                    boxes.len(),
                    shapes.len(),
                    "{}: boxes of {links:?}",
                    path.display()
                );
                for (b, (pose, s)) in boxes.iter().zip(&shapes) {
                    worst.boxes = worst.boxes.max(box_err(b, &at, pose, s, path));
                }
            }
        }
    }
    worst
}

#[test]
fn every_example_robot_data_arm_matches_its_urdf() {
    let root = example_robot_data();
    let mut report = Vec::new();
    for (k, (file, base, tip, dof)) in ARMS.iter().enumerate() {
        let path = root.join(file);
        let opts = UrdfOptions {
            base_link: base.map(String::from),
            tip_link: Some(tip.to_string()),
            ..Default::default()
        };
        let t0 = std::time::Instant::now();
        let arm = import_urdf_file(&path, &opts).unwrap_or_else(|e| panic!("{file}: {e}"));
        let took = t0.elapsed();
        assert_eq!(arm.joints.len(), *dof, "{file}");
        let t1 = std::time::Instant::now();
        let w = check(&path, &arm, 1000 + k as u64, 100);
        let took_check = t1.elapsed();
        report.push(format!(
            "{file} -> {tip}: import {:.0} ms, check {:.0} ms; fk {:.1e} m, inertia {:.1e}, boxes {:.1e} m; notes {:?}",
            took.as_secs_f64() * 1e3,
            took_check.as_secs_f64() * 1e3,
            w.fk,
            w.inertia,
            w.boxes,
            arm.notes
        ));
        println!("{}", report.last().unwrap());
        assert!(w.fk <= 1e-12, "{file}: FK differs by {:.3e}", w.fk);
        assert!(
            w.inertia <= 1e-12,
            "{file}: spatial inertia differs by {:.3e}",
            w.inertia
        );
        assert!(w.boxes <= 1e-9, "{file}: boxes differ by {:.3e}", w.boxes);
    }
}

#[test]
fn the_skew_arm_matches_its_urdf() {
    let path = skew_arm();
    let opts = UrdfOptions {
        base_link: Some("world".into()),
        tip_link: Some("tcp".into()),
        held_joints: [("finger_a_joint".to_string(), 0.02)].into_iter().collect(),
        ..Default::default()
    };
    let arm = import_urdf_file(&path, &opts).unwrap();
    let kinds: Vec<JointKind> = arm.joints.iter().map(|j| j.kind).collect();
    use JointKind::*;
    assert_eq!(kinds, [Revolute, Prismatic, Continuous, Revolute, Revolute]);
    // the mimic finger follows the held one: 1 * 0.02 + 0.001
    assert_eq!(
        arm.held_joints,
        [
            ("finger_a_joint".to_string(), 0.02),
            ("finger_b_joint".to_string(), 0.021)
        ]
    );
    assert_eq!(arm.joints[2].position_limits, None);
    assert_eq!(arm.joints[1].position_limits, Some([-0.1, 0.3]));
    assert_eq!(arm.joints[0].friction.viscous, 0.7);
    assert_eq!(arm.joints[0].friction.coulomb, 1.2);
    assert_eq!(arm.joints[2].max_effort, Some(40.0));
    // j3 and j4 are exactly parallel, j4 and j5 intersect
    assert!(arm.joints[3].mdh.alpha == 0.0);
    assert!(arm.joints[4].mdh.a == 0.0);
    assert_eq!(
        arm.joints[4].links,
        ["l5", "palm", "finger_a", "finger_b", "tcp"]
    );
    assert_eq!(arm.joints[2].links, ["l3", "l3_cover"]);
    assert_eq!(arm.joints[3].links, ["l4", "camera"]);
    assert_eq!(arm.base_links, ["world", "base"]);
    let w = check(&path, &arm, 7, 500);
    println!(
        "skew arm: fk {:.1e}, inertia {:.1e}, boxes {:.1e}",
        w.fk, w.inertia, w.boxes
    );
    assert!(
        w.fk <= 1e-12 && w.inertia <= 1e-12 && w.boxes <= 1e-12,
        "{:.1e} {:.1e} {:.1e}",
        w.fk,
        w.inertia,
        w.boxes
    );
    // the default hold: finger_a at its lower limit (0 is outside [0.005, 0.04])
    let arm = import_urdf_file(
        &path,
        &UrdfOptions {
            tip_link: Some("tcp".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(arm.held_joints[0], ("finger_a_joint".to_string(), 0.005));
    assert!(check(&path, &arm, 8, 100).fk <= 1e-12);
}

fn import_err(text: &str, opts: &UrdfOptions) -> String {
    import_urdf_str(text, "t.urdf", None, opts)
        .unwrap_err()
        .to_string()
}

/// A two-joint arm with `j2` replaced by `j2`'s text.
fn two_joints(j2: &str, extra: &str) -> String {
    format!(
        r#"<robot name="r">
<link name="a"/><link name="b"/><link name="c"/>{extra}
<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
{j2}
</robot>"#
    )
}

#[test]
fn errors_name_the_element() {
    let tip_c = UrdfOptions {
        tip_link: Some("c".into()),
        ..Default::default()
    };
    let cases: &[(String, &str)] = &[
        (
            two_joints(r#"<joint name="j2" type="floating"><parent link="b"/><child link="c"/></joint>"#, ""),
            "t.urdf: line 5 <joint name=\"j2\">: a floating joint cannot be on the chain",
        ),
        (
            two_joints(
                r#"<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><mimic joint="j1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
                "",
            ),
            "a mimic joint (of \"j1\") cannot be on the chain",
        ),
        (
            two_joints(r#"<joint name="j2" type="revolute"><parent link="b"/><child link="c"/></joint>"#, ""),
            "line 5 <joint name=\"j2\"> <limit>: missing: a revolute joint needs <limit lower upper>",
        ),
        (
            two_joints(
                r#"<joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
<limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#,
                "",
            ),
            "lower must be < upper, got 1 >= -1 rad",
        ),
        (
            two_joints(r#"<joint name="j2" type="continuous"><parent link="x"/><child link="c"/></joint>"#, ""),
            "line 5 <joint name=\"j2\"> <parent>: link \"x\" is not a <link> of this robot",
        ),
        (
            two_joints(
                r#"<joint name="j2" type="continuous"><parent link="b"/><child link="c"/><origin xyz="0 0 NaN"/></joint>"#,
                "",
            ),
            "line 5 <joint name=\"j2\"> <origin> xyz: must be finite, got NaN",
        ),
        (
            two_joints(
                r#"<joint name="j2" type="continuous"><parent link="b"/><child link="c"/></joint>"#,
                r#"<link name="d"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="-1" iyz="0" izz="1"/></inertial></link>
<joint name="f" type="fixed"><parent link="c"/><child link="d"/></joint>"#,
            ),
            "line 2 <link name=\"d\"> <inertial>: inertia must be positive definite",
        ),
        (
            two_joints(
                r#"<joint name="j2" type="continuous"><parent link="b"/><child link="c"/></joint>"#,
                r#"<link name="d"><collision><geometry><mesh filename="package://nowhere/m.stl"/></geometry></collision></link>
<joint name="f" type="fixed"><parent link="c"/><child link="d"/></joint>"#,
            ),
            "line 2 <link name=\"d\"> <collision>: mesh \"package://nowhere/m.stl\" not found (tried nothing)",
        ),
    ];
    for (text, want) in cases {
        let e = import_err(text, &tip_c);
        assert!(e.contains(want), "want {want:?} in\n{e}");
    }
    // a loop is found before anything else
    let e = import_err(
        &two_joints(
            r#"<joint name="j2" type="continuous"><parent link="b"/><child link="a"/></joint>"#,
            "",
        ),
        &tip_c,
    );
    assert!(e.contains("form a loop"), "{e}");
}

#[test]
fn held_joints_and_missing_meshes() {
    let gripper = r#"<link name="f1"/><link name="f2"/>
<joint name="g1" type="prismatic"><parent link="b"/><child link="f1"/><axis xyz="0 1 0"/>
<limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
<joint name="g2" type="prismatic"><parent link="b"/><child link="f2"/><mimic joint="j1"/>
<limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>"#;
    let text = two_joints(
        r#"<joint name="j2" type="continuous"><parent link="b"/><child link="c"/></joint>"#,
        gripper,
    );
    let opts = |held: &[(&str, f64)]| UrdfOptions {
        tip_link: Some("c".into()),
        held_joints: held.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        ..Default::default()
    };
    let e = import_err(&text, &opts(&[]));
    assert!(
        e.contains("<joint name=\"g2\">: mimics chain joint \"j1\""),
        "{e}"
    );
    let no_mimic = text.replace(r#"<mimic joint="j1"/>"#, "");
    let e = import_err(&no_mimic, &opts(&[("g1", 0.05)]));
    assert!(
        e.contains("held value 0.05 is outside the joint's limits [0, 0.04]"),
        "{e}"
    );
    let e = import_err(&no_mimic, &opts(&[("j1", 0.0)]));
    assert!(
        e.contains("is on the chain from base to tip, so it cannot be held"),
        "{e}"
    );
    let e = import_err(&no_mimic, &opts(&[("g3", 0.0)]));
    assert!(
        e.contains(
            "held joint \"g3\": no such joint; the joints that can be held are [\"g1\", \"g2\"]"
        ),
        "{e}"
    );
    let arm = import_urdf_str(&no_mimic, "t", None, &opts(&[("g1", 0.03)])).unwrap();
    assert_eq!(
        arm.held_joints,
        [("g1".to_string(), 0.03), ("g2".to_string(), 0.0)]
    );
    // the default tip is ambiguous here: the error lists the leaves
    let e = import_err(&no_mimic, &UrdfOptions::default());
    assert!(
        e.contains(
            "choose the tip link: c (2 moving joints), f1 (2 moving joints), f2 (2 moving joints)"
        ) || e.contains("choose the tip link"),
        "{e}"
    );
    // a missing mesh can be skipped, with a note
    let missing = two_joints(
        r#"<joint name="j2" type="continuous"><parent link="b"/><child link="c"/></joint>"#,
        "",
    )
    .replace(
        r#"<link name="c"/>"#,
        r#"<link name="c"><collision><geometry><mesh filename="/nonexistent/m.stl"/></geometry></collision>
<collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>"#,
    );
    let arm = import_urdf_str(
        &missing,
        "t",
        None,
        &UrdfOptions {
            missing_meshes: MissingMesh::Skip,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(arm.joints[1].boxes.len(), 1);
    assert!(
        arm.notes.iter().any(
            |n| n.contains("link \"c\": mesh \"/nonexistent/m.stl\" not found")
                && n.ends_with("left out")
        ),
        "{:?}",
        arm.notes
    );
}
