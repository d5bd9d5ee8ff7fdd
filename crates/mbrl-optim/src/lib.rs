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
//! - **Stochastic gradient descent** ([`sgd`], [`Sgd`]): `theta <- theta - eta_t g_t`
//!   with `g_t` the gradient of the loss on a mini-batch, plus momentum
//!   (`v <- beta v + g`, `theta <- theta - eta v`) and Adam (bias-corrected running
//!   moments `m`, `v` of the gradient, `theta <- theta - eta m_hat / (sqrt(v_hat) + eps)`).
//!   The [`LinearModel`] `y = W [1, x]` with its squared loss over a
//!   [`Dataset`](mbrl_core::data::Dataset) ([`linear_model`]) makes fitting a transition
//!   model `s' = w0 + w1 s + w2 a` a few lines. [`FullBatch`] runs the same solver on any
//!   [`Gradient`](mbrl_core::optim::Gradient) objective.
//! - **Cross-entropy method** ([`cem`], [`Cem`]): sample `x_i ~ N(mu, diag(sigma^2))`,
//!   keep the `K` cheapest (the elites), refit `mu`, `sigma` to them, smooth
//!   (`mu <- alpha mu_old + (1 - alpha) mu_elite`, the same for `sigma`), repeat
//!   (Rubinstein & Kroese 2004). Full covariance, quantile elites, a spread floor, box
//!   bounds (clipping or a truncated normal) and iCEM elite keeping are options.
//! - **Simulated annealing** ([`anneal`], [`SimulatedAnnealing`]) over any state type
//!   with a user neighbour `FnMut(&S, T, &mut dyn Rng) -> S`: Metropolis acceptance
//!   `P(accept) = min(1, exp(-(f' - f) / T_k))` under exponential, linear, logarithmic or
//!   fast (Cauchy) cooling, reannealing from the best state; [`GaussianAnnealing`] for
//!   real vectors in a box.
//! - **Generalized annealing** ([`generalized_annealing`], [`GeneralizedAnnealing`]): the
//!   method of scipy's `dual_annealing` (Tsallis & Stariolo; Xiang et al.): heavy-tailed
//!   visits `dx = sigma(T) x / |y|^((q_v - 1)/(3 - q_v))`, generalized acceptance
//!   `[1 - (1 - q_a) df / T_a]^(1/(1 - q_a))`, and L-BFGS local searches from the best
//!   points.
//! - **Evolutionary algorithms** ([`evolution`]): a real-valued [`GeneticAlgorithm`]
//!   (tournament selection, BLX/SBX/uniform crossover, Gaussian mutation, elitism) and
//!   [`Cmaes`], Hansen's `(mu/mu_w, lambda)`-CMA-ES: sample `N(m, sigma^2 C)`, move `m`
//!   to the weighted mean of the best, adapt `sigma` by the length of the evolution path
//!   and `C` by rank-one and rank-mu updates; IPOP restarts.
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
//! Learn a model of `s' = s + 0.5 a + noise` from data by SGD, then plan the action that
//! brings the state from 0 to 2 with CEM on the learned model:
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::optim::{AskTell, Stop, from_fn, minimize};
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_optim::{Cem, CemConfig, LearningRate, LinearModel, Method, Sgd, SgdConfig};
//! use rand::RngExt;
//!
//! let mut rng = rng_from_seed(0);
//! // 200 transitions (s, a) -> s'.
//! let (mut inputs, mut targets) = (Vec::new(), Vec::new());
//! for _ in 0..200 {
//!     let (s, a): (f64, f64) = (rng.random_range(-2.0..2.0), rng.random_range(-1.0..1.0));
//!     inputs.extend([s, a]);
//!     targets.push(s + 0.5 * a + 0.01 * rng.random_range(-1.0..1.0));
//! }
//! let data = Dataset::new(inputs, targets, 2, 1).unwrap();
//!
//! // Fit s' = w0 + w1 s + w2 a by mini-batch Adam.
//! let config = SgdConfig {
//!     learning_rate: LearningRate::Exponential { initial: 0.05, gamma: 0.999 },
//!     method: Method::adam(),
//!     ..SgdConfig::default()
//! };
//! let mut sgd = Sgd::new(config, &[0.0; 3]).unwrap();
//! let loss = LinearModel::squared_loss(&data);
//! let fit = minimize(&mut sgd, &loss, &Stop::new().max_iterations(300), &mut rng).unwrap();
//! let model = LinearModel::from_params(2, 1, fit.solution).unwrap();
//! assert!((model.weights(0)[1] - 0.5).abs() < 0.01);
//!
//! // Plan: the action a minimising (model(s = 0, a) - 2)^2.
//! let cost = from_fn(1, |a: &[f64]| (model.predict(&[0.0, a[0]]).unwrap()[0] - 2.0).powi(2));
//! let mut cem = Cem::new(CemConfig::default(), &[0.0], &[2.0]).unwrap();
//! minimize(&mut cem, &cost, &Stop::new().max_iterations(30), &mut rng).unwrap();
//! assert!((cem.mean()[0] - 4.0).abs() < 0.05);
//! ```

#![forbid(unsafe_code)]
#![deny(missing_docs)]

// ---- modules of optim-a (sgd, linear model, cem, test functions, parallel) ----
pub mod cem;
pub mod linear_model;
pub mod parallel;
pub mod sgd;
pub mod test_functions;

/// The examples of `README.md`, run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
// ---- end of optim-a modules ----

// ---- modules of optim-b (anneal, evolution): add `pub mod` lines below ----
pub mod anneal;
pub mod evolution;
pub mod generalized_annealing;
// ---- end of optim-b modules ----

// ---- re-exports of optim-a ----
pub use cem::{BoundHandling, Cem, CemConfig, CemSolution, Covariance, Elites};
pub use linear_model::{LinearModel, SquaredLoss};
pub use parallel::Parallel;
pub use sgd::{FullBatch, LearningRate, Method, Reduction, Sampling, Sgd, SgdConfig};
// ---- end of optim-a re-exports ----

// ---- re-exports of optim-b: add `pub use` lines below ----
pub use anneal::{
    AnnealConfig, Cooling, GaussianAnnealing, GaussianConfig, Neighbour, Restart,
    SimulatedAnnealing,
};
pub use evolution::{Cmaes, CmaesConfig, Crossover, GaConfig, GeneticAlgorithm, Ipop};
pub use generalized_annealing::{FiniteDifference, GeneralizedAnnealing, GsaConfig};
// ---- end of optim-b re-exports ----
