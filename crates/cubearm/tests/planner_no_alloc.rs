//! `Problem::evaluate` allocates nothing after the first call (counting global allocator).

mod common;

use common::{test_limits, TestDyn};
use cubearm::planner::{CurrentMode, Options, Problem, Weights};
use nalgebra::DMatrix;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn evaluate_does_not_allocate() {
    // the counter works
    let a0 = ALLOCS.load(Ordering::Relaxed);
    std::hint::black_box(vec![1u8; 16]);
    assert!(ALLOCS.load(Ordering::Relaxed) > a0);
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
        let before = ALLOCS.load(Ordering::Relaxed);
        for _ in 0..3 {
            p.evaluate(&h2).unwrap();
            p.evaluate(&h1).unwrap();
        }
        let after = ALLOCS.load(Ordering::Relaxed);
        assert_eq!(
            after - before,
            0,
            "{mode:?}: {} allocations",
            after - before
        );
    }
}
