//! # mbrl-mcts
//!
//! Monte Carlo tree search for two-player games ([`mbrl_core::game::Game`]) and for
//! MDPs with discrete actions ([`mbrl_core::mdp::Mdp`] +
//! [`DiscreteActions`](mbrl_core::mdp::DiscreteActions)): UCT and PUCT (AlphaZero's
//! selection rule), with random rollouts or your own evaluator.
//!
//! ## The method
//!
//! A search grows a tree of positions from the current one by repeated *simulations*.
//! Every edge `(s, a)` of the tree keeps a visit count `N(s, a)`, a value sum `W(s, a)`,
//! their mean `Q(s, a) = W / N`, and a prior `P(s, a)`. One simulation has four phases
//! (Browne et al., *A survey of Monte Carlo tree search methods*, 2012):
//!
//! 1. **Selection**: from the root, repeatedly move to the child that maximises the tree
//!    policy's score, until a node that has not been evaluated, a terminal node, or a
//!    node whose best option is a move not tried yet;
//! 2. **Expansion**: add the child of that move;
//! 3. **Simulation**: evaluate the new leaf, by default with one uniformly random
//!    playout to the end of the game;
//! 4. **Backpropagation**: add one visit and the value to every edge on the path.
//!
//! The tree policies are UCB1 applied to trees (UCT, Kocsis & Szepesvári, 2006) and the
//! prior-weighted PUCT (Rosin, 2011; Silver et al., 2017, 2018):
//!
//! ```text
//!     UCT(s, a)  = Q(s, a) + c sqrt( ln N(s) / N(s, a) ),                 c = sqrt(2)
//!     PUCT(s, a) = Q(s, a) + C(s) P(s, a) sqrt(N(s)) / (1 + N(s, a)),
//!     C(s)       = ln( (1 + N(s) + 19652) / 19652 ) + 1.25   (or a constant C).
//! ```
//!
//! **Values.** Game values lie in `[0, 1]`: a win is 1, a draw 1/2, a loss 0, seen from
//! the player who made the move into a node, so UCB1's `c = sqrt(2)` has its meaning
//! (its regret bound is for rewards in `[0, 1]`). Backpropagation flips the view at every
//! ply: a leaf worth `v` to the player to move adds `1 - v` to the edge into it, `v` to
//! the edge above, and so on (negamax). MDP values are discounted returns,
//! `r_1 + gamma r_2 + ...` along the path; stochastic transitions are sampled afresh at
//! every simulation and recorded as chance outcomes, so that `Q(s, a)` converges to the
//! expectation over next states ([`mdp`]). MDP searches rescale `Q` to `[0, 1]` by the
//! smallest and largest `Q` of the tree before the tree policy reads it (MuZero's
//! min-max normalisation), so `c` keeps its meaning whatever the scale of the rewards.
//!
//! The search stops at a budget of simulations or of wall-clock time; a cap on the nodes
//! keeps memory bounded in long searches. The move played is the most visited root move
//! (or one sampled with probability `N^(1/T)`). Between moves the subtree of the
//! position reached is kept (tree reuse). Root parallelism runs `trees` independent trees
//! from seeds drawn from the caller's generator and sums their root statistics in tree
//! order: the result depends on the seed and on `trees`, never on the number of threads.
//!
//! ## The crate
//!
//! | item | what |
//! | --- | --- |
//! | [`Mcts`], [`MdpMcts`] | the searches: budget, result, tree reuse, root parallelism; both implement [`Policy`](mbrl_core::policy::Policy) |
//! | [`SearchTree`], [`MdpSearchTree`] | one tree and the four phases as separate steps, to follow a simulation by hand |
//! | [`MctsConfig`] | every option, with documented defaults, validated once |
//! | [`Uct`], [`Puct`] | the tree policies ([`uct`], [`puct`]) |
//! | [`Evaluator`], [`MdpEvaluator`], [`RandomRollout`] | what a leaf is worth, and priors over its moves |
//! | [`tree`] | the arena: nodes in a `Vec`, `u32` ids, 32 bytes a node for byte-sized moves; invariant checks; the dump |
//!
//! ## Example
//!
//! UCT on tic-tac-toe: O must block at 3.
//!
//! ```
//! use mbrl_core::game::Game;
//! use mbrl_envs::TicTacToe;
//! use mbrl_mcts::{Mcts, MctsConfig};
//!
//! let game = TicTacToe::from_moves(&[1, 5, 2]).unwrap(); // X: 1, 2; O: 5
//! let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(2000)).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let result = mcts.search(&game, &mut rng).unwrap();
//! assert_eq!(result.best_move(), 3);
//!
//! // Visits and Q of every root move, and the expected line of play.
//! for m in result.moves() {
//!     println!("{}: N = {}, Q = {:?}", m.mv, m.visits, m.q());
//! }
//! assert_eq!(result.principal_variation()[0], 3);
//! // The top of the tree: N, W, Q and P per node.
//! println!("{}", mcts.dump(2, 3));
//! ```
//!
//! ## Features
//!
//! - `parallel`: the trees of root parallelism are searched on rayon's threads (the
//!   result is the same as without the feature).
//! - `serde`: `Serialize` / `Deserialize` on the configuration, the trees and the
//!   results.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod buffer;
pub mod config;
pub mod evaluator;
pub mod mcts;
pub mod mdp;
mod noise;
pub mod puct;
mod select;
pub mod tree;
pub mod uct;

pub use config::{DirichletNoise, Fpu, MctsConfig, TreePolicy};
pub use evaluator::{Evaluator, MdpEvaluator, RandomRollout};
pub use mcts::{Mcts, MoveStats, SearchResult, SearchTree, Selection};
pub use mdp::{MdpLabel, MdpMcts, MdpSearchTree, MdpSelection};
pub use puct::{Puct, PuctC};
pub use uct::Uct;

/// The examples of `README.md`, run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
