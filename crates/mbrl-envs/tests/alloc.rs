//! Stepping allocates nothing: a counting global allocator sees no allocation while the
//! control systems, the games and the tabular MDPs are stepped (after the caller's
//! buffers exist).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use mbrl_core::control::{Cost, Dynamics, SampledDynamics};
use mbrl_core::game::Game;
use mbrl_core::mdp::{Mdp, TabularModel};
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::{
    Chain, ConnectFour, DoubleIntegrator, GridMaze, LinearSystem1D, PendulumConfig, TicTacToe,
};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The allocations made on this thread by `f`.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn stepping_allocates_nothing() {
    // The counter sees allocations: a fresh vector is one.
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
    let mut rng = rng_from_seed(0);
    let di = DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(-1.0, 1.0)
        .unwrap();
    let pendulum = PendulumConfig {
        noise_std: 0.01,
        ..Default::default()
    }
    .build()
    .unwrap();
    let states = vec![0.5; 2 * 64];
    let actions = vec![0.3; 64];
    let mut next = vec![0.0; 2 * 64];
    let mut x = [1.0, 0.0];
    let mut y = [0.0; 2];
    let n = allocations(|| {
        let mut total = 0.0;
        for _ in 0..1000 {
            di.step(&x, &[0.5], &mut y);
            total += di.stage_cost(&y, &[0.5]);
            pendulum.sample_step(0, &y, &[1.0], &mut x, &mut rng);
            total += pendulum.stage_cost(&x, &[1.0]);
        }
        di.step_batch(&states, &actions, &mut next);
        pendulum.step_batch(&states, &actions, &mut next);
        assert!(total.is_finite());
    });
    assert_eq!(n, 0, "control systems allocated");

    let mut moves = Vec::with_capacity(9);
    let n = allocations(|| {
        for _ in 0..100 {
            let mut t = TicTacToe::new();
            while !t.is_over() {
                t.legal_moves(&mut moves);
                t.play(moves[0]);
            }
            let mut c = ConnectFour::new();
            while !c.is_over() {
                c.legal_moves(&mut moves);
                c.play(moves[moves.len() / 2]);
            }
        }
    });
    assert_eq!(n, 0, "games allocated");

    let maze = GridMaze::dyna_maze();
    let chain = Chain::new().with_slip(0.2).unwrap();
    let linear = LinearSystem1D::new();
    let mut branches = Vec::with_capacity(4);
    let n = allocations(|| {
        let (mut s, mut c, mut l) = (maze.start(), 0, 0.0);
        for i in 0..1000 {
            s = maze.step(&s, &(i % 4), &mut rng).next;
            maze.branches(s, i % 4, &mut branches);
            c = chain.step(&c, &Chain::RIGHT, &mut rng).next % 2;
            chain.branches(c, Chain::LEFT, &mut branches);
            l = linear.step(&l, &1.0, &mut rng).next;
        }
        assert!(l.is_finite());
    });
    assert_eq!(n, 0, "MDPs allocated");
}
