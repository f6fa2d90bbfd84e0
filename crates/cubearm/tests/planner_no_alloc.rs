//! `Problem::evaluate` allocates nothing after the first call (counting global allocator).

mod common;

use common::{test_limits, TestDyn};
use cubearm::planner::{CurrentMode, Options, Problem, Weights};
use nalgebra::DMatrix;

mod alloc_count;
use alloc_count::allocations;

#[test]
fn evaluate_does_not_allocate() {
    // the counter works
    let a0 = allocations();
    std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > a0);
    let via = DMatrix::from_fn(8, 6, |p, j| (0.7 * p as f64 + 1.3 * j as f64).sin());
    for mode in [
        CurrentMode::Candidates,
        CurrentMode::Dense { samples: 9 },
        CurrentMode::Off,
    ] {
        let opts = Options {
            abs_torque: true,
            current: mode,
            ..Default::default()
        };
        let mut p =
            Problem::new(&via, test_limits(6), Weights::default(), opts, TestDyn(6)).unwrap();
        let h1 = vec![0.7; 9];
        let h2: Vec<f64> = (0..9).map(|i| 0.4 + 0.1 * i as f64).collect();
        p.evaluate(&h1).unwrap();
        let before = allocations();
        for _ in 0..3 {
            p.evaluate(&h2).unwrap();
            p.evaluate(&h1).unwrap();
        }
        let after = allocations();
        assert_eq!(
            after - before,
            0,
            "{mode:?}: {} allocations",
            after - before
        );
    }
}
