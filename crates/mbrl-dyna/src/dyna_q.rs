//! Dyna-Q: Q-learning from real experience plus `n` Q-learning updates from a learned
//! model after every real step.
//!
//! Tabular Dyna-Q (Sutton 1991; Sutton & Barto 2018, section 8.2). In state `S`:
//!
//! ```text
//!     (b) A  <- epsilon-greedy(S, Q)                        ties broken at random
//!     (c) take A; observe R, S'
//!     (d) Q(S, A) <- Q(S, A) + alpha [R + gamma max_a Q(S', a) - Q(S, A)]
//!     (e) Model(S, A) <- R, S'
//!     (f) repeat n times:
//!             S~ <- a previously observed state-action pair, drawn uniformly    (O(1))
//!             R~, S~' <- sample of Model(S~, A~)
//!             Q(S~, A~) <- Q(S~, A~) + alpha [R~ + gamma max_a Q(S~', a) - Q(S~, A~)]
//! ```
//!
//! (no future term when the next state is terminal). With the [`DeterministicModel`]
//! `Model(S, A)` is the last outcome seen; with a [`SampleModel`](crate::SampleModel) the
//! planning sample is drawn from the empirical outcome distribution, which is what a
//! stochastic world needs. `n = 0` is plain one-step Q-learning (Watkins 1989).
//!
//! The planning loop allocates nothing: the seen pairs are a list (one uniform index
//! draw), the model is a flat array, and the update touches one row of `Q`.
//!
//! Sources: R. S. Sutton, *Dyna, an integrated architecture for learning, planning, and
//! reacting*, SIGART Bulletin 2(4), 1991; R. S. Sutton and A. G. Barto, *Reinforcement
//! Learning: An Introduction*, 2nd ed., 2018, section 8.2 (tabular Dyna-Q, Example 8.1).
//!
//! ```
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_dyna::{DynaQ, DynaQConfig, experiment};
//! use mbrl_envs::Chain;
//!
//! let chain = Chain::new();
//! let config = DynaQConfig { alpha: 0.1, gamma: 0.99, epsilon: 0.1, planning_steps: 5 };
//! let mut agent = DynaQ::for_mdp(config, &chain).unwrap();
//! let mut rng = rng_from_seed(0);
//! let curve = experiment::run_episodes(&mut agent, &chain, 10, 10_000, &mut rng).unwrap();
//! assert_eq!(curve.steps_per_episode.len(), 10);
//! // The greedy policy is right, right.
//! assert_eq!(agent.q().argmax(Chain::S0), Chain::RIGHT);
//! assert_eq!(agent.q().argmax(Chain::S1), Chain::RIGHT);
//! // Every real step made 1 direct and 5 planning updates.
//! let counts = agent.counts();
//! assert_eq!(counts.value_updates, 6 * counts.real_steps);
//! ```

use mbrl_core::error::Result;
use mbrl_core::mdp::{FiniteMdp, Step};
use rand::Rng;

use crate::agent::{Counts, Learner, TabularAgent, check_learning, impl_policy};
use crate::model::{DeterministicModel, Model};
use crate::table::QTable;

/// The parameters of [`DynaQ`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DynaQConfig {
    /// The step size `alpha` in `(0, 1]`. Default 0.1 (Example 8.1).
    pub alpha: f64,
    /// The discount `gamma` in `[0, 1]`. Default 0.95 (Example 8.1).
    pub gamma: f64,
    /// The exploration rate `epsilon` in `[0, 1]`. Default 0.1.
    pub epsilon: f64,
    /// Planning updates `n` per real step. Default 5.
    pub planning_steps: usize,
}

impl Default for DynaQConfig {
    fn default() -> Self {
        DynaQConfig {
            alpha: 0.1,
            gamma: 0.95,
            epsilon: 0.1,
            planning_steps: 5,
        }
    }
}

impl DynaQConfig {
    /// `Ok(())` if every parameter is in its domain; the error names the first that is
    /// not.
    ///
    /// ```
    /// use mbrl_dyna::DynaQConfig;
    /// let bad = DynaQConfig { alpha: 0.0, ..DynaQConfig::default() };
    /// assert_eq!(
    ///     bad.validate().unwrap_err().to_string(),
    ///     "invalid parameter `alpha` = 0: must lie in (0, 1]"
    /// );
    /// ```
    pub fn validate(&self) -> Result<()> {
        check_learning(self.alpha, self.gamma, self.epsilon)
    }
}

/// A Dyna-Q agent; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DynaQ<M = DeterministicModel> {
    config: DynaQConfig,
    learner: Learner,
    model: M,
}

impl DynaQ {
    /// A Dyna-Q agent with a [`DeterministicModel`] and an all-zero table.
    ///
    /// # Errors
    /// A parameter out of its domain (named in the message), or sizes a table cannot
    /// have.
    pub fn new(config: DynaQConfig, n_states: usize, n_actions: usize) -> Result<Self> {
        DynaQ::with_model(config, DeterministicModel::new(n_states, n_actions)?)
    }

    /// [`DynaQ::new`] sized for `mdp`.
    ///
    /// # Errors
    /// As [`DynaQ::new`].
    pub fn for_mdp<E: FiniteMdp + ?Sized>(config: DynaQConfig, mdp: &E) -> Result<Self> {
        DynaQ::new(config, mdp.n_states(), mdp.n_actions())
    }
}

impl<M: Model> DynaQ<M> {
    /// A Dyna-Q agent planning with `model` (for instance a
    /// [`SampleModel`](crate::SampleModel) for a stochastic world); the table is sized
    /// like the model.
    ///
    /// # Errors
    /// A parameter out of its domain (named in the message).
    pub fn with_model(config: DynaQConfig, model: M) -> Result<Self> {
        config.validate()?;
        let learner = Learner::new(
            model.n_states(),
            model.n_actions(),
            config.alpha,
            config.gamma,
            config.epsilon,
        )?;
        Ok(DynaQ {
            config,
            learner,
            model,
        })
    }

    /// The parameters.
    pub fn config(&self) -> &DynaQConfig {
        &self.config
    }

    /// The learned model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The action values.
    pub fn q(&self) -> &QTable {
        &self.learner.q
    }

    /// What the agent has done so far.
    pub fn counts(&self) -> Counts {
        self.learner.counts
    }
}

impl<M: Model> TabularAgent for DynaQ<M> {
    #[inline]
    fn q(&self) -> &QTable {
        &self.learner.q
    }

    #[inline]
    fn epsilon(&self) -> f64 {
        self.learner.epsilon
    }

    #[inline]
    fn counts(&self) -> Counts {
        self.learner.counts
    }

    fn learn<R: Rng + ?Sized>(
        &mut self,
        state: usize,
        action: usize,
        step: &Step<usize>,
        rng: &mut R,
    ) -> Result<()> {
        self.learner.check(state, action, step)?;
        let pair = self.learner.q.pair(state, action);
        let target = self.learner.target(step);
        self.learner.update(pair, target);
        self.model.observe(state, action, step);
        self.learner.counts.real_steps += 1;
        self.learner.counts.value_updates += 1;
        if self.config.planning_steps > 0 {
            self.plan(self.config.planning_steps, rng);
        }
        Ok(())
    }

    #[inline]
    fn plan<R: Rng + ?Sized>(&mut self, updates: usize, rng: &mut R) -> usize {
        if self.model.seen_pairs().is_empty() {
            return 0;
        }
        for _ in 0..updates {
            let pair = match self.model.sample_seen_pair(rng) {
                Some(p) => p,
                None => return 0,
            };
            let step = self.model.sample(pair, rng);
            let target = self.learner.target(&step);
            self.learner.update(pair, target);
        }
        let made = updates as u64;
        self.learner.counts.planning_updates += made;
        self.learner.counts.value_updates += made;
        updates
    }
}

impl_policy!(DynaQ);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SampleModel;

    fn step(next: usize, reward: f64, terminal: bool) -> Step<usize> {
        Step {
            next,
            reward,
            terminal,
        }
    }

    #[test]
    fn one_real_step_is_the_q_learning_update() {
        let config = DynaQConfig {
            alpha: 0.5,
            gamma: 0.9,
            epsilon: 0.0,
            planning_steps: 0,
        };
        let mut agent = DynaQ::new(config, 3, 2).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(0);
        agent.learn(1, 1, &step(2, 1.0, true), &mut rng).unwrap();
        assert_eq!(agent.q().get(1, 1), 0.5);
        // 0 --1--> 1: target 0 + 0.9 * 0.5, half of it.
        agent.learn(0, 1, &step(1, 0.0, false), &mut rng).unwrap();
        assert!((agent.q().get(0, 1) - 0.225).abs() < 1e-15);
        assert_eq!(agent.counts().value_updates, 2);
    }

    #[test]
    fn planning_replays_the_model_until_q_solves_it() {
        // After seeing each transition once, planning alone converges to the model's
        // optimal values: Q(1, R) = 1, Q(0, R) = gamma.
        let config = DynaQConfig {
            alpha: 0.5,
            gamma: 0.9,
            epsilon: 0.0,
            planning_steps: 0,
        };
        let mut agent = DynaQ::new(config, 3, 2).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(1);
        agent.learn(0, 1, &step(1, 0.0, false), &mut rng).unwrap();
        agent.learn(1, 1, &step(2, 1.0, true), &mut rng).unwrap();
        assert_eq!(agent.q().get(0, 1), 0.0);
        assert_eq!(agent.plan(2000, &mut rng), 2000);
        assert!((agent.q().get(1, 1) - 1.0).abs() < 1e-12);
        assert!((agent.q().get(0, 1) - 0.9).abs() < 1e-12);
        // Pairs never seen are never planned on.
        assert_eq!((agent.q().get(0, 0), agent.q().get(1, 0)), (0.0, 0.0));
        assert_eq!(agent.counts().planning_updates, 2000);
    }

    #[test]
    fn sample_model_planning_averages_the_outcomes() {
        // One pair with two outcomes, reward 1 (p = 3/4) and 0 (p = 1/4), both terminal:
        // planning drives Q towards 0.75; with alpha = 0.01 it hovers within a few
        // hundredths of it.
        let config = DynaQConfig {
            alpha: 0.01,
            gamma: 0.9,
            epsilon: 0.0,
            planning_steps: 0,
        };
        let mut agent = DynaQ::with_model(config, SampleModel::new(3, 1).unwrap()).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(2);
        for (next, r) in [(1, 1.0), (1, 1.0), (2, 0.0), (1, 1.0)] {
            agent.learn(0, 0, &step(next, r, true), &mut rng).unwrap();
        }
        agent.plan(20_000, &mut rng);
        let q = agent.q().get(0, 0);
        assert!((q - 0.75).abs() < 0.05, "{q}");
    }

    #[test]
    fn bad_transitions_are_errors() {
        let mut agent = DynaQ::new(DynaQConfig::default(), 3, 2).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(0);
        let e = agent
            .learn(3, 0, &step(0, 0.0, false), &mut rng)
            .unwrap_err();
        assert!(e.to_string().contains("`state` = 3"), "{e}");
        let e = agent
            .learn(0, 2, &step(0, 0.0, false), &mut rng)
            .unwrap_err();
        assert!(e.to_string().contains("`action` = 2"), "{e}");
        let e = agent
            .learn(0, 0, &step(7, 0.0, false), &mut rng)
            .unwrap_err();
        assert!(e.to_string().contains("`step.next` = 7"), "{e}");
        let e = agent
            .learn(0, 0, &step(1, f64::NAN, false), &mut rng)
            .unwrap_err();
        assert!(e.to_string().contains("`step.reward` = NaN"), "{e}");
        assert_eq!(agent.counts().real_steps, 0);
    }
}
