//! Training: mini-batch descent on the loss of the Gaussian head, with early stopping.
//!
//! Each epoch shuffles the training rows (Fisher-Yates, from the caller's generator) and
//! visits them in batches of `batch_size`. For each batch the forward and backward
//! passes give the gradient of the loss `L` of [the Gaussian head](super::gaussian), and
//! one [`StepState::apply`] of the configured [`StepRule`] (Adam by default) updates all
//! parameters, weights and log-variance bounds together.
//!
//! After each epoch the held-out rows give the validation loss, the mean Gaussian
//! negative log-likelihood per output in standardised units,
//!
//! ```text
//!   NLL = 1/(n k) sum_{j,i} 1/2 [ (mu_ji - y_ji)^2 e^{-s_ji} + s_ji + ln 2 pi ],
//! ```
//!
//! and training stops once `patience` epochs pass without a new best, restoring the
//! weights of the best epoch (Prechelt, *Early Stopping - But When?*, 1998).

use mbrl_core::descent::{StepRule, StepState};
use mbrl_core::{Error, Result};
use rand::{Rng, RngExt};

use super::config::PnnConfig;
use super::gaussian;
use super::mlp::{self, Layout, Workspace};

const LN_2PI: f64 = 1.837_877_066_409_345_3;

/// What a fit did: sizes, epochs, and the loss curves.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TrainReport {
    /// Rows trained on.
    pub n_train: usize,
    /// Rows held out for early stopping.
    pub n_validation: usize,
    /// Epochs run.
    pub epochs: usize,
    /// Parameter updates made (mini-batches).
    pub updates: u64,
    /// The epoch (counted from 0) whose weights were kept: the best validation loss, or
    /// the last epoch without held-out rows.
    pub best_epoch: usize,
    /// `true` if patience ran out before `max_epochs`.
    pub stopped_early: bool,
    /// The training loss `L` of each epoch (mean over its batches, weighted by size).
    pub train_loss: Vec<f64>,
    /// The validation NLL of each epoch (empty without held-out rows).
    pub validation_nll: Vec<f64>,
}

impl TrainReport {
    /// The validation NLL of the kept weights, if there were held-out rows.
    pub fn best_validation_nll(&self) -> Option<f64> {
        self.validation_nll.get(self.best_epoch).copied()
    }
}

/// The loss `L` of `cols` samples (`x`: `d x cols`, `y`: `k x cols`, standardised) and
/// its gradient with respect to every parameter, written into `grad`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn objective(
    layout: &Layout,
    theta: &[f64],
    x: &[f64],
    y: &[f64],
    cols: usize,
    bound_penalty: f64,
    ws: &mut Workspace,
    grad: &mut [f64],
) -> f64 {
    ws.ensure(layout, cols, true);
    mlp::forward(layout, theta, x, cols, ws, true);
    let k = layout.output_dim();
    let (max, min) = bounds(layout, theta);
    let (gw, gbounds) = grad.split_at_mut(layout.max_logvar);
    let (dmax, dmin) = gbounds.split_at_mut(k);
    let last = ws.act.len() - 1;
    let data = gaussian::loss_grad(
        &ws.act[last],
        y,
        cols,
        max,
        min,
        &mut ws.grad_cur,
        dmax,
        dmin,
    );
    mlp::backward(layout, theta, x, cols, ws, gw);
    dmax.iter_mut().for_each(|g| *g += bound_penalty);
    dmin.iter_mut().for_each(|g| *g -= bound_penalty);
    let decay = layout.weight_decay(theta, grad);
    let spread: f64 = max.iter().sum::<f64>() - min.iter().sum::<f64>();
    data + decay + bound_penalty * spread
}

/// The learned log-variance bounds `(max, min)`.
#[inline]
pub(crate) fn bounds<'a>(layout: &Layout, theta: &'a [f64]) -> (&'a [f64], &'a [f64]) {
    let k = layout.output_dim();
    (
        &theta[layout.max_logvar..layout.max_logvar + k],
        &theta[layout.min_logvar..layout.min_logvar + k],
    )
}

/// The mean Gaussian NLL per output of `n` rows (row-major, standardised).
fn validation_nll(
    layout: &Layout,
    theta: &[f64],
    x: &[f64],
    y: &[f64],
    n: usize,
    block: usize,
    ws: &mut Workspace,
) -> f64 {
    let (d, k) = (layout.input_dim(), layout.output_dim());
    let (max, min) = bounds(layout, theta);
    let mut sum = 0.0;
    let mut start = 0;
    while start < n {
        let cols = block.min(n - start);
        mlp::forward(
            layout,
            theta,
            &x[start * d..(start + cols) * d],
            cols,
            ws,
            false,
        );
        sum += gaussian::loss_sum(
            ws.output(),
            &y[start * k..(start + cols) * k],
            cols,
            max,
            min,
        );
        start += cols;
    }
    0.5 * (sum / (n * k) as f64 + LN_2PI)
}

/// One [`StepState::apply`], run by `pulp` inside a function compiled for the CPU's SIMD
/// features (the update is element-wise over all parameters: with AVX2 its square roots
/// and divisions take 4 lanes at a time; the values do not depend on it).
struct Update<'a> {
    rule: &'a StepRule,
    state: &'a mut StepState,
    theta: &'a mut [f64],
    grad: &'a [f64],
    eta: f64,
}

impl pulp::WithSimd for Update<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        self.state.apply(self.rule, self.theta, self.grad, self.eta);
    }
}

/// Rows of standardised data, row-major.
pub(crate) struct Rows<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub n: usize,
}

/// Trains `theta` in place on `train`, early-stopping on `val` (if it has rows).
pub(crate) fn train<R: Rng + ?Sized>(
    config: &PnnConfig,
    layout: &Layout,
    theta: &mut [f64],
    train: Rows<'_>,
    val: Rows<'_>,
    rng: &mut R,
) -> Result<TrainReport> {
    let (d, k) = (layout.input_dim(), layout.output_dim());
    let n = train.n;
    let batch = config.batch_size.min(n).max(1);
    let mut ws = Workspace::default();
    ws.ensure(layout, batch, true);
    let mut grad = vec![0.0; layout.len];
    let mut state = StepState::new(layout.len);
    let mut order: Vec<usize> = (0..n).collect();
    let mut bx = vec![0.0; d * batch];
    let mut by = vec![0.0; k * batch];
    let mut best = theta.to_vec();
    let mut report = TrainReport {
        n_train: n,
        n_validation: val.n,
        ..TrainReport::default()
    };
    let mut best_nll = f64::INFINITY;
    let mut since_best = 0;
    for epoch in 0..config.max_epochs {
        for i in (1..n).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        let mut loss_sum = 0.0;
        for chunk in order.chunks(batch) {
            let cols = chunk.len();
            for (j, &row) in chunk.iter().enumerate() {
                bx[j * d..(j + 1) * d].copy_from_slice(&train.x[row * d..(row + 1) * d]);
                by[j * k..(j + 1) * k].copy_from_slice(&train.y[row * k..(row + 1) * k]);
            }
            let loss = objective(
                layout,
                theta,
                &bx[..d * cols],
                &by[..k * cols],
                cols,
                config.bound_penalty,
                &mut ws,
                &mut grad,
            );
            let eta = config.learning_rate.at(state.steps());
            pulp::Arch::new().dispatch(Update {
                rule: &config.step_rule,
                state: &mut state,
                theta,
                grad: &grad,
                eta,
            });
            loss_sum += loss * cols as f64;
        }
        let loss = loss_sum / n as f64;
        report.epochs = epoch + 1;
        report.updates = state.steps();
        report.train_loss.push(loss);
        if !loss.is_finite() || theta.iter().any(|t| !t.is_finite()) {
            return Err(Error::numerical(format!(
                "network training diverged at epoch {epoch} (loss {loss}); \
                 try a smaller learning_rate"
            )));
        }
        if val.n == 0 {
            report.best_epoch = epoch;
            continue;
        }
        let nll = validation_nll(layout, theta, val.x, val.y, val.n, batch, &mut ws);
        report.validation_nll.push(nll);
        if nll < best_nll {
            best_nll = nll;
            best.copy_from_slice(theta);
            report.best_epoch = epoch;
            since_best = 0;
        } else {
            since_best += 1;
            if since_best >= config.patience {
                report.stopped_early = epoch + 1 < config.max_epochs;
                break;
            }
        }
    }
    if val.n > 0 {
        theta.copy_from_slice(&best);
    }
    Ok(report)
}
