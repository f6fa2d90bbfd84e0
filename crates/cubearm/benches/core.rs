//! Criterion benches of the hot paths: `cargo bench -p cubearm`.
use criterion::{criterion_group, criterion_main, Criterion};
use cubearm::{dynamics, ik, kinematics, Robot};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let r = Robot::powercube6();
    let q = [0.3, -0.8, -1.1, 0.4, 0.9, -0.2];
    let qd = [0.5, -0.3, 0.2, 1.0, -0.7, 0.4];
    let qdd = [1.0, 2.0, -1.5, 0.5, 3.0, -2.0];
    let pose = kinematics::fk(&r, &q);
    c.bench_function("fk", |b| b.iter(|| kinematics::fk(&r, black_box(&q))));
    c.bench_function("jacobian", |b| {
        b.iter(|| kinematics::jacobian(&r, black_box(&q)))
    });
    let mut out = Vec::with_capacity(16);
    c.bench_function("ik_all_solutions", |b| {
        b.iter(|| ik::ik_into(&r, black_box(&pose), &[0.0; 6], &mut out))
    });
    c.bench_function("rnea", |b| {
        b.iter(|| dynamics::rnea(&r, black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    c.bench_function("crba", |b| {
        b.iter(|| dynamics::mass_matrix(&r, black_box(&q)))
    });
    c.bench_function("forward_dynamics", |b| {
        b.iter(|| dynamics::forward_dynamics(&r, black_box(&q), black_box(&qd), black_box(&qdd)))
    });
}

criterion_group!(core, benches);
criterion_main!(core);
