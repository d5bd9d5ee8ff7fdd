//! # mbrl-uncertainty
//!
//! Models that know what they do not know, for learning the dynamics of model-based
//! reinforcement learning: `s' ~ N(mu(s, a), sigma^2(s, a))`, with the variance split
//! into an **epistemic** part (lack of data: it shrinks where data is dense and grows away
//! from it, which is what exploration and cautious planning need) and an **aleatoric**
//! part (the noise of the system itself).
//!
//! Every model implements [`Regressor`](mbrl_core::model::Regressor) and
//! [`ProbabilisticRegressor`](mbrl_core::model::ProbabilisticRegressor), takes inputs of
//! any dimension and predicts several outputs.
//!
//! - [`gp`]: exact **Gaussian processes** (Rasmussen & Williams 2006): kernels RBF,
//!   Matern 3/2 and 5/2, constant, white noise, dot product, their sums and products;
//!   `L = chol(K + s^2 I)`, `mean = k*' K^-1 y`, `var = k** - k*' K^-1 k*`;
//!   hyperparameters fitted by maximising the log marginal likelihood with L-BFGS.
//! - [`blr`]: **Bayesian linear regression** on feature maps ([`features`]): prior
//!   `w ~ N(0, alpha^-1 I)`, noise precision `beta`, posterior `S^-1 = alpha I + beta
//!   Phi'Phi`, `m = beta S Phi' y`, predictive variance `1/beta + phi' S phi`, `alpha`
//!   and `beta` by evidence maximisation (Bishop 2006, sec. 3.3-3.5).
//! - [`ensemble`]: **bootstrapped ensembles** of any regressor: `mu = mean_m mu_m`,
//!   `var = mean_m (var_m + mu_m^2) - mu^2`, the spread of the members' means being
//!   epistemic (Lakshminarayanan et al. 2017; Chua et al. 2018).
//! - [`explore`]: acting on uncertainty: the most uncertain of a set of candidate
//!   queries, optimistic and pessimistic values `mean +- beta std`.
//! - [`nn`]: **probabilistic neural networks**, multilayer perceptrons with a Gaussian
//!   head `N(mu(x), e^{s(x)})` whose log-variance stays between learned soft bounds,
//!   trained with Adam on the Gaussian negative log-likelihood with early stopping; an
//!   ensemble of them is PETS's probabilistic ensemble (Chua et al. 2018).
//! - [`normalize`]: per-column standardisation, shared by the models.
//!
//! ## Example
//!
//! A GP learns a one-dimensional dynamics `s' = 0.9 s + 0.2 sin(3 s) + e` from 40
//! noisy transitions, and is sure of itself only where it has seen data:
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::model::ProbabilisticRegressor;
//! use mbrl_core::model::Regressor;
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_uncertainty::gp::{GpConfig, Rbf, White};
//! use rand::RngExt;
//!
//! let g = |s: f64| 0.9 * s + 0.2 * (3.0 * s).sin();
//! let mut rng = rng_from_seed(7);
//! let mut data = Dataset::with_dims(1, 1).unwrap();
//! for _ in 0..40 {
//!     let s: f64 = rng.random_range(-2.0..2.0);
//!     let noise: f64 = rng.random_range(-0.05..0.05);
//!     data.push(&[s], &[g(s) + noise]).unwrap();
//! }
//! let mut gp = GpConfig::new(1.0 * Rbf::new(1.0) + White::new(1e-2)).build().unwrap();
//! gp.fit(&data, &mut rng).unwrap();
//!
//! let inside = gp.predict_distribution(&[0.5]).unwrap();
//! let outside = gp.predict_distribution(&[6.0]).unwrap();
//! assert!((inside.mean[0] - g(0.5)).abs() < 0.05);
//! assert!(outside.epistemic[0] > 100.0 * inside.epistemic[0]);
//! // The fitted noise variance is that of U(-0.05, 0.05), 0.05^2 / 3, give or take.
//! assert!(inside.aleatoric[0] > 2e-4 && inside.aleatoric[0] < 2e-3);
//! ```
//!
//! ## Features
//!
//! - `parallel`: rayon for ensemble members and for faer's dense kernels (the same
//!   results as without, whatever the number of threads);
//! - `serde`: `Serialize` / `Deserialize` on configurations and fitted models.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod blr;
pub mod ensemble;
pub mod explore;
pub mod features;
pub mod gp;
mod linalg;
pub mod nn;
pub mod normalize;
mod simd;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
