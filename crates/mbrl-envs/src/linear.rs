//! A one-dimensional linear system with Gaussian noise: the data source of the SGD example.
//!
//! ```text
//!     s_{t+1} = s_t + 0.5 a_t + e_t,        e_t ~ N(0, sigma^2),   a_t in {-1, +1},
//!     r_t     = -s_{t+1}^2                   (keep the state near 0),
//! ```
//!
//! with `sigma = 0.1` by default. The system is linear in its unknown coefficients
//! `theta = (1, 0.5)` ([`LinearSystem1D::STATE_COEF`], [`LinearSystem1D::ACTION_COEF`]),
//! so a learner fitting `s' = w0 + w1 s + w2 a` (the worked example's transition model,
//! with an intercept `w0` whose true value is 0) by least squares or stochastic gradient
//! descent on transitions collected under random actions should recover `(0, 1, 0.5)`,
//! with an irreducible mean squared error of `sigma^2`.
//!
//! It is the "learn the model from random interaction" step of model-based RL in its
//! smallest form (Sutton & Barto, *Reinforcement Learning: An Introduction*, 2nd ed.,
//! 2018, ch. 8; Deisenroth & Rasmussen, *PILCO*, ICML 2011, for learned dynamics).
//!
//! ```
//! use mbrl_envs::LinearSystem1D;
//! use mbrl_core::seed::rng_from_seed;
//!
//! let env = LinearSystem1D::new();
//! let mut rng = rng_from_seed(0);
//! let transitions = env.collect_random_transitions(100, 0.0, &mut rng);
//! assert_eq!(transitions.len(), 100);
//! // One trajectory: each transition starts where the previous one ended.
//! assert_eq!(transitions[1].state, transitions[0].next_state);
//! let data = LinearSystem1D::dataset(&transitions).unwrap();
//! assert_eq!((data.len(), data.input_dim(), data.output_dim()), (100, 2, 1));
//! ```

use mbrl_core::data::Dataset;
use mbrl_core::error::{Result, check_non_negative};
use mbrl_core::mdp::{DiscreteActions, Mdp, Step};
use mbrl_core::replay::Transition;
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// `s' = s + 0.5 a + e`, `e ~ N(0, sigma^2)`; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearSystem1D {
    noise_std: f64,
}

impl Default for LinearSystem1D {
    fn default() -> Self {
        LinearSystem1D::new()
    }
}

impl LinearSystem1D {
    /// The coefficient of the state, `1`.
    pub const STATE_COEF: f64 = 1.0;
    /// The coefficient of the action, `0.5`.
    pub const ACTION_COEF: f64 = 0.5;
    /// The default noise standard deviation, `0.1`.
    pub const DEFAULT_NOISE_STD: f64 = 0.1;
    /// The two actions, `[-1, +1]`.
    pub const ACTIONS: [f64; 2] = [-1.0, 1.0];

    /// The system with the default noise, `sigma = 0.1`.
    pub fn new() -> Self {
        LinearSystem1D {
            noise_std: Self::DEFAULT_NOISE_STD,
        }
    }

    /// The system with noise standard deviation `noise_std` (0 makes it deterministic).
    ///
    /// # Errors
    /// `noise_std` negative or not finite.
    ///
    /// ```
    /// use mbrl_envs::LinearSystem1D;
    /// assert_eq!(LinearSystem1D::with_noise_std(0.0).unwrap().noise_std(), 0.0);
    /// assert!(LinearSystem1D::with_noise_std(-0.1).is_err());
    /// ```
    pub fn with_noise_std(noise_std: f64) -> Result<Self> {
        check_non_negative("noise_std", noise_std)?;
        Ok(LinearSystem1D { noise_std })
    }

    /// The noise standard deviation `sigma`.
    pub fn noise_std(&self) -> f64 {
        self.noise_std
    }

    /// The noise-free next state `s + 0.5 a`.
    #[inline]
    pub fn mean_next(&self, state: f64, action: f64) -> f64 {
        Self::STATE_COEF * state + Self::ACTION_COEF * action
    }

    /// Samples `s' = s + 0.5 a + e`. Draws one standard normal unless `sigma = 0`.
    #[inline]
    pub fn sample_next<R: Rng + ?Sized>(&self, state: f64, action: f64, rng: &mut R) -> f64 {
        let mean = self.mean_next(state, action);
        if self.noise_std == 0.0 {
            mean
        } else {
            let z: f64 = rng.sample(StandardNormal);
            mean + self.noise_std * z
        }
    }

    /// One trajectory of `n` transitions from `s0` under actions drawn uniformly from
    /// `{-1, +1}`: transition `t + 1` starts where transition `t` ended.
    pub fn collect_random_transitions<R: Rng + ?Sized>(
        &self,
        n: usize,
        s0: f64,
        rng: &mut R,
    ) -> Vec<Transition<f64, f64>> {
        let mut out = Vec::with_capacity(n);
        let mut s = s0;
        for _ in 0..n {
            let a = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let step = self.step(&s, &a, rng);
            out.push(Transition {
                state: s,
                action: a,
                reward: step.reward,
                next_state: step.next,
                terminal: false,
            });
            s = step.next;
        }
        out
    }

    /// The regression data of the transitions: input `(s, a)`, target `s'`.
    ///
    /// # Errors
    /// A non-finite state or action.
    pub fn dataset(transitions: &[Transition<f64, f64>]) -> Result<Dataset> {
        let mut inputs = Vec::with_capacity(2 * transitions.len());
        let mut targets = Vec::with_capacity(transitions.len());
        for t in transitions {
            inputs.push(t.state);
            inputs.push(t.action);
            targets.push(t.next_state);
        }
        Dataset::new(inputs, targets, 2, 1)
    }

    /// [`collect_random_transitions`](Self::collect_random_transitions) followed by
    /// [`dataset`](Self::dataset).
    ///
    /// # Errors
    /// A non-finite `s0`.
    pub fn random_dataset<R: Rng + ?Sized>(
        &self,
        n: usize,
        s0: f64,
        rng: &mut R,
    ) -> Result<Dataset> {
        mbrl_core::error::check_finite("s0", s0)?;
        Self::dataset(&self.collect_random_transitions(n, s0, rng))
    }
}

impl Mdp for LinearSystem1D {
    type State = f64;
    type Action = f64;

    /// Episodes start at `s = 0`.
    fn initial_state<R: Rng + ?Sized>(&self, _rng: &mut R) -> f64 {
        0.0
    }

    /// `s' = s + 0.5 a + e` with reward `-s'^2`; never terminal. Any real action is
    /// accepted; the legal ones are `-1` and `+1`.
    fn step<R: Rng + ?Sized>(&self, state: &f64, action: &f64, rng: &mut R) -> Step<f64> {
        let next = self.sample_next(*state, *action, rng);
        Step {
            next,
            reward: -next * next,
            terminal: false,
        }
    }
}

impl DiscreteActions for LinearSystem1D {
    fn legal_actions(&self, _state: &f64, out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(&Self::ACTIONS);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbrl_core::seed::rng_from_seed;

    #[test]
    fn noise_free_step_is_the_linear_map() {
        let env = LinearSystem1D::with_noise_std(0.0).unwrap();
        let mut rng = rng_from_seed(0);
        let step = env.step(&1.0, &-1.0, &mut rng);
        assert_eq!(step.next, 0.5);
        assert_eq!(step.reward, -0.25);
        let mut a = Vec::new();
        env.legal_actions(&0.0, &mut a);
        assert_eq!(a, [-1.0, 1.0]);
    }

    #[test]
    fn bad_noise_is_an_error_naming_it() {
        let e = LinearSystem1D::with_noise_std(f64::NAN).unwrap_err();
        assert!(e.to_string().contains("`noise_std` = NaN"), "{e}");
        let mut rng = rng_from_seed(0);
        let e = LinearSystem1D::new()
            .random_dataset(3, f64::INFINITY, &mut rng)
            .unwrap_err();
        assert!(e.to_string().contains("`s0`"), "{e}");
    }

    #[test]
    fn dataset_rows_are_state_action_next() {
        let env = LinearSystem1D::new();
        let mut rng = rng_from_seed(3);
        let ts = env.collect_random_transitions(10, 2.0, &mut rng);
        assert_eq!(ts[0].state, 2.0);
        assert!(ts.iter().all(|t| t.action == 1.0 || t.action == -1.0));
        let d = LinearSystem1D::dataset(&ts).unwrap();
        for (i, t) in ts.iter().enumerate() {
            assert_eq!(d.input(i), &[t.state, t.action]);
            assert_eq!(d.target(i), &[t.next_state]);
        }
    }
}
