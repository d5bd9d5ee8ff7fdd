//! Stochastic gradient descent, with momentum or Adam.
//!
//! Minimises a loss that is a sum over samples, `L(theta) = sum_{i<n} l_i(theta)`
//! ([`FiniteSum`]), from gradients on mini-batches `B_t` of sample indices:
//!
//! ```text
//!     g_t = s_B sum_{i in B_t} grad l_i(theta_t),     s_B = 1 (summed) or 1 / |B_t| (mean),
//!     plain:     theta_{t+1} = theta_t - eta_t g_t,
//!     momentum:  v_{t+1} = beta v_t + g_t,           theta_{t+1} = theta_t - eta_t v_{t+1}
//!                (Nesterov: theta_{t+1} = theta_t - eta_t (g_t + beta v_{t+1})),
//!     Adam:      m_{t+1} = beta1 m_t + (1 - beta1) g_t,   v_{t+1} = beta2 v_t + (1 - beta2) g_t^2,
//!                theta_{t+1} = theta_t - eta_t m_hat / (sqrt(v_hat) + eps),
//!                m_hat = m_{t+1} / (1 - beta1^{t+1}),  v_hat = v_{t+1} / (1 - beta2^{t+1}),
//! ```
//!
//! with a learning rate `eta_t` that is constant, decays as `eta_0 / (1 + k t)` or as
//! `eta_0 gamma^t` ([`LearningRate`]; `t` counts updates from 0). One *epoch* (one
//! [`Minimizer::iterate`]) makes `ceil(n / b)` updates with batches of `b` samples, drawn
//! either as consecutive slices of a fresh random permutation (without replacement,
//! every sample once per epoch) or uniformly with replacement ([`Sampling`]). The full
//! batch (`batch_size: None`) draws nothing: plain gradient descent.
//!
//! Sources: Robbins & Monro, *A stochastic approximation method* (1951); Polyak, *Some
//! methods of speeding up the convergence of iteration methods* (1964) for momentum;
//! Sutskever et al., *On the importance of initialization and momentum in deep learning*
//! (ICML 2013) for the Nesterov form; Kingma & Ba, *Adam: a method for stochastic
//! optimization* (ICLR 2015).
//!
//! **Objectives that are not sums.** [`FullBatch`] wraps any [`Gradient`] objective as a
//! one-sample [`FiniteSum`], so the same solver runs (deterministic) gradient descent,
//! momentum or Adam on a test function.
//!
//! The worked example of the crate, two gradient steps of the transition model
//! `s' = w0 + w1 s + w2 a` on two transitions, summed gradient, `eta = 0.1`:
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::optim::Minimizer;
//! use mbrl_optim::{LearningRate, LinearModel, Reduction, Sgd, SgdConfig};
//!
//! // (s = 0, a = +1, s' = 0.55) and (s = 1, a = -1, s' = 0.40).
//! let data = Dataset::new(vec![0.0, 1.0, 1.0, -1.0], vec![0.55, 0.40], 2, 1).unwrap();
//! let loss = LinearModel::squared_loss(&data);
//! let config = SgdConfig {
//!     learning_rate: LearningRate::Constant(0.1),
//!     batch_size: None,           // full batch
//!     reduction: Reduction::Sum,  // summed gradient
//!     ..SgdConfig::default()
//! };
//! let mut sgd = Sgd::new(config, &[0.20, 0.90, 0.30]).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! sgd.iterate(&loss, &mut rng).unwrap();
//! let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
//! assert!(close(sgd.params(), &[0.13, 0.82, 0.39]));
//! sgd.iterate(&loss, &mut rng).unwrap();
//! assert!(close(sgd.params(), &[0.104, 0.788, 0.428]));
//! ```

use mbrl_core::descent::StepState;
use mbrl_core::error::{Error, Result, check_all_finite, check_at_least, check_dim};
use mbrl_core::optim::{FiniteSum, Gradient, Minimizer, Objective};
use rand::{Rng, RngExt};

/// The learning-rate schedule and the step rules are core's, shared with the training of
/// neural networks in `mbrl-uncertainty`; `Method` is this crate's name for the step rule.
pub use mbrl_core::descent::{LearningRate, StepRule as Method};

/// How mini-batches are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Sampling {
    /// Each epoch shuffles the samples and cuts the permutation into batches: every
    /// sample is used once per epoch (the last batch may be smaller).
    WithoutReplacement,
    /// Each batch draws `batch_size` indices uniformly with replacement.
    WithReplacement,
}

/// How the per-sample gradients of a batch are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Reduction {
    /// `g = sum_{i in B} grad l_i`: the gradient of the loss restricted to the batch.
    Sum,
    /// `g = (1 / |B|) sum_{i in B} grad l_i`: independent of the batch size, so one
    /// learning rate serves any batch size.
    Mean,
}

/// The configuration of [`Sgd`], validated by [`Sgd::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SgdConfig {
    /// The learning rate schedule. Default `Constant(0.01)`.
    pub learning_rate: LearningRate,
    /// The update rule. Default [`Method::Plain`].
    pub method: Method,
    /// Samples per mini-batch; `None` is the full batch. A batch larger than the data is
    /// cut to the data's size when drawing without replacement. Default `Some(32)`.
    pub batch_size: Option<usize>,
    /// How batches are drawn. Default [`Sampling::WithoutReplacement`].
    pub sampling: Sampling,
    /// How a batch's gradients are combined. Default [`Reduction::Mean`].
    pub reduction: Reduction,
    /// After each epoch, compute the loss of the new parameters with one more pass over
    /// all samples, so that [`Minimizer::best_solution`] reports `L(theta)` exactly.
    /// When `false` it reports the running estimate of the epoch instead (the batch
    /// losses seen during the epoch, scaled to `n` samples), which costs nothing.
    /// Default `true`.
    pub track_loss: bool,
}

impl Default for SgdConfig {
    fn default() -> Self {
        SgdConfig {
            learning_rate: LearningRate::Constant(0.01),
            method: Method::Plain,
            batch_size: Some(32),
            sampling: Sampling::WithoutReplacement,
            reduction: Reduction::Mean,
            track_loss: true,
        }
    }
}

impl SgdConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// A learning rate `<= 0` or not finite, a decay `< 0`, `gamma` outside `(0, 1]`, a
    /// momentum or Adam coefficient outside `[0, 1)`, `epsilon <= 0`, a batch size of 0.
    pub fn validate(&self) -> Result<()> {
        self.learning_rate.validate()?;
        self.method.validate()?;
        if let Some(b) = self.batch_size {
            check_at_least("batch_size", b, 1)?;
        }
        Ok(())
    }
}

/// Stochastic gradient descent on a [`FiniteSum`] loss; see the [module docs](self).
///
/// [`Minimizer::iterate`] runs one epoch. [`Minimizer::best_solution`] is the current
/// parameters and their loss (SGD returns its last iterate, not the best one seen);
/// [`Minimizer::evaluations`] counts gradient calls, one per mini-batch.
#[derive(Debug, Clone)]
pub struct Sgd {
    config: SgdConfig,
    theta: Vec<f64>,
    grad: Vec<f64>,
    state: StepState,
    order: Vec<usize>,
    batch: Vec<usize>,
    steps: u64,
    epochs: u64,
    calls: u64,
    loss: f64,
}

impl Sgd {
    /// A solver starting from `theta0`.
    ///
    /// # Errors
    /// An invalid `config` ([`SgdConfig::validate`]), an empty or non-finite `theta0`.
    pub fn new(config: SgdConfig, theta0: &[f64]) -> Result<Self> {
        config.validate()?;
        check_at_least("theta0 length", theta0.len(), 1)?;
        check_all_finite("theta0", theta0)?;
        let d = theta0.len();
        Ok(Sgd {
            config,
            theta: theta0.to_vec(),
            grad: vec![0.0; d],
            state: StepState::new(d),
            order: Vec::new(),
            batch: Vec::new(),
            steps: 0,
            epochs: 0,
            calls: 0,
            loss: f64::INFINITY,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SgdConfig {
        &self.config
    }

    /// The current parameters `theta`.
    pub fn params(&self) -> &[f64] {
        &self.theta
    }

    /// Restarts from `theta`, clearing the momentum / Adam state and the update count.
    ///
    /// # Errors
    /// `theta` of another length than the solver's, or non-finite.
    pub fn reset(&mut self, theta: &[f64]) -> Result<()> {
        check_dim("theta", self.theta.len(), theta.len())?;
        check_all_finite("theta", theta)?;
        self.theta.copy_from_slice(theta);
        self.state.reset();
        self.steps = 0;
        self.epochs = 0;
        self.loss = f64::INFINITY;
        Ok(())
    }

    /// Updates made so far (`t`).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Gradient calls so far (one per mini-batch, plus one per epoch when
    /// [`SgdConfig::track_loss`] is on): [`Minimizer::evaluations`].
    pub fn gradient_calls(&self) -> u64 {
        self.calls
    }

    /// Epochs made so far.
    pub fn epochs(&self) -> u64 {
        self.epochs
    }

    /// The learning rate of the next update, `eta_t`.
    pub fn learning_rate(&self) -> f64 {
        self.config.learning_rate.at(self.steps)
    }

    /// The loss of the current parameters as last computed (infinite before the first
    /// epoch); see [`SgdConfig::track_loss`].
    pub fn loss(&self) -> f64 {
        self.loss
    }

    /// One update on the given `batch` of sample indices (repetitions allowed). Returns
    /// the batch loss `sum_{i in batch} l_i` before the update. No allocation.
    ///
    /// # Errors
    /// A loss of another dimension than `theta`, an empty batch or an index out of
    /// range, or a non-finite loss or gradient (the parameters are then left as they
    /// were: lower the learning rate).
    pub fn step<L: FiniteSum + ?Sized>(&mut self, loss: &L, batch: &[usize]) -> Result<f64> {
        check_dim("theta0", loss.dim(), self.theta.len())?;
        if batch.is_empty() {
            return Err(Error::Empty { name: "batch" });
        }
        let n = loss.n_samples();
        if let Some(&i) = batch.iter().find(|&&i| i >= n) {
            return Err(Error::invalid(
                "batch",
                i,
                format!("sample index out of range for {n} samples"),
            ));
        }
        self.batch.clear();
        self.batch.extend_from_slice(batch);
        self.update(loss)
    }

    /// One update on the batch in `self.batch`.
    fn update<L: FiniteSum + ?Sized>(&mut self, loss: &L) -> Result<f64> {
        let batch = &self.batch;
        let value = loss.batch_gradient(&self.theta, batch, &mut self.grad);
        self.calls += 1;
        if !value.is_finite() || self.grad.iter().any(|g| !g.is_finite()) {
            return Err(Error::numerical(format!(
                "SGD diverged at update {}: the loss or its gradient is not finite \
                 (loss = {value}); lower the learning rate",
                self.steps
            )));
        }
        let scale = match self.config.reduction {
            Reduction::Sum => 1.0,
            Reduction::Mean => 1.0 / batch.len() as f64,
        };
        let eta = self.config.learning_rate.at(self.steps);
        if scale != 1.0 {
            self.grad.iter_mut().for_each(|g| *g *= scale);
        }
        self.state
            .apply(&self.config.method, &mut self.theta, &self.grad, eta);
        self.steps += 1;
        Ok(value)
    }

    /// One epoch: `ceil(n / b)` updates on mini-batches drawn as configured. Returns the
    /// loss of the parameters after the epoch (see [`SgdConfig::track_loss`]). No
    /// allocation after the first epoch.
    ///
    /// # Errors
    /// As [`Sgd::step`], and a loss with no samples.
    pub fn epoch<L, R>(&mut self, loss: &L, rng: &mut R) -> Result<f64>
    where
        L: FiniteSum + ?Sized,
        R: Rng + ?Sized,
    {
        check_dim("theta0", loss.dim(), self.theta.len())?;
        let n = loss.n_samples();
        if n == 0 {
            return Err(Error::Empty { name: "samples" });
        }
        let full = self.config.batch_size.is_none_or(|b| b >= n)
            && (self.config.sampling == Sampling::WithoutReplacement
                || self.config.batch_size.is_none());
        let mut running = 0.0;
        if full {
            self.batch.clear();
            self.batch.extend(0..n);
            running = self.update(loss)?;
        } else {
            let b = self.config.batch_size.unwrap_or(n);
            match self.config.sampling {
                Sampling::WithoutReplacement => {
                    self.order.clear();
                    self.order.extend(0..n);
                    for i in (1..n).rev() {
                        self.order.swap(i, rng.random_range(0..=i));
                    }
                    let mut start = 0;
                    while start < n {
                        let end = (start + b).min(n);
                        self.batch.clear();
                        self.batch.extend_from_slice(&self.order[start..end]);
                        running += self.update(loss)?;
                        start = end;
                    }
                }
                Sampling::WithReplacement => {
                    let batches = n.div_ceil(b);
                    for _ in 0..batches {
                        self.batch.clear();
                        self.batch.extend((0..b).map(|_| rng.random_range(0..n)));
                        running += self.update(loss)?;
                    }
                    running *= n as f64 / (batches * b) as f64;
                }
            }
        }
        self.epochs += 1;
        self.loss = if self.config.track_loss {
            self.batch.clear();
            self.batch.extend(0..n);
            let value = loss.batch_gradient(&self.theta, &self.batch, &mut self.grad);
            self.calls += 1;
            value
        } else {
            running
        };
        if !self.loss.is_finite() {
            return Err(Error::numerical(format!(
                "SGD diverged in epoch {}: the loss is {}; lower the learning rate",
                self.epochs, self.loss
            )));
        }
        Ok(self.loss)
    }
}

impl<L: FiniteSum + ?Sized> Minimizer<L> for Sgd {
    type Solution = Vec<f64>;

    fn iterate<R: Rng + ?Sized>(&mut self, loss: &L, rng: &mut R) -> Result<()> {
        self.epoch(loss, rng).map(|_| ())
    }

    fn best_solution(&self) -> Option<(&Vec<f64>, f64)> {
        self.loss.is_finite().then_some((&self.theta, self.loss))
    }

    fn evaluations(&self) -> u64 {
        self.calls
    }

    fn converged(&self) -> bool {
        self.epochs > 0 && self.grad.iter().all(|&g| g == 0.0)
    }
}

/// A [`Gradient`] objective seen as a [`FiniteSum`] of one sample, so that [`Sgd`] runs
/// gradient descent (with momentum or Adam) on it: every batch is the whole objective.
///
/// ```
/// use mbrl_core::optim::{minimize, Stop};
/// use mbrl_optim::test_functions::Rosenbrock;
/// use mbrl_optim::{FullBatch, LearningRate, Method, Sgd, SgdConfig};
///
/// let f = FullBatch(Rosenbrock::new(2).unwrap());
/// let config = SgdConfig {
///     learning_rate: LearningRate::Constant(0.01),
///     method: Method::adam(),
///     ..SgdConfig::default()
/// };
/// let mut sgd = Sgd::new(config, &[-1.2, 1.0]).unwrap();
/// let mut rng = mbrl_core::seed::rng_from_seed(0);
/// let r = minimize(&mut sgd, &f, &Stop::new().max_iterations(20_000), &mut rng).unwrap();
/// assert!(r.cost < 1e-6, "{}", r.cost);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullBatch<G>(pub G);

impl<G: Gradient> FiniteSum for FullBatch<G> {
    fn dim(&self) -> usize {
        self.0.dim()
    }

    fn n_samples(&self) -> usize {
        1
    }

    /// `grad f(theta)` once per entry of `batch` (normally one).
    fn batch_gradient(&self, theta: &[f64], batch: &[usize], grad: &mut [f64]) -> f64 {
        let value = self.0.gradient(theta, grad);
        let times = batch.len() as f64;
        if times != 1.0 {
            grad.iter_mut().for_each(|g| *g *= times);
        }
        value * times
    }
}

impl<G: Objective> Objective for FullBatch<G> {
    fn dim(&self) -> usize {
        self.0.dim()
    }

    fn cost(&self, x: &[f64]) -> f64 {
        self.0.cost(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LinearModel;
    use approx::assert_abs_diff_eq;
    use mbrl_core::data::Dataset;
    use mbrl_core::optim::{Stop, minimize};
    use mbrl_core::seed::rng_from_seed;

    fn worked_data() -> Dataset {
        Dataset::new(vec![0.0, 1.0, 1.0, -1.0], vec![0.55, 0.40], 2, 1).unwrap()
    }

    fn worked_config() -> SgdConfig {
        SgdConfig {
            learning_rate: LearningRate::Constant(0.1),
            batch_size: None,
            reduction: Reduction::Sum,
            ..SgdConfig::default()
        }
    }

    #[test]
    fn worked_example_two_iterations() {
        let data = worked_data();
        let loss = LinearModel::squared_loss(&data);
        let mut sgd = Sgd::new(worked_config(), &[0.20, 0.90, 0.30]).unwrap();
        let mut rng = rng_from_seed(0);
        sgd.iterate(&loss, &mut rng).unwrap();
        for (got, want) in sgd.params().iter().zip([0.13, 0.82, 0.39]) {
            assert_abs_diff_eq!(*got, want, epsilon = 1e-12);
        }
        sgd.iterate(&loss, &mut rng).unwrap();
        for (got, want) in sgd.params().iter().zip([0.104, 0.788, 0.428]) {
            assert_abs_diff_eq!(*got, want, epsilon = 1e-12);
        }
        // The reported cost is L(theta_2): residuals 0.104 + 0.428 - 0.55 = -0.018 and
        // 0.104 + 0.788 - 0.428 - 0.40 = 0.064.
        assert_abs_diff_eq!(
            sgd.loss(),
            0.018f64.powi(2) + 0.064f64.powi(2),
            epsilon = 1e-12
        );
        // Full batch draws nothing: the generator is untouched.
        assert_eq!(rng.random::<u64>(), rng_from_seed(0).random::<u64>());
        // Two gradient calls per epoch (the update and the loss tracking).
        assert_eq!(sgd.gradient_calls(), 4);
    }

    #[test]
    fn mean_reduction_halves_the_step_of_two_samples_and_step_matches_epoch() {
        let data = worked_data();
        let loss = LinearModel::squared_loss(&data);
        let mut a = Sgd::new(
            SgdConfig {
                reduction: Reduction::Mean,
                learning_rate: LearningRate::Constant(0.2),
                ..worked_config()
            },
            &[0.2, 0.9, 0.3],
        )
        .unwrap();
        let mut b = Sgd::new(worked_config(), &[0.2, 0.9, 0.3]).unwrap();
        a.epoch(&loss, &mut rng_from_seed(1)).unwrap();
        b.step(&loss, &[1, 0]).unwrap();
        for (x, y) in a.params().iter().zip(b.params()) {
            assert_abs_diff_eq!(*x, *y, epsilon = 1e-15);
        }
    }

    #[test]
    fn without_replacement_uses_each_sample_once_per_epoch() {
        // Loss l_i = theta * i with gradient i: the summed updates of one epoch add up to
        // sum_i i whatever the order.
        struct Count(usize);
        impl FiniteSum for Count {
            fn dim(&self) -> usize {
                1
            }
            fn n_samples(&self) -> usize {
                self.0
            }
            fn batch_gradient(&self, _: &[f64], batch: &[usize], grad: &mut [f64]) -> f64 {
                grad[0] = batch.iter().map(|&i| i as f64).sum();
                0.0
            }
        }
        let config = SgdConfig {
            learning_rate: LearningRate::Constant(1.0),
            batch_size: Some(7),
            reduction: Reduction::Sum,
            track_loss: false,
            ..SgdConfig::default()
        };
        let mut sgd = Sgd::new(config, &[0.0]).unwrap();
        let mut rng = rng_from_seed(3);
        sgd.epoch(&Count(50), &mut rng).unwrap();
        assert_eq!(sgd.params()[0], -(49.0 * 50.0 / 2.0));
        assert_eq!(sgd.steps(), 8); // ceil(50 / 7)
        let mut with = Sgd::new(
            SgdConfig {
                sampling: Sampling::WithReplacement,
                ..config
            },
            &[0.0],
        )
        .unwrap();
        with.epoch(&Count(50), &mut rng).unwrap();
        assert_eq!(with.steps(), 8);
        // With replacement, 56 draws; the sum differs from the permutation's.
        assert_ne!(with.params()[0], -(49.0 * 50.0 / 2.0));
    }

    #[test]
    fn momentum_and_adam_converge_on_a_quadratic() {
        let f = FullBatch(crate::test_functions::Sphere::new(3).unwrap());
        for method in [
            Method::Plain,
            Method::momentum(),
            Method::Momentum {
                beta: 0.9,
                nesterov: true,
            },
            Method::adam(),
        ] {
            let config = SgdConfig {
                learning_rate: LearningRate::Constant(0.05),
                method,
                ..SgdConfig::default()
            };
            let mut sgd = Sgd::new(config, &[1.0, -2.0, 0.5]).unwrap();
            let r = minimize(
                &mut sgd,
                &f,
                &Stop::new().max_iterations(2000).target_cost(1e-12),
                &mut rng_from_seed(0),
            )
            .unwrap();
            assert!(r.cost <= 1e-12, "{method:?}: {}", r.cost);
        }
    }

    #[test]
    fn adam_first_step_has_size_eta_in_every_coordinate() {
        let f = FullBatch(crate::test_functions::Sphere::new(2).unwrap());
        let config = SgdConfig {
            learning_rate: LearningRate::Constant(0.01),
            method: Method::adam(),
            ..SgdConfig::default()
        };
        let mut sgd = Sgd::new(config, &[3.0, -0.001]).unwrap();
        sgd.step(&f, &[0]).unwrap();
        // m_hat = g, v_hat = g^2: the step is eta sign(g) (up to eps).
        assert_abs_diff_eq!(sgd.params()[0], 2.99, epsilon = 1e-9);
        assert_abs_diff_eq!(sgd.params()[1], 0.009, epsilon = 1e-6);
    }

    #[test]
    fn learning_rate_schedules() {
        let c = LearningRate::Constant(0.3);
        assert_eq!(c.at(100), 0.3);
        let it = LearningRate::InverseTime {
            initial: 1.0,
            decay: 0.5,
        };
        assert_eq!(it.at(0), 1.0);
        assert_eq!(it.at(2), 0.5);
        let ex = LearningRate::Exponential {
            initial: 2.0,
            gamma: 0.5,
        };
        assert_eq!(ex.at(3), 0.25);
    }

    #[test]
    fn bad_configurations_name_the_parameter() {
        let theta = [0.0];
        for (lr, name) in [
            (LearningRate::Constant(0.0), "`learning_rate` = 0"),
            (LearningRate::Constant(-0.1), "`learning_rate` = -0.1"),
            (LearningRate::Constant(f64::NAN), "`learning_rate` = NaN"),
            (
                LearningRate::InverseTime {
                    initial: 0.1,
                    decay: -1.0,
                },
                "`decay` = -1",
            ),
            (
                LearningRate::Exponential {
                    initial: 0.1,
                    gamma: 1.5,
                },
                "`gamma` = 1.5",
            ),
        ] {
            let config = SgdConfig {
                learning_rate: lr,
                ..SgdConfig::default()
            };
            let e = Sgd::new(config, &theta).unwrap_err();
            assert!(e.to_string().contains(name), "{e}");
        }
        let config = SgdConfig {
            batch_size: Some(0),
            ..SgdConfig::default()
        };
        assert!(
            Sgd::new(config, &theta)
                .unwrap_err()
                .to_string()
                .contains("`batch_size` = 0")
        );
        let config = SgdConfig {
            method: Method::Momentum {
                beta: 1.0,
                nesterov: false,
            },
            ..SgdConfig::default()
        };
        assert!(
            Sgd::new(config, &theta)
                .unwrap_err()
                .to_string()
                .contains("`beta` = 1")
        );
        assert!(Sgd::new(SgdConfig::default(), &[]).is_err());
        assert!(Sgd::new(SgdConfig::default(), &[f64::NAN]).is_err());
    }

    #[test]
    fn wrong_dimension_and_divergence_are_errors() {
        let data = worked_data();
        let loss = LinearModel::squared_loss(&data);
        let mut sgd = Sgd::new(worked_config(), &[0.0, 0.0]).unwrap();
        let e = sgd.epoch(&loss, &mut rng_from_seed(0)).unwrap_err();
        assert!(e.to_string().contains("`theta0`"), "{e}");
        assert!(matches!(
            e,
            Error::DimensionMismatch {
                expected: 3,
                got: 2,
                ..
            }
        ));
        let mut sgd = Sgd::new(worked_config(), &[0.0; 3]).unwrap();
        assert!(sgd.step(&loss, &[2]).is_err());
        assert!(sgd.step(&loss, &[]).is_err());
        // A learning rate far too large diverges: an error, not a NaN.
        let config = SgdConfig {
            learning_rate: LearningRate::Constant(1e3),
            ..worked_config()
        };
        let mut sgd = Sgd::new(config, &[0.2, 0.9, 0.3]).unwrap();
        let r = minimize(
            &mut sgd,
            &loss,
            &Stop::new().max_iterations(1000),
            &mut rng_from_seed(0),
        );
        assert!(matches!(r, Err(Error::Numerical(_))), "{r:?}");
        assert!(sgd.params().iter().all(|t| t.is_finite()));
    }
}
