//! The probabilistic network: fitting, prediction, parameters.

use std::sync::Mutex;

use mbrl_core::data::Dataset;
use mbrl_core::error::{Error, Result, check_all_finite, check_at_least, check_dim};
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use rand::{Rng, RngExt};

use super::config::PnnConfig;
use super::gaussian;
use super::mlp::{self, Layout, Workspace};
use super::train::{self, Rows, TrainReport};
use crate::normalize::Standardizer;

/// Samples per forward pass in prediction: large enough for the matrix products to run
/// at full speed, small enough for a 200-unit layer's activations (400 KiB) to stay in
/// cache.
pub const PREDICT_BLOCK: usize = 256;

/// What fitting produced: the shape, the parameters and the normalisers.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Fitted {
    layout: Layout,
    params: Vec<f64>,
    input: Standardizer,
    target: Standardizer,
    report: TrainReport,
}

/// Workspaces for `&self` prediction, one per thread predicting at the same time: a
/// prediction pops one (or makes one, the only allocation, on first use), uses it and
/// pushes it back, so concurrent callers never wait on each other's computation and a
/// warm network predicts without allocating.
#[derive(Default)]
struct Pool(Mutex<Vec<Workspace>>);

impl Pool {
    fn take(&self) -> Workspace {
        self.0
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .pop()
            .unwrap_or_default()
    }

    fn give(&self, ws: Workspace) {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push(ws);
    }
}

impl Clone for Pool {
    fn clone(&self) -> Self {
        Pool::default()
    }
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Pool")
    }
}

/// A probabilistic neural network: a multilayer perceptron with a Gaussian head,
/// `y | x ~ N(mu(x), diag e^{s(x)})`; see the [module docs](super).
///
/// Made by [`PnnConfig::build`], fitted by [`Regressor::fit`]. As a single network it
/// reports its whole predictive variance as aleatoric (the head's `e^s`) and an epistemic
/// variance of 0: epistemic uncertainty comes from an ensemble of networks
/// (an [`Ensemble`](crate::ensemble::Ensemble) of 5 `Pnn`s on bootstrap resamples is
/// PETS's probabilistic ensemble).
///
/// Prediction takes `&self` and draws its buffers from an internal pool (a mutex held
/// only to pop and push a workspace), so after the first call it allocates nothing, and
/// threads may predict with one network at once. [`Pnn::predict_with`] takes the
/// caller's own [`Workspace`] instead.
///
/// With the `serde` feature the network (configuration, parameters, normalisers,
/// training report) serialises; the workspaces do not.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pnn {
    config: PnnConfig,
    fitted: Option<Fitted>,
    #[cfg_attr(feature = "serde", serde(skip))]
    pool: Pool,
}

impl PartialEq for Pnn {
    /// Same configuration, same fitted state (the workspaces are not compared).
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config && self.fitted == other.fitted
    }
}

impl Pnn {
    pub(crate) fn from_valid_config(config: PnnConfig) -> Self {
        Pnn {
            config,
            fitted: None,
            pool: Pool::default(),
        }
    }

    /// The settings.
    pub fn config(&self) -> &PnnConfig {
        &self.config
    }

    /// `true` once fitted (or [initialised](Pnn::initialize)).
    pub fn is_fitted(&self) -> bool {
        self.fitted.is_some()
    }

    fn fitted(&self) -> Result<&Fitted> {
        self.fitted.as_ref().ok_or(Error::NotFitted)
    }

    /// The report of the last fit.
    pub fn report(&self) -> Option<&TrainReport> {
        self.fitted.as_ref().map(|f| &f.report)
    }

    /// All parameters in one vector: `[W_1, b_1, ..., W_{L+1}, b_{L+1}, max_logvar,
    /// min_logvar]`, each `W_l` (`n_l x n_{l-1}`) column-major.
    pub fn parameters(&self) -> Option<&[f64]> {
        self.fitted.as_ref().map(|f| f.params.as_slice())
    }

    /// The number of parameters (0 before fitting).
    pub fn n_parameters(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| f.params.len())
    }

    /// The widths of the layers, `[input_dim, hidden..., 2 output_dim]` (empty before
    /// fitting).
    pub fn layer_sizes(&self) -> &[usize] {
        self.fitted
            .as_ref()
            .map_or(&[], |f| f.layout.sizes.as_slice())
    }

    /// The learned log-variance bounds `(max, min)` per output, in standardised units.
    pub fn logvar_bounds(&self) -> Option<(&[f64], &[f64])> {
        self.fitted
            .as_ref()
            .map(|f| train::bounds(&f.layout, &f.params))
    }

    /// Replaces the parameters (same layout as [`Pnn::parameters`]).
    ///
    /// # Errors
    /// Not fitted, a wrong length, or a non-finite value.
    pub fn set_parameters(&mut self, theta: &[f64]) -> Result<()> {
        let f = self.fitted.as_mut().ok_or(Error::NotFitted)?;
        check_dim("parameters", f.params.len(), theta.len())?;
        check_all_finite("parameters", theta)?;
        f.params.copy_from_slice(theta);
        Ok(())
    }

    /// Fresh random weights for `input_dim` inputs and `output_dim` outputs, without
    /// training: identity normalisers, biases 0, bounds at their initial values.
    /// What [`Regressor::fit`] starts from; useful on its own to check gradients.
    ///
    /// # Errors
    /// A dimension of 0.
    pub fn initialize<R: Rng + ?Sized>(
        &mut self,
        input_dim: usize,
        output_dim: usize,
        rng: &mut R,
    ) -> Result<()> {
        check_at_least("input_dim", input_dim, 1)?;
        check_at_least("output_dim", output_dim, 1)?;
        let layout = Layout::new(
            input_dim,
            &self.config.hidden,
            self.config.output_weight_decay,
            output_dim,
        );
        let mut params = vec![0.0; layout.len];
        layout.init(
            self.config.init,
            self.config.max_logvar,
            self.config.min_logvar,
            &mut params,
            rng,
        );
        self.fitted = Some(Fitted {
            layout,
            params,
            input: Standardizer::identity(input_dim),
            target: Standardizer::identity(output_dim),
            report: TrainReport::default(),
        });
        Ok(())
    }

    /// The training loss `L` (data term, weight decay and bound penalty; see
    /// [the Gaussian head](super::gaussian)) of all rows of `data` as one batch, after the
    /// network's normalisers, and its gradient with respect to [`Pnn::parameters`]
    /// written into `grad`. This is exactly what a training step descends.
    ///
    /// # Errors
    /// Not fitted, empty data, dimensions that differ from the network's, or `grad` of
    /// the wrong length.
    pub fn loss_gradient(&self, data: &Dataset, grad: &mut [f64]) -> Result<f64> {
        let f = self.fitted()?;
        check_data(f, data)?;
        check_dim("grad", f.params.len(), grad.len())?;
        let mut x = data.inputs().to_vec();
        let mut y = data.targets().to_vec();
        f.input.apply(&mut x);
        f.target.apply(&mut y);
        let mut ws = Workspace::default();
        Ok(train::objective(
            &f.layout,
            &f.params,
            &x,
            &y,
            data.len(),
            self.config.bound_penalty,
            &mut ws,
            grad,
        ))
    }

    /// A workspace sized for prediction batches of [`PREDICT_BLOCK`] rows, for
    /// [`Pnn::predict_with`].
    ///
    /// # Errors
    /// Not fitted.
    pub fn workspace(&self) -> Result<Workspace> {
        let f = self.fitted()?;
        let mut ws = Workspace::default();
        ws.ensure(&f.layout, PREDICT_BLOCK, false);
        Ok(ws)
    }

    /// Predicts means and variances (`rows x output_dim`) with the caller's workspace:
    /// no lock, and no allocation once `ws` has seen a batch this size (or
    /// [`PREDICT_BLOCK`] rows).
    ///
    /// # Errors
    /// Not fitted, slices of the wrong length, or non-finite inputs.
    pub fn predict_with(
        &self,
        ws: &mut Workspace,
        inputs: &[f64],
        mean: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        let f = self.fitted()?;
        let n = check_inputs(f, inputs)?;
        let k = f.layout.output_dim();
        check_dim("mean", n * k, mean.len())?;
        check_dim("variance", n * k, variance.len())?;
        predict_block(f, ws, inputs, n, mean, Some(variance));
        Ok(())
    }

    fn predict_pooled(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        variance: Option<(&'static str, &mut [f64])>,
    ) -> Result<()> {
        let f = self.fitted()?;
        let n = check_inputs(f, inputs)?;
        let k = f.layout.output_dim();
        check_dim("mean", n * k, mean.len())?;
        if let Some((name, v)) = &variance {
            check_dim(name, n * k, v.len())?;
        }
        let variance = variance.map(|(_, v)| v);
        let mut ws = self.pool.take();
        predict_block(f, &mut ws, inputs, n, mean, variance);
        self.pool.give(ws);
        Ok(())
    }
}

fn check_data(f: &Fitted, data: &Dataset) -> Result<()> {
    if data.is_empty() {
        return Err(Error::Empty { name: "data" });
    }
    check_dim("input_dim", f.layout.input_dim(), data.input_dim())?;
    check_dim("output_dim", f.layout.output_dim(), data.output_dim())
}

/// The number of rows in `inputs`, after checking its length and values.
fn check_inputs(f: &Fitted, inputs: &[f64]) -> Result<usize> {
    let d = f.layout.input_dim();
    if !inputs.len().is_multiple_of(d) {
        return Err(Error::invalid(
            "inputs",
            format!("a slice of length {}", inputs.len()),
            format!("length must be a multiple of input_dim = {d}"),
        ));
    }
    check_all_finite("inputs", inputs)?;
    Ok(inputs.len() / d)
}

/// The forward passes of `n` checked rows, block by block, into `mean` (and `variance`).
fn predict_block(
    f: &Fitted,
    ws: &mut Workspace,
    inputs: &[f64],
    n: usize,
    mean: &mut [f64],
    mut variance: Option<&mut [f64]>,
) {
    let (d, k) = (f.layout.input_dim(), f.layout.output_dim());
    ws.ensure(&f.layout, n.clamp(1, PREDICT_BLOCK), false);
    let block = ws.capacity().clamp(1, PREDICT_BLOCK);
    let (max, min) = train::bounds(&f.layout, &f.params);
    let normalize = !f.input.is_identity();
    let mut start = 0;
    while start < n {
        let cols = block.min(n - start);
        let rows = &inputs[start * d..(start + cols) * d];
        if normalize {
            let mut x = std::mem::take(&mut ws.input);
            x[..d * cols].copy_from_slice(rows);
            f.input.apply(&mut x[..d * cols]);
            mlp::forward(&f.layout, &f.params, &x[..d * cols], cols, ws, false);
            ws.input = x;
        } else {
            mlp::forward(&f.layout, &f.params, rows, cols, ws, false);
        }
        let m = &mut mean[start * k..(start + cols) * k];
        let v = variance
            .as_deref_mut()
            .map(|v| &mut v[start * k..(start + cols) * k]);
        gaussian::predictive(ws.output(), cols, max, min, m, v);
        f.target.restore_mean(m);
        if let Some(v) = variance.as_deref_mut() {
            f.target
                .restore_variance(&mut v[start * k..(start + cols) * k]);
        }
        start += cols;
    }
}

impl Regressor for Pnn {
    /// Fits the network on `data`: standardises inputs and targets with statistics of
    /// the training rows, holds out `validation_fraction` of the rows (a random subset)
    /// for early stopping, initialises the weights from `rng` (unless `warm_start` and
    /// already fitted with the same shape) and trains (see [`train`](super::train)).
    ///
    /// # Errors
    /// Empty data; training that diverges to non-finite values (a
    /// [`Numerical`](Error::Numerical) error suggesting a smaller learning rate).
    fn fit<R: Rng + ?Sized>(&mut self, data: &Dataset, rng: &mut R) -> Result<()> {
        if data.is_empty() {
            return Err(Error::Empty { name: "data" });
        }
        check_all_finite("inputs", data.inputs())?;
        check_all_finite("targets", data.targets())?;
        let (d, k, n) = (data.input_dim(), data.output_dim(), data.len());
        let layout = Layout::new(d, &self.config.hidden, self.config.output_weight_decay, k);
        let warm =
            self.config.warm_start && self.fitted.as_ref().is_some_and(|f| f.layout == layout);
        let mut params = match (warm, self.fitted.take()) {
            (true, Some(f)) => f.params,
            _ => {
                let mut p = vec![0.0; layout.len];
                layout.init(
                    self.config.init,
                    self.config.max_logvar,
                    self.config.min_logvar,
                    &mut p,
                    rng,
                );
                p
            }
        };
        // Hold out a random floor(fraction n) rows, leaving at least one to train on.
        let n_val = ((self.config.validation_fraction * n as f64).floor() as usize).min(n - 1);
        let mut order: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        let gather = |idx: &[usize]| {
            let mut x = Vec::with_capacity(idx.len() * d);
            let mut y = Vec::with_capacity(idx.len() * k);
            for &i in idx {
                x.extend_from_slice(data.input(i));
                y.extend_from_slice(data.target(i));
            }
            (x, y)
        };
        let (mut xv, mut yv) = gather(&order[..n_val]);
        let (mut xt, mut yt) = gather(&order[n_val..]);
        let input = if self.config.normalize_inputs {
            Standardizer::fit(&xt, d)
        } else {
            Standardizer::identity(d)
        };
        let target = if self.config.normalize_targets {
            Standardizer::fit(&yt, k)
        } else {
            Standardizer::identity(k)
        };
        for x in [&mut xt, &mut xv] {
            input.apply(x);
        }
        for y in [&mut yt, &mut yv] {
            target.apply(y);
        }
        let report = train::train(
            &self.config,
            &layout,
            &mut params,
            Rows {
                x: &xt,
                y: &yt,
                n: n - n_val,
            },
            Rows {
                x: &xv,
                y: &yv,
                n: n_val,
            },
            rng,
        )?;
        self.fitted = Some(Fitted {
            layout,
            params,
            input,
            target,
            report,
        });
        Ok(())
    }

    fn input_dim(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| f.layout.input_dim())
    }

    fn output_dim(&self) -> usize {
        self.fitted.as_ref().map_or(0, |f| f.layout.output_dim())
    }

    fn predict_into(&self, inputs: &[f64], mean: &mut [f64]) -> Result<()> {
        self.predict_pooled(inputs, mean, None)
    }

    fn predict(&self, input: &[f64]) -> Result<Vec<f64>> {
        let f = self.fitted()?;
        check_dim("input", f.layout.input_dim(), input.len())?;
        let mut mean = vec![0.0; f.layout.output_dim()];
        self.predict_into(input, &mut mean)?;
        Ok(mean)
    }
}

impl ProbabilisticRegressor for Pnn {
    /// Mean, epistemic variance 0 (one network has no disagreement to measure) and the
    /// head's aleatoric variance `e^s`, mapped back to target units.
    fn predict_var_into(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        epistemic: &mut [f64],
        aleatoric: &mut [f64],
    ) -> Result<()> {
        check_dim("epistemic", aleatoric.len(), epistemic.len())?;
        self.predict_pooled(inputs, mean, Some(("aleatoric", aleatoric)))?;
        epistemic.fill(0.0);
        Ok(())
    }

    /// The network itself (member 0): its mean and variance, without allocating.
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
                "a single network has 1 member",
            ));
        }
        self.predict_pooled(inputs, mean, Some(("variance", variance)))
    }

    fn predict_distribution(&self, input: &[f64]) -> Result<mbrl_core::model::Predictive> {
        let f = self.fitted()?;
        check_dim("input", f.layout.input_dim(), input.len())?;
        let k = f.layout.output_dim();
        let mut p = mbrl_core::model::Predictive {
            mean: vec![0.0; k],
            epistemic: vec![0.0; k],
            aleatoric: vec![0.0; k],
        };
        self.predict_var_into(input, &mut p.mean, &mut p.epistemic, &mut p.aleatoric)?;
        Ok(p)
    }
}
