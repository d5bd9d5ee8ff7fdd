//! # mbrl-dyna
//!
//! Dyna: learn a model of the world from real experience, and plan with it between real
//! steps. Tabular Dyna-Q, Dyna-Q+ and prioritized sweeping on any
//! [`FiniteMdp`](mbrl_core::mdp::FiniteMdp), after Sutton & Barto, *Reinforcement
//! Learning: An Introduction* (2nd ed., 2018), chapter 8.
//!
//! ## The method
//!
//! An agent keeps action values `Q(s, a)` ([`QTable`]) and acts epsilon-greedily on them
//! (ties broken at random). After every real transition `s --a--> (r, s')` it
//!
//! 1. updates `Q` from the real transition (one-step Q-learning),
//!
//!    ```text
//!        Q(s, a) <- Q(s, a) + alpha [ r + gamma max_a' Q(s', a') - Q(s, a) ],
//!    ```
//!
//! 2. updates its [`Model`] of the world (the last outcome of the pair, or the counts of
//!    its outcomes), and
//! 3. **plans**: makes `n` more updates of the same form from transitions the model
//!    simulates.
//!
//! Planning turns computation into fewer real steps: on Sutton & Barto's Dyna maze
//! (shortest path 14 moves) the episodes of an agent with `n = 50` are down to about 17
//! steps (epsilon-greedy) from the third episode on, where Q-learning (`n = 0`) takes 25
//! to 35 episodes to get there. The variants differ in *what* they plan on:
//!
//! | agent | planning update | for |
//! | --- | --- | --- |
//! | [`DynaQ`] | a previously seen pair drawn uniformly (`O(1)`) | the baseline (section 8.2) |
//! | [`DynaQPlus`] | a visited state and any action, reward `r + kappa sqrt(tau)` for a pair untried for `tau` steps | worlds that change (section 8.3) |
//! | [`PrioritizedSweeping`] | the pair of largest `|target - Q|`, then its predecessors | focusing updates (section 8.4) |
//!
//! Every agent implements [`TabularAgent`] (learn, plan, count) and
//! [`mbrl_core::policy::Policy`]; [`experiment`] runs them on fixed or changing worlds
//! and records learning curves (steps per episode, cumulative reward per step, value
//! updates). Planning updates allocate nothing.
//!
//! ## Example
//!
//! Dyna-Q on the three-state chain `S0 <-> S1 -> S2` (+1 on reaching `S2`):
//!
//! ```
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_dyna::{DynaQ, DynaQConfig, TabularAgent, experiment};
//! use mbrl_envs::Chain;
//!
//! let chain = Chain::new(); // gamma = 0.99
//! let config = DynaQConfig { alpha: 0.1, gamma: 0.99, epsilon: 0.1, planning_steps: 5 };
//! let mut agent = DynaQ::for_mdp(config, &chain).unwrap();
//! let mut rng = rng_from_seed(7);
//! let curve = experiment::run_episodes(&mut agent, &chain, 30, 1000, &mut rng).unwrap();
//! // The greedy policy is right, right, and the episodes are about 2 steps long (the
//! // shortest is 2; epsilon = 0.1 exploration adds a few).
//! assert_eq!(agent.q().greedy_policy()[..2], [Chain::RIGHT, Chain::RIGHT]);
//! let last: usize = curve.steps_per_episode[20..].iter().sum();
//! assert!(last <= 30, "{last} steps in 10 episodes");
//! ```
//!
//! ## Features
//!
//! - `serde`: `Serialize` / `Deserialize` on tables, models, queues, agents, configs and
//!   curves.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod agent;
pub mod dyna_q;
pub mod dyna_q_plus;
pub mod experiment;
pub mod model;
pub mod prioritized_sweeping;
pub mod queue;
pub mod table;

pub use agent::{Counts, TabularAgent};
pub use dyna_q::{DynaQ, DynaQConfig};
pub use dyna_q_plus::{DynaQPlus, DynaQPlusConfig};
pub use experiment::LearningCurve;
pub use model::{DeterministicModel, Model, SampleModel};
pub use prioritized_sweeping::{PrioritizedSweeping, PrioritizedSweepingConfig};
pub use queue::PriorityQueue;
pub use table::QTable;

/// The README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
