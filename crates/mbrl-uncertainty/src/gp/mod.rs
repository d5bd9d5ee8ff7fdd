//! Gaussian-process regression.
//!
//! A Gaussian process puts a prior `f ~ GP(0, k(x, x'))` on the unknown function and
//! observes `y = f(x) + e`, `e ~ N(0, s^2)`. Given training inputs `X` and targets `y`,
//! the posterior at a test input `x*` is Gaussian with (Rasmussen & Williams, *Gaussian
//! Processes for Machine Learning*, MIT Press 2006, eqs. 2.25-2.26, Algorithm 2.1)
//!
//! ```text
//!   L = chol(K + s^2 I),      K = k(X, X),  k* = k(X, x*)
//!   alpha = L' \ (L \ y)
//!   mean(x*) = k*' alpha
//!   var(x*)  = k(x*, x*) - v'v,   v = L \ k*
//!   log p(y | X, theta) = -1/2 y' alpha - sum_i log L_ii - n/2 log 2 pi
//! ```
//!
//! The kernel's hyperparameters `theta` (signal variance, length scales, noise level) are
//! fitted by maximising the log marginal likelihood, whose gradient is (R&W eq. 5.9)
//!
//! ```text
//!   d log p / d theta_j = 1/2 tr( (alpha alpha' - K^-1) dK/dtheta_j ),
//! ```
//!
//! with box-bounded L-BFGS ([`mbrl_core::lbfgs`]) on `log theta`, from the kernel's own
//! hyperparameters and optionally from random restarts, as scikit-learn's
//! `GaussianProcessRegressor` does.
//!
//! - [`kernel`]: the covariance functions ([`Rbf`], [`Matern32`], [`Matern52`],
//!   [`Constant`], [`White`], [`DotProduct`], sums and products);
//! - [`GaussianProcess`] / [`GpConfig`]: fitting, prediction (mean, variance split into
//!   epistemic and aleatoric, full covariance, posterior samples), incremental updates;
//! - [`log_marginal_likelihood`]: the objective and its gradient on their own.
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::model::{ProbabilisticRegressor, Regressor};
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_uncertainty::gp::{GpConfig, Matern52, White};
//!
//! // s' = s + 0.1 sin(s), observed with noise: learn it from 30 samples.
//! let mut rng = rng_from_seed(1);
//! let s: Vec<f64> = (0..30).map(|i| -3.0 + 0.2 * i as f64).collect();
//! let next: Vec<f64> = s.iter().map(|x| x + 0.1 * x.sin()).collect();
//! let data = Dataset::new(s, next, 1, 1).unwrap();
//! let config = GpConfig {
//!     normalize_targets: true,
//!     ..GpConfig::new(1.0 * Matern52::new(1.0) + White::new(1e-3))
//! };
//! let mut gp = config.build().unwrap();
//! gp.fit(&data, &mut rng).unwrap();
//! let p = gp.predict_distribution(&[0.3]).unwrap();
//! assert!((p.mean[0] - (0.3 + 0.1 * 0.3f64.sin())).abs() < 1e-2);
//! assert!(p.std(0) < 0.05);
//! ```

pub mod kernel;
mod lml;
mod process;

pub use kernel::{
    Constant, DotProduct, Hyperparameter, Kernel, Matern32, Matern52, Product, Rbf, Sum, White,
};
pub use lml::{FitReport, log_marginal_likelihood};
pub use process::{GaussianProcess, GpConfig, Outputs};
