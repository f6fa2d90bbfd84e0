//! The collision model on arms other than the paper's: prismatic joints (the SCARA's quill, the
//! rail of the 10-joint arm), a base frame, 4 and 10 joints. Boxes are added to every link; on
//! random configurations within the padded limits no pair proven apart meets, and no box corner
//! moves faster than the speed bound.

use cubearm::collision::{intersect_obb_obb, CollisionModel, CollisionOptions, Obb, SkipReason};
use cubearm::kinematics::link_poses;
use cubearm::model::{self, JointKind, Model};
use nalgebra::{Matrix3, Vector3};

mod arms;

/// `model` with two boxes per link (one at the frame origin, one offset along x) and a base box.
fn boxed(mut m: Model) -> Model {
    for (i, j) in m.joints.iter_mut().enumerate() {
        let s = 0.04 + 0.005 * (i % 3) as f64;
        j.boxes = vec![
            model::Obb {
                center: Vector3::zeros(),
                rotation: Matrix3::identity(),
                size: Vector3::repeat(s),
            },
            model::Obb {
                center: Vector3::new(0.08, 0.0, -0.02),
                rotation: cubearm::kinematics::rpy_to_matrix(0.1, 0.2, 0.3),
                size: Vector3::new(0.1, 0.03, 0.03),
            },
        ];
    }
    m.base_boxes = vec![model::Obb {
        center: Vector3::new(0.0, 0.0, -0.05),
        rotation: Matrix3::identity(),
        size: Vector3::new(0.3, 0.3, 0.1),
    }];
    m.validate("boxed").unwrap();
    m
}

fn arms_with_boxes() -> Vec<Model> {
    let mut hung = arms::test_arm("puma_ceiling").into_model();
    hung.joints.iter_mut().for_each(|j| j.boxes.clear());
    vec![
        boxed(arms::test_arm("scara4").into_model()),
        boxed(arms::test_arm("snake10").into_model()),
        boxed(hung),
    ]
}

/// Uniform joint values within the limits widened by `pad`.
fn q_padded(m: &Model, g: &mut arms::Lcg, pad: f64) -> Vec<f64> {
    m.joints
        .iter()
        .map(|j| g.uniform(j.limits.q_min - pad, j.limits.q_max + pad))
        .collect()
}

#[test]
fn pairs_proven_apart_never_meet() {
    let mut total = 0;
    for m in arms_with_boxes() {
        let model = CollisionModel::new(&m, CollisionOptions::default()).unwrap();
        let pad = model.options().limit_padding;
        let ids: Vec<_> = model.box_ids().collect();
        let apart: Vec<(usize, usize)> = model
            .skipped()
            .iter()
            .filter(|s| matches!(s.reason, SkipReason::Unreachable { .. }))
            .map(|s| {
                let at = |b| ids.iter().position(|x| *x == b).unwrap();
                (at(s.pair.a), at(s.pair.b))
            })
            .collect();
        total += apart.len();
        let mut g = arms::Lcg(11);
        for _ in 0..5000 {
            let q = q_padded(&m, &mut g, pad);
            let w = model.boxes_world(&q);
            for &(a, b) in &apart {
                assert!(
                    !intersect_obb_obb(&w[a].1, &w[b].1, 0.0),
                    "{}: {} / {} at {q:?}",
                    m.name,
                    w[a].0,
                    w[b].0
                );
            }
        }
    }
    assert!(total > 50, "{total} pairs proven apart in all");
}

#[test]
fn no_corner_moves_faster_than_the_bound() {
    for m in arms_with_boxes() {
        let model = CollisionModel::new(&m, CollisionOptions::default()).unwrap();
        let v: Vec<f64> = m.joints.iter().map(|j| j.limits.velocity).collect();
        let bound = model.max_point_speed(&v);
        let (mut g, h) = (arms::Lcg(3), 1e-7);
        let mut seen = 0.0f64;
        for _ in 0..2000 {
            let q = arms::random_q(&m, &mut g);
            let q2: Vec<f64> = q
                .iter()
                .zip(&v)
                .map(|(x, &vi)| x + if g.unit() < 0.5 { vi } else { -vi } * h)
                .collect();
            let (p1, p2) = (link_poses(&m, &q), link_poses(&m, &q2));
            for (k, j) in m.joints.iter().enumerate() {
                for b in &j.boxes {
                    for c in Obb::from_model(b).vertices() {
                        let d = (p2[k].apply(&c) - p1[k].apply(&c)).norm() / h;
                        assert!(
                            d <= bound * (1.0 + 1e-5),
                            "{} link {}: {d} > {bound}",
                            m.name,
                            k + 1
                        );
                        seen = seen.max(d);
                    }
                }
            }
        }
        assert!(
            seen > 0.3 * bound,
            "{}: seen {seen} m/s, bound {bound} m/s",
            m.name
        );
        // a slide moves its link at its speed
        if let Some(p) = m.joints.iter().position(|j| j.kind == JointKind::Prismatic) {
            let only: Vec<f64> = (0..m.dof())
                .map(|i| if i == p { 1.0 } else { 0.0 })
                .collect();
            assert!((model.max_point_speed(&only) - 1.0).abs() < 1e-12);
        }
    }
}
