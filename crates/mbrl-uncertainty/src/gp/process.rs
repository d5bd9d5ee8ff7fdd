//! Exact Gaussian-process regression: configuration, fitting (Algorithm 2.1 of Rasmussen
//! & Williams), prediction, posterior samples and incremental updates.

use mbrl_core::data::Dataset;
use mbrl_core::error::{check_all_finite, check_at_least, check_dim, check_non_negative};
use mbrl_core::lbfgs::LbfgsConfig;
use mbrl_core::model::{Predictive, ProbabilisticRegressor, Regressor};
use mbrl_core::{Error, Result};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::kernel::{Hyperparameter, Kernel};
use super::lml::{self, FitReport, Problem};
use crate::linalg::{self, Scratch};
use crate::normalize::Standardizer;

const LN_2PI: f64 = 1.837_877_066_409_345_3;

/// Test points per block in prediction: the unit of parallel work, and the bound on the
/// `n x block` cross-covariance held at once.
const BLOCK: usize = 256;

/// How a GP with several outputs shares its hyperparameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Outputs {
    /// One kernel for every output (its log marginal likelihood is the sum over the
    /// outputs): one Cholesky factor serves them all. The default, as in scikit-learn.
    #[default]
    Shared,
    /// One GP per output, each with its own hyperparameters and factor (PILCO-style
    /// dynamics models, whose state dimensions vary on different scales).
    Independent,
}

/// Settings of a [`GaussianProcess`]; see [`GpConfig::new`] for the defaults.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GpConfig<K> {
    /// The prior covariance (its hyperparameters are the starting point of fitting).
    pub kernel: K,
    /// Variance added to the diagonal of the training covariance, a noise level that is
    /// not fitted (scikit-learn's `alpha`). Reported as aleatoric variance. Default:
    /// `1e-10`.
    pub fixed_noise: f64,
    /// Standardise each target column before fitting (predictions are mapped back).
    /// Default: `false` (scikit-learn's `normalize_y`).
    pub normalize_targets: bool,
    /// Standardise each input column before fitting: the length scales are then in units
    /// of the inputs' standard deviations. Default: `false`.
    pub normalize_inputs: bool,
    /// Fit the free hyperparameters by maximising the log marginal likelihood.
    /// Default: `true`.
    pub optimize: bool,
    /// Optimiser runs from random points (log-uniform within the bounds) beside the run
    /// from the kernel's own hyperparameters. Default: 0 (scikit-learn's
    /// `n_restarts_optimizer`).
    pub restarts: usize,
    /// How outputs share hyperparameters. Default: [`Outputs::Shared`].
    pub outputs: Outputs,
    /// The L-BFGS settings of hyperparameter fitting. Default: `LbfgsConfig::default()`
    /// (scipy's L-BFGS-B tolerances).
    pub optimizer: LbfgsConfig,
    /// The largest jitter tried, relative to the mean prior variance, when `K` is not
    /// numerically positive definite: jitter grows from `1e-12` by factors of 10 up to
    /// this, and fitting fails with an error beyond. Default: `1e-6`.
    pub max_jitter: f64,
}

impl<K: Kernel> GpConfig<K> {
    /// The configuration with `kernel` and every other field at its default.
    pub fn new(kernel: K) -> Self {
        GpConfig {
            kernel,
            fixed_noise: 1e-10,
            normalize_targets: false,
            normalize_inputs: false,
            optimize: true,
            restarts: 0,
            outputs: Outputs::Shared,
            optimizer: LbfgsConfig::default(),
            max_jitter: 1e-6,
        }
    }

    /// Checks the configuration and makes an unfitted GP.
    ///
    /// # Errors
    /// A negative or non-finite `fixed_noise` or `max_jitter`, an invalid kernel or
    /// optimiser setting.
    pub fn build(self) -> Result<GaussianProcess<K>> {
        check_non_negative("fixed_noise", self.fixed_noise)?;
        check_non_negative("max_jitter", self.max_jitter)?;
        self.kernel.validate(None)?;
        self.optimizer.validate()?;
        Ok(GaussianProcess {
            config: self,
            fitted: None,
        })
    }
}

/// The posterior of one group of outputs that share a kernel.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Head<K> {
    kernel: K,
    /// The output columns this head predicts.
    outputs: Vec<usize>,
    /// `L` of `K + (fixed_noise + jitter) I` (`n x n` column-major, lower triangle).
    chol: Vec<f64>,
    /// Normalised targets (`n x k` column-major).
    y: Vec<f64>,
    /// `alpha = K^-1 y` (`n x k` column-major).
    alpha: Vec<f64>,
    /// The variance added to the diagonal: `fixed_noise + jitter`.
    diag_add: f64,
    report: FitReport,
}

#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Fitted<K> {
    n: usize,
    d: usize,
    m: usize,
    /// Training inputs (normalised if configured), `n x d` row-major.
    x: Vec<f64>,
    x_norm: Standardizer,
    y_norm: Standardizer,
    heads: Vec<Head<K>>,
}

/// An exact Gaussian process regressor with any [`Kernel`], for several outputs.
///
/// Fitting follows Rasmussen & Williams, *Gaussian Processes for Machine Learning*
/// (2006), Algorithm 2.1:
///
/// ```text
///   L = chol(K(X, X) + s^2 I),   alpha = L' \ (L \ y),
///   mean(x*) = k*' alpha,        v = L \ k*,        var(x*) = k(x*, x*) - v'v,
///   log p(y | X) = -1/2 y' alpha - sum_i log L_ii - n/2 log 2 pi,
/// ```
///
/// after maximising `log p(y | X, theta)` over the kernel's free hyperparameters with
/// box-bounded L-BFGS (see [`GpConfig`]). The predictive variance is split into the
/// epistemic part `var(x*)` of the latent function and the aleatoric part, the noise
/// variance of the kernel's [`White`](super::White) terms plus
/// [`GpConfig::fixed_noise`].
///
/// ```
/// use mbrl_core::data::Dataset;
/// use mbrl_core::model::{ProbabilisticRegressor, Regressor};
/// use mbrl_core::seed::rng_from_seed;
/// use mbrl_uncertainty::gp::{GpConfig, Rbf, White};
///
/// let xs: Vec<f64> = (0..20).map(|i| i as f64 / 19.0 * 6.0 - 3.0).collect();
/// let ys: Vec<f64> = xs.iter().map(|x| x.sin()).collect();
/// let data = Dataset::new(xs, ys, 1, 1).unwrap();
/// let mut gp = GpConfig::new(1.0 * Rbf::new(1.0) + White::new(1e-2)).build().unwrap();
/// gp.fit(&data, &mut rng_from_seed(0)).unwrap();
/// let p = gp.predict_distribution(&[0.5]).unwrap();
/// assert!((p.mean[0] - 0.5f64.sin()).abs() < 1e-2);
/// // Far from the data the latent function is uncertain again.
/// assert!(gp.predict_distribution(&[30.0]).unwrap().epistemic[0] > 0.1);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaussianProcess<K> {
    config: GpConfig<K>,
    fitted: Option<Fitted<K>>,
}

/// Where prediction writes variances.
enum VarOut<'a> {
    None,
    Split(&'a mut [f64], &'a mut [f64]),
    Total(&'a mut [f64]),
}

/// Cholesky of `K + (fixed_noise + jitter) I` with jitter grown until it succeeds.
/// Returns the factor and the jitter.
fn factor_with_jitter<K: Kernel>(
    kernel: &K,
    x: &[f64],
    n: usize,
    d: usize,
    fixed_noise: f64,
    max_jitter: f64,
    scratch: &mut Scratch,
) -> Result<(Vec<f64>, f64)> {
    let mut chol = vec![0.0; n * n];
    let mut columns = Vec::new();
    lml::gram_lower(kernel, x, n, d, fixed_noise, &mut chol, &mut columns);
    let mean_diag = (0..n).map(|i| chol[i + i * n]).sum::<f64>() / n as f64;
    if !mean_diag.is_finite() {
        return Err(Error::numerical(format!(
            "the kernel matrix has non-finite entries (mean diagonal {mean_diag})"
        )));
    }
    if linalg::cholesky_in_place(&mut chol, n, scratch) {
        return Ok((chol, 0.0));
    }
    let scale = mean_diag.max(f64::MIN_POSITIVE);
    let mut rel = 1e-12;
    while rel <= max_jitter * (1.0 + 1e-9) {
        let jitter = rel * scale;
        lml::gram_lower(
            kernel,
            x,
            n,
            d,
            fixed_noise + jitter,
            &mut chol,
            &mut columns,
        );
        if linalg::cholesky_in_place(&mut chol, n, scratch) {
            return Ok((chol, jitter));
        }
        rel *= 10.0;
    }
    Err(Error::numerical(format!(
        "the kernel matrix is not positive definite even with jitter {:e} (max_jitter = \
         {max_jitter:e} of the mean prior variance {mean_diag:e})",
        max_jitter * scale
    )))
}

impl<K: Kernel> Head<K> {
    fn log_marginal_likelihood(&self, n: usize) -> f64 {
        let k = self.outputs.len();
        let fit: f64 = self.y.iter().zip(&self.alpha).map(|(a, b)| a * b).sum();
        -0.5 * fit - k as f64 * linalg::half_log_det(&self.chol, n) - 0.5 * (n * k) as f64 * LN_2PI
    }
}

impl<K: Kernel> GaussianProcess<K> {
    /// The configuration.
    pub fn config(&self) -> &GpConfig<K> {
        &self.config
    }

    fn fitted(&self) -> Result<&Fitted<K>> {
        self.fitted.as_ref().ok_or(Error::NotFitted)
    }

    /// `true` once fitted.
    pub fn is_fitted(&self) -> bool {
        self.fitted.is_some()
    }

    /// The number of training points.
    pub fn n_train(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| f.n)
    }

    /// The fitted kernel of output `output` (the same kernel for every output with
    /// [`Outputs::Shared`]).
    ///
    /// # Errors
    /// Not fitted, or an output out of range.
    pub fn kernel(&self, output: usize) -> Result<&K> {
        let f = self.fitted()?;
        let (h, _) = self.head_of(f, output)?;
        Ok(&f.heads[h].kernel)
    }

    /// The fitted hyperparameters of output `output`, named.
    ///
    /// # Errors
    /// As [`GaussianProcess::kernel`].
    pub fn hyperparameters(&self, output: usize) -> Result<Vec<Hyperparameter>> {
        Ok(self.kernel(output)?.hyperparameters())
    }

    /// The fit reports, one per group of outputs sharing a kernel (one with
    /// [`Outputs::Shared`], one per output with [`Outputs::Independent`]).
    ///
    /// # Errors
    /// Not fitted.
    pub fn reports(&self) -> Result<Vec<&FitReport>> {
        Ok(self.fitted()?.heads.iter().map(|h| &h.report).collect())
    }

    /// The log marginal likelihood of the training targets under the fitted model,
    /// summed over outputs (of the normalised targets if targets are normalised).
    ///
    /// # Errors
    /// Not fitted.
    pub fn log_marginal_likelihood(&self) -> Result<f64> {
        let f = self.fitted()?;
        Ok(f.heads.iter().map(|h| h.log_marginal_likelihood(f.n)).sum())
    }

    /// The noise variance of output `output` in target units: the kernel's noise part
    /// plus [`GpConfig::fixed_noise`], at input `input` (constant for white noise).
    ///
    /// # Errors
    /// Not fitted, wrong input length, output out of range.
    pub fn noise_variance(&self, input: &[f64], output: usize) -> Result<f64> {
        let f = self.fitted()?;
        check_dim("input", f.d, input.len())?;
        let (h, _) = self.head_of(f, output)?;
        let mut z = input.to_vec();
        f.x_norm.apply(&mut z);
        let s = f.y_norm.scale()[output];
        Ok((f.heads[h].kernel.diag(&z).1 + self.config.fixed_noise) * s * s)
    }

    /// The head serving `output` and the output's position in it.
    fn head_of(&self, f: &Fitted<K>, output: usize) -> Result<(usize, usize)> {
        if output >= f.m {
            return Err(Error::invalid(
                "output",
                output,
                format!("the model has {} output(s)", f.m),
            ));
        }
        Ok(match self.config.outputs {
            Outputs::Shared => (0, output),
            Outputs::Independent => (output, 0),
        })
    }

    /// Checks and normalises test inputs; returns them and the number of rows.
    fn prepare_inputs(&self, f: &Fitted<K>, inputs: &[f64]) -> Result<(Vec<f64>, usize)> {
        if !inputs.len().is_multiple_of(f.d) {
            return Err(Error::invalid(
                "inputs",
                format!("a slice of length {}", inputs.len()),
                format!("length must be a multiple of input_dim = {}", f.d),
            ));
        }
        check_all_finite("inputs", inputs)?;
        let mut z = inputs.to_vec();
        f.x_norm.apply(&mut z);
        Ok((z, inputs.len() / f.d))
    }

    /// `K(X, xs)` for a block of test points into `kt` (`n x c` column-major).
    fn cross(kernel: &K, f: &Fitted<K>, xs: &[f64], c: usize, kt: &mut [f64]) {
        let (n, d) = (f.n, f.d);
        let mut scratch = vec![0.0; kernel.scratch_columns() * n];
        for (t, col) in kt[..n * c].chunks_mut(n).enumerate() {
            kernel.eval_rows(&f.x, &xs[t * d..(t + 1) * d], None, col, &mut scratch);
        }
    }

    /// Mean, latent variance and noise variance (target units, `c x m` row-major) of one
    /// block of test points.
    fn predict_block(&self, f: &Fitted<K>, xb: &[f64], c: usize, want_var: bool) -> [Vec<f64>; 3] {
        let (n, m) = (f.n, f.m);
        let mut out = [vec![0.0; c * m], vec![0.0; c * m], vec![0.0; c * m]];
        let mut kt = vec![0.0; n * c];
        let max_k = f.heads.iter().map(|h| h.outputs.len()).max().unwrap_or(0);
        let mut mu = vec![0.0; max_k * c];
        let (ymean, yscale) = (f.y_norm.mean(), f.y_norm.scale());
        for head in &f.heads {
            let k = head.outputs.len();
            Self::cross(&head.kernel, f, xb, c, &mut kt);
            // Means: alpha' K(X, xs), `k x c` column-major.
            linalg::matmul_tn(&mut mu, &head.alpha, &kt, n, k, c);
            if want_var {
                linalg::solve_lower(&head.chol, n, &mut kt, c);
            }
            for t in 0..c {
                let (latent, noise) = if want_var {
                    let (prior, nz) = head.kernel.diag(&xb[t * f.d..(t + 1) * f.d]);
                    let vv =
                        crate::gp::kernel::dot(&kt[t * n..(t + 1) * n], &kt[t * n..(t + 1) * n]);
                    ((prior - vv).max(0.0), nz + self.config.fixed_noise)
                } else {
                    (0.0, 0.0)
                };
                for (j, &o) in head.outputs.iter().enumerate() {
                    let s = yscale[o];
                    out[0][t * m + o] = ymean[o] + s * mu[t * k + j];
                    out[1][t * m + o] = latent * s * s;
                    out[2][t * m + o] = noise * s * s;
                }
            }
        }
        out
    }

    fn predict_impl(&self, inputs: &[f64], mean: &mut [f64], mut var: VarOut<'_>) -> Result<()> {
        let f = self.fitted()?;
        let (xs, rows) = self.prepare_inputs(f, inputs)?;
        let m = f.m;
        check_dim("mean", rows * m, mean.len())?;
        match &var {
            VarOut::None => {}
            VarOut::Split(e, a) => {
                check_dim("epistemic", rows * m, e.len())?;
                check_dim("aleatoric", rows * m, a.len())?;
            }
            VarOut::Total(v) => check_dim("variance", rows * m, v.len())?,
        }
        let want_var = !matches!(var, VarOut::None);
        // Fixed blocks of test points, whatever the number of threads: each block is
        // computed alike, so the results do not depend on the threads.
        let blocks: Vec<(usize, usize)> = (0..rows)
            .step_by(BLOCK)
            .map(|s| (s, BLOCK.min(rows - s)))
            .collect();
        let run = |&(s, c): &(usize, usize)| {
            self.predict_block(f, &xs[s * f.d..(s + c) * f.d], c, want_var)
        };
        #[cfg(feature = "parallel")]
        let outs: Vec<[Vec<f64>; 3]> = {
            use rayon::prelude::*;
            blocks.par_iter().map(run).collect()
        };
        #[cfg(not(feature = "parallel"))]
        let outs: Vec<[Vec<f64>; 3]> = blocks.iter().map(run).collect();
        for (&(s, c), [mu, latent, noise]) in blocks.iter().zip(outs) {
            let range = s * m..(s + c) * m;
            mean[range.clone()].copy_from_slice(&mu);
            match &mut var {
                VarOut::None => {}
                VarOut::Split(e, a) => {
                    e[range.clone()].copy_from_slice(&latent);
                    a[range].copy_from_slice(&noise);
                }
                VarOut::Total(v) => {
                    for ((v, l), z) in v[range].iter_mut().zip(&latent).zip(&noise) {
                        *v = l + z;
                    }
                }
            }
        }
        Ok(())
    }

    /// The full posterior covariance of the latent function of output `output` at the
    /// rows of `inputs` (`c x c`, symmetric, row-major), in target units:
    /// `K(xs, xs) - V'V` with `V = L \ K(X, xs)`. Add the noise variance on the diagonal
    /// for the covariance of new observations.
    ///
    /// # Errors
    /// Not fitted, inputs that are not whole finite rows, an output out of range.
    pub fn predict_covariance(&self, inputs: &[f64], output: usize) -> Result<Vec<f64>> {
        let f = self.fitted()?;
        let (h, _) = self.head_of(f, output)?;
        let (xs, c) = self.prepare_inputs(f, inputs)?;
        let head = &f.heads[h];
        let n = f.n;
        let mut kt = vec![0.0; n * c];
        Self::cross(&head.kernel, f, &xs, c, &mut kt);
        linalg::solve_lower(&head.chol, n, &mut kt, c);
        let mut cov = vec![0.0; c * c];
        linalg::matmul_tn(&mut cov, &kt, &kt, n, c, c);
        let s2 = f.y_norm.scale()[output].powi(2);
        let d = f.d;
        for j in 0..c {
            for i in 0..c {
                let prior =
                    head.kernel
                        .eval(&xs[i * d..(i + 1) * d], &xs[j * d..(j + 1) * d], false);
                cov[i + j * c] = (prior - cov[i + j * c]) * s2;
            }
        }
        // Symmetrise exactly (the two triangles differ by round-off).
        for j in 0..c {
            for i in j + 1..c {
                let v = 0.5 * (cov[i + j * c] + cov[j + i * c]);
                cov[i + j * c] = v;
                cov[j + i * c] = v;
            }
        }
        Ok(cov)
    }

    /// `n_samples` joint draws of the latent function of output `output` at the rows of
    /// `inputs` from the posterior, in target units (`n_samples x c`, row-major):
    /// `f = mean + L_* z`, `L_* L_*' = ` [`GaussianProcess::predict_covariance`] (with
    /// growing jitter if needed), `z ~ N(0, I)`.
    ///
    /// # Errors
    /// As [`GaussianProcess::predict_covariance`]; a covariance that cannot be factored
    /// even with the largest jitter.
    pub fn sample_posterior<R: Rng + ?Sized>(
        &self,
        inputs: &[f64],
        output: usize,
        n_samples: usize,
        rng: &mut R,
    ) -> Result<Vec<f64>> {
        let f = self.fitted()?;
        let c = inputs.len() / f.d;
        let mut cov = self.predict_covariance(inputs, output)?;
        let mut mean = vec![0.0; c * f.m];
        self.predict_impl(inputs, &mut mean, VarOut::None)?;
        let mean_diag = (0..c).map(|i| cov[i + i * c]).sum::<f64>() / c.max(1) as f64;
        let base = cov.clone();
        let mut scratch = Scratch::default();
        let mut rel = 0.0;
        loop {
            if linalg::cholesky_in_place(&mut cov, c, &mut scratch) {
                break;
            }
            rel = if rel == 0.0 { 1e-12 } else { rel * 10.0 };
            if rel > 1e-6 * (1.0 + 1e-9) {
                return Err(Error::numerical(
                    "the posterior covariance is not positive semi-definite even with jitter",
                ));
            }
            cov.copy_from_slice(&base);
            let j = rel * mean_diag.max(f64::MIN_POSITIVE);
            for i in 0..c {
                cov[i + i * c] += j;
            }
        }
        let mut out = vec![0.0; n_samples * c];
        let mut z = vec![0.0; c];
        for s in 0..n_samples {
            for zi in z.iter_mut() {
                *zi = StandardNormal.sample(rng);
            }
            let row = &mut out[s * c..(s + 1) * c];
            for i in 0..c {
                let mut v = mean[i * f.m + output];
                for (j, zj) in z.iter().enumerate().take(i + 1) {
                    v += cov[i + j * c] * zj;
                }
                row[i] = v;
            }
        }
        Ok(out)
    }

    /// Adds training points without refitting from scratch: the hyperparameters (and the
    /// normalisation) stay as fitted, and the Cholesky factor grows by a block,
    ///
    /// ```text
    ///   L_new = [ L   0  ]     L21' = L \ K(X, X_new),
    ///           [ L21 L22 ],   L22 L22' = K(X_new, X_new) + s^2 I - L21 L21',
    /// ```
    ///
    /// in `O(n^2 k)` for `k` new points instead of the `O((n + k)^3)` of a new fit.
    ///
    /// # Errors
    /// Not fitted, data of other dimensions, or a new block that is not positive definite
    /// even with jitter (for instance a duplicate of a training point without noise). The
    /// model is unchanged on error.
    pub fn add_points(&mut self, data: &Dataset) -> Result<()> {
        let config = self.config.clone();
        let f = self.fitted.as_mut().ok_or(Error::NotFitted)?;
        check_dim("input_dim", f.d, data.input_dim())?;
        check_dim("output_dim", f.m, data.output_dim())?;
        let k = data.len();
        if k == 0 {
            return Ok(());
        }
        let (n, d) = (f.n, f.d);
        let nn = n + k;
        let mut xnew = data.inputs().to_vec();
        f.x_norm.apply(&mut xnew);
        let mut ynew = data.targets().to_vec();
        f.y_norm.apply(&mut ynew);
        let mut scratch = Scratch::default();
        let mut new_heads = Vec::with_capacity(f.heads.len());
        for head in &f.heads {
            let kernel = &head.kernel;
            // B = L \ K(X, X_new), n x k.
            let mut b = vec![0.0; n * k];
            for t in 0..k {
                let xt = &xnew[t * d..(t + 1) * d];
                for i in 0..n {
                    b[i + t * n] = kernel.eval(&f.x[i * d..(i + 1) * d], xt, false);
                }
            }
            linalg::solve_lower(&head.chol, n, &mut b, k);
            let mut btb = vec![0.0; k * k];
            linalg::matmul_tn(&mut btb, &b, &b, n, k, k);
            let mut extra = 0.0;
            let mean_prior = (0..k)
                .map(|t| {
                    let xt = &xnew[t * d..(t + 1) * d];
                    kernel.eval(xt, xt, true)
                })
                .sum::<f64>()
                / k as f64;
            let s = loop {
                let mut s = vec![0.0; k * k];
                lml::gram_lower(
                    kernel,
                    &xnew,
                    k,
                    d,
                    head.diag_add + extra,
                    &mut s,
                    &mut Vec::new(),
                );
                for j in 0..k {
                    for i in j..k {
                        s[i + j * k] -= btb[i + j * k];
                    }
                }
                if linalg::cholesky_in_place(&mut s, k, &mut scratch) {
                    break s;
                }
                extra = if extra == 0.0 {
                    1e-12 * mean_prior.max(f64::MIN_POSITIVE)
                } else {
                    extra * 10.0
                };
                if extra > config.max_jitter * mean_prior.max(f64::MIN_POSITIVE) * (1.0 + 1e-9) {
                    return Err(Error::numerical(
                        "the new points make the kernel matrix not positive definite even \
                         with jitter (a duplicate input without noise?)",
                    ));
                }
            };
            let mut chol = vec![0.0; nn * nn];
            for j in 0..n {
                chol[j * nn + j..j * nn + n].copy_from_slice(&head.chol[j * n + j..(j + 1) * n]);
                for t in 0..k {
                    chol[j * nn + n + t] = b[j + t * n];
                }
            }
            for j in 0..k {
                for i in j..k {
                    chol[(n + j) * nn + n + i] = s[i + j * k];
                }
            }
            let kk = head.outputs.len();
            let mut y = vec![0.0; nn * kk];
            for (c, &o) in head.outputs.iter().enumerate() {
                y[c * nn..c * nn + n].copy_from_slice(&head.y[c * n..(c + 1) * n]);
                for t in 0..k {
                    y[c * nn + n + t] = ynew[t * f.m + o];
                }
            }
            let mut alpha = y.clone();
            linalg::cholesky_solve(&chol, nn, &mut alpha, kk);
            let mut h = Head {
                kernel: kernel.clone(),
                outputs: head.outputs.clone(),
                chol,
                y,
                alpha,
                diag_add: head.diag_add,
                report: head.report.clone(),
            };
            h.report.log_marginal_likelihood = h.log_marginal_likelihood(nn);
            new_heads.push(h);
        }
        f.x.extend_from_slice(&xnew);
        f.n = nn;
        f.heads = new_heads;
        Ok(())
    }
}

impl<K: Kernel> Regressor for GaussianProcess<K> {
    fn fit<R: Rng + ?Sized>(&mut self, data: &Dataset, rng: &mut R) -> Result<()> {
        if data.is_empty() {
            return Err(Error::Empty { name: "data" });
        }
        let (n, d, m) = (data.len(), data.input_dim(), data.output_dim());
        check_at_least("data rows", n, 1)?;
        self.config.kernel.validate(Some(d))?;
        let mut x = data.inputs().to_vec();
        let x_norm = if self.config.normalize_inputs {
            Standardizer::fit(&x, d)
        } else {
            Standardizer::identity(d)
        };
        x_norm.apply(&mut x);
        let mut y_rows = data.targets().to_vec();
        let y_norm = if self.config.normalize_targets {
            Standardizer::fit(&y_rows, m)
        } else {
            Standardizer::identity(m)
        };
        y_norm.apply(&mut y_rows);
        let groups: Vec<Vec<usize>> = match self.config.outputs {
            Outputs::Shared => vec![(0..m).collect()],
            Outputs::Independent => (0..m).map(|o| vec![o]).collect(),
        };
        let mut scratch = Scratch::default();
        let mut heads = Vec::with_capacity(groups.len());
        for outputs in groups {
            let k = outputs.len();
            let mut y = vec![0.0; n * k];
            for (c, &o) in outputs.iter().enumerate() {
                for i in 0..n {
                    y[c * n + i] = y_rows[i * m + o];
                }
            }
            let mut kernel = self.config.kernel.clone();
            let pb = Problem {
                x: &x,
                n,
                d,
                y: &y,
                m: k,
                diag_add: self.config.fixed_noise,
            };
            // Extra diagonal beyond `fixed_noise` when `K` is singular at the starting
            // hyperparameters (duplicate inputs without noise): found once, then kept
            // fixed during fitting so that the objective stays smooth.
            let mut base_jitter = 0.0;
            let mut report = if self.config.optimize {
                let first = lml::optimize(
                    &mut kernel,
                    &pb,
                    self.config.restarts,
                    &self.config.optimizer,
                    rng,
                );
                match first {
                    Ok(r) => r,
                    Err(Error::Numerical(_)) => {
                        let (_, jitter) = factor_with_jitter(
                            &kernel,
                            &x,
                            n,
                            d,
                            self.config.fixed_noise,
                            self.config.max_jitter,
                            &mut scratch,
                        )?;
                        base_jitter = jitter;
                        let pb = Problem {
                            diag_add: self.config.fixed_noise + jitter,
                            ..pb
                        };
                        lml::optimize(
                            &mut kernel,
                            &pb,
                            self.config.restarts,
                            &self.config.optimizer,
                            rng,
                        )?
                    }
                    Err(e) => return Err(e),
                }
            } else {
                FitReport {
                    log_marginal_likelihood: f64::NAN,
                    starts: 0,
                    failed_starts: 0,
                    evaluations: 0,
                    iterations: 0,
                    status: None,
                    jitter: 0.0,
                }
            };
            let (chol, jitter) = factor_with_jitter(
                &kernel,
                &x,
                n,
                d,
                self.config.fixed_noise + base_jitter,
                self.config.max_jitter,
                &mut scratch,
            )?;
            let jitter = jitter + base_jitter;
            let mut alpha = y.clone();
            linalg::cholesky_solve(&chol, n, &mut alpha, k);
            report.jitter = jitter;
            let mut head = Head {
                kernel,
                outputs,
                chol,
                y,
                alpha,
                diag_add: self.config.fixed_noise + jitter,
                report,
            };
            head.report.log_marginal_likelihood = head.log_marginal_likelihood(n);
            heads.push(head);
        }
        self.fitted = Some(Fitted {
            n,
            d,
            m,
            x,
            x_norm,
            y_norm,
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
        self.predict_impl(inputs, mean, VarOut::None)
    }

    fn predict(&self, input: &[f64]) -> Result<Vec<f64>> {
        let f = self.fitted()?;
        check_dim("input", f.d, input.len())?;
        let mut mean = vec![0.0; f.m];
        self.predict_impl(input, &mut mean, VarOut::None)?;
        Ok(mean)
    }
}

impl<K: Kernel> ProbabilisticRegressor for GaussianProcess<K> {
    fn predict_var_into(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        epistemic: &mut [f64],
        aleatoric: &mut [f64],
    ) -> Result<()> {
        self.predict_impl(inputs, mean, VarOut::Split(epistemic, aleatoric))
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
            VarOut::Split(&mut p.epistemic, &mut p.aleatoric),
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
        self.predict_impl(inputs, mean, VarOut::Total(variance))
    }
}
