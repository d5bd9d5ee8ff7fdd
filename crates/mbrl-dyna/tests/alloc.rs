//! No allocation per planning update, shown with a counting global allocator.
//!
//! The allocator counts allocations made on the current thread only (a const-initialised
//! thread-local counter), so the test harness's other threads do not disturb the count.
//! The unsafe code is the `GlobalAlloc` impl this measurement needs; the library itself
//! is `#![forbid(unsafe_code)]`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mbrl_core::mdp::FiniteMdp;
use mbrl_core::seed::rng_from_seed;
use mbrl_dyna::experiment::run_episodes;
use mbrl_dyna::{
    DynaQ, DynaQConfig, DynaQPlus, DynaQPlusConfig, PrioritizedSweeping, PrioritizedSweepingConfig,
    SampleModel, TabularAgent,
};
use mbrl_envs::{Chain, GridMaze};

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

struct Counting;

// SAFETY: forwards to the system allocator; the counter is a thread-local `Cell` with
// a const initialiser, which neither allocates nor registers a destructor.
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
    ALLOCATIONS.with(|c| c.get())
}

/// Allocations made by `f`.
fn count<T>(f: impl FnOnce() -> T) -> (u64, T) {
    let before = allocations();
    let out = f();
    (allocations() - before, out)
}

/// Real steps on `mdp` with no recording (episodes restart at the initial state).
fn real_steps<A: TabularAgent, M: FiniteMdp>(agent: &mut A, mdp: &M, steps: usize, seed: u64) {
    let mut rng = rng_from_seed(seed);
    let mut s = mdp.initial_state(&mut rng);
    for _ in 0..steps {
        let a = agent.choose(s, &mut rng);
        let step = mdp.step(&s, &a, &mut rng);
        agent.learn(s, a, &step, &mut rng).unwrap();
        s = if step.terminal {
            mdp.initial_state(&mut rng)
        } else {
            step.next
        };
    }
}

#[test]
fn planning_allocates_nothing() {
    let maze = GridMaze::dyna_maze();
    let mut rng = rng_from_seed(3);

    // Dyna-Q: warm up (the model learns its pairs), then 200,000 planning updates.
    let config = DynaQConfig {
        planning_steps: 50,
        ..Default::default()
    };
    let mut dq = DynaQ::for_mdp(config, &maze).unwrap();
    run_episodes(&mut dq, &maze, 5, 100_000, &mut rng).unwrap();
    let (n, made) = count(|| dq.plan(200_000, &mut rng));
    assert_eq!(
        (n, made),
        (0, 200_000),
        "Dyna-Q planning allocated {n} times"
    );
    // Whole real steps (act, learn, 50 planning updates each) allocate only when the
    // model meets a new pair or state (a push onto its lists, amortised).
    use mbrl_dyna::Model;
    let (pairs, states) = (
        dq.model().seen_pairs().len(),
        dq.model().seen_states().len(),
    );
    let (n, ()) = count(|| real_steps(&mut dq, &maze, 2_000, 11));
    let new = dq.model().seen_pairs().len() - pairs + dq.model().seen_states().len() - states;
    println!("2000 real steps of Dyna-Q (n = 50): {n} allocations, {new} new pairs and states");
    assert!(
        n as usize <= new,
        "Dyna-Q real steps allocated {n} times for {new} new entries"
    );

    // Dyna-Q+ (visited states, untried actions, bonus).
    let mut plus = DynaQPlus::for_mdp(DynaQPlusConfig::default(), &maze).unwrap();
    run_episodes(&mut plus, &maze, 5, 100_000, &mut rng).unwrap();
    let (n, made) = count(|| plus.plan(200_000, &mut rng));
    assert_eq!(
        (n, made),
        (0, 200_000),
        "Dyna-Q+ planning allocated {n} times"
    );

    // Prioritized sweeping: the queue and the predecessor lists are sized already.
    let mut ps = PrioritizedSweeping::for_mdp(PrioritizedSweepingConfig::default(), &maze).unwrap();
    run_episodes(&mut ps, &maze, 3, 100_000, &mut rng).unwrap();
    // Refill the queue with real steps, then sweep it.
    real_steps(&mut ps, &maze, 500, 12);
    let (n, made) = count(|| ps.plan(1_000_000, &mut rng));
    assert_eq!(
        n, 0,
        "prioritized sweeping allocated {n} times in {made} updates"
    );
    assert!(made > 0, "the queue was empty: nothing was measured");

    // The sample model on a stochastic world.
    let chain = Chain::new().with_slip(0.3).unwrap();
    let model = SampleModel::new(chain.n_states(), chain.n_actions()).unwrap();
    let mut sq = DynaQ::with_model(DynaQConfig::default(), model).unwrap();
    run_episodes(&mut sq, &chain, 50, 100_000, &mut rng).unwrap();
    let (n, made) = count(|| sq.plan(100_000, &mut rng));
    assert_eq!(
        (n, made),
        (0, 100_000),
        "sample-model planning allocated {n} times"
    );
}
