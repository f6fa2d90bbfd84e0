//! Criterion benches of the hot paths: `cargo bench -p cubearm`.
#[path = "../tests/ik_common/mod.rs"]
mod ik_common;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use cubearm::collision::{CollisionModel, CollisionOptions, Obb};
use cubearm::{dynamics, ik, kinematics, Robot};
use nalgebra::Vector3;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let r = Robot::powercube6();
    let q = [0.3, -0.8, -1.1, 0.4, 0.9, -0.2];
    let qd = [0.5, -0.3, 0.2, 1.0, -0.7, 0.4];
    let qdd = [1.0, 2.0, -1.5, 0.5, 3.0, -2.0];
    let pose = kinematics::fk(&r, &q);
    c.bench_function("fk", |b| b.iter(|| kinematics::fk(&r, black_box(&q))));
    // into a stack buffer (`jacobian` returns a heap Matrix6xX for convenience)
    let mut jac = [0.0; 36];
    c.bench_function("jacobian", |b| {
        b.iter(|| kinematics::jacobian_into(&r, black_box(&q), &mut jac))
    });
    let mut out = ik::IkSolutions::with_capacity(6, 16);
    c.bench_function("ik_all_solutions", |b| {
        b.iter(|| ik::ik_into(&r, black_box(&pose), &[0.0; 6], &mut out))
    });
    c.bench_function("rnea", |b| {
        b.iter(|| dynamics::rnea(&r, black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    // 1000 varied states (fixed seed): with one fixed state the branch predictor and the
    // sin/cos of the same six angles make RNEA look faster than it is on a real batch
    let states = varied_states(&r, 1000, 0x5eed);
    let mut g = c.benchmark_group("rnea_varied");
    g.throughput(Throughput::Elements(states.len() as u64));
    g.bench_function("1000_states", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (q, qd, qdd) in black_box(&states) {
                acc += dynamics::rnea(&r, q, qd, qdd)[1];
            }
            acc
        })
    });
    // the same states through the four-lane batch, row-major (n, 6) slices as NumPy holds them
    let flat = |k: usize| -> Vec<f64> { states.iter().flat_map(|s| [s.0, s.1, s.2][k]).collect() };
    let (bq, bqd, bqdd) = (flat(0), flat(1), flat(2));
    let mut tau = vec![0.0; bq.len()];
    g.bench_function("1000_states_batch", |b| {
        b.iter(|| {
            dynamics::rnea_batch(
                &r,
                black_box(&bq),
                black_box(&bqd),
                black_box(&bqdd),
                &mut tau,
            );
            tau[1]
        })
    });
    g.finish();
    // all solutions of 1000 poses of the varied configurations (within the limits)
    let poses: Vec<_> = states
        .iter()
        .map(|(q, _, _)| kinematics::fk(&r, q))
        .collect();
    let mut g = c.benchmark_group("ik_varied");
    g.throughput(Throughput::Elements(poses.len() as u64));
    g.bench_function("1000_poses", |b| {
        b.iter(|| {
            let mut n = 0;
            for p in black_box(&poses) {
                ik::ik_into(&r, p, &[0.0; 6], &mut out);
                n += out.len();
            }
            n
        })
    });
    g.finish();
    // into a stack buffer, as the plants and forward dynamics use it (`mass_matrix` returns a
    // heap DMatrix for convenience)
    let mut m = [0.0; 36];
    c.bench_function("crba", |b| {
        b.iter(|| dynamics::mass_matrix_into(&r, black_box(&q), &mut m))
    });
    c.bench_function("forward_dynamics", |b| {
        b.iter(|| dynamics::forward_dynamics(&r, black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    // the full check of one collision-free configuration: every tested pair of the paper's arm
    // (25 boxes) and the 3 environment boxes of examples/pick_place.toml, 5 mm margin; the arm
    // is above the pick table, so the environment tests are not culled away
    let model = CollisionModel::new(&r, CollisionOptions::default()).unwrap();
    let mut data = model.data();
    let q_free = [0.0f64, -70.0, -195.0, 0.0, 55.0, 165.0].map(f64::to_radians);
    let rz = |deg: f64| nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), deg.to_radians());
    let env = [
        Obb::axis_aligned(
            Vector3::new(0.55, 0.0, -0.27),
            Vector3::new(0.25, 0.5, 0.02),
        ),
        Obb::axis_aligned(
            Vector3::new(0.55, 0.22, -0.17),
            Vector3::new(0.15, 0.01, 0.08),
        ),
        Obb::new(
            Vector3::new(-0.45, 0.35, -0.22),
            *rz(-30.0).matrix(),
            Vector3::new(0.2, 0.2, 0.02),
        ),
    ];
    assert!(!model.check(&mut data, &q_free, &env, 0.005));
    c.bench_function("collision_check", |b| {
        b.iter(|| model.check(&mut data, black_box(&q_free), black_box(&env), 0.005))
    });
}

type State = ([f64; 6], [f64; 6], [f64; 6]);

/// `n` states uniform within the joint limits and +-the velocity and acceleration limits, from a
/// 64-bit LCG (Knuth's MMIX constants) seeded with `seed`: deterministic, no dev-dependency.
fn varied_states(r: &Robot, n: usize, seed: u64) -> Vec<State> {
    let mut s = seed;
    let mut unit = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let mut q = [0.0; 6];
            let mut qd = [0.0; 6];
            let mut qdd = [0.0; 6];
            for (k, j) in r.joints.iter().enumerate() {
                let l = &j.limits;
                q[k] = l.q_min + (l.q_max - l.q_min) * unit();
                qd[k] = l.velocity * (2.0 * unit() - 1.0);
                qdd[k] = l.acceleration * (2.0 * unit() - 1.0);
            }
            (q, qd, qdd)
        })
        .collect()
}

/// The dense check of a 60 s, 6-joint trajectory at 1 kHz (60 001 samples, every limit and the
/// current with the arm's dynamics): all cores, and one thread.
fn trajectory_benches(c: &mut Criterion) {
    use cubearm::planner::{JointLimits, Limits};
    use cubearm::spline::Spline;
    use cubearm::trajectory::{dense_check, dense_check_threads, Trajectory};
    let r = Robot::powercube6();
    // 21 via-points of a random walk within the limits, 22 intervals over 60 s
    let mut s = 0x7ea1u64;
    let mut unit = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let m = 20;
    let mut via = nalgebra::DMatrix::<f64>::zeros(m + 1, 6);
    for p in 1..=m {
        for (j, joint) in r.joints.iter().enumerate() {
            let step = 0.6 * (2.0 * unit() - 1.0);
            via[(p, j)] =
                (via[(p - 1, j)] + step).clamp(joint.limits.q_min * 0.8, joint.limits.q_max * 0.8);
        }
    }
    let spline = Spline::new(&via, &vec![60.0 / (m + 2) as f64; m + 2]).unwrap();
    let traj = Trajectory::from(&spline);
    let joints = (0..r.dof())
        .map(|k| {
            let (l, m) = (&r.joints[k].limits, r.motor(k).unwrap());
            JointLimits {
                velocity: l.velocity,
                acceleration: l.acceleration,
                jerk: l.jerk,
                position_min: l.q_min,
                position_max: l.q_max,
                i_gap: m.igap,
                kb: m.kb,
                km: m.km,
                gear: m.gear_ratio,
            }
        })
        .collect();
    let limits = Limits::new(joints, 25.0).unwrap();
    let samples = dense_check(&traj, &limits, &r, 1000.0).unwrap().samples;
    let mut g = c.benchmark_group("dense_check_60s");
    g.throughput(Throughput::Elements((samples * 6) as u64)); // joint-samples
    g.bench_function("all_cores", |b| {
        b.iter(|| dense_check(black_box(&traj), &limits, &r, 1000.0).unwrap())
    });
    g.bench_function("one_thread", |b| {
        b.iter(|| dense_check_threads(black_box(&traj), &limits, &r, 1000.0, 1).unwrap())
    });
    g.finish();
}

/// The numerical IK from the middle of the joint box (a start that knows nothing of the target)
/// to the first solution (what `ik::ik_nearest` runs for an arm of the numerical class), on the
/// core model, 200 poses of uniform random configurations (fixed seed): the 7-joint Panda and
/// xArm7, the UR5 without its closed form. And the UR5's closed form through the dispatch, all
/// solutions within [-pi, pi].
fn ik_benches(c: &mut Criterion) {
    use cubearm::ik::{flange_target, numerical, NumericalOptions};
    use ik_common::{middle, panda, ur5, xarm7, Lcg};
    let opts = NumericalOptions::default();
    let mut g = c.benchmark_group("ik_numerical");
    for (arm, seed) in [(panda(), 1), (xarm7(), 2), (ur5(), 3)] {
        let robot = arm.robot();
        let mut rng = Lcg(seed);
        let poses: Vec<_> = (0..200)
            .map(|_| flange_target(&robot, &arm.fk(&rng.q(&arm))))
            .collect();
        let q_ref = middle(&arm);
        let mut q = vec![0.0; arm.rows.len()];
        g.throughput(Throughput::Elements(poses.len() as u64));
        g.bench_function(arm.name, |b| {
            b.iter(|| {
                let mut solved = 0;
                for p in black_box(&poses) {
                    solved += numerical::nearest_into(robot.model(), p, &q_ref, &opts, &mut q)
                        .is_ok() as usize;
                }
                solved
            })
        });
    }
    g.finish();
    let mut arm = ur5();
    arm.lo = vec![-std::f64::consts::PI; 6];
    arm.hi = vec![std::f64::consts::PI; 6];
    let robot = arm.robot();
    let mut rng = Lcg(4);
    let poses: Vec<_> = (0..1000).map(|_| arm.fk(&rng.q(&arm))).collect();
    let mut out = ik::IkSolutions::with_capacity(6, 16);
    let mut g = c.benchmark_group("ik_three_parallel");
    g.throughput(Throughput::Elements(poses.len() as u64));
    g.bench_function("ur5_1000_poses", |b| {
        b.iter(|| {
            let mut n = 0;
            for p in black_box(&poses) {
                n += ik::ik_into(&robot, p, &[0.0; 6], &mut out).count();
            }
            n
        })
    });
    g.finish();
}

criterion_group!(core, benches, trajectory_benches, ik_benches);
criterion_main!(core);
