//! mbrl and the Rust peers on the same tasks, in one criterion run.
//!
//! One group per task; in each group every peer and ours are functions of the group,
//! and ours is the function named `mbrl` (so `peer / mbrl` is the ratio). The tasks and
//! their parameters are those of the peer programs (`../shared/peers/rust/src/bin/*.rs`)
//! and of our own benches (`benches/mcts.rs`, `benches/optim.rs`,
//! `benches/uncertainty.rs`):
//!
//! - `mcts_tictactoe`: UCT, `c = sqrt 2` (treant's and mcts's `UCTPolicy::new(sqrt 2)`
//!   on +1/0/-1 rewards is UCB1 with `c = sqrt 2` on [0, 1] values), uniformly random
//!   rollouts, one node added per simulation, no transposition table, 10,000
//!   simulations from the empty board on a fresh tree. Building the searcher and
//!   dropping the tree are not timed. Peers: `treant` 0.4.0, `mcts` 0.3.0.
//! - `mcts_connect4`: the same on the 7 x 6 board (treant only; `treant_c4/`).
//! - `anneal_rastrigin`: 2-D Rastrigin in `[-5.12, 5.12]^2`, 100 seeds, x0 uniform in
//!   the box (the same x0 on both sides), each run stopped at f < 1e-3 or 10,000
//!   evaluations; one iteration is the 100 runs. argmin's `SimulatedAnnealing` with the
//!   peer's geometric schedule (`T0 = 1` to `1e-4` over the budget) and Gaussian
//!   neighbour (every coordinate moved by `N(0, T / T0)`, clamped); ours
//!   (`GaussianAnnealing`) with the same schedule and neighbour (reflected into the box),
//!   and, as `mbrl_tuned`, with the settings of `benches/optim.rs`.
//! - `cmaes_rosenbrock`: 10-D Rosenbrock from x0 = 0, sigma0 = 0.5, the default
//!   population (10), stop at f <= 1e-8 (safety cap 1e6 evaluations); one iteration is
//!   the runs of seeds 0..10. Peer: `cmaes` 0.2.2.
//! - `gp`: 1-D, N = 1000, the data of `benches/data/gp_n1000_d1.txt` (scikit-learn's
//!   draws); `fit_fixed` (hyperparameters `C(1) * RBF(0.5) + White(0.01)`, the peers at
//!   the same values as far as they can express them), `predict_mean_std` (mean and
//!   standard deviation, noise included, at the 1000 test points from the fixed model),
//!   `fit_optimized` (each crate's own hyperparameter optimisation: ours L-BFGS from
//!   the fixed values; friedrich's `GaussianProcess::default`; egobox's
//!   `Kriging::params().nugget(0.01)`, COBYLA multistart on rayon's pool). Peers:
//!   `friedrich` 0.6.0, `egobox-gp` 0.37.1.
//!
//! When a group starts, the quality each side reached is printed to stderr (lines
//! starting `quality`): the move chosen, its visits and the tree size; successes and
//! evaluations; the exact log marginal likelihood (at each side's fitted
//! hyperparameters and mean, computed the same way for all) and the test RMSE.
//!
//! ```text
//! cargo bench --manifest-path benches/peers/Cargo.toml
//! cargo bench --manifest-path benches/peers/Cargo.toml -- --warm-up-time 1 --measurement-time 3
//! cargo bench --manifest-path benches/peers/Cargo.toml -- mcts_tictactoe
//! ```

use std::cell::{Cell, RefCell};
use std::f64::consts::{PI, SQRT_2};
use std::hint::black_box;
use std::marker::PhantomData;

use criterion::{
    BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
};

// ---------------------------------------------------------------------------------------
// Shared helpers
// ---------------------------------------------------------------------------------------

/// SplitMix64 (Steele, Lea, Flood 2014): the generator of the peers' rollouts and
/// starting points.
#[derive(Clone, Debug)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn new(seed: u64) -> Self {
        SplitMix64(seed ^ 0x5851_F42D_4C95_7F2D)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `0..n` (multiply-shift).
    fn below(&mut self, n: u32) -> u32 {
        (((self.next_u64() >> 32) * u64::from(n)) >> 32) as u32
    }

    /// Standard normal (Box-Muller, one of the pair).
    fn normal(&mut self) -> f64 {
        let u = 1.0 - self.unit();
        let v = self.unit();
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// A group's quality report, run the first time one of the group's benchmarks starts
/// (so a filtered run does not pay for the reports of the groups it leaves out).
struct Report<F: FnOnce()>(Cell<Option<F>>);

impl<F: FnOnce()> Report<F> {
    fn new(f: F) -> Self {
        Report(Cell::new(Some(f)))
    }

    fn once(&self) {
        if let Some(f) = self.0.take() {
            f()
        }
    }
}

// ---------------------------------------------------------------------------------------
// MCTS: the boards of the peers and their treant / mcts adapters
// ---------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    First,
    Second,
}

/// A two-player board as the peers see it: moves are cells (tic-tac-toe) or columns
/// (connect four), given as the set bits of `free`.
trait PeerBoard: Copy + Default + Send + Sync + 'static {
    /// The moves still open, as a bit mask (ignores whether the game is over).
    fn free(&self) -> u64;
    /// Plays `m` for the side to move.
    fn play(&mut self, m: u8);
    /// Plies played.
    fn plies(&self) -> u8;
    /// `Some(winner)` (None = draw) once the game is over.
    fn result(&self) -> Option<Option<Side>>;

    fn mover(&self) -> Side {
        if self.plies().is_multiple_of(2) {
            Side::First
        } else {
            Side::Second
        }
    }

    fn legal(&self) -> Vec<u8> {
        if self.result().is_some() {
            return Vec::new();
        }
        let mut f = self.free();
        let mut out = Vec::with_capacity(f.count_ones() as usize);
        while f != 0 {
            out.push(f.trailing_zeros() as u8);
            f &= f - 1;
        }
        out
    }

    /// A uniformly random playout to the end; the winner (None = draw).
    fn rollout(mut self, rng: &mut SplitMix64) -> Option<Side> {
        loop {
            if let Some(r) = self.result() {
                return r;
            }
            let mut f = self.free();
            for _ in 0..rng.below(f.count_ones()) {
                f &= f - 1;
            }
            self.play(f.trailing_zeros() as u8);
        }
    }
}

/// 0 in play, 1 first won, 2 second won, 3 draw.
fn decode(r: u8) -> Option<Option<Side>> {
    match r {
        0 => None,
        1 => Some(Some(Side::First)),
        2 => Some(Some(Side::Second)),
        _ => Some(None),
    }
}

/// Tic-tac-toe: cells 0..9 row by row, one 9-bit mask per side.
#[derive(Clone, Copy, Debug, Default)]
struct Ttt {
    marks: [u16; 2],
    plies: u8,
    result: u8,
}

const TTT_LINES: [u16; 8] = [
    0o007, 0o070, 0o700, // rows
    0o111, 0o222, 0o444, // columns
    0o421, 0o124, // diagonals
];

/// Whether `mask` holds a full row, column or diagonal.
fn has_line(mask: u16) -> bool {
    for line in TTT_LINES {
        if mask & line == line {
            return true;
        }
    }
    false
}

impl PeerBoard for Ttt {
    fn free(&self) -> u64 {
        u64::from(0o777 & !(self.marks[0] | self.marks[1]))
    }
    fn play(&mut self, m: u8) {
        let p = usize::from(self.plies % 2);
        self.marks[p] |= 1 << m;
        self.plies += 1;
        let mine = self.marks[p];
        if has_line(mine) {
            self.result = p as u8 + 1;
        } else if self.plies == 9 {
            self.result = 3;
        }
    }
    fn plies(&self) -> u8 {
        self.plies
    }
    fn result(&self) -> Option<Option<Side>> {
        decode(self.result)
    }
}

/// Connect four: a 7-bit column of 6 cells and a guard bit per column, one mask per
/// side; moves are columns 0..7.
#[derive(Clone, Copy, Debug, Default)]
struct C4 {
    marks: [u64; 2],
    heights: [u8; 7],
    plies: u8,
    result: u8,
}

impl PeerBoard for C4 {
    fn free(&self) -> u64 {
        (0..7)
            .filter(|&c| self.heights[c] < 6)
            .fold(0, |m, c| m | 1 << c)
    }
    fn play(&mut self, m: u8) {
        let c = usize::from(m);
        let p = usize::from(self.plies % 2);
        self.marks[p] |= 1 << (7 * c + usize::from(self.heights[c]));
        self.heights[c] += 1;
        self.plies += 1;
        let b = self.marks[p];
        let four = [1, 7, 6, 8].iter().any(|&d| {
            let pairs = b & (b >> d);
            pairs & (pairs >> (2 * d)) != 0
        });
        if four {
            self.result = p as u8 + 1;
        } else if self.plies == 42 {
            self.result = 3;
        }
    }
    fn plies(&self) -> u8 {
        self.plies
    }
    fn result(&self) -> Option<Option<Side>> {
        decode(self.result)
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct Pos<B>(B);

/// The rollout generator of a search thread; every fresh search starts from the same
/// seed, so its rollouts are the same from one iteration to the next.
struct RolloutRng(SplitMix64);

impl Default for RolloutRng {
    fn default() -> Self {
        RolloutRng(SplitMix64::new(1))
    }
}

/// The evaluator: the winner of one random rollout from the new node.
struct Rollouts;

/// treant's search configuration.
struct TreantUct<B>(PhantomData<fn() -> B>);

/// mcts 0.3's search configuration.
struct MctsUct<B>(PhantomData<fn() -> B>);

impl<B: PeerBoard> treant::MCTS for TreantUct<B> {
    type State = Pos<B>;
    type Eval = Rollouts;
    type TreePolicy = treant::tree_policy::UCTPolicy;
    type NodeData = ();
    type TranspositionTable = ();
    type ExtraThreadData = RolloutRng;
    fn rng_seed(&self) -> Option<u64> {
        Some(0)
    }
}

impl<B: PeerBoard> mcts::MCTS for MctsUct<B> {
    type State = Pos<B>;
    type Eval = Rollouts;
    type TreePolicy = mcts::tree_policy::UCTPolicy;
    type NodeData = ();
    type TranspositionTable = ();
    type ExtraThreadData = RolloutRng;
}

/// The game and the evaluator, written once for both crates (their traits are the same).
macro_rules! game_and_evaluator {
    ($k:ident, $spec:ident) => {
        impl<B: PeerBoard> $k::GameState for Pos<B> {
            type Move = u8;
            type Player = Side;
            type MoveList = Vec<u8>;
            fn current_player(&self) -> Side {
                self.0.mover()
            }
            fn available_moves(&self) -> Vec<u8> {
                self.0.legal()
            }
            fn make_move(&mut self, m: &u8) {
                self.0.play(*m)
            }
        }

        impl<B: PeerBoard> $k::Evaluator<$spec<B>> for Rollouts {
            type StateEvaluation = Option<Side>;
            fn evaluate_new_state(
                &self,
                state: &Pos<B>,
                moves: &Vec<u8>,
                handle: Option<$k::SearchHandle<$spec<B>>>,
            ) -> (Vec<()>, Option<Side>) {
                let winner = match handle {
                    Some(mut h) => state.0.rollout(&mut h.thread_data().extra_data.0),
                    // The root, evaluated when the manager is built.
                    None => state.0.rollout(&mut SplitMix64::new(0)),
                };
                (vec![(); moves.len()], winner)
            }
            fn evaluate_existing_state(
                &self,
                state: &Pos<B>,
                existing: &Option<Side>,
                mut handle: $k::SearchHandle<$spec<B>>,
            ) -> Option<Side> {
                // A terminal node revisited keeps its exact value.
                if state.0.result().is_some() {
                    *existing
                } else {
                    state.0.rollout(&mut handle.thread_data().extra_data.0)
                }
            }
            fn interpret_evaluation_for_player(&self, winner: &Option<Side>, p: &Side) -> i64 {
                match winner {
                    None => 0,
                    Some(w) if w == p => 1,
                    Some(_) => -1,
                }
            }
        }
    };
}

game_and_evaluator!(treant, TreantUct);
game_and_evaluator!(mcts, MctsUct);

fn treant_manager<B: PeerBoard>() -> treant::MCTSManager<TreantUct<B>> {
    treant::MCTSManager::new(
        Pos(B::default()),
        TreantUct(PhantomData),
        Rollouts,
        treant::tree_policy::UCTPolicy::new(SQRT_2),
        (),
    )
}

fn mcts_manager<B: PeerBoard>() -> mcts::MCTSManager<MctsUct<B>> {
    mcts::MCTSManager::new(
        Pos(B::default()),
        MctsUct(PhantomData),
        Rollouts,
        mcts::tree_policy::UCTPolicy::new(SQRT_2),
        (),
    )
}

const MCTS_SIMS: u64 = 10_000;

/// One group: treant (and mcts 0.3 when `with_mcts`) against mbrl-mcts from `root`.
fn uct_group<B, G>(c: &mut Criterion, name: &str, root: G, with_mcts: bool)
where
    B: PeerBoard,
    G: mbrl::core::game::Game + PartialEq + Send + 'static,
    G::Move: Send + Into<u64> + Copy,
{
    use mbrl::core::seed::rng_from_seed;
    use mbrl::mcts::{Mcts, MctsConfig};
    let config = MctsConfig::uct().with_simulations(MCTS_SIMS as u32);

    // What each side's search of 10,000 simulations found.
    let quality = Report::new(|| {
        let mut m = treant_manager::<B>();
        m.playout_n(MCTS_SIMS);
        let stats = m.root_child_stats();
        let best = m.best_move().unwrap();
        let visits = stats.iter().find(|s| s.mov == best).map_or(0, |s| s.visits);
        eprintln!(
            "quality {name}/treant: move {best}, {visits} of {MCTS_SIMS} root visits, {} tree nodes",
            m.tree().num_nodes()
        );
        if with_mcts {
            let mut m = mcts_manager::<B>();
            m.playout_n(MCTS_SIMS);
            let best = m.best_move().unwrap();
            let visits = m
                .tree()
                .root_node()
                .moves()
                .find(|mi| *mi.get_move() == best)
                .map_or(0, |mi| mi.visits());
            eprintln!(
                "quality {name}/mcts: move {best}, {visits} of {MCTS_SIMS} root visits, {} tree nodes",
                m.tree().num_nodes()
            );
        }
        let mut ours = Mcts::<G>::new(config.clone()).unwrap();
        let r = ours.search(&root, &mut rng_from_seed(0)).unwrap();
        eprintln!(
            "quality {name}/mbrl: move {} (0-based as the peers' moves), {} of {MCTS_SIMS} root visits, {} tree nodes",
            Into::<u64>::into(r.best_move()) - 1,
            r.best().visits,
            r.nodes()
        );
    });

    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(MCTS_SIMS));
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(20);
    group.bench_function("treant", |b| {
        quality.once();
        b.iter_batched(
            treant_manager::<B>,
            |mut m| {
                m.playout_n(MCTS_SIMS);
                m
            },
            BatchSize::PerIteration,
        )
    });
    if with_mcts {
        group.bench_function("mcts", |b| {
            quality.once();
            b.iter_batched(
                mcts_manager::<B>,
                |mut m| {
                    m.playout_n(MCTS_SIMS);
                    m
                },
                BatchSize::PerIteration,
            )
        });
    }
    group.bench_function("mbrl", |b| {
        quality.once();
        let mut rng = rng_from_seed(0);
        b.iter_batched(
            || Mcts::<G>::new(config.clone()).unwrap(),
            |mut mcts| {
                black_box(mcts.search(&root, &mut rng).unwrap().best_move());
                mcts
            },
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

fn mcts_tictactoe(c: &mut Criterion) {
    uct_group::<Ttt, _>(c, "mcts_tictactoe", mbrl::envs::TicTacToe::new(), true);
}

fn mcts_connect4(c: &mut Criterion) {
    uct_group::<C4, _>(c, "mcts_connect4", mbrl::envs::ConnectFour::new(), false);
}

// ---------------------------------------------------------------------------------------
// Simulated annealing on 2-D Rastrigin
// ---------------------------------------------------------------------------------------

const BOX: f64 = 5.12;
const SA_SEEDS: u64 = 100;
const SA_BUDGET: u64 = 10_000;
const SA_TARGET: f64 = 1e-3;

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|&v| v * v - 10.0 * (2.0 * PI * v).cos())
            .sum::<f64>()
}

/// The starting point of a seed, the same for every side.
fn sa_x0(seed: u64) -> Vec<f64> {
    let mut rng = SplitMix64::new(seed.wrapping_mul(0x9E37_79B9).wrapping_add(17));
    (0..2).map(|_| -BOX + 2.0 * BOX * rng.unit()).collect()
}

/// The geometric rate that takes `T` from `T0` to `1e-4 T0` over the budget.
fn sa_rate() -> f64 {
    1e-4f64.powf(1.0 / SA_BUDGET as f64)
}

/// argmin's problem: Rastrigin, and the Gaussian neighbour of the peer.
struct ArgminRastrigin {
    rng: RefCell<SplitMix64>,
}

impl argmin::core::CostFunction for ArgminRastrigin {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(rastrigin(x))
    }
}

impl argmin::solver::simulatedannealing::Anneal for ArgminRastrigin {
    type Param = Vec<f64>;
    type Output = Vec<f64>;
    type Float = f64;
    /// Every coordinate moved by `N(0, T / T0)` (`T0 = 1`), clamped to the box.
    fn anneal(&self, x: &Vec<f64>, temp: f64) -> Result<Vec<f64>, argmin::core::Error> {
        let sd = temp.sqrt();
        let mut rng = self.rng.borrow_mut();
        Ok(x.iter()
            .map(|&v| (v + sd * rng.normal()).clamp(-BOX, BOX))
            .collect())
    }
}

/// The outcome of 100 runs: successes, evaluations in all, median evaluations of a
/// success.
type SaOutcome = (u32, u64, f64);

fn sa_argmin() -> SaOutcome {
    use argmin::core::Executor;
    use argmin::solver::simulatedannealing::{SATempFunc, SimulatedAnnealing};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use rand_xoshiro::rand_core::SeedableRng;
    let (mut ok, mut all, mut ok_evals) = (0, 0, Vec::new());
    for seed in 0..SA_SEEDS {
        let problem = ArgminRastrigin {
            rng: RefCell::new(SplitMix64::new(seed.wrapping_add(1000))),
        };
        let solver = SimulatedAnnealing::new_with_rng(1.0, Xoshiro256PlusPlus::seed_from_u64(seed))
            .unwrap()
            .with_temp_func(SATempFunc::Exponential(sa_rate()));
        // 1 evaluation of x0 + 9,999 iterations = 10,000 evaluations.
        let res = Executor::new(problem, solver)
            .configure(|s| {
                s.param(sa_x0(seed))
                    .max_iters(SA_BUDGET - 1)
                    .target_cost(SA_TARGET)
            })
            .run()
            .unwrap();
        let evals = res.problem.counts.get("cost_count").copied().unwrap_or(0);
        all += evals;
        if res.state.get_best_cost() < SA_TARGET {
            ok += 1;
            ok_evals.push(evals as f64);
        }
    }
    (ok, all, median(&ok_evals))
}

/// Ours: `same_schedule` = argmin's schedule and neighbour; else the settings of
/// `benches/optim.rs` (`T0 = 2`, `T_k = 2 * 0.999^k`, one coordinate moved per step by
/// `N(0, (2 sqrt(T_k / T0))^2)`).
fn sa_mbrl(same_schedule: bool) -> SaOutcome {
    use mbrl::core::control::Bounds;
    use mbrl::core::optim::{Stop, minimize};
    use mbrl::core::seed::rng_from_seed;
    use mbrl::optim::test_functions::Rastrigin;
    use mbrl::optim::{AnnealConfig, Cooling, GaussianAnnealing, GaussianConfig};
    let f = Rastrigin::new(2).unwrap();
    let stop = Stop::new()
        .max_evaluations(SA_BUDGET)
        .target_cost(SA_TARGET);
    let (config, gaussian) = if same_schedule {
        (
            AnnealConfig {
                initial_temperature: 1.0,
                cooling: Cooling::Exponential { rate: sa_rate() },
                restart: None,
            },
            GaussianConfig {
                sigma: 1.0,
                ..GaussianConfig::default()
            },
        )
    } else {
        (
            AnnealConfig {
                initial_temperature: 2.0,
                cooling: Cooling::Exponential { rate: 0.999 },
                restart: None,
            },
            GaussianConfig {
                sigma: 2.0,
                one_coordinate: true,
                ..GaussianConfig::default()
            },
        )
    };
    let (mut ok, mut all, mut ok_evals) = (0, 0, Vec::new());
    for seed in 0..SA_SEEDS {
        let bounds = Bounds::uniform(2, -BOX, BOX).unwrap();
        let mut sa = GaussianAnnealing::new(config, gaussian, sa_x0(seed), Some(bounds)).unwrap();
        let r = minimize(&mut sa, &f, &stop, &mut rng_from_seed(seed)).unwrap();
        all += r.evaluations;
        if r.cost < SA_TARGET {
            ok += 1;
            ok_evals.push(r.evaluations as f64);
        }
    }
    (ok, all, median(&ok_evals))
}

fn anneal_rastrigin(c: &mut Criterion) {
    let sides: [(&str, &dyn Fn() -> SaOutcome); 3] = [
        ("argmin", &sa_argmin),
        ("mbrl", &|| sa_mbrl(true)),
        ("mbrl_tuned", &|| sa_mbrl(false)),
    ];
    let quality = Report::new(|| {
        for (name, run) in sides {
            let (ok, all, med) = run();
            eprintln!(
                "quality anneal_rastrigin/{name}: {ok}/{SA_SEEDS} runs reach f < 1e-3 within \
                 {SA_BUDGET} evaluations; {all} evaluations in all; median of the successes {med}"
            );
        }
    });
    let mut group = c.benchmark_group("anneal_rastrigin");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    for (name, run) in sides {
        group.bench_function(name, |b| {
            quality.once();
            b.iter(|| black_box(run()))
        });
    }
    group.finish();
}

// ---------------------------------------------------------------------------------------
// CMA-ES on 10-D Rosenbrock
// ---------------------------------------------------------------------------------------

const ES_DIM: usize = 10;
const ES_SEEDS: u64 = 10;
const ES_TARGET: f64 = 1e-8;
const ES_MAX_EVALS: usize = 1_000_000;

fn rosenbrock_dv(x: &cmaes::DVector<f64>) -> f64 {
    (0..x.len() - 1)
        .map(|i| 100.0 * (x[i + 1] - x[i] * x[i]).powi(2) + (1.0 - x[i]).powi(2))
        .sum()
}

/// The runs of seeds 0..10: (evaluations, best f) of each.
type EsRuns = Vec<(u64, f64)>;

fn es_cmaes() -> EsRuns {
    (0..ES_SEEDS)
        .map(|seed| {
            let mut state = cmaes::CMAESOptions::new(vec![0.0; ES_DIM], 0.5)
                .fun_target(ES_TARGET)
                .max_function_evals(ES_MAX_EVALS)
                .seed(seed)
                .build(rosenbrock_dv)
                .unwrap();
            let data = state.run();
            let best = data.overall_best.map_or(f64::NAN, |b| b.value);
            (state.function_evals() as u64, best)
        })
        .collect()
}

fn es_mbrl() -> EsRuns {
    use mbrl::core::optim::{Stop, minimize};
    use mbrl::core::seed::rng_from_seed;
    use mbrl::optim::test_functions::Rosenbrock;
    use mbrl::optim::{Cmaes, CmaesConfig};
    let config = CmaesConfig {
        sigma: 0.5,
        ..CmaesConfig::default()
    };
    let f = Rosenbrock::new(ES_DIM).unwrap();
    let stop = Stop::new()
        .max_evaluations(ES_MAX_EVALS as u64)
        .target_cost(ES_TARGET);
    (0..ES_SEEDS)
        .map(|seed| {
            let mut es = Cmaes::new(config, vec![0.0; ES_DIM]).unwrap();
            let r = minimize(&mut es, &f, &stop, &mut rng_from_seed(seed)).unwrap();
            (r.evaluations, r.cost)
        })
        .collect()
}

fn cmaes_rosenbrock(c: &mut Criterion) {
    let sides = [("cmaes", es_cmaes as fn() -> EsRuns), ("mbrl", es_mbrl)];
    let quality = Report::new(|| {
        for (name, run) in sides {
            let runs = run();
            let hits: Vec<f64> = runs
                .iter()
                .filter(|r| r.1 <= ES_TARGET)
                .map(|r| r.0 as f64)
                .collect();
            let missed: Vec<(u64, f64)> =
                runs.iter().copied().filter(|r| r.1 > ES_TARGET).collect();
            eprintln!(
                "quality cmaes_rosenbrock/{name}: {}/{ES_SEEDS} seeds reach f <= 1e-8, median \
                 evaluations {}, {} evaluations in all; the others (evaluations, f): {missed:?}",
                hits.len(),
                median(&hits),
                runs.iter().map(|r| r.0).sum::<u64>()
            );
        }
    });
    let mut group = c.benchmark_group("cmaes_rosenbrock");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    for (name, run) in sides {
        group.bench_function(name, |b| {
            quality.once();
            b.iter(|| black_box(run()))
        });
    }
    group.finish();
}

// ---------------------------------------------------------------------------------------
// Gaussian processes, 1-D, N = 1000
// ---------------------------------------------------------------------------------------

mod gp {
    use egobox_gp::correlation_models::SquaredExponentialCorr;
    use egobox_gp::mean_models::ConstantMean;
    use egobox_gp::{Kriging, ThetaTuning};
    use linfa::traits::Fit;
    use mbrl::core::data::Dataset;
    use mbrl::core::model::{ProbabilisticRegressor, Regressor};
    use mbrl::core::seed::rng_from_seed;
    use mbrl::uncertainty::gp::{Constant, GaussianProcess, GpConfig, Product, Rbf, Sum, White};
    use ndarray::{Array1, Array2, Axis};

    type K = Sum<Product<Constant, Rbf>, White>;
    type Ego = egobox_gp::GaussianProcess<f64, ConstantMean, SquaredExponentialCorr>;
    type Friedrich = friedrich::gaussian_process::GaussianProcess<
        friedrich::kernel::Gaussian,
        friedrich::prior::ConstantPrior,
    >;

    /// The fixed hyperparameters: `C(1) * RBF(0.5) + White(0.01)`.
    const SIGNAL: f64 = 1.0;
    const LS: f64 = 0.5;
    const NOISE_VAR: f64 = 0.01;

    /// The data of `benches/data/gp_n1000_d1.txt`, in each crate's layout.
    pub struct Data {
        x: Vec<f64>,
        y: Vec<f64>,
        xt: Vec<f64>,
        ft: Vec<f64>,
        pub train: Dataset,
        rows: Vec<Vec<f64>>,
        rows_t: Vec<Vec<f64>>,
        ego_train: linfa::Dataset<f64, f64, ndarray::Ix1>,
        ego_xt: Array2<f64>,
        /// The standard deviation of x (ddof 1): egobox's `theta = std / length scale`.
        std_x: f64,
    }

    pub fn load() -> Data {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/gp_n1000_d1.txt");
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut lines = text.lines();
        let head: Vec<usize> = lines
            .next()
            .unwrap()
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(head[..2], [1000, 1]);
        let mut pairs = |n: usize| -> (Vec<f64>, Vec<f64>) {
            (0..n)
                .map(|_| {
                    let v: Vec<f64> = lines
                        .next()
                        .unwrap()
                        .split_whitespace()
                        .map(|s| s.parse().unwrap())
                        .collect();
                    (v[0], v[1])
                })
                .unzip()
        };
        let (x, y) = pairs(head[0]);
        let (xt, ft) = pairs(head[2]);
        let ego_x = Array2::from_shape_vec((x.len(), 1), x.clone()).unwrap();
        let std_x = ego_x.std_axis(Axis(0), 1.0)[0];
        Data {
            train: Dataset::new(x.clone(), y.clone(), 1, 1).unwrap(),
            rows: x.iter().map(|&v| vec![v]).collect(),
            rows_t: xt.iter().map(|&v| vec![v]).collect(),
            ego_train: linfa::Dataset::new(ego_x, Array1::from(y.clone())),
            ego_xt: Array2::from_shape_vec((xt.len(), 1), xt.clone()).unwrap(),
            x,
            y,
            xt,
            ft,
            std_x,
        }
    }

    fn kernel(signal: f64, ls: f64, noise_var: f64) -> K {
        Constant::new(signal) * Rbf::new(ls) + White::new(noise_var)
    }

    pub fn ours(optimize: bool) -> GaussianProcess<K> {
        GpConfig {
            optimize,
            fixed_noise: 1e-10,
            restarts: 0,
            ..GpConfig::new(kernel(SIGNAL, LS, NOISE_VAR))
        }
        .build()
        .unwrap()
    }

    pub fn friedrich_fixed(d: &Data) -> Friedrich {
        friedrich::gaussian_process::GaussianProcess::builder(d.rows.clone(), d.y.clone())
            .set_kernel(friedrich::kernel::Gaussian::new(LS, SIGNAL))
            .set_noise(NOISE_VAR.sqrt())
            .train()
    }

    pub fn friedrich_optimized(d: &Data) -> Friedrich {
        friedrich::gaussian_process::GaussianProcess::default(d.rows.clone(), d.y.clone())
    }

    /// egobox cannot fix the process variance (estimated in closed form, 1.0 here is
    /// only what the nugget is relative to) nor the constant mean (GLS); the nugget is
    /// the noise variance relative to the process variance.
    pub fn egobox_fixed(d: &Data) -> Ego {
        Ego::params(ConstantMean::default(), SquaredExponentialCorr::default())
            .theta_tuning(ThetaTuning::Fixed(Array1::from(vec![d.std_x / LS])))
            .nugget(NOISE_VAR / SIGNAL)
            .fit(&d.ego_train)
            .unwrap()
    }

    pub fn egobox_optimized(d: &Data) -> Ego {
        Kriging::params()
            .nugget(NOISE_VAR / SIGNAL)
            .fit(&d.ego_train)
            .unwrap()
    }

    /// Mean and standard deviation (noise included) at the test points.
    pub fn predict_ours(g: &GaussianProcess<K>, d: &Data) -> (Vec<f64>, Vec<f64>) {
        let m = d.xt.len();
        let (mut mean, mut epi, mut ale) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        g.predict_var_into(&d.xt, &mut mean, &mut epi, &mut ale)
            .unwrap();
        let std = epi.iter().zip(&ale).map(|(e, a)| (e + a).sqrt()).collect();
        (mean, std)
    }

    pub fn predict_friedrich(g: &Friedrich, d: &Data) -> (Vec<f64>, Vec<f64>) {
        let (mean, var) = g.predict_mean_variance(&d.rows_t);
        let noise = g.noise * g.noise;
        (mean, var.iter().map(|v| (v + noise).sqrt()).collect())
    }

    pub fn predict_egobox(g: &Ego, d: &Data) -> (Vec<f64>, Vec<f64>) {
        let (mean, var) = g.predict_valvar(&d.ego_xt).unwrap();
        let noise = NOISE_VAR / SIGNAL * g.variance();
        (
            mean.to_vec(),
            var.iter().map(|v| (v + noise).sqrt()).collect(),
        )
    }

    /// A model in common terms: `y ~ GP(c, s * RBF(l) + n)`.
    struct Hyper {
        mean: f64,
        signal: f64,
        ls: f64,
        noise_var: f64,
    }

    /// The exact log marginal likelihood of the data under `h` (the same computation for
    /// every side: ours, with these hyperparameters fixed, on `y - c`).
    fn lml(d: &Data, h: &Hyper) -> f64 {
        let y: Vec<f64> = d.y.iter().map(|v| v - h.mean).collect();
        let data = Dataset::new(d.x.clone(), y, 1, 1).unwrap();
        let mut g = GpConfig {
            optimize: false,
            fixed_noise: 1e-10,
            restarts: 0,
            ..GpConfig::new(kernel(h.signal, h.ls, h.noise_var))
        }
        .build()
        .unwrap();
        g.fit(&data, &mut rng_from_seed(0)).unwrap();
        g.log_marginal_likelihood().unwrap()
    }

    fn rmse(d: &Data, mean: &[f64]) -> f64 {
        let sq: f64 = mean.iter().zip(&d.ft).map(|(a, b)| (a - b).powi(2)).sum();
        (sq / d.ft.len() as f64).sqrt()
    }

    /// A far point, where a stationary kernel's prediction is the prior mean.
    const FAR: f64 = 1e4;

    fn hyper_ours(g: &GaussianProcess<K>) -> Hyper {
        let h = g.hyperparameters(0).unwrap();
        Hyper {
            mean: 0.0,
            signal: h[0].value,
            ls: h[1].value,
            noise_var: h[2].value,
        }
    }

    fn hyper_friedrich(g: &Friedrich) -> Hyper {
        Hyper {
            mean: g.predict(&vec![FAR]),
            signal: g.kernel.ampl,
            ls: g.kernel.ls,
            noise_var: g.noise * g.noise,
        }
    }

    fn hyper_egobox(g: &Ego, d: &Data) -> Hyper {
        let far = Array2::from_elem((1, 1), FAR);
        Hyper {
            mean: g.predict(&far).unwrap()[0],
            signal: g.variance(),
            ls: d.std_x / g.theta()[0],
            noise_var: NOISE_VAR / SIGNAL * g.variance(),
        }
    }

    fn print(mode: &str, name: &str, d: &Data, h: &Hyper, mean: &[f64], extra: &str) {
        eprintln!(
            "quality gp/{mode}/{name}: exact log marginal likelihood {:.4}, test RMSE {:.6}; \
             mean {:.4}, signal variance {:.4}, length scale {:.4}, noise variance {:.3e}{extra}",
            lml(d, h),
            rmse(d, mean),
            h.mean,
            h.signal,
            h.ls,
            h.noise_var
        );
    }

    pub fn report(d: &Data) {
        let mut rng = rng_from_seed(0);
        for (mode, optimize) in [("fit_fixed", false), ("fit_optimized", true)] {
            let mut g = ours(optimize);
            g.fit(&d.train, &mut rng).unwrap();
            let r = g.reports().unwrap()[0].clone();
            let extra = if optimize {
                format!(
                    "; {} likelihood evaluations, {} iterations, {:?}",
                    r.evaluations, r.iterations, r.status
                )
            } else {
                String::new()
            };
            print(
                mode,
                "mbrl",
                d,
                &hyper_ours(&g),
                &predict_ours(&g, d).0,
                &extra,
            );

            let g = if optimize {
                friedrich_optimized(d)
            } else {
                friedrich_fixed(d)
            };
            let extra = format!("; friedrich's own likelihood() {:.4}", g.likelihood());
            let mean = predict_friedrich(&g, d).0;
            print(mode, "friedrich", d, &hyper_friedrich(&g), &mean, &extra);

            let g = if optimize {
                egobox_optimized(d)
            } else {
                egobox_fixed(d)
            };
            let extra = format!("; egobox's reduced likelihood {:.4}", g.likelihood());
            let mean = predict_egobox(&g, d).0;
            print(mode, "egobox", d, &hyper_egobox(&g, d), &mean, &extra);
        }
        eprintln!(
            "quality gp: egobox's hyperparameter search runs on rayon's pool ({} threads); \
             the others on one thread",
            std::thread::available_parallelism().map_or(1, |n| n.get())
        );
    }
}

fn gp(c: &mut Criterion) {
    use mbrl::core::model::Regressor;
    use mbrl::core::seed::rng_from_seed;
    let d = gp::load();
    let quality = Report::new(|| gp::report(&d));
    let mut group = c.benchmark_group("gp");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);

    group.bench_function(BenchmarkId::new("fit_fixed", "mbrl"), |b| {
        quality.once();
        let mut rng = rng_from_seed(0);
        b.iter(|| {
            let mut g = gp::ours(false);
            g.fit(black_box(&d.train), &mut rng).unwrap();
            g
        })
    });
    group.bench_function(BenchmarkId::new("fit_fixed", "friedrich"), |b| {
        quality.once();
        b.iter(|| gp::friedrich_fixed(black_box(&d)))
    });
    group.bench_function(BenchmarkId::new("fit_fixed", "egobox"), |b| {
        quality.once();
        b.iter(|| gp::egobox_fixed(black_box(&d)))
    });

    let mut ours = gp::ours(false);
    ours.fit(&d.train, &mut rng_from_seed(0)).unwrap();
    let friedrich = gp::friedrich_fixed(&d);
    let egobox = gp::egobox_fixed(&d);
    group.bench_function(BenchmarkId::new("predict_mean_std", "mbrl"), |b| {
        quality.once();
        b.iter(|| gp::predict_ours(&ours, black_box(&d)))
    });
    group.bench_function(BenchmarkId::new("predict_mean_std", "friedrich"), |b| {
        quality.once();
        b.iter(|| gp::predict_friedrich(&friedrich, black_box(&d)))
    });
    group.bench_function(BenchmarkId::new("predict_mean_std", "egobox"), |b| {
        quality.once();
        b.iter(|| gp::predict_egobox(&egobox, black_box(&d)))
    });

    group.bench_function(BenchmarkId::new("fit_optimized", "mbrl"), |b| {
        quality.once();
        let mut rng = rng_from_seed(0);
        b.iter(|| {
            let mut g = gp::ours(true);
            g.fit(black_box(&d.train), &mut rng).unwrap();
            g
        })
    });
    group.bench_function(BenchmarkId::new("fit_optimized", "friedrich"), |b| {
        quality.once();
        b.iter(|| gp::friedrich_optimized(black_box(&d)))
    });
    group.bench_function(BenchmarkId::new("fit_optimized", "egobox"), |b| {
        quality.once();
        b.iter(|| gp::egobox_optimized(black_box(&d)))
    });
    group.finish();
}

criterion_group!(
    benches,
    mcts_tictactoe,
    mcts_connect4,
    anneal_rastrigin,
    cmaes_rosenbrock,
    gp
);
criterion_main!(benches);
