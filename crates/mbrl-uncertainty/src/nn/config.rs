//! The settings of a probabilistic network: architecture, initialisation, training.

use mbrl_core::Result;
use mbrl_core::descent::{LearningRate, StepRule};
use mbrl_core::error::{Error, check_at_least, check_finite, check_non_negative};

use super::activation::Activation;
use super::pnn::Pnn;

/// One hidden layer: its width, its non-linearity, and the weight decay `lambda` of the
/// weight matrix that feeds it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Layer {
    /// Number of units, at least 1.
    pub units: usize,
    /// The activation.
    pub activation: Activation,
    /// `lambda >= 0` in the penalty `lambda / 2 ||W||^2` of the weights into this layer.
    pub weight_decay: f64,
}

impl Layer {
    /// A layer of `units` with `activation` and weight decay `5e-5` (PETS's value for the
    /// inner layers).
    pub fn new(units: usize, activation: Activation) -> Self {
        Layer {
            units,
            activation,
            weight_decay: 5e-5,
        }
    }

    /// A SiLU (swish) layer, the PETS choice.
    pub fn silu(units: usize) -> Self {
        Layer::new(units, Activation::Silu)
    }

    /// A ReLU layer.
    pub fn relu(units: usize) -> Self {
        Layer::new(units, Activation::Relu)
    }

    /// A tanh layer.
    pub fn tanh(units: usize) -> Self {
        Layer::new(units, Activation::Tanh)
    }

    /// The same layer with weight decay `lambda`.
    pub fn with_weight_decay(self, lambda: f64) -> Self {
        Layer {
            weight_decay: lambda,
            ..self
        }
    }
}

/// How the initial weights are drawn (biases start at 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Init {
    /// He (Kaiming) for the weights into ReLU layers, Xavier for the others. The default.
    #[default]
    Auto,
    /// Xavier / Glorot: `W ~ N(0, 2 / (fan_in + fan_out))` (Glorot & Bengio 2010).
    Xavier,
    /// He: `W ~ N(0, 2 / fan_in)` (He et al. 2015).
    He,
}

/// Settings of a [`Pnn`]; [`Default`] gives the documented defaults, and
/// [`PnnConfig::build`] checks them once.
///
/// The defaults follow PETS (Chua et al. 2018) scaled to the width this workspace
/// benchmarks: two hidden layers of 200 SiLU units, Adam with learning rate `1e-3`,
/// batches of 256, weight decay `2.5e-5` on the input layer, `5e-5` on the hidden one and
/// `1e-4` on the output layer, log-variance bounds starting at `[-10, 0.5]` (in
/// standardised target units) pulled together with `c = 0.01`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PnnConfig {
    /// The hidden layers, input side first. May be empty (a linear model with a Gaussian
    /// head). Default: `[silu(200) with decay 2.5e-5, silu(200) with decay 5e-5]`.
    pub hidden: Vec<Layer>,
    /// Weight decay of the output layer's weights. Default: `1e-4`.
    pub output_weight_decay: f64,
    /// How weights are initialised. Default: [`Init::Auto`].
    pub init: Init,
    /// The update rule. Default: [`StepRule::adam()`] (`beta1 = 0.9`, `beta2 = 0.999`,
    /// `eps = 1e-8`).
    pub step_rule: StepRule,
    /// The learning-rate schedule, indexed by update count. Default:
    /// `LearningRate::Constant(1e-3)`.
    pub learning_rate: LearningRate,
    /// Samples per mini-batch (the last batch of an epoch may be smaller; a training set
    /// smaller than this is one batch). Default: 256.
    pub batch_size: usize,
    /// Passes over the training data at most. Default: 200.
    pub max_epochs: usize,
    /// Early stopping: stop after this many epochs without a new best validation loss,
    /// and keep the best weights. Default: 20.
    pub patience: usize,
    /// Fraction of the data held out for early stopping, in `[0, 1)`; `floor(fraction n)`
    /// rows (and always at least one row left for training). With no held-out rows the
    /// network trains for `max_epochs` and keeps its last weights. Default: 0.1.
    pub validation_fraction: f64,
    /// Initial upper log-variance bound (standardised units). Default: 0.5.
    pub max_logvar: f64,
    /// Initial lower log-variance bound (standardised units). Default: -10.
    pub min_logvar: f64,
    /// `c`, the weight of `sum max - sum min` in the loss. Default: 0.01.
    pub bound_penalty: f64,
    /// Standardise each input column with statistics of the training rows. Default:
    /// `true`.
    pub normalize_inputs: bool,
    /// Standardise each target column (predictions are mapped back). Default: `true`.
    pub normalize_targets: bool,
    /// Refitting a fitted network of the same shape starts from its current weights
    /// (a fresh Adam state, normalisers refitted), as PETS does between episodes, instead
    /// of from new random weights. Default: `false`.
    pub warm_start: bool,
}

impl Default for PnnConfig {
    fn default() -> Self {
        PnnConfig {
            hidden: vec![
                Layer::silu(200).with_weight_decay(2.5e-5),
                Layer::silu(200).with_weight_decay(5e-5),
            ],
            output_weight_decay: 1e-4,
            init: Init::Auto,
            step_rule: StepRule::adam(),
            learning_rate: LearningRate::Constant(1e-3),
            batch_size: 256,
            max_epochs: 200,
            patience: 20,
            validation_fraction: 0.1,
            max_logvar: 0.5,
            min_logvar: -10.0,
            bound_penalty: 0.01,
            normalize_inputs: true,
            normalize_targets: true,
            warm_start: false,
        }
    }
}

impl PnnConfig {
    /// The default settings with the given hidden layers.
    pub fn with_hidden(hidden: Vec<Layer>) -> Self {
        PnnConfig {
            hidden,
            ..PnnConfig::default()
        }
    }

    /// Checks every setting.
    ///
    /// # Errors
    /// A layer of 0 units, a negative or non-finite weight decay, an invalid step rule or
    /// learning rate, a batch size, epoch count or patience of 0, a validation fraction
    /// outside `[0, 1)`, non-finite bounds or `min_logvar >= max_logvar`, a negative
    /// bound penalty.
    pub fn validate(&self) -> Result<()> {
        for (i, layer) in self.hidden.iter().enumerate() {
            if layer.units == 0 {
                return Err(Error::invalid(
                    "hidden.units",
                    0,
                    format!("hidden layer {i} must have at least 1 unit"),
                ));
            }
            if !(layer.weight_decay >= 0.0 && layer.weight_decay.is_finite()) {
                return Err(Error::invalid(
                    "hidden.weight_decay",
                    layer.weight_decay,
                    format!("hidden layer {i}: must be non-negative and finite"),
                ));
            }
        }
        check_non_negative("output_weight_decay", self.output_weight_decay)?;
        self.step_rule.validate()?;
        self.learning_rate.validate()?;
        check_at_least("batch_size", self.batch_size, 1)?;
        check_at_least("max_epochs", self.max_epochs, 1)?;
        check_at_least("patience", self.patience, 1)?;
        if !(0.0..1.0).contains(&self.validation_fraction) {
            return Err(Error::invalid(
                "validation_fraction",
                self.validation_fraction,
                "must lie in [0, 1)",
            ));
        }
        check_finite("max_logvar", self.max_logvar)?;
        check_finite("min_logvar", self.min_logvar)?;
        if self.min_logvar >= self.max_logvar {
            return Err(Error::invalid(
                "min_logvar",
                self.min_logvar,
                format!("must be below max_logvar = {}", self.max_logvar),
            ));
        }
        check_non_negative("bound_penalty", self.bound_penalty)
    }

    /// Checks the settings and makes an unfitted network.
    ///
    /// # Errors
    /// As [`PnnConfig::validate`].
    pub fn build(self) -> Result<Pnn> {
        self.validate()?;
        Ok(Pnn::from_valid_config(self))
    }
}
