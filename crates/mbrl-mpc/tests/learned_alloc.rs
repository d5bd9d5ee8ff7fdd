//! Learned dynamics allocate nothing per step after warm-up (with a regressor that does
//! not: `mbrl-uncertainty`'s probabilistic networks and ensembles of them), and neither
//! does a whole plan through them with particles; shown with a counting global
//! allocator.
//!
//! The allocator counts the allocations of the test's thread and of its rayon pool's
//! workers, not those of the test harness's own threads; this file holds a single test
//! so that no other test runs beside it. The unsafe code is the `GlobalAlloc` impl this
//! measurement needs.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use mbrl_core::control::{Dynamics, SampledDynamics};
use mbrl_core::descent::LearningRate;
use mbrl_core::model::ProbabilisticRegressor;
use mbrl_core::replay::{DynamicsTarget, Transition, dynamics_dataset};
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::Pendulum;
use mbrl_mpc::rollout::{ParticleConfig, TrajectorySampling};
use mbrl_mpc::{LearnedConfig, LearnedDynamics, Mpc, MpcConfig, ShootingCem, ShootingCemConfig};
use mbrl_uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl_uncertainty::nn::{Layer, PnnConfig};
use rand::RngExt;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Whether this thread's allocations count: the test's thread and the workers of its
    /// rayon pool (marked by the pool's start handler), not the test harness's own
    /// threads, whose first blocking wait allocates at a moment of their choosing.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

/// Counts the calling thread's allocations from now on.
fn count_this_thread() {
    COUNTED.with(|c| c.set(true));
}

struct Counting;

// SAFETY: forwards to the system allocator; it reads a thread-local `Cell` with a const
// initialiser (no allocation, no destructor) and bumps an atomic counter.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTED.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTED.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    f();
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

fn fitted<M: ProbabilisticRegressor>(model: M) -> LearnedDynamics<M> {
    let p = Pendulum::new();
    let mut rng = rng_from_seed(0);
    let mut transitions = Vec::new();
    for _ in 0..200 {
        let s = vec![rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
        let a = vec![rng.random_range(-2.0..2.0)];
        let mut next = vec![0.0; 2];
        p.step(&s, &a, &mut next);
        transitions.push(Transition {
            state: s,
            action: a,
            reward: 0.0,
            next_state: next,
            terminal: false,
        });
    }
    let data = dynamics_dataset(&transitions, DynamicsTarget::Delta).unwrap();
    let config = LearnedConfig {
        angles: vec![0],
        ..LearnedConfig::default()
    };
    let mut learned = LearnedDynamics::new(model, 2, 1, config)
        .unwrap()
        .with_bounds(mbrl_core::control::Bounds::uniform(1, -2.0, 2.0).unwrap())
        .unwrap();
    learned.fit(&data, &mut rng).unwrap();
    learned
}

#[test]
fn steps_and_plans_through_learned_networks_allocate_nothing_when_warm() {
    count_this_thread();
    // With `parallel`, plan from inside a rayon pool: calls from outside one go through
    // rayon's global injector, which allocates (see `tests/alloc.rs`).
    #[cfg(feature = "parallel")]
    {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .start_handler(|_| count_this_thread())
            .build()
            .unwrap();
        // Every worker started (their start-up allocations are not a plan's).
        pool.broadcast(|_| ());
        // The planning helpers held, as in `tests/alloc.rs`.
        pool.install(|| mbrl_mpc::team::with_helpers(check));
    }
    #[cfg(not(feature = "parallel"))]
    check();
}

fn check() {
    let net = PnnConfig {
        max_epochs: 5,
        learning_rate: LearningRate::Constant(3e-3),
        ..PnnConfig::with_hidden(vec![Layer::silu(16); 2])
    }
    .build()
    .unwrap();
    let single = fitted(net.clone());
    let ensemble = fitted(Ensemble::new(EnsembleConfig::default(), net).unwrap());
    assert_eq!(ensemble.n_members(), 5);

    let rows = 300;
    let mut rng = rng_from_seed(1);
    let states: Vec<f64> = (0..2 * rows).map(|_| rng.random_range(-3.0..3.0)).collect();
    let actions: Vec<f64> = (0..rows).map(|_| rng.random_range(-2.0..2.0)).collect();
    let members: Vec<usize> = (0..rows).map(|i| (i * 3 + 1) % 5).collect();
    let zeros = vec![0; rows];
    let mut next = vec![0.0; 2 * rows];
    // Warm-up: the first batch of this size fills the pools.
    single.step_batch(&states, &actions, &mut next);
    single.sample_step_batch(&zeros, &states, &actions, &mut next, &mut rng);
    ensemble.sample_step_batch(&members, &states, &actions, &mut next, &mut rng);
    let n = count(|| {
        for _ in 0..10 {
            single.step_batch(&states, &actions, &mut next);
            single.sample_step_batch(&zeros, &states, &actions, &mut next, &mut rng);
            single.step(&states[..2], &actions[..1], &mut next[..2]);
            ensemble.sample_step_batch(&members, &states, &actions, &mut next, &mut rng);
            // Smaller batches reuse the same buffers.
            ensemble.sample_step_batch(
                &members[..7],
                &states[..14],
                &actions[..7],
                &mut next[..14],
                &mut rng,
            );
        }
    });
    assert!(next.iter().all(|v| v.is_finite()));
    assert_eq!(n, 0, "allocations in warm batched steps");

    // A whole plan: CEM through the ensemble with 5 particles per candidate, TS-infinity.
    let h = 15;
    let cem = ShootingCem::new(
        h,
        ShootingCemConfig {
            population: 100,
            elites: 10,
            ..ShootingCemConfig::default()
        },
    )
    .unwrap();
    let particles = ParticleConfig {
        particles: 5,
        sampling: TrajectorySampling::Infinity,
        risk: 0.0,
    };
    let config = MpcConfig {
        horizon: h,
        iterations: 3,
        ..MpcConfig::default()
    };
    let p = Pendulum::new();
    let mut mpc = Mpc::with_particles(ensemble, p.clone(), cem, config, particles).unwrap();
    let (mut x, mut u, mut x1) = (Pendulum::hanging_down(), [0.0], [0.0; 2]);
    for _ in 0..2 {
        mpc.act_into(&x, &mut u, &mut rng).unwrap();
        p.step(&x, &u, &mut x1);
        x = x1;
    }
    let plans = 50;
    let n = count(|| {
        for _ in 0..plans {
            mpc.act_into(&x, &mut u, &mut rng).unwrap();
            p.step(&x, &u, &mut x1);
            x = x1;
        }
    });
    assert_eq!(mpc.last_stats().non_finite, 0);
    println!("{n} allocations in {plans} warm plans");
    #[cfg(not(feature = "parallel"))]
    assert_eq!(
        n, 0,
        "allocations in {plans} warm plans through the learned ensemble"
    );
    // With `parallel` the blocks of a population run on two threads, and the model's
    // buffer pools (the adapter's and each network's) hold one set of buffers per
    // thread predicting at the same time: the first time both threads predict at once,
    // a pool makes its second set (and may grow it once, from the last partial block's
    // size to a full block's). That happens once per pool (2 threads, 6 pools, a dozen
    // or so buffers per set), whenever it happens, and never again (measured: 18 to 64
    // in 50 plans); a plan that allocated per prediction would make hundreds per plan.
    #[cfg(feature = "parallel")]
    assert!(n <= 300, "{n} allocations in {plans} warm plans");
}
