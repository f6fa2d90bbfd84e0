//! The collision model of the paper's arm against independent brute force: the pair filter never
//! skips a pair that can collide, checks answer as testing every pair would, and the speed bound
//! behind the trajectory step holds.

#[path = "collision_common/mod.rs"]
mod common;

use cubearm::collision::{
    intersect_obb_obb, Body, BoxId, CollisionModel, CollisionOptions, Contact, Obb, SkipReason,
};
use cubearm::kinematics::link_poses;
const DOF: usize = 6;
use cubearm::Robot;
use nalgebra::Vector3;
use std::collections::{BTreeSet, HashMap};

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn q(&mut self, robot: &Robot, widen: f64) -> [f64; DOF] {
        std::array::from_fn(|i| {
            let j = &robot.joints[i].limits;
            j.q_min - widen + (j.q_max - j.q_min + 2.0 * widen) * self.next()
        })
    }
}

fn environment() -> Vec<Obb> {
    vec![
        // table top under the support's foot (touches the foot: skipped by default)
        Obb::axis_aligned(Vector3::new(0.3, 0.0, -0.52), Vector3::new(0.8, 0.8, 0.02)),
        // a wall behind the arm
        Obb::axis_aligned(Vector3::new(-0.75, 0.0, 0.2), Vector3::new(0.02, 1.0, 0.8)),
        // a turned box in front
        Obb::new(
            Vector3::new(0.55, 0.3, -0.2),
            cubearm::kinematics::rpy_to_matrix(0.2, 0.0, 0.6),
            Vector3::new(0.1, 0.15, 0.2),
        ),
    ]
}

#[test]
fn skipped_pairs_never_collide_within_the_widened_limits() {
    let robot = common::robot();
    let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
    let pad = model.options().limit_padding;
    let index: HashMap<BoxId, usize> = model.box_ids().enumerate().map(|(i, b)| (b, i)).collect();
    let unreachable: Vec<(usize, usize, f64)> = model
        .skipped()
        .iter()
        .filter_map(|s| match s.reason {
            SkipReason::Unreachable { clearance } => {
                Some((index[&s.pair.a], index[&s.pair.b], clearance))
            }
            _ => None,
        })
        .collect();
    assert!(
        unreachable.len() > 100,
        "{} pairs proven apart",
        unreachable.len()
    );
    let mut rng = Lcg(42);
    let mut closest = vec![f64::INFINITY; unreachable.len()];
    for sample in 0..20_000 {
        let q = rng.q(&robot, pad);
        let w = model.boxes_world(&q);
        for (k, &(a, b, clearance)) in unreachable.iter().enumerate() {
            assert!(
                !intersect_obb_obb(&w[a].1, &w[b].1, 0.0),
                "{} / {} at {q:?}",
                w[a].0,
                w[b].0
            );
            // grown boxes meet only within sqrt(3) * margin: below clearance / sqrt(3) never
            let m = clearance / 3f64.sqrt() * 0.999;
            assert!(
                !intersect_obb_obb(&w[a].1, &w[b].1, m),
                "{} / {} at margin {m}",
                w[a].0,
                w[b].0
            );
            if sample >= 2000 {
                continue;
            }
            // the distance seen, from a box vertex to the other box (an upper bound of the
            // true distance): the clearance never exceeds it
            let local = |p: &Vector3<f64>, o: &Obb| {
                let l = o.rotation.transpose() * (p - o.center);
                Vector3::from_fn(|i, _| (l[i].abs() - o.half_extents[i]).max(0.0)).norm()
            };
            let d = w[a]
                .1
                .vertices()
                .iter()
                .map(|v| local(v, &w[b].1))
                .fold(f64::INFINITY, f64::min);
            closest[k] = closest[k].min(d);
        }
    }
    // sanity of the bound: never above what was seen
    for (k, &(_, _, clearance)) in unreachable.iter().enumerate() {
        assert!(
            clearance <= closest[k] + 1e-9,
            "pair {k}: clearance {clearance} > seen {}",
            closest[k]
        );
    }
}

/// Every pair on different, non-adjacent bodies, and every robot box but the base against the
/// environment, tested directly on `boxes_world`.
fn brute_force(
    model: &CollisionModel,
    q: &[f64; DOF],
    env: &[Obb],
    margin: f64,
) -> BTreeSet<Contact> {
    let w = model.boxes_world(q);
    let mut out = BTreeSet::new();
    for i in 0..w.len() {
        for j in i + 1..w.len() {
            let (a, b) = (
                w[i].0.body.chain_index().unwrap(),
                w[j].0.body.chain_index().unwrap(),
            );
            if b > a + 1 && intersect_obb_obb(&w[i].1, &w[j].1, margin) {
                out.insert(Contact {
                    a: w[i].0,
                    b: w[j].0,
                });
            }
        }
        if w[i].0.body != Body::Base {
            for (k, e) in env.iter().enumerate() {
                if intersect_obb_obb(&w[i].1, e, margin) {
                    out.insert(Contact {
                        a: w[i].0,
                        b: BoxId {
                            body: Body::Environment,
                            index: k,
                        },
                    });
                }
            }
        }
    }
    out
}

#[test]
fn checks_answer_as_testing_every_pair() {
    let robot = common::robot();
    let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
    let mut data = model.data();
    let env = environment();
    let mut rng = Lcg(7);
    let (mut hits, mut free) = (0, 0);
    let mut out = Vec::new();
    for i in 0..6000 {
        // a third of the samples up to 0.3 rad outside the limits (the fallback path)
        let q = rng.q(&robot, if i % 3 == 0 { 0.3 } else { 0.0 });
        for margin in [0.0, 0.01, 0.05] {
            let expected = brute_force(&model, &q, &env, margin);
            model.collisions_into(&mut data, &q, &env, margin, &mut out);
            let got: BTreeSet<Contact> = out.iter().copied().collect();
            assert_eq!(got.len(), out.len(), "no duplicates");
            assert_eq!(got, expected, "q = {q:?}, margin {margin}");
            assert_eq!(
                model.check(&mut data, &q, &env, margin),
                !expected.is_empty()
            );
            if expected.is_empty() {
                free += 1
            } else {
                hits += 1
            }
        }
    }
    assert!(hits > 1000 && free > 1000, "{hits} colliding, {free} free");
}

#[test]
fn skipping_base_vs_environment_is_an_option() {
    let robot = common::robot();
    // the table top 1 mm into the foot plate (whose bottom is at z = -0.5 m)
    let table = [Obb::axis_aligned(
        Vector3::new(0.0, 0.0, -0.519),
        Vector3::new(1.0, 1.0, 0.02),
    )];
    let by_default = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
    let mut data = by_default.data();
    assert!(!by_default.check(&mut data, &[0.0; DOF], &table, 0.0));
    let with_base = CollisionModel::new(
        &robot,
        CollisionOptions {
            skip_base_vs_environment: false,
            ..Default::default()
        },
    )
    .unwrap();
    let c = with_base.collisions(&mut data, &[0.0; DOF], &table, 0.0);
    assert_eq!(
        c,
        vec![Contact {
            a: BoxId {
                body: Body::Base,
                index: 3
            },
            b: BoxId {
                body: Body::Environment,
                index: 0
            }
        }]
    );
}

#[test]
fn every_pair_is_listed_once_with_a_reason() {
    let robot = common::robot();
    let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
    let n = model.num_boxes();
    let mut all: Vec<_> = model.pairs().to_vec();
    all.extend(model.skipped().iter().map(|s| s.pair));
    let set: BTreeSet<_> = all.iter().copied().collect();
    assert_eq!(set.len(), n * (n - 1) / 2);
    assert_eq!(all.len(), set.len());
    for s in model.skipped() {
        let (a, b) = (
            s.pair.a.body.chain_index().unwrap(),
            s.pair.b.body.chain_index().unwrap(),
        );
        match s.reason {
            SkipReason::SameBody => assert_eq!(a, b),
            SkipReason::Adjacent => assert_eq!(b, a + 1),
            SkipReason::Unreachable { clearance } => {
                assert!(b > a + 1 && clearance > model.options().min_clearance)
            }
            // the built-in arm lists no pairs (tests/collision_skip.rs tests listed ones)
            SkipReason::Listed { .. } => panic!("{s:?}: powercube6 lists no pairs"),
        }
    }
    for p in model.pairs() {
        let (a, b) = (
            p.a.body.chain_index().unwrap(),
            p.b.body.chain_index().unwrap(),
        );
        assert!(b > a + 1);
    }
    // without the options nothing but same-body pairs is skipped
    let none = CollisionModel::new(
        &robot,
        CollisionOptions {
            skip_adjacent: false,
            skip_unreachable: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(none
        .skipped()
        .iter()
        .all(|s| s.reason == SkipReason::SameBody));
    assert!(CollisionModel::new(
        &robot,
        CollisionOptions {
            limit_padding: -1.0,
            ..Default::default()
        }
    )
    .is_err());
}

#[test]
fn point_speed_bound_holds() {
    let robot = common::robot();
    let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
    let v: [f64; DOF] = std::array::from_fn(|i| robot.joints[i].limits.velocity);
    let bound = model.max_point_speed(&v);
    let per_link: Vec<f64> = (1..=DOF)
        .map(|k| (1..=k).map(|j| v[j - 1] * model.reach_radius(j, k)).sum())
        .collect();
    let mut rng = Lcg(3);
    let h = 1e-7;
    let mut seen = 0.0f64;
    for _ in 0..3000 {
        let q = rng.q(&robot, 0.0);
        // extreme joint velocities: every joint at +-V_j
        let qd: [f64; DOF] = std::array::from_fn(|i| if rng.next() < 0.5 { v[i] } else { -v[i] });
        let q2: [f64; DOF] = std::array::from_fn(|i| q[i] + qd[i] * h);
        let (p1, p2) = (link_poses(&robot, &q), link_poses(&robot, &q2));
        for k in 1..=DOF {
            for b in &robot.joints[k - 1].boxes {
                let local = Obb::from_model(b);
                for c in local.vertices() {
                    let speed = ((p2[k - 1].r * c + p2[k - 1].p) - (p1[k - 1].r * c + p1[k - 1].p))
                        .norm()
                        / h;
                    assert!(
                        speed <= per_link[k - 1] * (1.0 + 1e-5),
                        "link {k}: {speed} > {}",
                        per_link[k - 1]
                    );
                    seen = seen.max(speed);
                }
            }
        }
    }
    assert!(seen <= bound);
    // the bound is not wildly loose: within a factor 2 of the fastest corner seen
    assert!(seen > 0.5 * bound, "seen {seen} m/s, bound {bound} m/s");
    println!("fastest box corner seen {seen:.2} m/s, bound {bound:.2} m/s");
}
