//! Benchmarks of `mbrl-mcts`, on the task of the peers (`treant` and `mcts` in
//! `../shared/peers/rust`, the pure-Python UCT of `../shared/peers/python/mcts_bench.py`):
//! UCT with c = sqrt(2) and uniformly random rollouts from the empty board, one node
//! added per simulation, no transposition table. The figures and the side-by-side
//! comparisons are in `docs/BENCHMARKS.md` (section `mbrl-mcts`).
//!
//! ```text
//! cargo bench --bench mcts                                   # one thread
//! RAYON_NUM_THREADS=1 cargo bench --bench mcts --features parallel -- parallel
//! RAYON_NUM_THREADS=2 cargo bench --bench mcts --features parallel -- parallel
//! cargo bench --bench mcts -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! Criterion's throughput is in simulations ("elements") per second. `fresh` times a
//! search with a new searcher (the arena grows during the search, as the peers' trees
//! do; building the searcher and dropping the tree are outside the timing, as in the
//! peers' benchmark); `warm` reuses one searcher whose arena has already grown.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use mbrl::core::game::Game;
use mbrl::core::seed::rng_from_seed;
use mbrl::envs::{ConnectFour, TicTacToe};
use mbrl::mcts::{Mcts, MctsConfig};

fn uct_group<G>(c: &mut Criterion, name: &str, root: G)
where
    G: Game + PartialEq + Send + 'static,
    G::Move: Send,
{
    let mut group = c.benchmark_group(name);
    for sims in [10_000u32, 100_000] {
        let config = MctsConfig::uct().with_simulations(sims);
        group.throughput(Throughput::Elements(u64::from(sims)));
        group.bench_function(format!("uct_{}k_fresh", sims / 1000), |b| {
            let mut rng = rng_from_seed(0);
            b.iter_batched(
                || Mcts::<G>::new(config.clone()).unwrap(),
                |mut mcts| {
                    let mv = mcts.search(&root, &mut rng).unwrap().best_move();
                    black_box(mv);
                    mcts
                },
                BatchSize::PerIteration,
            )
        });
        group.bench_function(format!("uct_{}k_warm", sims / 1000), |b| {
            let mut rng = rng_from_seed(0);
            let mut mcts = Mcts::<G>::new(config.clone()).unwrap();
            b.iter(|| {
                mcts.clear();
                black_box(mcts.search(&root, &mut rng).unwrap().best_move())
            })
        });
    }
    group.finish();
}

fn tictactoe(c: &mut Criterion) {
    uct_group(c, "mcts_tictactoe", TicTacToe::new());
}

fn connect_four(c: &mut Criterion) {
    uct_group(c, "mcts_connect4", ConnectFour::new());
}

/// Root parallelism: 2 trees of 50,000 simulations each (100,000 in all), on rayon's
/// global pool, whose size is set by `RAYON_NUM_THREADS` (run the group once with 1 and
/// once with 2; the result of a search is the same on both). The throughput ratio is
/// the parallel speed-up.
#[cfg(feature = "parallel")]
fn parallel(c: &mut Criterion) {
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "default".into());
    let mut group = c.benchmark_group("mcts_parallel");
    let config = MctsConfig {
        trees: 2,
        ..MctsConfig::uct().with_simulations(100_000)
    };
    group.throughput(Throughput::Elements(100_000));
    group.bench_function(format!("tictactoe_2_trees_{threads}_threads"), |b| {
        let mut rng = rng_from_seed(0);
        let mut mcts = Mcts::<TicTacToe>::new(config.clone()).unwrap();
        b.iter(|| {
            mcts.clear();
            black_box(
                mcts.search(&TicTacToe::new(), &mut rng)
                    .unwrap()
                    .best_move(),
            )
        })
    });
    group.bench_function(format!("connect4_2_trees_{threads}_threads"), |b| {
        let mut rng = rng_from_seed(0);
        let mut mcts = Mcts::<ConnectFour>::new(config.clone()).unwrap();
        b.iter(|| {
            mcts.clear();
            black_box(
                mcts.search(&ConnectFour::new(), &mut rng)
                    .unwrap()
                    .best_move(),
            )
        })
    });
    group.finish();
}

#[cfg(not(feature = "parallel"))]
fn parallel(_: &mut Criterion) {}

criterion_group!(benches, tictactoe, connect_four, parallel);
criterion_main!(benches);
