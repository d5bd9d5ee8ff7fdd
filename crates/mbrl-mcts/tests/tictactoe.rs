//! Tic-tac-toe strength, with random rollouts and values in [0, 1] (win 1, draw 1/2,
//! loss 0):
//!
//! - 1000 simulations a move against a uniformly random opponent, 500 games each side:
//!   as X at least 95% wins and no loss; as O at least 80% wins and at most 1% losses;
//!   at 3200 simulations no loss as O (500 games);
//! - 3200 simulations a move against a perfect opponent (negamax over every position,
//!   a uniformly random choice among its optimal moves): no loss in 200 games as X and
//!   200 as O;
//! - self-play at 3200 simulations: 100 games, all draws.
//!
//! for UCT (c = sqrt(2)) and for PUCT with uniform priors. Every search starts from a
//! fresh tree (`reuse_tree: false`), as the plain Python UCT the issue quotes does
//! (98 / 2 / 0 as X and 88 / 11 / 1 as O in 100 games against random). Seeds are fixed.

mod common;

use common::{Perfect, play_game, random_move, tally};
use mbrl_core::game::{Game, Player};
use mbrl_core::policy::Policy;
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::TicTacToe;
use mbrl_mcts::{Evaluator, Fpu, Mcts, MctsConfig, Puct, PuctC, RandomRollout, TreePolicy};
use rand::Rng;

fn uct(simulations: u32) -> MctsConfig {
    MctsConfig {
        reuse_tree: false,
        ..MctsConfig::uct().with_simulations(simulations)
    }
}

/// PUCT with uniform priors and rollout values. AlphaZero's `C(s)` with `c_init = 2.5`:
/// on values in [0, 1], the `c_init = 1.25` that AlphaZero tuned for a network's
/// priors lost 1 of 200 games as O against the perfect player in our trials, 2.5 none of
/// 800 (four seeds); first-play urgency: the parent's value.
fn puct(simulations: u32) -> MctsConfig {
    MctsConfig {
        policy: TreePolicy::Puct(Puct {
            c: PuctC::AlphaZero {
                c_base: Puct::C_BASE,
                c_init: 2.5,
            },
        }),
        fpu: Fpu::ParentValue { reduction: 0.0 },
        reuse_tree: false,
        ..MctsConfig::uct().with_simulations(simulations)
    }
}

/// `games` games of the search (as `side`) against `opponent`; (wins, draws, losses).
fn match_up(
    config: &MctsConfig,
    side: Player,
    games: usize,
    seed: u64,
    mut opponent: impl FnMut(&TicTacToe, &mut mbrl_core::seed::SeedRng) -> u8,
) -> (usize, usize, usize) {
    let mut rng = rng_from_seed(seed);
    let mut opp_rng = rng_from_seed(seed ^ 0x5eed);
    let mut mcts = Mcts::new(config.clone()).unwrap();
    let outcomes: Vec<_> = (0..games)
        .map(|_| {
            play_game(TicTacToe::new(), |p, g| {
                if p == side {
                    mcts.act(g, &mut rng).unwrap()
                } else {
                    opponent(g, &mut opp_rng)
                }
            })
        })
        .collect();
    tally(&outcomes, side)
}

fn vs_random_1000(config: MctsConfig, seed: u64) {
    let (w, d, l) = match_up(&config, Player::First, 500, seed, random_move);
    println!("as X vs random, 1000 simulations: {w} wins, {d} draws, {l} losses of 500");
    assert!(w >= 475 && l == 0, "as X: {w} / {d} / {l}");
    let (w, d, l) = match_up(&config, Player::Second, 500, seed + 1, |g, r| {
        random_move(g, r)
    });
    println!("as O vs random, 1000 simulations: {w} wins, {d} draws, {l} losses of 500");
    assert!(w >= 400 && l <= 5, "as O: {w} / {d} / {l}");
}

fn vs_random_3200_as_o(config: MctsConfig, seed: u64) {
    let (w, d, l) = match_up(&config, Player::Second, 500, seed, random_move);
    println!("as O vs random, 3200 simulations: {w} wins, {d} draws, {l} losses of 500");
    assert_eq!(l, 0, "as O: {w} / {d} / {l}");
}

fn vs_perfect(config: MctsConfig, seed: u64) {
    let mut perfect = Perfect::new();
    for (side, s) in [(Player::First, seed), (Player::Second, seed + 1)] {
        let (w, d, l) = match_up(&config, side, 200, s, |g, r| perfect.play(g, r));
        println!("as {side:?} vs perfect, 3200 simulations: {w} / {d} / {l} of 200");
        assert_eq!((w, l), (0, 0), "as {side:?}: {w} / {d} / {l}");
    }
}

fn self_play(config: MctsConfig, seed: u64) {
    let mut rng = rng_from_seed(seed);
    let mut x = Mcts::new(config.clone()).unwrap();
    let mut o = Mcts::new(config).unwrap();
    let mut games = std::collections::BTreeSet::new();
    let outcomes: Vec<_> = (0..100)
        .map(|_| {
            let mut record = Vec::new();
            let outcome = play_game(TicTacToe::new(), |p, g| {
                let mv = if p == Player::First {
                    x.act(g, &mut rng).unwrap()
                } else {
                    o.act(g, &mut rng).unwrap()
                };
                record.push(mv);
                mv
            });
            games.insert(record);
            outcome
        })
        .collect();
    let (xw, d, ow) = tally(&outcomes, Player::First);
    println!(
        "self-play, 3200 simulations: {d} draws of 100 ({} distinct games)",
        games.len()
    );
    assert_eq!((xw, d, ow), (0, 100, 0));
}

#[test]
fn uct_vs_random_at_1000_simulations() {
    vs_random_1000(uct(1000), 10);
}

#[test]
fn uct_vs_random_as_o_at_3200_simulations() {
    vs_random_3200_as_o(uct(3200), 12);
}

#[test]
fn uct_vs_perfect_at_3200_simulations() {
    vs_perfect(uct(3200), 14);
}

#[test]
fn uct_self_play_at_3200_simulations_draws() {
    self_play(uct(3200), 16);
}

#[test]
fn puct_vs_random_at_1000_simulations() {
    vs_random_1000(puct(1000), 20);
}

#[test]
fn puct_vs_random_as_o_at_3200_simulations() {
    vs_random_3200_as_o(puct(3200), 22);
}

#[test]
fn puct_vs_perfect_at_3200_simulations() {
    vs_perfect(puct(3200), 24);
}

#[test]
fn puct_self_play_at_3200_simulations_draws() {
    self_play(puct(3200), 26);
}

/// Rollout values, but a prior that puts all its mass on one move.
#[derive(Clone)]
struct Misled {
    favourite: u8,
    rollout: RandomRollout<u8>,
}

impl Evaluator<TicTacToe> for Misled {
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &TicTacToe,
        moves: &[u8],
        priors: &mut Vec<f64>,
        rng: &mut R,
    ) -> f64 {
        priors.extend(
            moves
                .iter()
                .map(|&m| if m == self.favourite { 1.0 } else { 0.0 }),
        );
        if priors.iter().all(|&p| p == 0.0) {
            priors.clear(); // the favourite is not legal here: uniform
        }
        self.rollout.evaluate(state, moves, priors, rng)
    }
}

#[test]
fn puct_with_all_prior_mass_on_a_losing_move_still_avoids_it() {
    // X: 1, 2; O: 5. O must block at 3; the prior puts everything on 4, which loses
    // at once (X plays 3).
    let g = TicTacToe::from_moves(&[1, 5, 2]).unwrap();
    let mut x_wins_after_4 = g;
    x_wins_after_4.play(4);
    x_wins_after_4.play(3);
    assert!(x_wins_after_4.is_over());
    let misled = Misled {
        favourite: 4,
        rollout: RandomRollout::new(),
    };
    // With a handful of simulations the prior decides: the favourite is played.
    let mut few = Mcts::with_evaluator(
        MctsConfig {
            fpu: Fpu::Value(0.5),
            ..puct(8)
        },
        misled.clone(),
    )
    .unwrap();
    let played = few.search(&g, &mut rng_from_seed(29)).unwrap().best_move();
    assert_eq!(played, 4, "{}", few.dump(2, 9));
    // With a fixed first-play urgency (a draw's 1/2) the untried moves, whose prior is 0,
    // are opened once the favourite's value has fallen below it.
    for fpu in [Fpu::Value(0.5), Fpu::Infinite] {
        let config = MctsConfig { fpu, ..puct(3200) };
        let mut mcts = Mcts::with_evaluator(config, misled.clone()).unwrap();
        let mut rng = rng_from_seed(30);
        let result = mcts.search(&g, &mut rng).unwrap();
        let four = result.stats(&4).unwrap();
        println!(
            "{fpu:?}: plays {}; the favourite 4 had P = {:.2}, N = {}, Q = {:.3}",
            result.best_move(),
            four.prior,
            four.visits,
            four.q().unwrap()
        );
        assert_eq!(result.best_move(), 3, "{fpu:?}\n{}", mcts.dump(2, 9));
        assert!((four.prior - 1.0).abs() < 1e-6);
        // 4 loses (value 0 for O) and 3 holds the draw (1/2) at best.
        assert!(four.q().unwrap() < 0.25, "Q(4) = {:?}", four.q());
        assert!(
            result.best().q().unwrap() > 0.4,
            "Q(3) = {:?}",
            result.best().q()
        );
    }
}
