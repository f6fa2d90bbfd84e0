//! Batch checks allocate nothing once the scratch is warm (a counting global allocator).

#[path = "collision_common/mod.rs"]
mod common;

use cubearm::collision::{CollisionModel, CollisionOptions, Obb};
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn checks_do_not_allocate() {
    let robot = common::robot();
    let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
    let mut data = model.data();
    let env = [Obb::axis_aligned(
        Vector3::new(0.0, 0.0, 0.3),
        Vector3::new(0.3, 0.3, 0.3),
    )];
    let qs: Vec<[f64; 6]> = (0..1000)
        .map(|i| std::array::from_fn(|j| ((i * 7 + j * 13) % 100) as f64 / 100.0 * 4.0 - 2.0))
        .collect();
    let mut out = Vec::with_capacity(400);
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut hits = 0;
    for q in &qs {
        hits += model.check(&mut data, q, &env, 0.01) as usize;
        model.collisions_into(&mut data, q, &env, 0.01, &mut out);
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0, "allocations during 2000 checks");
    assert!(hits > 0);
}
