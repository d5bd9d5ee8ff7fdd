//! Probabilistic neural networks: multilayer perceptrons with a Gaussian head, the
//! members of PETS's probabilistic ensemble (Chua, Calandra, McAllister & Levine, *Deep
//! Reinforcement Learning in a Handful of Trials using Probabilistic Dynamics Models*,
//! NeurIPS 2018).
//!
//! A network maps an input `x` (for dynamics, the state and action) through hidden
//! layers `h_l = act(W_l h_{l-1} + b_l)` (ReLU, tanh or SiLU; [`mlp`]) to `2k` outputs,
//! a mean `mu(x)` and a log-variance `s(x)` for each of the `k` targets, the
//! log-variance kept softly inside learned bounds ([`gaussian`]):
//!
//! ```text
//!   y | x ~ N( mu(x), diag e^{s(x)} ),
//!   s = min + softplus( max - softplus(max - r) - min ),   r the raw output.
//! ```
//!
//! It is trained ([`train`]) with Adam ([`mbrl_core::descent`]) on mini-batches of the
//! Gaussian negative log-likelihood (the PETS loss, plus weight decay and a small
//! penalty `c (max - min)` on the bounds), with inputs and targets standardised on the
//! training rows, and early stopping on a held-out fraction (keeping the best weights):
//!
//! ```text
//!   L(theta) = 1/(B k) sum_{j,i} [ (mu_i(x_j) - y_ji)^2 e^{-s_i(x_j)} + s_i(x_j) ]
//!              + sum_l lambda_l/2 ||W_l||^2 + c sum_i (max_i - min_i)
//! ```
//!
//! One network's variance is **aleatoric**: it learns the noise of the data, including
//! noise that changes with the input (heteroscedastic). Its **epistemic** uncertainty is
//! reported as 0; an [`Ensemble`](crate::ensemble::Ensemble) of networks, each trained
//! on its own bootstrap resample from its own initial weights, measures it by the members'
//! disagreement. That ensemble of 5 is PETS's "PE" model, and trajectory sampling
//! propagates each particle through one member
//! ([`predict_member_into`](mbrl_core::model::ProbabilisticRegressor::predict_member_into)).
//!
//! The forward and backward passes work on whole batches with faer's matrix products
//! (one sample per column), and prediction reuses buffers, so it allocates nothing once
//! warm. Everything is `f64` and deterministic for a seed.
//!
//! - [`PnnConfig`] (with [`Layer`], [`Activation`], [`Init`]): the settings and their
//!   defaults (2 x 200 SiLU, Adam `1e-3`, batch 256, PETS's weight decays);
//! - [`Pnn`]: the network, a [`Regressor`](mbrl_core::model::Regressor) and
//!   [`ProbabilisticRegressor`](mbrl_core::model::ProbabilisticRegressor);
//! - [`TrainReport`]: epochs, losses, the kept epoch.
//!
//! # Example
//!
//! Noise that grows with `|x|`: one network learns both the mean and how the noise
//! changes.
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::model::ProbabilisticRegressor;
//! use mbrl_core::model::Regressor;
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_uncertainty::nn::{Layer, PnnConfig};
//! use rand::RngExt;
//! use rand_distr::{Distribution, StandardNormal};
//!
//! let noise = |x: f64| 0.05 + 0.1 * x.abs();
//! let mut rng = rng_from_seed(3);
//! let mut data = Dataset::with_dims(1, 1).unwrap();
//! for _ in 0..600 {
//!     let x: f64 = rng.random_range(-2.0..2.0);
//!     let e: f64 = StandardNormal.sample(&mut rng);
//!     data.push(&[x], &[x.sin() + noise(x) * e]).unwrap();
//! }
//! let config = PnnConfig {
//!     max_epochs: 150,
//!     batch_size: 64,
//!     learning_rate: mbrl_core::descent::LearningRate::Constant(3e-3),
//!     ..PnnConfig::with_hidden(vec![Layer::silu(32); 2])
//! };
//! let mut net = config.build().unwrap();
//! net.fit(&data, &mut rng).unwrap();
//!
//! let near = net.predict_distribution(&[0.1]).unwrap();
//! let far = net.predict_distribution(&[1.8]).unwrap();
//! assert!((near.mean[0] - 0.1f64.sin()).abs() < 0.05);
//! assert_eq!(near.epistemic[0], 0.0);
//! // The predicted noise std follows 0.05 + 0.1 |x|: 0.06 near 0, 0.23 at 1.8.
//! assert!(far.std(0) > 2.0 * near.std(0));
//! ```

pub mod activation;
mod config;
pub mod gaussian;
pub mod mlp;
mod pnn;
pub mod train;

pub use activation::Activation;
pub use config::{Init, Layer, PnnConfig};
pub use mlp::Workspace;
pub use pnn::{PREDICT_BLOCK, Pnn};
pub use train::TrainReport;
