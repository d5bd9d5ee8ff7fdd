//! # mbrl-core
//!
//! The vocabulary every crate of the `mbrl` workspace speaks: what a decision problem
//! is, what a model and an optimizer are, what a policy is, how errors read and how runs
//! are seeded. Algorithm crates depend on this crate only, and are generic over its
//! traits, so that a tree search, a model predictive controller or a Dyna agent can be
//! pointed at your own problem by implementing one or two traits.
//!
//! ## The problems
//!
//! A **Markov decision process** is `(S, A, P, r, gamma)`: in state `s` the agent takes
//! action `a`, the world moves to `s' ~ P(. | s, a)` and pays `r(s, a, s')`. The agent
//! seeks a policy `pi(a | s)` that maximises the expected discounted return
//!
//! ```text
//!     G_t = r_t + gamma r_{t+1} + gamma^2 r_{t+2} + ...,      V^pi(s) = E[G_t | s_t = s].
//! ```
//!
//! [`mdp::Mdp`] is a simulator of one, stepped from any state; [`mdp::FiniteMdp`] numbers
//! states and actions (tabular methods); [`mdp::TabularModel`] states `P` itself, so that
//! [`mdp::value_iteration`] computes `V*` by the Bellman optimality backup
//! `V(s) <- max_a sum_s' P(s'|s,a) [r + gamma V(s')]`.
//!
//! A **game** ([`game::Game`]) is two-player, alternating, deterministic and zero-sum:
//! what one player wins the other loses, so a position has one value, negated at every
//! ply (negamax).
//!
//! **Continuous control** ([`control`]) is `x_{t+1} = f(x_t, u_t)` with a cost
//! `J = sum_t c(x_t, u_t) + c_T(x_T)` to minimise; [`control::Dynamics`] steps into a
//! caller's buffer, [`control::SampledDynamics`] samples stochastic or learned models.
//!
//! ## The tools
//!
//! - **Models** ([`model`]): a [`model::Regressor`] learns `y = f(x)` from a
//!   [`data::Dataset`]; a [`model::ProbabilisticRegressor`] predicts
//!   `y ~ N(mu(x), sigma^2_epistemic(x) + sigma^2_aleatoric(x))`.
//! - **Optimizers** ([`optim`]): an [`optim::Objective`] `f: R^d -> R`; population
//!   methods in ask-and-tell form ([`optim::AskTell`]) with warm start; any iterative
//!   [`optim::Minimizer`] driven by [`optim::minimize`] with stopping rules and an
//!   observer; [`lbfgs`], a box-constrained L-BFGS shared by the crates that need a local
//!   quasi-Newton step (Gaussian-process fitting, generalized annealing); [`descent`], the
//!   gradient step rules (momentum, Adam) shared by SGD and neural-network training.
//! - **Policies** ([`policy`]): `act(state) -> action`; planners are policies.
//! - **Experience** ([`replay`]): transitions, a ring replay buffer, and the dataset of a
//!   dynamics model.
//! - **Errors** ([`error`]): one [`Error`] type whose messages name the bad parameter and
//!   its value.
//! - **Seeding** ([`seed`]): every draw comes from the caller's generator; the same seed
//!   gives the same result on every run and with any number of threads.
//!
//! ## Example
//!
//! A one-step decision problem solved with a hand-written random search, through the
//! core traits only:
//!
//! ```
//! use mbrl_core::optim::{Objective, from_fn};
//! use mbrl_core::seed::rng_from_seed;
//! use rand::RngExt;
//!
//! // Reward -(a - 2)^2 for action a, as a cost to minimise.
//! let cost = from_fn(1, |a: &[f64]| (a[0] - 2.0).powi(2));
//! let mut rng = rng_from_seed(42);
//! let best = (0..1000)
//!     .map(|_| rng.random_range(-5.0..5.0))
//!     .min_by(|a: &f64, b: &f64| cost.cost(&[*a]).total_cmp(&cost.cost(&[*b])))
//!     .unwrap();
//! assert!((best - 2.0).abs() < 0.05);
//! ```

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod control;
pub mod data;
pub mod descent;
pub mod error;
pub mod game;
pub mod lbfgs;
pub mod mdp;
pub mod model;
pub mod optim;
pub mod policy;
pub mod replay;
pub mod seed;

pub use error::{Error, Result};

/// The traits and types most code needs, in one `use`.
pub mod prelude {
    pub use crate::control::{Bounds, Cost, Dynamics, QuadraticCost, SampledDynamics};
    pub use crate::data::Dataset;
    pub use crate::error::{Error, Result};
    pub use crate::game::{Game, Outcome, Player};
    pub use crate::lbfgs::{LbfgsConfig, lbfgs};
    pub use crate::mdp::{DiscreteActions, FiniteMdp, Mdp, Step, TabularModel};
    pub use crate::model::{Predictive, ProbabilisticRegressor, Regressor};
    pub use crate::optim::{
        AskTell, Control, FiniteSum, Gradient, Minimizer, Objective, Observer, Progress, Stop,
        minimize, minimize_with,
    };
    pub use crate::policy::Policy;
    pub use crate::replay::{ReplayBuffer, Transition};
    pub use crate::seed::rng_from_seed;
}
