//! Acting on uncertainty: where to query next, and values with a margin.
//!
//! - **Uncertainty sampling** (active learning, exploration): of a set of candidate
//!   inputs, query the one whose prediction is most uncertain,
//!   `argmax_c sum_k var_k(x_c)`. Epistemic variance is the one that more data removes,
//!   so it is the usual choice; aleatoric variance is noise that no query reduces.
//! - **Confidence bounds**: `mean + beta std` is optimistic (upper confidence bound,
//!   GP-UCB: Srinivas, Krause, Kakade & Seeger, ICML 2010) and `mean - beta std`
//!   pessimistic (a cautious planner's value).
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::model::Regressor;
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_uncertainty::explore::{Uncertainty, most_uncertain, optimistic, pessimistic};
//! use mbrl_uncertainty::gp::{GpConfig, Rbf};
//!
//! let data = Dataset::new(vec![-1.0, 0.0, 1.0], vec![1.0, 0.0, 1.0], 1, 1).unwrap();
//! let config = GpConfig { optimize: false, fixed_noise: 1e-4, ..GpConfig::new(Rbf::new(1.0)) };
//! let mut gp = config.build().unwrap();
//! gp.fit(&data, &mut rng_from_seed(0)).unwrap();
//! // Of these candidates, 3.0 is farthest from the data.
//! let (best, _var) = most_uncertain(&gp, &[0.5, 3.0, -1.5], Uncertainty::Epistemic).unwrap();
//! assert_eq!(best, 1);
//! let hi = optimistic(&gp, &[3.0], 2.0).unwrap();
//! let lo = pessimistic(&gp, &[3.0], 2.0).unwrap();
//! assert!(hi[0] > lo[0] + 3.0);
//! ```

use mbrl_core::error::{check_dim, check_finite, check_non_negative};
use mbrl_core::model::ProbabilisticRegressor;
use mbrl_core::{Error, Result};

/// Which variance [`most_uncertain`] ranks by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Uncertainty {
    /// Model uncertainty, which data reduces. The default.
    #[default]
    Epistemic,
    /// Noise.
    Aleatoric,
    /// Their sum, the predictive variance.
    Total,
}

/// The candidate row of `candidates` (`c x input_dim`, row-major) with the largest
/// variance of the kind `which`, summed over outputs; returns its index and variance.
/// Ties go to the first.
///
/// # Errors
/// No candidates, rows of the wrong length, or an error of the model.
pub fn most_uncertain<M: ProbabilisticRegressor + ?Sized>(
    model: &M,
    candidates: &[f64],
    which: Uncertainty,
) -> Result<(usize, f64)> {
    let (d, k) = (model.input_dim(), model.output_dim());
    if candidates.is_empty() {
        return Err(Error::Empty { name: "candidates" });
    }
    if d == 0 || !candidates.len().is_multiple_of(d) {
        return Err(Error::invalid(
            "candidates",
            format!("a slice of length {}", candidates.len()),
            format!("must be whole rows of input_dim = {d} (is the model fitted?)"),
        ));
    }
    let rows = candidates.len() / d;
    let (mut mean, mut epi, mut ale) = (
        vec![0.0; rows * k],
        vec![0.0; rows * k],
        vec![0.0; rows * k],
    );
    model.predict_var_into(candidates, &mut mean, &mut epi, &mut ale)?;
    let mut best = (0, f64::NEG_INFINITY);
    for r in 0..rows {
        let v: f64 = (0..k)
            .map(|j| {
                let i = r * k + j;
                match which {
                    Uncertainty::Epistemic => epi[i],
                    Uncertainty::Aleatoric => ale[i],
                    Uncertainty::Total => epi[i] + ale[i],
                }
            })
            .sum();
        if v > best.1 {
            best = (r, v);
        }
    }
    Ok(best)
}

/// `mean + beta * std` for every row of `inputs` into `out` (`rows x output_dim`), with
/// the total predictive standard deviation: optimistic for `beta > 0`, pessimistic for
/// `beta < 0`.
///
/// # Errors
/// A non-finite `beta`, wrong lengths, or an error of the model.
pub fn confidence_bound_into<M: ProbabilisticRegressor + ?Sized>(
    model: &M,
    inputs: &[f64],
    beta: f64,
    out: &mut [f64],
) -> Result<()> {
    check_finite("beta", beta)?;
    let n = out.len();
    let (mut epi, mut ale) = (vec![0.0; n], vec![0.0; n]);
    model.predict_var_into(inputs, out, &mut epi, &mut ale)?;
    for ((o, e), a) in out.iter_mut().zip(&epi).zip(&ale) {
        *o += beta * (e + a).sqrt();
    }
    Ok(())
}

fn bound<M: ProbabilisticRegressor + ?Sized>(
    model: &M,
    input: &[f64],
    beta: f64,
) -> Result<Vec<f64>> {
    check_dim("input", model.input_dim(), input.len())?;
    let mut out = vec![0.0; model.output_dim()];
    confidence_bound_into(model, input, beta, &mut out)?;
    Ok(out)
}

/// The optimistic value `mean + beta * std` of one input row (`beta >= 0`).
///
/// # Errors
/// A negative or non-finite `beta`, a row of the wrong length, or an error of the model.
pub fn optimistic<M: ProbabilisticRegressor + ?Sized>(
    model: &M,
    input: &[f64],
    beta: f64,
) -> Result<Vec<f64>> {
    check_non_negative("beta", beta)?;
    bound(model, input, beta)
}

/// The pessimistic value `mean - beta * std` of one input row (`beta >= 0`).
///
/// # Errors
/// As [`optimistic`].
pub fn pessimistic<M: ProbabilisticRegressor + ?Sized>(
    model: &M,
    input: &[f64],
    beta: f64,
) -> Result<Vec<f64>> {
    check_non_negative("beta", beta)?;
    bound(model, input, -beta)
}
