//! Body pairs a robot file lists as never needing a self-collision test (`[[collision.skip]]`,
//! an SRDF's `<disable_collisions>`): read and validated with errors naming the entry, reported
//! as `SkipReason::Listed`, no effect on any other pair or on the environment (identity with the
//! same model without the list), and carried through the robot file writer and the URDF export.

use cubearm::collision::{
    always_colliding_pairs, Body, CollisionModel, CollisionOptions, Contact, SkipReason,
};
use cubearm::model::{builtin_toml, Obb, SkipPair};
use cubearm::urdf::import::UrdfOptions;
use cubearm::urdf::robot_file::robot_file;
use cubearm::{Error, Model};
use nalgebra::{Matrix3, Vector3};

mod arms;

fn with_skip(entries: &str) -> String {
    format!("{}\n{entries}", builtin_toml("powercube6").unwrap())
}

fn load_err(text: &str) -> String {
    match Model::from_toml(text, "test.toml") {
        Ok(_) => panic!("expected an error"),
        Err(e @ Error::Model { .. }) => e.to_string(),
        Err(e) => panic!("expected a model error, got {e}"),
    }
}

const TWO: &str = r#"
[[collision.skip]]
bodies = ["base", "link4"]
reason = "the forearm never reaches the support here"

[[collision.skip]]
bodies = ["link6", "link2"]
reason = "Never"
"#;

#[test]
fn the_list_is_read_in_si_body_numbers() {
    let m = Model::from_toml(&with_skip(TWO), "test.toml").unwrap();
    assert_eq!(
        m.skip_pairs,
        vec![
            SkipPair {
                bodies: [0, 4],
                reason: "the forearm never reaches the support here".into()
            },
            SkipPair {
                bodies: [6, 2],
                reason: "Never".into()
            },
        ]
    );
}

#[test]
fn bad_entries_are_named() {
    let cases = [
        (
            "[[collision.skip]]\nbodies = [\"base\", \"link7\"]\nreason = \"x\"",
            "collision.skip 1.bodies[1]: unknown body \"link7\": expected \"base\" or \"link1\" .. \"link6\"",
        ),
        (
            "[[collision.skip]]\nbodies = [\"link3\", \"link3\"]\nreason = \"x\"",
            "collision.skip 1 bodies: a pair of \"link3\" with itself",
        ),
        (
            "[[collision.skip]]\nbodies = [\"link2\", \"link5\"]\nreason = \"x\"\n[[collision.skip]]\nbodies = [\"link5\", \"link2\"]\nreason = \"y\"",
            "collision.skip 2 bodies: \"link2\" and \"link5\" are already collision.skip 1",
        ),
        (
            "[[collision.skip]]\nbodies = [\"link2\", \"link5\"]\nreason = \" \"",
            "collision.skip 1 reason: must not be empty",
        ),
        (
            "[[collision.skip]]\nbodies = [\"link2\"]\nreason = \"x\"",
            "collision.skip 1.bodies: expected 2 body names, got 1",
        ),
        (
            "[[collision.skip]]\nbodies = [\"link2\", \"link01\"]\nreason = \"x\"",
            "collision.skip 1.bodies[1]: unknown body \"link01\"",
        ),
        (
            "[[collision.skip]]\nbodies = [\"link2\", \"link4\"]",
            "collision.skip 1.reason: missing",
        ),
        (
            "[[collision.skip]]\nbodies = [\"link2\", \"link4\"]\nreason = \"x\"\nwhy = 1",
            "collision.skip 1.why: unknown key",
        ),
        ("[collision]\nskips = 1", "collision.skips: unknown key"),
    ];
    for (entry, want) in cases {
        let e = load_err(&with_skip(entry));
        assert!(e.contains(want), "{entry}:\n got {e}\nwant {want}");
    }
}

#[test]
fn validate_refuses_what_the_file_reader_would() {
    let mut m = Model::builtin("powercube6").unwrap();
    m.skip_pairs = vec![SkipPair {
        bodies: [2, 9],
        reason: "x".into(),
    }];
    let e = m.validate("code").unwrap_err().to_string();
    assert!(
        e.contains("collision.skip 1 bodies: unknown body \"link9\""),
        "{e}"
    );
}

/// powercube6 with a large box on every link, so that most body pairs are tested.
fn boxed() -> Model {
    let mut m = Model::builtin("powercube6").unwrap();
    for j in &mut m.joints {
        j.boxes.push(Obb {
            center: Vector3::new(0.05, 0.0, 0.0),
            rotation: Matrix3::identity(),
            size: Vector3::new(0.25, 0.12, 0.12),
        });
    }
    m.validate("boxed").unwrap();
    m
}

fn body_pair(c: &Contact) -> [usize; 2] {
    [
        c.a.body.chain_index().unwrap(),
        c.b.body.chain_index().unwrap(),
    ]
}

#[test]
fn listed_pairs_are_skipped_and_nothing_else_changes() {
    let plain = boxed();
    let without = CollisionModel::new(&plain, CollisionOptions::default()).unwrap();
    // list the two body pairs that collide most often without the list
    let mut g = arms::Lcg(11);
    let qs: Vec<Vec<f64>> = (0..3000)
        .map(|_| {
            plain
                .joints
                .iter()
                .map(|j| g.uniform(j.limits.q_min, j.limits.q_max))
                .collect()
        })
        .collect();
    let mut data = without.data();
    let mut counts = std::collections::BTreeMap::<[usize; 2], usize>::new();
    for q in &qs {
        for c in without.collisions(&mut data, q, &[], 0.0) {
            *counts.entry(body_pair(&c)).or_default() += 1;
        }
    }
    let mut by_count: Vec<_> = counts.into_iter().collect();
    by_count.sort_by_key(|(_, n)| std::cmp::Reverse(*n));
    assert!(by_count.len() >= 3, "{by_count:?}");
    let listed: Vec<[usize; 2]> = by_count[..2].iter().map(|(p, _)| *p).collect();
    let mut with_list = plain.clone();
    with_list.skip_pairs = listed
        .iter()
        .map(|&p| SkipPair {
            bodies: [p[1], p[0]], // either order
            reason: "test".into(),
        })
        .collect();
    with_list.validate("listed").unwrap();
    let with = CollisionModel::new(&with_list, CollisionOptions::default()).unwrap();

    // every box pair of a listed body pair moves from tested to Listed; the rest is identical
    let is_listed =
        |a: Body, b: Body| listed.contains(&[a.chain_index().unwrap(), b.chain_index().unwrap()]);
    let moved: Vec<_> = without
        .pairs()
        .iter()
        .filter(|p| is_listed(p.a.body, p.b.body))
        .collect();
    assert!(!moved.is_empty());
    let kept: Vec<_> = without
        .pairs()
        .iter()
        .filter(|p| !is_listed(p.a.body, p.b.body))
        .copied()
        .collect();
    assert_eq!(with.pairs(), &kept[..]);
    for p in &moved {
        let s = with.skipped().iter().find(|s| s.pair == **p).unwrap();
        assert_eq!(
            s.reason,
            SkipReason::Listed {
                reason: "test".into()
            }
        );
    }
    assert_eq!(with.skipped().len(), without.skipped().len() + moved.len());

    // identity: the contacts with the list are those without it on non-listed body pairs, with
    // and without environment boxes (the environment is never affected)
    let table = Obb {
        center: Vector3::new(0.4, 0.0, 0.1),
        rotation: Matrix3::identity(),
        size: Vector3::new(0.4, 0.6, 0.2),
    };
    let env = [cubearm::collision::Obb::from_model(&table)];
    let mut d1 = with.data();
    let (mut hits_before, mut hits_after, mut env_hits) = (0, 0, 0);
    for q in &qs {
        for e in [&env[..], &[][..]] {
            let a = without.collisions(&mut data, q, e, 0.0);
            let b = with.collisions(&mut d1, q, e, 0.0);
            let want: Vec<Contact> = a
                .iter()
                .filter(|c| c.b.body == Body::Environment || !is_listed(c.a.body, c.b.body))
                .copied()
                .collect();
            assert_eq!(b, want, "q = {q:?}");
            assert_eq!(with.check(&mut d1, q, e, 0.0), !want.is_empty());
            if e.is_empty() {
                hits_before += usize::from(!a.is_empty());
                hits_after += usize::from(!b.is_empty());
            } else {
                env_hits += b.iter().filter(|c| c.b.body == Body::Environment).count();
            }
        }
    }
    println!(
        "self-collision in {hits_before} of {} poses without the list, {hits_after} with it; {env_hits} environment contacts",
        qs.len()
    );
    assert!(hits_after < hits_before);
    assert!(env_hits > 0);
}

#[test]
fn the_list_round_trips_through_the_robot_file_and_the_urdf_export() {
    let mut m = Model::from_toml(&with_skip(TWO), "test.toml").unwrap();
    m.skip_pairs[1].reason = "quotes \" and <xml> & 'apostrophes'".into();
    let text = robot_file(&m, &[], &[]);
    let back = Model::from_toml(&text, "written.toml").unwrap();
    assert_eq!(back.skip_pairs, m.skip_pairs);
    let urdf = cubearm::urdf::to_urdf(&m);
    assert!(urdf.contains("<cubearm:disable_collisions link1=\"base_link\" link2=\"link4\""));
    let imported = Model::from_urdf_str(&urdf, "export.urdf", &UrdfOptions::default()).unwrap();
    assert_eq!(imported.skip_pairs, m.skip_pairs);
}

#[test]
fn always_colliding_pairs_are_those_that_touch_in_every_pose() {
    // link frame 2's origin is fixed in the base frame at (0, 0, 0.27) (rows 1 and 2 have a = 0,
    // row 2 d = 0): a base box around that point and a link-2 box at its frame origin touch in
    // every pose; the paper's own boxes have no such pair
    let pc6 = Model::builtin("powercube6").unwrap();
    assert!(always_colliding_pairs(&pc6, 300, 5).unwrap().is_empty());
    let mut m = pc6.clone();
    m.base_boxes.push(Obb {
        center: Vector3::new(0.0, 0.0, 0.27),
        rotation: Matrix3::identity(),
        size: Vector3::repeat(0.1),
    });
    m.joints[1].boxes.push(Obb {
        center: Vector3::zeros(),
        rotation: Matrix3::identity(),
        size: Vector3::repeat(0.05),
    });
    m.validate("always").unwrap();
    let always = always_colliding_pairs(&m, 300, 5).unwrap();
    assert_eq!(
        always,
        vec![SkipPair {
            bodies: [0, 2],
            reason: "always in collision in 300 samples".into()
        }]
    );
    // listed, the pair is skipped and no longer reported
    m.skip_pairs = always;
    assert!(always_colliding_pairs(&m, 300, 5).unwrap().is_empty());
    assert!(always_colliding_pairs(&m, 0, 5).is_err());
}
