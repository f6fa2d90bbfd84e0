//! The collision boxes of the paper's arm (powercube6_boxes.toml): loading, q = 0 free, and
//! folded configurations detected with the right pairs.

#[path = "collision_common/mod.rs"]
mod common;

use cubearm::collision::{Body, BoxId, CollisionModel, CollisionOptions, Contact, SkipReason};
const DOF: usize = 6;
use std::collections::BTreeSet;

fn deg(q: [f64; DOF]) -> [f64; DOF] {
    q.map(f64::to_radians)
}

fn id(body: Body, index: usize) -> BoxId {
    BoxId { body, index }
}

fn contact(a: (Body, usize), b: (Body, usize)) -> Contact {
    Contact {
        a: id(a.0, a.1),
        b: id(b.0, b.1),
    }
}

fn contacts(model: &CollisionModel, q: [f64; DOF], margin: f64) -> BTreeSet<Contact> {
    let mut data = model.data();
    model
        .collisions(&mut data, &deg(q), &[], margin)
        .into_iter()
        .collect()
}

#[test]
fn every_body_has_three_to_five_boxes() {
    let robot = common::robot();
    for (k, j) in robot.joints.iter().enumerate() {
        assert!(
            (3..=5).contains(&j.boxes.len()),
            "link {} has {} boxes",
            k + 1,
            j.boxes.len()
        );
    }
    assert_eq!(robot.base_boxes.len(), 4);
    let counts: Vec<usize> = robot.joints.iter().map(|j| j.boxes.len()).collect();
    assert_eq!(counts, [3, 4, 3, 3, 4, 4]);
    // link 2's pipe as written: 360 x 70 x 70 mm centred at (145, 0, 100) mm in frame 2
    let pipe = &robot.joints[1].boxes[1];
    assert!((pipe.size - nalgebra::Vector3::new(0.36, 0.07, 0.07)).amax() < 1e-12);
    assert!((pipe.center - nalgebra::Vector3::new(0.145, 0.0, 0.1)).amax() < 1e-12);
}

#[test]
fn q_zero_has_no_self_collision_except_adjacent_pairs() {
    let robot = common::robot();
    let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
    assert!(contacts(&model, [0.0; DOF], 0.0).is_empty());
    // not even within 1 cm
    assert!(contacts(&model, [0.0; DOF], 0.01).is_empty());
    // testing every pair of different bodies: only adjacent ones touch at q = 0
    let all = CollisionModel::new(
        &robot,
        CollisionOptions {
            skip_adjacent: false,
            skip_unreachable: false,
            ..Default::default()
        },
    )
    .unwrap();
    let touching = contacts(&all, [0.0; DOF], 0.0);
    assert!(!touching.is_empty());
    for c in &touching {
        let (a, b) = (
            c.a.body.chain_index().unwrap(),
            c.b.body.chain_index().unwrap(),
        );
        assert_eq!(b, a + 1, "{c} at q = 0");
    }
}

/// The forearm folded back under the upper arm (joint 3 at -225 deg, 5 deg inside its limit)
/// with the shoulder tilted 40 deg down: the elbow is at (0.222, 0, 0.084) m, the forearm runs
/// horizontally back through the base column, 84 mm above the base origin. Its pipe (link 4 box
/// 1, z in [54, 114] mm) crosses the joint-1 module (base box 0, z < 90 mm) and module 1's
/// output flange (link 1 box 0, z in [90, 105] mm), and nothing else.
#[test]
fn forearm_folded_into_the_base() {
    let model = CollisionModel::new(&common::robot(), CollisionOptions::default()).unwrap();
    let expected: BTreeSet<Contact> = [
        contact((Body::Base, 0), (Body::Link(4), 1)),
        contact((Body::Link(1), 0), (Body::Link(4), 1)),
    ]
    .into();
    let q = [0.0, 40.0, -225.0, 0.0, 0.0, 0.0];
    assert!(model.model().within_limits(&deg(q), 0.0));
    assert_eq!(contacts(&model, q, 0.0), expected);
    // turned about joint 1, the square module's corners (63.6 mm from the axis) also catch
    // module 4's flange (link 4 box 0, 67 mm from the axis at its nearest); nothing else
    for q1 in [70.0, -135.0] {
        let q = [q1, 40.0, -225.0, 0.0, 0.0, 0.0];
        let found = contacts(&model, q, 0.0);
        assert!(found.is_superset(&expected), "q1 = {q1} deg: {found:?}");
        for c in &found {
            assert!(
                c.a == id(Body::Base, 0) || c.a == id(Body::Link(1), 0),
                "{c}"
            );
            assert_eq!(c.b.body, Body::Link(4), "{c}");
        }
        let mut data = model.data();
        assert!(model.check(&mut data, &deg(q), &[], 0.0));
    }
    // 20 deg less fold on joint 3 tilts the forearm 25 deg down: it runs into the support (top
    // plate and tube, base boxes 1 and 2) below the module; only the base is hit
    let found = contacts(&model, [0.0, 40.0, -205.0, 0.0, 0.0, 0.0], 0.0);
    assert!(
        found.contains(&contact((Body::Base, 1), (Body::Link(4), 1))),
        "{found:?}"
    );
    assert!(
        found.contains(&contact((Body::Base, 2), (Body::Link(4), 1))),
        "{found:?}"
    );
    assert!(found.iter().all(|c| c.a.body == Body::Base), "{found:?}");
}

/// The wrist folded back onto the upper arm as far as the limits allow: upper arm near vertical
/// (q2 = -84 deg), forearm folded 40 deg onto it (q3 = -230 deg, its limit), the gripper bent
/// back (q5 = 115 deg, its limit) and rolled towards the upper-arm pipe (q4 = 40 deg, q6 = -40
/// deg). The forearm (0.5 m) is longer than the upper arm (0.29 m) and joint 5 stops at 115 deg,
/// so the gripper cannot reach the pipe: a few cm remain, and a 45 mm margin flags exactly the
/// pair upper-arm pipe / gripper body first among the pairs of link 2 with the wrist.
#[test]
fn wrist_folded_onto_the_upper_arm_within_the_limits() {
    let model = CollisionModel::new(&common::robot(), CollisionOptions::default()).unwrap();
    let q = [0.0, -84.0, -230.0, 40.0, 115.0, -40.0];
    assert!(model.model().within_limits(&deg(q), 0.0));
    assert!(contacts(&model, q, 0.0).is_empty());
    let pipe_gripper = contact((Body::Link(2), 1), (Body::Link(6), 2));
    let upper_arm_contacts = |margin: f64| -> Vec<Contact> {
        contacts(&model, q, margin)
            .into_iter()
            .filter(|c| c.a.body == Body::Link(2) && c.b.body >= Body::Link(5))
            .collect()
    };
    assert!(upper_arm_contacts(0.03).is_empty());
    assert_eq!(upper_arm_contacts(0.045), vec![pipe_gripper]);
    // nothing of the wrist head (link 5) comes near link 2
    assert!(contacts(&model, q, 0.1)
        .iter()
        .all(|c| !(c.a.body == Body::Link(2) && c.b.body == Body::Link(5))));
}

/// The same fold with joint 5 at 135 deg, 20 deg past its limit: the gripper body and fingers hit
/// the upper-arm pipe.
#[test]
fn wrist_folded_into_the_upper_arm_past_the_joint5_limit() {
    let model = CollisionModel::new(&common::robot(), CollisionOptions::default()).unwrap();
    let q = [0.0, -84.0, -230.0, 40.0, 135.0, -40.0];
    assert!(!model.model().within_limits(&deg(q), 0.0));
    let found = contacts(&model, q, 0.0);
    assert!(
        found.contains(&contact((Body::Link(2), 1), (Body::Link(6), 2))),
        "{found:?}"
    );
    assert!(
        found.contains(&contact((Body::Link(2), 1), (Body::Link(6), 3))),
        "{found:?}"
    );
    for c in &found {
        assert_eq!(c.b.body, Body::Link(6), "{c}");
    }
}

/// Joint 3 at +90 deg (40 deg past its limit) swings the forearm back horizontally through the
/// shoulder module: the pair shoulder cube / forearm pipe, skipped as unreachable within the
/// limits, is still reported because the configuration is outside them.
#[test]
fn unreachable_pairs_are_tested_outside_the_limits() {
    let model = CollisionModel::new(&common::robot(), CollisionOptions::default()).unwrap();
    let pair = contact((Body::Link(1), 2), (Body::Link(4), 1));
    let skipped = model
        .skipped()
        .iter()
        .find(|s| s.pair.a == pair.a && s.pair.b == pair.b)
        .expect("the pair is skipped");
    assert!(matches!(skipped.reason, SkipReason::Unreachable { .. }));
    let found = contacts(&model, [0.0, 0.0, 90.0, 0.0, 0.0, 0.0], 0.0);
    assert!(found.contains(&pair), "{found:?}");
}
