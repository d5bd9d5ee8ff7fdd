//! Evaluators: what a search asks about a new leaf.
//!
//! When a simulation reaches a position the tree has not evaluated, the evaluator gives
//!
//! - a **value**: for games, the expected score of the player to move, in `[0, 1]` (win
//!   1, draw 1/2, loss 0; a network head `v` in `[-1, 1]` maps to `(v + 1) / 2`); for
//!   MDPs, an estimate of the discounted return from the state;
//! - optionally **priors** over the legal moves, which PUCT uses to rank them. Leave the
//!   `priors` buffer empty for uniform priors (the search then creates children lazily,
//!   one per visit, and stores nothing for untried moves); or push one non-negative
//!   weight per move, in the order of the moves given, and the search normalises them.
//!
//! The default evaluator, [`RandomRollout`], gives uniform priors and the result of one
//! uniformly random playout: to the end of the game, or for MDPs until a terminal state
//! or the depth limit. A heuristic or a network plugs in by implementing [`Evaluator`]
//! (games) or [`MdpEvaluator`] (MDPs):
//!
//! ```
//! use mbrl_core::game::Game;
//! use mbrl_envs::TicTacToe;
//! use mbrl_mcts::{Evaluator, Mcts, MctsConfig};
//! use rand::Rng;
//!
//! /// Prefers the centre and the corners; values every position as even.
//! #[derive(Clone)]
//! struct Shape;
//! impl Evaluator<TicTacToe> for Shape {
//!     fn evaluate<R: Rng + ?Sized>(
//!         &mut self,
//!         _state: &TicTacToe,
//!         moves: &[u8],
//!         priors: &mut Vec<f64>,
//!         _rng: &mut R,
//!     ) -> f64 {
//!         priors.extend(moves.iter().map(|&m| match m { 5 => 4.0, 1 | 3 | 7 | 9 => 2.0, _ => 1.0 }));
//!         0.5
//!     }
//! }
//!
//! let mut mcts = Mcts::with_evaluator(MctsConfig::puct().with_simulations(200), Shape).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let result = mcts.search(&TicTacToe::new(), &mut rng).unwrap();
//! assert_eq!(result.best_move(), 5);
//! ```

use mbrl_core::game::Game;
use mbrl_core::mdp::{DiscreteActions, Mdp};
use rand::{Rng, RngExt};

/// Evaluates the leaves of a game tree; see the [module docs](self).
pub trait Evaluator<G: Game> {
    /// Evaluates the position `state`, which is not over and whose legal moves are
    /// `moves` (never empty, in the order of [`Game::legal_moves`]).
    ///
    /// Returns the value of `state` for the player to move, in `[0, 1]`. `priors` comes
    /// empty: leave it empty for uniform priors, or push `moves.len()` non-negative
    /// weights (not all zero). A value outside `[0, 1]` or bad priors make the search
    /// return an error.
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &G,
        moves: &[G::Move],
        priors: &mut Vec<f64>,
        rng: &mut R,
    ) -> f64;
}

/// Evaluates the leaves of an MDP tree; see the [module docs](self).
pub trait MdpEvaluator<M: Mdp> {
    /// Estimates the discounted return from the non-terminal `state` of `mdp`, whose
    /// legal actions are `actions` (never empty), when at most `steps_left` more steps
    /// may be taken (the rest of the depth limit; at least 1).
    ///
    /// `priors` comes empty: leave it empty for uniform priors or push one non-negative
    /// weight per action.
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        mdp: &M,
        state: &M::State,
        actions: &[M::Action],
        steps_left: u32,
        priors: &mut Vec<f64>,
        rng: &mut R,
    ) -> f64;
}

/// Uniform priors and one uniformly random playout (the default evaluator).
///
/// Games: plays uniformly random moves to the end and returns the outcome for the player
/// to move at the leaf (1, 1/2 or 0). MDPs: takes uniformly random actions until a
/// terminal state or `steps_left` steps and returns the discounted sum of the rewards.
/// It keeps one move buffer, so a playout allocates nothing once the buffer has grown.
#[derive(Debug)]
pub struct RandomRollout<A> {
    buf: Vec<A>,
}

impl<A> Default for RandomRollout<A> {
    fn default() -> Self {
        RandomRollout {
            buf: crate::buffer::scratch(),
        }
    }
}

impl<A: Clone> Clone for RandomRollout<A> {
    /// A new evaluator with its own buffer (of the same minimum room, see the crate's
    /// notes on root parallelism).
    fn clone(&self) -> Self {
        RandomRollout {
            buf: crate::buffer::clone_scratch(&self.buf),
        }
    }
}

impl<A> RandomRollout<A> {
    /// The random-rollout evaluator.
    pub fn new() -> Self {
        RandomRollout::default()
    }
}

impl<G: Game> Evaluator<G> for RandomRollout<G::Move> {
    #[inline]
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &G,
        moves: &[G::Move],
        _priors: &mut Vec<f64>,
        rng: &mut R,
    ) -> f64 {
        let me = state.to_move();
        let mut s = state.clone();
        let mut mv = moves[rng.random_range(0..moves.len())];
        loop {
            s.play(mv);
            if let Some(outcome) = s.outcome() {
                return outcome.unit_score(me);
            }
            s.legal_moves(&mut self.buf);
            mv = self.buf[rng.random_range(0..self.buf.len())];
        }
    }
}

impl<M> MdpEvaluator<M> for RandomRollout<M::Action>
where
    M: DiscreteActions,
{
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        mdp: &M,
        state: &M::State,
        actions: &[M::Action],
        steps_left: u32,
        _priors: &mut Vec<f64>,
        rng: &mut R,
    ) -> f64 {
        let gamma = mdp.discount();
        let mut discount = 1.0;
        let mut total = 0.0;
        let first = rng.random_range(0..actions.len());
        let mut step = mdp.step(state, &actions[first], rng);
        for k in 0..steps_left {
            total += discount * step.reward;
            discount *= gamma;
            if step.terminal || k + 1 == steps_left {
                break;
            }
            mdp.legal_actions(&step.next, &mut self.buf);
            if self.buf.is_empty() {
                break;
            }
            let a = rng.random_range(0..self.buf.len());
            step = mdp.step(&step.next, &self.buf[a], rng);
        }
        total
    }
}
