//! # mbrl-optim
//!
//! Optimizers for model-based reinforcement learning: fitting models by stochastic
//! gradient descent, and planning (choosing action sequences) with derivative-free
//! population methods. Every method speaks the vocabulary of
//! [`mbrl_core::optim`]: it minimises an [`Objective`](mbrl_core::optim::Objective) (or
//! a [`FiniteSum`](mbrl_core::optim::FiniteSum) loss), implements
//! [`Minimizer`](mbrl_core::optim::Minimizer) so that
//! [`minimize`](mbrl_core::optim::minimize) runs it with stopping rules and an observer,
//! and, when it is population based, [`AskTell`](mbrl_core::optim::AskTell) with warm
//! start, which is what model predictive control plans with. Every method takes its
//! randomness from the caller's generator and validates its configuration once, when
//! it is built.
//!
//! ## The methods
//!
//! - **Stochastic gradient descent** (`sgd`): `theta <- theta - eta_t g_t` with
//!   `g_t` the gradient of the loss on a mini-batch, plus momentum
//!   (`v <- beta v + g`, `theta <- theta - eta v`) and Adam (bias-corrected running
//!   moments `m`, `v` of the gradient, `theta <- theta - eta m_hat / (sqrt(v_hat) + eps)`).
//!   The `LinearModel` `y = W [1, x]` with its squared loss over a
//!   [`Dataset`](mbrl_core::data::Dataset) makes fitting a transition model
//!   `s' = w0 + w1 s + w2 a` a few lines.
//! - **Cross-entropy method** (`cem`): sample `x_i ~ N(mu, diag(sigma^2))`, keep the
//!   `K` cheapest (the elites), refit `mu`, `sigma` to them, smooth
//!   (`mu <- alpha mu_old + (1 - alpha) mu_elite`), repeat (Rubinstein & Kroese 2004).
//!   Full covariance, quantile elites, a spread floor, box bounds and iCEM elite keeping
//!   are options.
//! - **Simulated annealing** and **generalized annealing** (`anneal`): Metropolis
//!   acceptance `P(accept) = min(1, exp(-(f' - f) / T))` under a cooling schedule `T_k`.
//! - **Evolutionary algorithms** (`evolution`): a real-valued genetic algorithm and
//!   CMA-ES.
//! - [`test_functions`]: sphere, Rosenbrock, Rastrigin and Ackley in any dimension, with
//!   gradients.
//!
//! ## Features
//!
//! - `parallel`: population costs are evaluated with rayon when the objective is
//!   wrapped in [`Parallel`] (see [`parallel`]). Only the evaluation is split between
//!   threads; sampling and updates stay on the caller's generator, so results are
//!   bitwise the same as without the feature, for a seed and any number of threads.
//!   Every population method of the crate evaluates through
//!   [`Objective::cost_batch`](mbrl_core::optim::Objective::cost_batch), so the wrapper
//!   is the one mechanism for all of them.
//! - `serde`: `Serialize` / `Deserialize` on configurations and states.
//!
//! ## Example
//!
//! ```
//! use mbrl_core::optim::Objective;
//! use mbrl_optim::test_functions::{Rastrigin, TestFunction};
//!
//! let f = Rastrigin::new(2).unwrap();
//! assert_eq!(f.cost(&f.minimizer()), 0.0);
//! ```

#![forbid(unsafe_code)]
#![deny(missing_docs)]

// ---- modules of optim-a (sgd, linear model, cem, test functions, parallel) ----
pub mod cem;
pub mod linear_model;
pub mod parallel;
pub mod sgd;
pub mod test_functions;
// ---- end of optim-a modules ----

// ---- modules of optim-b (anneal, evolution): add `pub mod` lines below ----
// ---- end of optim-b modules ----

// ---- re-exports of optim-a ----
pub use cem::{BoundHandling, Cem, CemConfig, CemSolution, Covariance, Elites};
pub use linear_model::{LinearModel, SquaredLoss};
pub use parallel::Parallel;
pub use sgd::{FullBatch, LearningRate, Method, Reduction, Sampling, Sgd, SgdConfig};
// ---- end of optim-a re-exports ----

// ---- re-exports of optim-b: add `pub use` lines below ----
// ---- end of optim-b re-exports ----
