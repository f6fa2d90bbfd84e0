//! IK round trips on every 6- and 7-joint arm of the example-robot-data wheel, loading the same
//! URDF files as Pinocchio (through cubearm's URDF import, whose FK the import tests compare
//! with an independent reading of the files), through the public API: the class the robot's
//! dispatch recognises from the geometry (never the name), and the numerical solver on every
//! arm. Poses and solutions are checked with the test's own FK (`ik_common`).
mod ik_common;
mod urdf_common;

use cubearm::ik::{flange_target, ik_into, ik_nearest, IkSolutions, IkSolver, IkStatus};
use cubearm::urdf::import::{import_urdf_file, UrdfOptions};
use cubearm::urdf::MissingMesh;
use ik_common::{middle, of_imported, pose_error, Lcg, MdhChain};
use urdf_common::example_robot_data;

/// (file, tip link, joints, the class expected): the 6- and 7-joint arms.
const ARMS: &[(&str, &str, usize, &str)] = &[
    (
        "ur_description/urdf/ur3_robot.urdf",
        "tool0",
        6,
        "three_parallel",
    ),
    (
        "ur_description/urdf/ur5_robot.urdf",
        "tool0",
        6,
        "three_parallel",
    ),
    (
        "ur_description/urdf/ur5_joint_limited_robot.urdf",
        "tool0",
        6,
        "three_parallel",
    ),
    (
        "ur_description/urdf/ur10_robot.urdf",
        "tool0",
        6,
        "three_parallel",
    ),
    (
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        7,
        "numerical",
    ),
    (
        "xarm_description/urdf/xarm7.urdf",
        "link_eef",
        7,
        "numerical",
    ),
    (
        "kinova_description/robots/kinova.urdf",
        "j2s6s200_end_effector",
        6,
        "opw",
    ),
    ("z1_description/urdf/z1.urdf", "link06", 6, "three_parallel"),
    (
        "z1_description/urdf/z1.urdf",
        "gripperMover",
        7,
        "numerical",
    ),
    ("so_arm_description/urdf/so100.urdf", "jaw", 6, "numerical"),
];

fn load(file: &str, tip: &str) -> MdhChain {
    let opts = UrdfOptions {
        tip_link: Some(tip.to_string()),
        missing_meshes: MissingMesh::Skip,
        ..Default::default()
    };
    let arm = import_urdf_file(&example_robot_data().join(file), &opts).unwrap();
    // the test chain's name is static; the file names one arm each
    let name: &'static str = Box::leak(format!("{file}:{tip}").into_boxed_str());
    of_imported(&arm, name)
}

#[test]
fn every_arm_round_trips() {
    for &(file, tip, dof, class) in ARMS {
        let c = load(file, tip);
        assert_eq!(c.rows.len(), dof, "{file}");
        let robot = c.robot();
        assert_eq!(
            robot.ik_solver().name(),
            class,
            "{file}: {}",
            IkSolver::why_not_closed_form(&robot)
        );
        let numerical = IkSolver::Numerical(Default::default());
        let mut g = Lcg(21);
        let q_ref = middle(&c);
        let mut sols = IkSolutions::new(dof);
        let mut num = IkSolutions::new(dof);
        let (n, mut solved) = (400, 0);
        for k in 0..n {
            let q_true = g.q(&c);
            let t = c.fk(&q_true);
            // the numerical solver on every arm (the public solver value on the core model)
            let flange = flange_target(&robot, &t);
            match numerical.solve_into(&robot, &flange, &q_ref, &mut num) {
                IkStatus::Solved(m) => {
                    assert_eq!(m, num.len());
                    for q in &num {
                        assert!(c.within_limits(q), "{file}: {q:?}");
                        assert!(pose_error(&c.fk(q), &t) < 1e-9, "{file}: {q:?}");
                    }
                    solved += 1;
                }
                st => eprintln!("{file}: {st}"),
            }
            // the robot's own class
            let st = ik_into(&robot, &t, &q_ref, &mut sols);
            if class != "numerical" {
                assert_eq!(st, IkStatus::Solved(sols.len()), "{file}");
                assert!(
                    sols.iter()
                        .any(|s| s.iter().zip(&q_true).all(|(a, b)| (a - b).abs() < 1e-7)),
                    "{file}: {q_true:?} not among {sols:?}"
                );
                // the numerical solutions of a few poses are among the closed form's
                if k % 20 == 0 {
                    for s in &num {
                        assert!(
                            sols.iter()
                                .any(|k| k.iter().zip(s).all(|(a, b)| (a - b).abs() < 1e-5)),
                            "{file}: numerical {s:?} not among {sols:?}"
                        );
                    }
                }
            }
            for s in &sols {
                assert!(
                    c.within_limits(s) && pose_error(&c.fk(s), &t) < 1e-9,
                    "{file}: {s:?}"
                );
            }
            if k % 50 == 0 && st.count() > 0 {
                let near = ik_nearest(&robot, &t, &q_true, None).unwrap();
                assert!(pose_error(&c.fk(&near), &t) < 1e-9, "{file}: {near:?}");
            }
        }
        eprintln!("{file} ({tip}): {solved} of {n} solved numerically");
        assert!(solved as f64 >= 0.995 * n as f64, "{file}: {solved} of {n}");
    }
}
