//! A counting global allocator shows that annealing steps on real vectors, genetic
//! algorithm generations and CMA-ES generations (eigendecompositions included) allocate
//! nothing once their buffers have grown.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mbrl_core::control::Bounds;
use mbrl_core::optim::Minimizer;
use mbrl_core::seed::rng_from_seed;
use mbrl_optim::test_functions::{Rastrigin, Rosenbrock};
use mbrl_optim::{
    AnnealConfig, Cmaes, CmaesConfig, GaConfig, GaussianAnnealing, GaussianConfig, GeneticAlgorithm,
};

struct Counting;

thread_local! {
    /// Allocations made on this thread: the work measured runs on the test's own thread
    /// (faer with `Par::Seq`), and the harness's other threads stay out of the count.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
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

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn steps_and_generations_allocate_nothing_after_warm_up() {
    let mut rng = rng_from_seed(0);

    let f = Rastrigin::new(10).unwrap();
    let bounds = Bounds::uniform(10, -5.12, 5.12).unwrap();
    let mut sa = GaussianAnnealing::new(
        AnnealConfig::default(),
        GaussianConfig::default(),
        vec![1.0; 10],
        Some(bounds.clone()),
    )
    .unwrap();
    for _ in 0..10 {
        sa.step(&f, &mut rng).unwrap();
    }
    let n = allocations(|| {
        for _ in 0..10_000 {
            sa.step(&f, &mut rng).unwrap();
        }
    });
    assert_eq!(n, 0, "annealing: {n} allocations in 10,000 steps");

    let mut ga = GeneticAlgorithm::uniform(GaConfig::default(), bounds).unwrap();
    for _ in 0..5 {
        ga.iterate(&f, &mut rng).unwrap();
    }
    let n = allocations(|| {
        for _ in 0..500 {
            ga.iterate(&f, &mut rng).unwrap();
        }
    });
    assert_eq!(
        n, 0,
        "genetic algorithm: {n} allocations in 500 generations"
    );

    let f = Rosenbrock::new(10).unwrap();
    let mut es = Cmaes::new(CmaesConfig::default(), vec![0.0; 10]).unwrap();
    for _ in 0..5 {
        es.iterate(&f, &mut rng).unwrap();
    }
    let n = allocations(|| {
        for _ in 0..300 {
            es.iterate(&f, &mut rng).unwrap();
        }
    });
    assert_eq!(n, 0, "CMA-ES: {n} allocations in 300 generations");
}
