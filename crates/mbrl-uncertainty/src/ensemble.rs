//! Ensembles: `M` copies of any regressor, each trained on its own resample of the data.
//!
//! Member `m` is fitted on a bootstrap resample of the data (`n` rows drawn with
//! replacement; Efron 1979; Breiman 1996), or on all of it with its own seed
//! (Lakshminarayanan, Pritzel & Blundell, *Simple and Scalable Predictive Uncertainty
//! Estimation using Deep Ensembles*, NeurIPS 2017). The ensemble predicts the mixture
//! of its members' Gaussians, moment-matched:
//!
//! ```text
//!   mu    = 1/M sum_m mu_m
//!   var   = 1/M sum_m (var_m + mu_m^2) - mu^2
//!         = [ 1/M sum_m (mu_m - mu)^2  +  1/M sum_m epi_m ]  +  1/M sum_m ale_m
//!             (disagreement of the means) (members' own epistemic)  (aleatoric)
//! ```
//!
//! The **epistemic** part is the bracket: where the members were trained on data they
//! agree, away from it their fits diverge. The **aleatoric** part is the mean of the
//! members' noise variances. (A member that knows only its total variance, such as a
//! probabilistic network, reports it all as aleatoric.) Trajectory sampling (PETS; Chua
//! et al. 2018) propagates each particle through one member:
//! [`ProbabilisticRegressor::predict_member_into`] gives member `m`'s own mean and
//! variance.
//!
//! Training draws one seed per member from the caller's generator first; under the
//! `parallel` feature the members then train on rayon's pool, with the same result.
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::model::{ProbabilisticRegressor, Regressor};
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_uncertainty::blr::BlrConfig;
//! use mbrl_uncertainty::ensemble::{Ensemble, EnsembleConfig};
//! use mbrl_uncertainty::features::Polynomial;
//!
//! let x: Vec<f64> = (0..40).map(|i| -1.0 + i as f64 / 20.0).collect();
//! let y: Vec<f64> = x.iter().map(|v| v * v * v + 0.05 * (31.0 * v).sin()).collect();
//! let data = Dataset::new(x, y, 1, 1).unwrap();
//! let member = BlrConfig::new(Polynomial::new(4)).build().unwrap();
//! let mut ens = Ensemble::new(EnsembleConfig::default(), member).unwrap();
//! ens.fit(&data, &mut rng_from_seed(3)).unwrap();
//! let near = ens.predict_distribution(&[0.0]).unwrap();
//! let far = ens.predict_distribution(&[4.0]).unwrap();
//! assert!(far.epistemic[0] > 100.0 * near.epistemic[0]);
//! ```

use mbrl_core::data::Dataset;
use mbrl_core::error::{check_at_least, check_dim};
use mbrl_core::model::{Predictive, ProbabilisticRegressor, Regressor};
use mbrl_core::seed::{rng_from_seed, task_seeds};
use mbrl_core::{Error, Result};
use rand::Rng;

/// What each member is trained on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Resample {
    /// A bootstrap resample of the data (`n` rows with replacement). The default.
    #[default]
    Bootstrap,
    /// All the data; members differ by their own seeds only (random initialisation,
    /// random features, mini-batch order).
    Full,
}

/// Settings of an [`Ensemble`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EnsembleConfig {
    /// The number of members `M`. Default: 5 (PETS).
    pub members: usize,
    /// What each member is trained on. Default: [`Resample::Bootstrap`].
    pub resample: Resample,
}

impl Default for EnsembleConfig {
    fn default() -> Self {
        EnsembleConfig {
            members: 5,
            resample: Resample::Bootstrap,
        }
    }
}

/// An ensemble of regressors; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ensemble<M> {
    members: Vec<M>,
    resample: Resample,
    dims: Option<(usize, usize)>,
}

/// The four parts of an ensemble's prediction, each `rows x output_dim`.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EnsemblePrediction {
    /// The mean of the members' means.
    pub mean: Vec<f64>,
    /// The variance of the members' means (their disagreement).
    pub disagreement: Vec<f64>,
    /// The mean of the members' own epistemic variances.
    pub member_epistemic: Vec<f64>,
    /// The mean of the members' aleatoric variances.
    pub aleatoric: Vec<f64>,
}

impl<M: Clone> Ensemble<M> {
    /// `config.members` copies of `prototype` (an unfitted model).
    ///
    /// # Errors
    /// `members == 0`.
    pub fn new(config: EnsembleConfig, prototype: M) -> Result<Self> {
        check_at_least("members", config.members, 1)?;
        Ok(Ensemble {
            members: vec![prototype; config.members],
            resample: config.resample,
            dims: None,
        })
    }
}

impl<M> Ensemble<M> {
    /// An ensemble of the given (unfitted, possibly different) members.
    ///
    /// # Errors
    /// No members.
    pub fn from_members(members: Vec<M>, resample: Resample) -> Result<Self> {
        if members.is_empty() {
            return Err(Error::Empty { name: "members" });
        }
        Ok(Ensemble {
            members,
            resample,
            dims: None,
        })
    }

    /// The members.
    pub fn members(&self) -> &[M] {
        &self.members
    }

    /// The number of members `M`.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Always `false`: an ensemble has at least one member.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    fn dims(&self) -> Result<(usize, usize)> {
        self.dims.ok_or(Error::NotFitted)
    }
}

impl<M: Regressor> Ensemble<M> {
    /// Checks an input batch; returns the number of rows.
    fn rows(&self, inputs: &[f64], out: &[f64], name: &'static str) -> Result<usize> {
        let (d, k) = self.dims()?;
        if !inputs.len().is_multiple_of(d) {
            return Err(Error::invalid(
                "inputs",
                format!("a slice of length {}", inputs.len()),
                format!("length must be a multiple of input_dim = {d}"),
            ));
        }
        let rows = inputs.len() / d;
        check_dim(name, rows * k, out.len())?;
        Ok(rows)
    }

    /// The mean of the members' means and their variance (the disagreement), for members
    /// that predict a mean only.
    ///
    /// # Errors
    /// Not fitted, wrong lengths, or an error of a member.
    pub fn predict_spread_into(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        let rows = self.rows(inputs, mean, "mean")?;
        check_dim("variance", mean.len(), variance.len())?;
        let mut mu = vec![0.0; mean.len()];
        mean.fill(0.0);
        variance.fill(0.0);
        let mut count = 0.0;
        for member in &self.members {
            member.predict_into(inputs, &mut mu)?;
            count += 1.0;
            welford(mean, variance, &mu, count);
        }
        let _ = rows;
        variance.iter_mut().for_each(|v| *v /= count);
        Ok(())
    }
}

/// One step of Welford's running mean and sum of squared deviations.
fn welford(mean: &mut [f64], m2: &mut [f64], x: &[f64], count: f64) {
    for ((m, s), &v) in mean.iter_mut().zip(m2.iter_mut()).zip(x) {
        let delta = v - *m;
        *m += delta / count;
        *s += delta * (v - *m);
    }
}

impl<M: ProbabilisticRegressor> Ensemble<M> {
    /// The prediction split into its four parts: mean, disagreement of the members'
    /// means, mean member epistemic variance, mean aleatoric variance.
    ///
    /// # Errors
    /// Not fitted, inputs that are not whole rows, or an error of a member.
    pub fn predict_parts(&self, inputs: &[f64]) -> Result<EnsemblePrediction> {
        let (d, k) = self.dims()?;
        let len = inputs.len() / d * k;
        let mut p = EnsemblePrediction {
            mean: vec![0.0; len],
            disagreement: vec![0.0; len],
            member_epistemic: vec![0.0; len],
            aleatoric: vec![0.0; len],
        };
        self.parts_into(
            inputs,
            &mut p.mean,
            &mut p.disagreement,
            &mut p.member_epistemic,
            &mut p.aleatoric,
        )?;
        Ok(p)
    }

    fn parts_into(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        disagreement: &mut [f64],
        member_epi: &mut [f64],
        aleatoric: &mut [f64],
    ) -> Result<()> {
        self.rows(inputs, mean, "mean")?;
        let len = mean.len();
        let (mut mu, mut epi, mut ale) = (vec![0.0; len], vec![0.0; len], vec![0.0; len]);
        mean.fill(0.0);
        disagreement.fill(0.0);
        member_epi.fill(0.0);
        aleatoric.fill(0.0);
        let mut count = 0.0;
        for member in &self.members {
            member.predict_var_into(inputs, &mut mu, &mut epi, &mut ale)?;
            count += 1.0;
            welford(mean, disagreement, &mu, count);
            for i in 0..len {
                member_epi[i] += epi[i];
                aleatoric[i] += ale[i];
            }
        }
        for i in 0..len {
            disagreement[i] /= count;
            member_epi[i] /= count;
            aleatoric[i] /= count;
        }
        Ok(())
    }
}

impl<M: Regressor + Send> Regressor for Ensemble<M> {
    fn fit<R: Rng + ?Sized>(&mut self, data: &Dataset, rng: &mut R) -> Result<()> {
        if data.is_empty() {
            return Err(Error::Empty { name: "data" });
        }
        // One seed per member, drawn before any work is split.
        let seeds = task_seeds(rng, self.members.len());
        let resample = self.resample;
        let train = |member: &mut M, seed: u64| -> Result<()> {
            let mut rng = rng_from_seed(seed);
            match resample {
                Resample::Bootstrap => {
                    let sample = data.bootstrap(&mut rng)?;
                    member.fit(&sample, &mut rng)
                }
                Resample::Full => member.fit(data, &mut rng),
            }
        };
        #[cfg(feature = "parallel")]
        let results: Vec<Result<()>> = {
            use rayon::prelude::*;
            self.members
                .par_iter_mut()
                .zip(seeds.par_iter())
                .map(|(m, &s)| train(m, s))
                .collect()
        };
        #[cfg(not(feature = "parallel"))]
        let results: Vec<Result<()>> = self
            .members
            .iter_mut()
            .zip(&seeds)
            .map(|(m, &s)| train(m, s))
            .collect();
        self.dims = None;
        for r in results {
            r?;
        }
        self.dims = Some((data.input_dim(), data.output_dim()));
        Ok(())
    }

    fn input_dim(&self) -> usize {
        self.dims.map_or(0, |d| d.0)
    }

    fn output_dim(&self) -> usize {
        self.dims.map_or(0, |d| d.1)
    }

    fn predict_into(&self, inputs: &[f64], mean: &mut [f64]) -> Result<()> {
        self.rows(inputs, mean, "mean")?;
        let mut mu = vec![0.0; mean.len()];
        mean.fill(0.0);
        for member in &self.members {
            member.predict_into(inputs, &mut mu)?;
            for (a, b) in mean.iter_mut().zip(&mu) {
                *a += b;
            }
        }
        let count = self.members.len() as f64;
        mean.iter_mut().for_each(|v| *v /= count);
        Ok(())
    }

    fn predict(&self, input: &[f64]) -> Result<Vec<f64>> {
        let (d, k) = self.dims()?;
        check_dim("input", d, input.len())?;
        let mut mean = vec![0.0; k];
        self.predict_into(input, &mut mean)?;
        Ok(mean)
    }
}

impl<M: ProbabilisticRegressor + Send> ProbabilisticRegressor for Ensemble<M> {
    fn predict_var_into(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        epistemic: &mut [f64],
        aleatoric: &mut [f64],
    ) -> Result<()> {
        check_dim("epistemic", mean.len(), epistemic.len())?;
        check_dim("aleatoric", mean.len(), aleatoric.len())?;
        let mut member_epi = vec![0.0; mean.len()];
        self.parts_into(inputs, mean, epistemic, &mut member_epi, aleatoric)?;
        for (e, m) in epistemic.iter_mut().zip(&member_epi) {
            *e += m;
        }
        Ok(())
    }

    fn predict_distribution(&self, input: &[f64]) -> Result<Predictive> {
        let (d, k) = self.dims()?;
        check_dim("input", d, input.len())?;
        let mut p = Predictive {
            mean: vec![0.0; k],
            epistemic: vec![0.0; k],
            aleatoric: vec![0.0; k],
        };
        self.predict_var_into(input, &mut p.mean, &mut p.epistemic, &mut p.aleatoric)?;
        Ok(p)
    }

    fn n_members(&self) -> usize {
        self.members.len()
    }

    fn predict_member_into(
        &self,
        member: usize,
        inputs: &[f64],
        mean: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        let m = self.members.get(member).ok_or_else(|| {
            Error::invalid(
                "member",
                member,
                format!("the ensemble has {} member(s)", self.members.len()),
            )
        })?;
        self.dims()?;
        m.predict_member_into(0, inputs, mean, variance)
    }
}
