//! Batched prediction of a warm probabilistic network allocates nothing: counted with a
//! global allocator, for the pooled `&self` path (the trait methods), for per-member
//! prediction, and for the caller's own workspace.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mbrl_core::data::Dataset;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::nn::{Layer, PnnConfig};
use rand::RngExt;

struct Counting;

thread_local! {
    /// Allocations made on this thread: the work measured runs on the test's own thread
    /// (faer with `Par::Seq`), and the harness's other threads stay out of the count.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn warm_prediction_allocates_nothing() {
    // A dynamics-shaped network: (state 3, action 1) -> change of state 3.
    let mut rng = rng_from_seed(4);
    let n = 300;
    let x: Vec<f64> = (0..4 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let y: Vec<f64> = x
        .chunks_exact(4)
        .flat_map(|r| [r[0] * r[3], r[1] - r[2], (r[0] + r[1]).sin()])
        .collect();
    let data = Dataset::new(x, y, 4, 3).unwrap();
    let mut net = PnnConfig {
        max_epochs: 3,
        ..PnnConfig::with_hidden(vec![Layer::silu(200); 2])
    }
    .build()
    .unwrap();
    net.fit(&data, &mut rng).unwrap();

    // 1000 rows: four blocks of 256 (the last partial).
    let rows = 1000;
    let inputs: Vec<f64> = (0..4 * rows).map(|_| rng.random_range(-1.0..1.0)).collect();
    let (mut mean, mut epi, mut ale) = (
        vec![0.0; 3 * rows],
        vec![0.0; 3 * rows],
        vec![0.0; 3 * rows],
    );
    let mut var = vec![0.0; 3 * rows];
    let mut ws = net.workspace().unwrap();
    // Warm-up: the pool makes its workspace, faer its thread-local packing buffers.
    net.predict_var_into(&inputs, &mut mean, &mut epi, &mut ale)
        .unwrap();
    net.predict_with(&mut ws, &inputs, &mut mean, &mut var)
        .unwrap();

    let before = allocations();
    for _ in 0..5 {
        net.predict_var_into(&inputs, &mut mean, &mut epi, &mut ale)
            .unwrap();
        net.predict_into(&inputs, &mut mean).unwrap();
        net.predict_member_into(0, &inputs, &mut mean, &mut var)
            .unwrap();
        // A smaller batch reuses the same buffers.
        net.predict_var_into(
            &inputs[..40],
            &mut mean[..30],
            &mut epi[..30],
            &mut ale[..30],
        )
        .unwrap();
        net.predict_with(&mut ws, &inputs, &mut mean, &mut var)
            .unwrap();
    }
    let after = allocations();
    assert_eq!(after - before, 0, "{} allocations", after - before);
    assert!(mean.iter().chain(&ale).all(|v| v.is_finite()));
    assert_eq!(ale, var);
}
