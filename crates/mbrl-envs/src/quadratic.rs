//! A one-step decision with a quadratic reward: the problem of the CEM example.
//!
//! ```text
//!     s_0 = 0,     s_1 = s_0 + a,     r = -(s_1 - c)^2,     terminal after one step,
//! ```
//!
//! with target `c = 2` by default. The best action is `a* = c - s_0 = 2` with reward 0.
//! Seen as an [`Objective`] over the action, the cost is the negative reward,
//! `f(a) = (s_0 + a - c)^2`, with gradient `f'(a) = 2 (s_0 + a - c)`: the smallest
//! problem on which to watch the cross-entropy method (Rubinstein & Kroese, *The
//! Cross-Entropy Method*, 2004) shrink its sampling distribution onto the optimum.
//!
//! ```
//! use mbrl_envs::OneStepQuadratic;
//! use mbrl_core::mdp::Mdp;
//! use mbrl_core::optim::Objective;
//!
//! let env = OneStepQuadratic::new();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let s0 = env.initial_state(&mut rng);
//! let step = env.step(&s0, &1.5, &mut rng);
//! assert_eq!((step.next, step.reward, step.terminal), (1.5, -0.25, true));
//! assert_eq!(env.cost(&[1.5]), 0.25);
//! assert_eq!(env.best_action(), 2.0);
//! ```

use mbrl_core::error::{Result, check_finite};
use mbrl_core::mdp::{Mdp, Step};
use mbrl_core::optim::{Gradient, Objective};
use rand::Rng;

/// `s1 = s0 + a`, reward `-(s1 - c)^2`, one step; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct OneStepQuadratic {
    target: f64,
}

impl Default for OneStepQuadratic {
    fn default() -> Self {
        OneStepQuadratic::new()
    }
}

impl OneStepQuadratic {
    /// The default target, `c = 2`.
    pub const DEFAULT_TARGET: f64 = 2.0;
    /// The initial state `s_0 = 0`.
    pub const INITIAL_STATE: f64 = 0.0;

    /// The problem with target `c = 2`.
    pub fn new() -> Self {
        OneStepQuadratic {
            target: Self::DEFAULT_TARGET,
        }
    }

    /// The problem with target `c`.
    ///
    /// # Errors
    /// A non-finite `target`.
    ///
    /// ```
    /// use mbrl_envs::OneStepQuadratic;
    /// assert_eq!(OneStepQuadratic::with_target(-1.0).unwrap().best_action(), -1.0);
    /// assert!(OneStepQuadratic::with_target(f64::NAN).is_err());
    /// ```
    pub fn with_target(target: f64) -> Result<Self> {
        check_finite("target", target)?;
        Ok(OneStepQuadratic { target })
    }

    /// The target `c`.
    pub fn target(&self) -> f64 {
        self.target
    }

    /// The optimal action from `s_0 = 0`, `a* = c`.
    pub fn best_action(&self) -> f64 {
        self.target - Self::INITIAL_STATE
    }

    /// The reward of `a` from `s_0`: `-(s_0 + a - c)^2`.
    #[inline]
    pub fn reward(&self, action: f64) -> f64 {
        let d = Self::INITIAL_STATE + action - self.target;
        -d * d
    }
}

impl Mdp for OneStepQuadratic {
    type State = f64;
    type Action = f64;

    /// `s_0 = 0`.
    fn initial_state<R: Rng + ?Sized>(&self, _rng: &mut R) -> f64 {
        Self::INITIAL_STATE
    }

    /// `s_1 = s + a`, reward `-(s_1 - c)^2`, always terminal. (A state value alone does
    /// not tell whether the step was taken, so [`Mdp::is_terminal`] keeps its default and
    /// the end of the episode is reported by [`Step::terminal`].)
    fn step<R: Rng + ?Sized>(&self, state: &f64, action: &f64, _rng: &mut R) -> Step<f64> {
        let next = state + action;
        let d = next - self.target;
        Step {
            next,
            reward: -d * d,
            terminal: true,
        }
    }

    /// The episode has one step, so the discount does not matter: 1.
    fn discount(&self) -> f64 {
        1.0
    }
}

impl Objective for OneStepQuadratic {
    fn dim(&self) -> usize {
        1
    }

    /// `(s_0 + a - c)^2`, the negative reward.
    #[inline]
    fn cost(&self, x: &[f64]) -> f64 {
        -self.reward(x[0])
    }
}

impl Gradient for OneStepQuadratic {
    #[inline]
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        let d = Self::INITIAL_STATE + x[0] - self.target;
        grad[0] = 2.0 * d;
        d * d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objective_is_negative_reward_and_gradient_matches_finite_difference() {
        let env = OneStepQuadratic::with_target(0.7).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(0);
        for a in [-3.0, 0.0, 0.7, 2.5] {
            let step = env.step(&0.0, &a, &mut rng);
            assert_eq!(env.cost(&[a]), -step.reward);
            let mut g = [0.0];
            let c = env.gradient(&[a], &mut g);
            assert_eq!(c, env.cost(&[a]));
            let h = 1e-6;
            let fd = (env.cost(&[a + h]) - env.cost(&[a - h])) / (2.0 * h);
            approx::assert_abs_diff_eq!(g[0], fd, epsilon = 1e-6);
        }
        assert_eq!(env.cost(&[env.best_action()]), 0.0);
        let e = OneStepQuadratic::with_target(f64::INFINITY).unwrap_err();
        assert!(e.to_string().contains("`target` = inf"), "{e}");
    }
}
