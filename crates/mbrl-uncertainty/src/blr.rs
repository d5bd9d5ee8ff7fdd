//! Bayesian linear regression on feature maps, with evidence maximisation.
//!
//! The model (Bishop, *Pattern Recognition and Machine Learning*, 2006, sec. 3.3-3.5):
//! `y = w' phi(x) + e` with the prior `w ~ N(0, alpha^-1 I)` and noise
//! `e ~ N(0, beta^-1)`. With the design matrix `Phi` (`n x p`, row `i` = `phi(x_i)'`),
//! the posterior over the weights is Gaussian, in closed form (eqs. 3.53-3.54),
//!
//! ```text
//!   S^-1 = A = alpha I + beta Phi'Phi,        m = beta S Phi' y,
//! ```
//!
//! and the predictive distribution at `x` (eqs. 3.58-3.59) is
//!
//! ```text
//!   mean = m' phi(x),      var = 1/beta  +  phi(x)' S phi(x)
//!                                (aleatoric)  (epistemic)
//! ```
//!
//! The log evidence (eq. 3.86), with `E(m) = beta/2 |y - Phi m|^2 + alpha/2 m'm`, is
//!
//! ```text
//!   log p(y | alpha, beta) = p/2 log alpha + n/2 log beta - E(m) - 1/2 log |A| - n/2 log 2 pi,
//! ```
//!
//! and is maximised over `alpha` and `beta` by MacKay's fixed-point iteration (eqs.
//! 3.91-3.95) in the eigenbasis `Phi'Phi u_i = lambda_i u_i`:
//!
//! ```text
//!   gamma = sum_i beta lambda_i / (alpha + beta lambda_i)    (well-determined parameters)
//!   alpha <- gamma / m'm,          1/beta <- |y - Phi m|^2 / (n - gamma).
//! ```
//!
//! Each output has its own `alpha`, `beta` and posterior; the features are shared. The
//! model is a GP with kernel `k(x, x') = phi(x)'phi(x') / alpha` and noise `1/beta`, at a
//! cost of `O(n p^2)` instead of `O(n^3)`.
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::model::{ProbabilisticRegressor, Regressor};
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_uncertainty::blr::BlrConfig;
//! use mbrl_uncertainty::features::Polynomial;
//!
//! // y = 1 - 2x + x^2 observed without noise but for a little rounding.
//! let x: Vec<f64> = (0..50).map(|i| -1.0 + i as f64 / 25.0).collect();
//! let y: Vec<f64> = x.iter().map(|v| 1.0 - 2.0 * v + v * v + 1e-3 * (7.0 * v).sin()).collect();
//! let data = Dataset::new(x, y, 1, 1).unwrap();
//! let mut blr = BlrConfig::new(Polynomial::new(2)).build().unwrap();
//! blr.fit(&data, &mut rng_from_seed(0)).unwrap();
//! let w = blr.weights(0).unwrap();
//! assert!((w[0] - 1.0).abs() < 1e-3 && (w[1] + 2.0).abs() < 1e-3 && (w[2] - 1.0).abs() < 1e-3);
//! let p = blr.predict_distribution(&[0.5]).unwrap();
//! assert!(p.aleatoric[0].sqrt() < 2e-3); // evidence maximisation found the small noise
//! ```

use mbrl_core::data::Dataset;
use mbrl_core::error::{check_at_least, check_dim, check_positive};
use mbrl_core::model::{Predictive, ProbabilisticRegressor, Regressor};
use mbrl_core::{Error, Result};
use rand::Rng;

use crate::features::FeatureMap;
use crate::linalg::{self, Scratch};

const LN_2PI: f64 = 1.837_877_066_409_345_3;
/// The precisions stay within `[PRECISION_MIN, PRECISION_MAX]` during evidence
/// maximisation (an exact fit would otherwise send `beta` to infinity).
const PRECISION_MIN: f64 = 1e-12;
const PRECISION_MAX: f64 = 1e12;

/// Settings of [`BayesianLinearRegression`]; see [`BlrConfig::new`] for the defaults.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BlrConfig<F> {
    /// The feature map `phi`.
    pub features: F,
    /// Prior precision `alpha` of the weights (the start of evidence maximisation).
    /// Default: 1.
    pub alpha: f64,
    /// Noise precision `beta` (the start of evidence maximisation). Default: 1.
    pub beta: f64,
    /// Maximise the evidence over `alpha` and `beta`. Default: `true`.
    pub optimize: bool,
    /// Fixed-point iterations at most. Default: 500.
    pub max_iterations: usize,
    /// Stop when `log alpha` and `log beta` change by less than this. Default: `1e-10`.
    pub tolerance: f64,
}

impl<F: FeatureMap> BlrConfig<F> {
    /// The configuration with feature map `features` and the defaults.
    pub fn new(features: F) -> Self {
        BlrConfig {
            features,
            alpha: 1.0,
            beta: 1.0,
            optimize: true,
            max_iterations: 500,
            tolerance: 1e-10,
        }
    }

    /// Checks the configuration and makes an unfitted model.
    ///
    /// # Errors
    /// A non-positive `alpha`, `beta` or `tolerance`, or `max_iterations == 0`.
    pub fn build(self) -> Result<BayesianLinearRegression<F>> {
        check_positive("alpha", self.alpha)?;
        check_positive("beta", self.beta)?;
        check_positive("tolerance", self.tolerance)?;
        check_at_least("max_iterations", self.max_iterations, 1)?;
        Ok(BayesianLinearRegression {
            config: self,
            fitted: None,
        })
    }
}

/// The posterior of one output.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Head {
    alpha: f64,
    beta: f64,
    /// Posterior mean of the weights.
    mean: Vec<f64>,
    /// Cholesky factor of `A = alpha I + beta Phi'Phi` (`p x p`, lower).
    chol: Vec<f64>,
    log_evidence: f64,
    iterations: usize,
}

#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Fitted<F> {
    features: F,
    d: usize,
    m: usize,
    p: usize,
    heads: Vec<Head>,
}

/// Bayesian linear regression; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BayesianLinearRegression<F> {
    config: BlrConfig<F>,
    fitted: Option<Fitted<F>>,
}

/// Rows handled per block in prediction.
const BLOCK: usize = 256;

impl<F: FeatureMap> BayesianLinearRegression<F> {
    /// The configuration.
    pub fn config(&self) -> &BlrConfig<F> {
        &self.config
    }

    fn fitted(&self) -> Result<&Fitted<F>> {
        self.fitted.as_ref().ok_or(Error::NotFitted)
    }

    fn head(&self, output: usize) -> Result<&Head> {
        let f = self.fitted()?;
        f.heads.get(output).ok_or_else(|| {
            Error::invalid("output", output, format!("the model has {} output(s)", f.m))
        })
    }

    /// The fitted feature map.
    ///
    /// # Errors
    /// Not fitted.
    pub fn features(&self) -> Result<&F> {
        Ok(&self.fitted()?.features)
    }

    /// The posterior mean of the weights of output `output`.
    ///
    /// # Errors
    /// Not fitted, or an output out of range.
    pub fn weights(&self, output: usize) -> Result<&[f64]> {
        Ok(&self.head(output)?.mean)
    }

    /// The prior precision `alpha` of output `output` (fitted if optimised).
    ///
    /// # Errors
    /// As [`BayesianLinearRegression::weights`].
    pub fn alpha(&self, output: usize) -> Result<f64> {
        Ok(self.head(output)?.alpha)
    }

    /// The noise precision `beta` of output `output` (fitted if optimised).
    ///
    /// # Errors
    /// As [`BayesianLinearRegression::weights`].
    pub fn beta(&self, output: usize) -> Result<f64> {
        Ok(self.head(output)?.beta)
    }

    /// The log evidence `log p(y | alpha, beta)` of output `output`.
    ///
    /// # Errors
    /// As [`BayesianLinearRegression::weights`].
    pub fn log_evidence(&self, output: usize) -> Result<f64> {
        Ok(self.head(output)?.log_evidence)
    }

    /// Fixed-point iterations made for output `output` (0 without optimisation).
    ///
    /// # Errors
    /// As [`BayesianLinearRegression::weights`].
    pub fn iterations(&self, output: usize) -> Result<usize> {
        Ok(self.head(output)?.iterations)
    }

    fn predict_impl(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        mut var: Option<(&mut [f64], Option<&mut [f64]>)>,
    ) -> Result<()> {
        let f = self.fitted()?;
        let (d, m, p) = (f.d, f.m, f.p);
        if !inputs.len().is_multiple_of(d) {
            return Err(Error::invalid(
                "inputs",
                format!("a slice of length {}", inputs.len()),
                format!("length must be a multiple of input_dim = {d}"),
            ));
        }
        mbrl_core::error::check_all_finite("inputs", inputs)?;
        let rows = inputs.len() / d;
        check_dim("mean", rows * m, mean.len())?;
        if let Some((v, a)) = &var {
            check_dim("variance", rows * m, v.len())?;
            if let Some(a) = a {
                check_dim("aleatoric", rows * m, a.len())?;
            }
        }
        let block = BLOCK.min(rows.max(1));
        let mut phi = vec![0.0; p * block];
        let mut v = vec![0.0; p * block];
        for start in (0..rows).step_by(block) {
            let c = block.min(rows - start);
            for t in 0..c {
                let r = start + t;
                f.features
                    .map(&inputs[r * d..(r + 1) * d], &mut phi[t * p..(t + 1) * p]);
            }
            for (o, head) in f.heads.iter().enumerate() {
                for t in 0..c {
                    let ph = &phi[t * p..(t + 1) * p];
                    mean[(start + t) * m + o] = ph.iter().zip(&head.mean).map(|(a, b)| a * b).sum();
                }
                if let Some((epi, ale)) = &mut var {
                    v[..p * c].copy_from_slice(&phi[..p * c]);
                    linalg::solve_lower(&head.chol, p, &mut v, c);
                    for t in 0..c {
                        let e: f64 = v[t * p..(t + 1) * p].iter().map(|a| a * a).sum();
                        let idx = (start + t) * m + o;
                        match ale {
                            Some(a) => {
                                epi[idx] = e;
                                a[idx] = 1.0 / head.beta;
                            }
                            None => epi[idx] = e + 1.0 / head.beta,
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// `A = alpha I + beta G`, its factor, and the posterior mean `m = beta A^-1 Phi'y`.
fn posterior(
    g: &[f64],
    phit_y: &[f64],
    p: usize,
    alpha: f64,
    beta: f64,
    scratch: &mut Scratch,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut a: Vec<f64> = g.iter().map(|v| beta * v).collect();
    for i in 0..p {
        a[i + i * p] += alpha;
    }
    if !linalg::cholesky_in_place(&mut a, p, scratch) {
        return Err(Error::numerical(format!(
            "alpha I + beta Phi'Phi is not positive definite (alpha = {alpha:e}, beta = {beta:e})"
        )));
    }
    let mut mean: Vec<f64> = phit_y.iter().map(|v| beta * v).collect();
    linalg::cholesky_solve(&a, p, &mut mean, 1);
    Ok((a, mean))
}

impl<F: FeatureMap> Regressor for BayesianLinearRegression<F> {
    fn fit<R: Rng + ?Sized>(&mut self, data: &Dataset, rng: &mut R) -> Result<()> {
        if data.is_empty() {
            return Err(Error::Empty { name: "data" });
        }
        let (n, d, m) = (data.len(), data.input_dim(), data.output_dim());
        let mut features = self.config.features.clone();
        features.prepare(data.inputs(), d, rng)?;
        let p = features.n_features();
        check_at_least("n_features", p, 1)?;
        // Phi' (p x n column-major: the features of row i are contiguous).
        let mut phit = vec![0.0; p * n];
        for i in 0..n {
            features.map(data.input(i), &mut phit[i * p..(i + 1) * p]);
        }
        mbrl_core::error::check_all_finite("features", &phit)?;
        // G = Phi'Phi.
        let mut g = vec![0.0; p * p];
        faer::linalg::matmul::matmul(
            linalg::view_mut(&mut g, p, p),
            faer::Accum::Replace,
            linalg::view(&phit, p, n),
            linalg::view(&phit, p, n).transpose(),
            1.0,
            linalg::par(),
        );
        // Eigenvalues of G and the projections of Phi'y on its eigenvectors.
        let eig = if self.config.optimize {
            let e = linalg::view(&g, p, p)
                .self_adjoint_eigen(faer::Side::Lower)
                .map_err(|e| Error::numerical(format!("eigendecomposition of Phi'Phi: {e:?}")))?;
            let lambda: Vec<f64> = (0..p).map(|i| e.S().column_vector()[i].max(0.0)).collect();
            Some((e.U().to_owned(), lambda))
        } else {
            None
        };
        let mut scratch = Scratch::default();
        let mut heads = Vec::with_capacity(m);
        let mut yk = vec![0.0; n];
        for o in 0..m {
            for (i, y) in yk.iter_mut().enumerate() {
                *y = data.target(i)[o];
            }
            let yy: f64 = yk.iter().map(|v| v * v).sum();
            let mut phit_y = vec![0.0; p];
            // Phi'y (`phit` is p x n).
            for (j, v) in phit_y.iter_mut().enumerate() {
                *v = (0..n).map(|i| phit[i * p + j] * yk[i]).sum();
            }
            let (mut alpha, mut beta) = (self.config.alpha, self.config.beta);
            let mut iterations = 0;
            if let Some((u, lambda)) = &eig {
                let b: Vec<f64> = (0..p)
                    .map(|i| (0..p).map(|j| u[(j, i)] * phit_y[j]).sum())
                    .collect();
                for it in 0..self.config.max_iterations {
                    iterations = it + 1;
                    let mut gamma = 0.0;
                    let (mut mm, mut fit, mut quad) = (0.0, 0.0, 0.0);
                    for i in 0..p {
                        let denom = alpha + beta * lambda[i];
                        let mi = beta * b[i] / denom;
                        gamma += beta * lambda[i] / denom;
                        mm += mi * mi;
                        fit += mi * b[i];
                        quad += lambda[i] * mi * mi;
                    }
                    let residual = (yy - 2.0 * fit + quad).max(PRECISION_MIN * yy.max(1e-300));
                    let new_alpha = if mm > 0.0 {
                        (gamma / mm).clamp(PRECISION_MIN, PRECISION_MAX)
                    } else {
                        PRECISION_MAX
                    };
                    let dof = n as f64 - gamma;
                    let new_beta = if dof > 0.0 {
                        (dof / residual).clamp(PRECISION_MIN, PRECISION_MAX)
                    } else {
                        PRECISION_MAX
                    };
                    let change = (new_alpha / alpha)
                        .ln()
                        .abs()
                        .max((new_beta / beta).ln().abs());
                    alpha = new_alpha;
                    beta = new_beta;
                    if change < self.config.tolerance {
                        break;
                    }
                }
            }
            let (chol, mean) = posterior(&g, &phit_y, p, alpha, beta, &mut scratch)?;
            // The log evidence, with the residual computed directly.
            let mut residual = 0.0;
            for i in 0..n {
                let pred: f64 = phit[i * p..(i + 1) * p]
                    .iter()
                    .zip(&mean)
                    .map(|(a, b)| a * b)
                    .sum();
                residual += (yk[i] - pred).powi(2);
            }
            let mm: f64 = mean.iter().map(|v| v * v).sum();
            let e_m = 0.5 * beta * residual + 0.5 * alpha * mm;
            let log_evidence = 0.5 * p as f64 * alpha.ln() + 0.5 * n as f64 * beta.ln()
                - e_m
                - linalg::half_log_det(&chol, p)
                - 0.5 * n as f64 * LN_2PI;
            heads.push(Head {
                alpha,
                beta,
                mean,
                chol,
                log_evidence,
                iterations,
            });
        }
        self.fitted = Some(Fitted {
            features,
            d,
            m,
            p,
            heads,
        });
        Ok(())
    }

    fn input_dim(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| f.d)
    }

    fn output_dim(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| f.m)
    }

    fn predict_into(&self, inputs: &[f64], mean: &mut [f64]) -> Result<()> {
        self.predict_impl(inputs, mean, None)
    }

    fn predict(&self, input: &[f64]) -> Result<Vec<f64>> {
        let f = self.fitted()?;
        check_dim("input", f.d, input.len())?;
        let mut mean = vec![0.0; f.m];
        self.predict_impl(input, &mut mean, None)?;
        Ok(mean)
    }
}

impl<F: FeatureMap> ProbabilisticRegressor for BayesianLinearRegression<F> {
    fn predict_var_into(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        epistemic: &mut [f64],
        aleatoric: &mut [f64],
    ) -> Result<()> {
        self.predict_impl(inputs, mean, Some((epistemic, Some(aleatoric))))
    }

    fn predict_distribution(&self, input: &[f64]) -> Result<Predictive> {
        let f = self.fitted()?;
        check_dim("input", f.d, input.len())?;
        let mut p = Predictive {
            mean: vec![0.0; f.m],
            epistemic: vec![0.0; f.m],
            aleatoric: vec![0.0; f.m],
        };
        self.predict_impl(
            input,
            &mut p.mean,
            Some((&mut p.epistemic, Some(&mut p.aleatoric))),
        )?;
        Ok(p)
    }

    fn predict_member_into(
        &self,
        member: usize,
        inputs: &[f64],
        mean: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        if member != 0 {
            return Err(Error::invalid(
                "member",
                member,
                "the model has 1 member(s)",
            ));
        }
        self.predict_impl(inputs, mean, Some((variance, None)))
    }
}
