//! Learned models: regressors, and regressors that know their uncertainty.
//!
//! A [`Regressor`] is fitted on a [`Dataset`] and predicts a target row for each input
//! row. A [`ProbabilisticRegressor`] also predicts a Gaussian around the mean, with the
//! variance split in two:
//!
//! - **epistemic**: what the model does not know for lack of data (a GP's posterior
//!   variance of the latent function, the disagreement of an ensemble); it shrinks with
//!   more data and grows away from it;
//! - **aleatoric**: the noise of the process itself (a GP's noise variance, the mean of
//!   an ensemble's members' variances); more data does not remove it.
//!
//! The predictive variance is their sum. Predictions are batched: `inputs` holds `n`
//! rows (`n x input_dim`, row-major) and the outputs `n x output_dim`.
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::model::{ProbabilisticRegressor, Regressor};
//! use mbrl_core::{Error, Result};
//! use rand::Rng;
//!
//! /// Predicts the target mean, with the target variance as aleatoric noise.
//! #[derive(Default)]
//! struct MeanModel { mean: Option<(f64, f64)> }
//!
//! impl Regressor for MeanModel {
//!     fn fit<R: Rng + ?Sized>(&mut self, data: &Dataset, _rng: &mut R) -> Result<()> {
//!         if data.is_empty() { return Err(Error::Empty { name: "data" }); }
//!         let st = data.column_stats();
//!         self.mean = Some((st.target.mean[0], st.target.std[0].powi(2)));
//!         Ok(())
//!     }
//!     fn input_dim(&self) -> usize { 1 }
//!     fn output_dim(&self) -> usize { 1 }
//!     fn predict_into(&self, inputs: &[f64], mean: &mut [f64]) -> Result<()> {
//!         let (m, _) = self.mean.ok_or(Error::NotFitted)?;
//!         mean[..inputs.len()].fill(m);
//!         Ok(())
//!     }
//! }
//! impl ProbabilisticRegressor for MeanModel {
//!     fn predict_var_into(&self, inputs: &[f64], mean: &mut [f64],
//!                         epistemic: &mut [f64], aleatoric: &mut [f64]) -> Result<()> {
//!         self.predict_into(inputs, mean)?;
//!         let (_, v) = self.mean.ok_or(Error::NotFitted)?;
//!         epistemic[..inputs.len()].fill(0.0);
//!         aleatoric[..inputs.len()].fill(v);
//!         Ok(())
//!     }
//! }
//!
//! let data = Dataset::new(vec![0.0, 1.0], vec![1.0, 3.0], 1, 1).unwrap();
//! let mut model = MeanModel::default();
//! assert!(model.predict(&[0.5]).is_err()); // not fitted yet
//! model.fit(&data, &mut mbrl_core::seed::rng_from_seed(0)).unwrap();
//! let p = model.predict_distribution(&[0.5]).unwrap();
//! assert_eq!((p.mean[0], p.variance(0)), (2.0, 1.0));
//! ```

use rand::Rng;

use crate::data::Dataset;
use crate::error::{Result, check_dim};

/// A model fitted on a [`Dataset`] that predicts targets from inputs.
pub trait Regressor {
    /// Fits the model on `data`, replacing what it learned before. Methods that draw
    /// (bootstraps, random restarts, mini-batches) draw from `rng` only.
    ///
    /// # Errors
    /// Empty data, data of dimensions the model cannot take, or a numerical failure.
    fn fit<R: Rng + ?Sized>(&mut self, data: &Dataset, rng: &mut R) -> Result<()>;

    /// The input dimension the model takes (after fitting).
    fn input_dim(&self) -> usize;

    /// The output dimension the model predicts (after fitting).
    fn output_dim(&self) -> usize;

    /// Predicts the mean of each input row (`inputs.len() / input_dim()` rows) into
    /// `mean` (`rows x output_dim()`).
    ///
    /// # Errors
    /// [`crate::Error::NotFitted`], or slices of the wrong length.
    fn predict_into(&self, inputs: &[f64], mean: &mut [f64]) -> Result<()>;

    /// Predicts the mean for one input row.
    ///
    /// # Errors
    /// As [`Regressor::predict_into`].
    fn predict(&self, input: &[f64]) -> Result<Vec<f64>> {
        check_dim("input", self.input_dim(), input.len())?;
        let mut mean = vec![0.0; self.output_dim()];
        self.predict_into(input, &mut mean)?;
        Ok(mean)
    }
}

/// The Gaussian predictive distribution of one input row: mean and the two parts of the
/// variance, one entry per output dimension.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Predictive {
    /// Predictive mean.
    pub mean: Vec<f64>,
    /// Epistemic variance (model uncertainty).
    pub epistemic: Vec<f64>,
    /// Aleatoric variance (noise).
    pub aleatoric: Vec<f64>,
}

impl Predictive {
    /// Total predictive variance of output `k`: epistemic plus aleatoric.
    pub fn variance(&self, k: usize) -> f64 {
        self.epistemic[k] + self.aleatoric[k]
    }

    /// Total predictive standard deviation of output `k`.
    pub fn std(&self, k: usize) -> f64 {
        self.variance(k).sqrt()
    }
}

/// A [`Regressor`] with a Gaussian predictive distribution.
pub trait ProbabilisticRegressor: Regressor {
    /// Predicts mean, epistemic variance and aleatoric variance for each input row; the
    /// three outputs are `rows x output_dim()`.
    ///
    /// # Errors
    /// [`crate::Error::NotFitted`], or slices of the wrong length.
    fn predict_var_into(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        epistemic: &mut [f64],
        aleatoric: &mut [f64],
    ) -> Result<()>;

    /// The predictive distribution of one input row.
    ///
    /// # Errors
    /// As [`ProbabilisticRegressor::predict_var_into`].
    fn predict_distribution(&self, input: &[f64]) -> Result<Predictive> {
        check_dim("input", self.input_dim(), input.len())?;
        let k = self.output_dim();
        let mut p = Predictive {
            mean: vec![0.0; k],
            epistemic: vec![0.0; k],
            aleatoric: vec![0.0; k],
        };
        self.predict_var_into(input, &mut p.mean, &mut p.epistemic, &mut p.aleatoric)?;
        Ok(p)
    }

    /// The number of members whose individual predictions can be drawn (an ensemble's
    /// size). Default: 1, the model itself.
    fn n_members(&self) -> usize {
        1
    }

    /// Predicts with member `member` alone: its mean and its own (aleatoric) variance.
    /// Trajectory sampling in MPC propagates each particle through one member. The
    /// default, for single models, is the whole model with its total variance.
    ///
    /// # Errors
    /// As [`ProbabilisticRegressor::predict_var_into`]; a member out of range.
    fn predict_member_into(
        &self,
        member: usize,
        inputs: &[f64],
        mean: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        if member >= self.n_members() {
            return Err(crate::Error::invalid(
                "member",
                member,
                format!("the model has {} member(s)", self.n_members()),
            ));
        }
        let mut epistemic = vec![0.0; variance.len()];
        self.predict_var_into(inputs, mean, &mut epistemic, variance)?;
        for (v, e) in variance.iter_mut().zip(&epistemic) {
            *v += e;
        }
        Ok(())
    }
}
