//! # mbrl-envs
//!
//! The environments and games of the mbrl worked examples, written against the traits
//! of [`mbrl_core`]: MDP simulators ([`Mdp`](mbrl_core::mdp::Mdp), with
//! [`FiniteMdp`](mbrl_core::mdp::FiniteMdp) and an exact
//! [`TabularModel`](mbrl_core::mdp::TabularModel) for the tabular ones), two-player games
//! ([`Game`](mbrl_core::game::Game)) on bitboards, and continuous-control systems
//! ([`Dynamics`](mbrl_core::control::Dynamics) and [`Cost`](mbrl_core::control::Cost),
//! stepping into the caller's buffer without allocating). Each one is small, fast to
//! step from any state, and checked against a figure from its source: position counts,
//! shortest paths, closed-form steps, optimal values.
//!
//! | environment | kind | dynamics and reward (or cost) | used by |
//! | --- | --- | --- | --- |
//! | [`LinearSystem1D`] | `Mdp<f64, f64>` | `s' = s + 0.5 a + e`, `e ~ N(0, 0.1^2)`, `a in {-1, +1}` | learning a model by SGD |
//! | [`OneStepQuadratic`] | `Mdp<f64, f64>`, `Objective` | `s1 = s0 + a`, `r = -(s1 - 2)^2`, one step | CEM |
//! | [`TicTacToe`] | `Game`, move = cell 1..=9 | lines of three; 5,478 positions, value 0 | UCT, PUCT |
//! | [`ConnectFour`] | `Game`, move = column 1..=7 | 7 x 6, four in a line by shifts of 1, 7, 6, 8 | UCT, PUCT |
//! | [`DoubleIntegrator`] | `Dynamics`, `Cost` | `p += v dt + u dt^2/2`, `v += u dt` (or Euler); `x'Qx + u'Ru` | MPC, LQR |
//! | [`Pendulum`] | `SampledDynamics`, `Cost` | `w' = clip(w + (15 sin th + 3 u) dt, 8)`, `th' = th + w' dt`; `wrap(th)^2 + 0.1 w^2 + 0.001 u^2` (`wrap` into `[-pi, pi)`) | swing-up MPC, learned models |
//! | [`Chain`] | `FiniteMdp`, `TabularModel` | `S0 - S1 - S2`, `R` right, `L` left, `+1` at `S2`; optional slip | Dyna-Q, MCTS on MDPs |
//! | [`GridMaze`], [`ChangingMaze`] | `FiniteMdp`, `TabularModel` | four moves on a grid, `+1` at the goal; `V*(s) = gamma^(d(s) - 1)` | Dyna-Q, Dyna-Q+, prioritized sweeping |
//!
//! The sources: Sutton & Barto, *Reinforcement Learning: An Introduction* (2nd ed.,
//! 2018), chapter 8 (the chain and the mazes); Gymnasium's `Pendulum-v1`; the classical
//! double integrator of linear-quadratic control; Tromp's and Pons' connect-four
//! bitboards. Each module states its dynamics in full and cites its source.
//!
//! Randomness comes only from the caller's generator (`&mut R where R: Rng + ?Sized`),
//! so the same seed gives the same trajectory; deterministic environments draw nothing.
//! Constructors validate their parameters and return an
//! [`Error`](mbrl_core::Error) naming the bad one.
//!
//! ## Example
//!
//! A tabular model, a game and a control system, each through its core trait:
//!
//! ```
//! use mbrl_core::control::Dynamics;
//! use mbrl_core::game::{Game, Outcome, Player};
//! use mbrl_core::mdp::value_iteration;
//! use mbrl_envs::{DoubleIntegrator, GridMaze, TicTacToe};
//!
//! // Dyna maze: 14 moves from start to goal, so V*(start) = 0.95^13.
//! let maze = GridMaze::dyna_maze();
//! let values = value_iteration(&maze, 0.95, 1e-12, 1000).unwrap();
//! assert_eq!(maze.shortest_path_len(), Some(14));
//! assert!((values.v[maze.start()] - 0.95f64.powi(13)).abs() < 1e-9);
//!
//! // Tic-tac-toe: X wins on the diagonal.
//! let game = TicTacToe::from_moves(&[1, 2, 5, 3, 9]).unwrap();
//! assert_eq!(game.outcome(), Some(Outcome::Win(Player::First)));
//!
//! // Double integrator: one exact step from rest.
//! let sys = DoubleIntegrator::new(0.1).unwrap();
//! let mut next = [0.0; 2];
//! sys.step(&[1.0, 0.0], &[1.0], &mut next);
//! assert!((next[0] - 1.005).abs() < 1e-12 && (next[1] - 0.1).abs() < 1e-12);
//! ```
//!
//! ## Features
//!
//! - `serde`: `Serialize` / `Deserialize` on every environment and its configuration.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod chain;
pub mod connect_four;
pub mod double_integrator;
pub mod linear;
pub mod maze;
pub mod pendulum;
pub mod quadratic;
pub mod tictactoe;

pub use chain::Chain;
pub use connect_four::ConnectFour;
pub use double_integrator::{Discretization, DoubleIntegrator};
pub use linear::LinearSystem1D;
pub use maze::{ChangingMaze, GridMaze};
pub use pendulum::{Pendulum, PendulumConfig};
pub use quadratic::OneStepQuadratic;
pub use tictactoe::TicTacToe;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
