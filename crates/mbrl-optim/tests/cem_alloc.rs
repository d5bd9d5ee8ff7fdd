//! The CEM loop allocates nothing per generation after the first: shown with a counting
//! global allocator. This file is its own test binary, so the allocator does not see the
//! other tests; its single test runs alone in this process.
//!
//! (`unsafe` is needed to implement `GlobalAlloc`; the library itself forbids it.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mbrl_core::control::Bounds;
use mbrl_core::optim::{AskTell, Minimizer, Objective};
use mbrl_core::seed::rng_from_seed;
use mbrl_optim::test_functions::Sphere;
use mbrl_optim::{BoundHandling, Cem, CemConfig, CemSolution, Covariance, Elites};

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

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// Allocations made by generations 2..=`generations` of `cem` on `f`.
fn allocations_after_the_first<O: Objective>(cem: &mut Cem, f: &O, generations: usize) -> u64 {
    let mut rng = rng_from_seed(0);
    cem.iterate(f, &mut rng).unwrap();
    let before = allocations();
    for _ in 1..generations {
        cem.iterate(f, &mut rng).unwrap();
    }
    allocations() - before
}

#[test]
fn cem_generations_after_the_first_allocate_nothing() {
    let f1 = mbrl_core::optim::from_fn(1, |a: &[f64]| (a[0] - 2.0).powi(2));
    let sphere = Sphere::new(20).unwrap();
    let configs = [
        (
            "1-D worked example",
            CemConfig {
                population: 20,
                elites: Elites::Count(5),
                ..CemConfig::default()
            },
            1,
        ),
        (
            "diagonal, quantile elites, iCEM, elite mean",
            CemConfig {
                population: 100,
                elites: Elites::Quantile(0.1),
                keep_elites: 0.3,
                solution: CemSolution::EliteMean,
                min_std: 1e-3,
                ..CemConfig::default()
            },
            20,
        ),
        (
            "truncated normal in a box",
            CemConfig {
                bounds: Some(Bounds::uniform(20, -1.0, 2.0).unwrap()),
                bound_handling: BoundHandling::TruncatedNormal,
                ..CemConfig::default()
            },
            20,
        ),
        (
            "full covariance (faer Cholesky) with clipping",
            CemConfig {
                covariance: Covariance::Full,
                elites: Elites::Count(30),
                bounds: Some(Bounds::uniform(20, -1.0, 2.0).unwrap()),
                ..CemConfig::default()
            },
            20,
        ),
    ];
    for (name, config, d) in configs {
        let mut cem = Cem::isotropic(config, &vec![1.5; d], 1.0).unwrap();
        let n = if d == 1 {
            allocations_after_the_first(&mut cem, &f1, 50)
        } else {
            allocations_after_the_first(&mut cem, &sphere, 50)
        };
        assert_eq!(n, 0, "{name}: {n} allocations in 49 generations");
        assert_eq!(cem.generations(), 50);
    }
    // The counter does count: building a solver allocates its buffers (all of them,
    // up front: the first generation then allocates nothing either).
    let before = allocations();
    let mut cem = Cem::isotropic(CemConfig::default(), &[0.0; 20], 1.0).unwrap();
    assert!(allocations() > before);
    let before = allocations();
    cem.iterate(&sphere, &mut rng_from_seed(1)).unwrap();
    assert_eq!(allocations(), before);
    assert!(cem.best().is_some());
}
