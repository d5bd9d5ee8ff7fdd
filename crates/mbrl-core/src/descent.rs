//! Gradient step rules: plain steps, momentum, Nesterov momentum and Adam, with learning
//! rate schedules. The update of stochastic gradient descent (`mbrl-optim`) and of neural
//! network training (`mbrl-uncertainty`), written once.
//!
//! Given a gradient `g_t` (of a mini-batch loss, already scaled) and a learning rate
//! `eta_t`, each rule updates the parameters `theta` in place:
//!
//! ```text
//!   plain:     theta <- theta - eta g
//!   momentum:  v <- beta v + g;   theta <- theta - eta v              (heavy ball, Polyak 1964)
//!   Nesterov:  v <- beta v + g;   theta <- theta - eta (g + beta v)   (Sutskever et al. 2013)
//!   Adam:      m <- b1 m + (1 - b1) g;   s <- b2 s + (1 - b2) g^2     (Kingma & Ba 2015)
//!              theta <- theta - eta (m / (1 - b1^t)) / (sqrt(s / (1 - b2^t)) + eps)
//! ```
//!
//! ```
//! use mbrl_core::descent::{LearningRate, StepRule, StepState};
//!
//! // Minimise (theta - 3)^2 with Adam.
//! let rule = StepRule::adam();
//! let mut state = StepState::new(1);
//! let mut theta = [0.0];
//! for t in 0..2000 {
//!     let g = [2.0 * (theta[0] - 3.0)];
//!     state.apply(&rule, &mut theta, &g, LearningRate::Constant(0.05).at(t));
//! }
//! assert!((theta[0] - 3.0).abs() < 1e-3);
//! ```

use crate::error::{Error, Result, check_non_negative, check_open_unit_interval, check_positive};

/// The learning rate `eta_t` as a function of the update count `t = 0, 1, ...`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LearningRate {
    /// `eta_t = eta`.
    Constant(f64),
    /// `eta_t = initial / (1 + decay t)`: the Robbins-Monro decay that makes SGD converge
    /// to a minimiser rather than hover around it.
    InverseTime {
        /// `eta_0 > 0`.
        initial: f64,
        /// `k >= 0`.
        decay: f64,
    },
    /// `eta_t = initial gamma^t`.
    Exponential {
        /// `eta_0 > 0`.
        initial: f64,
        /// `gamma` in `(0, 1]`.
        gamma: f64,
    },
}

impl LearningRate {
    /// `eta_t`.
    #[inline]
    pub fn at(&self, t: u64) -> f64 {
        match *self {
            LearningRate::Constant(eta) => eta,
            LearningRate::InverseTime { initial, decay } => initial / (1.0 + decay * t as f64),
            LearningRate::Exponential { initial, gamma } => initial * gamma.powf(t as f64),
        }
    }

    /// Checks the schedule's parameters.
    ///
    /// # Errors
    /// A learning rate that is not positive and finite, a negative decay, or `gamma`
    /// outside `(0, 1]`.
    pub fn validate(&self) -> Result<()> {
        match *self {
            LearningRate::Constant(eta) => check_positive("learning_rate", eta),
            LearningRate::InverseTime { initial, decay } => {
                check_positive("learning_rate", initial)?;
                check_non_negative("decay", decay)
            }
            LearningRate::Exponential { initial, gamma } => {
                check_positive("learning_rate", initial)?;
                check_open_unit_interval("gamma", gamma)
            }
        }
    }
}

/// The update rule applied to a gradient.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum StepRule {
    /// `theta <- theta - eta g`.
    Plain,
    /// Heavy-ball momentum, `v <- beta v + g`, `theta <- theta - eta v` (or the Nesterov
    /// form `theta <- theta - eta (g + beta v)`).
    Momentum {
        /// `beta` in `[0, 1)`; 0.9 is usual.
        beta: f64,
        /// Use the Nesterov look-ahead form.
        nesterov: bool,
    },
    /// Adam, with bias-corrected moments.
    Adam {
        /// `beta1` in `[0, 1)`; 0.9 is usual.
        beta1: f64,
        /// `beta2` in `[0, 1)`; 0.999 is usual.
        beta2: f64,
        /// `eps > 0`; 1e-8 is usual.
        epsilon: f64,
    },
}

impl StepRule {
    /// Momentum with `beta = 0.9`.
    pub fn momentum() -> Self {
        StepRule::Momentum {
            beta: 0.9,
            nesterov: false,
        }
    }

    /// Adam with the defaults of Kingma & Ba: `beta1 = 0.9`, `beta2 = 0.999`,
    /// `eps = 1e-8`.
    pub fn adam() -> Self {
        StepRule::Adam {
            beta1: 0.9,
            beta2: 0.999,
            epsilon: 1e-8,
        }
    }

    /// Checks the rule's parameters.
    ///
    /// # Errors
    /// A `beta` outside `[0, 1)` or a non-positive `epsilon`.
    pub fn validate(&self) -> Result<()> {
        let below_one = |name: &'static str, v: f64| {
            if (0.0..1.0).contains(&v) {
                Ok(())
            } else {
                Err(Error::invalid(name, v, "must lie in [0, 1)"))
            }
        };
        match *self {
            StepRule::Plain => Ok(()),
            StepRule::Momentum { beta, .. } => below_one("beta", beta),
            StepRule::Adam {
                beta1,
                beta2,
                epsilon,
            } => {
                below_one("beta1", beta1)?;
                below_one("beta2", beta2)?;
                check_positive("epsilon", epsilon)
            }
        }
    }
}

/// The memory of a [`StepRule`]: velocity (first moment), second moment, update count.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StepState {
    first: Vec<f64>,
    second: Vec<f64>,
    steps: u64,
}

impl StepState {
    /// Zero moments for `dim` parameters.
    pub fn new(dim: usize) -> Self {
        StepState {
            first: vec![0.0; dim],
            second: vec![0.0; dim],
            steps: 0,
        }
    }

    /// Updates made so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Forgets the moments and the count.
    pub fn reset(&mut self) {
        self.first.fill(0.0);
        self.second.fill(0.0);
        self.steps = 0;
    }

    /// Applies one update of `rule` with gradient `grad` and learning rate `eta` to
    /// `theta` in place. No allocation. `theta`, `grad` and the state have one length.
    /// (Always inlined, so that a caller may compile it for SIMD lanes inside a function
    /// built for the CPU's features, as network training does.)
    #[inline(always)]
    pub fn apply(&mut self, rule: &StepRule, theta: &mut [f64], grad: &[f64], eta: f64) {
        debug_assert_eq!(theta.len(), grad.len());
        debug_assert_eq!(theta.len(), self.first.len());
        match *rule {
            StepRule::Plain => {
                for (t, g) in theta.iter_mut().zip(grad) {
                    *t -= eta * g;
                }
            }
            StepRule::Momentum { beta, nesterov } => {
                for ((t, &g), v) in theta.iter_mut().zip(grad).zip(self.first.iter_mut()) {
                    *v = beta * *v + g;
                    *t -= if nesterov {
                        eta * (g + beta * *v)
                    } else {
                        eta * *v
                    };
                }
            }
            StepRule::Adam {
                beta1,
                beta2,
                epsilon,
            } => {
                let k = (self.steps + 1).min(i32::MAX as u64) as i32;
                let c1 = 1.0 - beta1.powi(k);
                let c2 = 1.0 - beta2.powi(k);
                for (((t, &g), m), v) in theta
                    .iter_mut()
                    .zip(grad)
                    .zip(self.first.iter_mut())
                    .zip(self.second.iter_mut())
                {
                    *m = beta1 * *m + (1.0 - beta1) * g;
                    *v = beta2 * *v + (1.0 - beta2) * g * g;
                    *t -= eta * (*m / c1) / ((*v / c2).sqrt() + epsilon);
                }
            }
        }
        self.steps += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_adam_step_has_the_size_of_the_learning_rate() {
        // After bias correction the first Adam step is eta * g / (|g| + eps) = eta sign(g).
        let mut s = StepState::new(2);
        let mut theta = [1.0, 1.0];
        s.apply(&StepRule::adam(), &mut theta, &[4.0, -0.01], 0.1);
        approx::assert_abs_diff_eq!(theta[0], 0.9, epsilon = 1e-9);
        approx::assert_abs_diff_eq!(theta[1], 1.1, epsilon = 1e-6);
        assert_eq!(s.steps(), 1);
    }

    #[test]
    fn momentum_accumulates_a_constant_gradient() {
        // With g = 1 each step, v_t = 1 + beta + ... + beta^(t-1).
        let rule = StepRule::Momentum {
            beta: 0.5,
            nesterov: false,
        };
        let mut s = StepState::new(1);
        let mut theta = [0.0];
        for _ in 0..3 {
            s.apply(&rule, &mut theta, &[1.0], 1.0);
        }
        // v = 1, 1.5, 1.75: theta = -(1 + 1.5 + 1.75).
        approx::assert_abs_diff_eq!(theta[0], -4.25, epsilon = 1e-12);
        let nesterov = StepRule::Momentum {
            beta: 0.5,
            nesterov: true,
        };
        let mut s = StepState::new(1);
        let mut theta = [0.0];
        s.apply(&nesterov, &mut theta, &[1.0], 1.0);
        approx::assert_abs_diff_eq!(theta[0], -1.5, epsilon = 1e-12);
    }

    #[test]
    fn schedules_and_validation() {
        assert_eq!(LearningRate::Constant(0.1).at(100), 0.1);
        let inv = LearningRate::InverseTime {
            initial: 1.0,
            decay: 1.0,
        };
        assert_eq!(inv.at(3), 0.25);
        let exp = LearningRate::Exponential {
            initial: 1.0,
            gamma: 0.5,
        };
        assert_eq!(exp.at(2), 0.25);
        let e = LearningRate::Constant(0.0).validate().unwrap_err();
        assert!(e.to_string().contains("`learning_rate` = 0"));
        assert!(
            StepRule::Momentum {
                beta: 1.0,
                nesterov: false
            }
            .validate()
            .is_err()
        );
        let bad = StepRule::Adam {
            beta1: 0.9,
            beta2: 0.999,
            epsilon: 0.0,
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("`epsilon`")
        );
    }
}
