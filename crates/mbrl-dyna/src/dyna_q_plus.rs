//! Dyna-Q+: Dyna-Q with an exploration bonus in planning, for worlds that change.
//!
//! A model learned in a world that later changes is wrong where the agent has not looked
//! for a while. Dyna-Q+ (Sutton & Barto 2018, section 8.3) keeps, for every pair, the
//! number of real steps `tau(s, a)` since it was last tried, and plans as if the reward
//! were
//!
//! ```text
//!     r + kappa sqrt(tau(s, a)),
//! ```
//!
//! so that values flow towards pairs untried for long and the agent goes back to test
//! them. Planning draws a previously visited state uniformly and **any** action
//! uniformly: an action never tried from a visited state is allowed, and its model is
//! "back to the same state with reward 0" (the footnote to section 8.3), with `tau` the
//! number of real steps so far. A real step is the Q-learning update of Dyna-Q (no bonus
//! in the direct update, none in action selection).
//!
//! ```text
//!     planning update:  S~ <- uniform visited state, A~ <- uniform action,
//!                       (R~, S~') <- Model(S~, A~)   or (0, S~) if A~ was never tried from S~,
//!                       Q(S~, A~) <- Q(S~, A~) + alpha [R~ + kappa sqrt(tau) + gamma max_a Q(S~', a) - Q(S~, A~)]
//! ```
//!
//! With `kappa = 0` and `untried_actions = false` this is Dyna-Q again (drawing a seen
//! pair as a visited state and then one of its tried actions differs only in the
//! weighting of states).
//!
//! Sources: R. S. Sutton, *Integrated architectures for learning, planning, and reacting
//! based on approximating dynamic programming*, ICML 1990; Sutton & Barto,
//! *Reinforcement Learning: An Introduction*, 2nd ed., 2018, section 8.3 (Examples 8.2
//! and 8.3, the blocking and shortcut mazes, Figures 8.4 and 8.5).
//!
//! ```
//! use mbrl_core::mdp::Step;
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_dyna::{DynaQPlus, DynaQPlusConfig, TabularAgent};
//!
//! // One state visited once; the untried action 1 gets the bonus kappa sqrt(tau).
//! let config = DynaQPlusConfig { alpha: 1.0, gamma: 0.0, kappa: 0.01, ..Default::default() };
//! let mut agent = DynaQPlus::new(config, 2, 2).unwrap();
//! let mut rng = rng_from_seed(0);
//! for _ in 0..4 {
//!     agent.learn(0, 0, &Step { next: 1, reward: 0.0, terminal: true }, &mut rng).unwrap();
//! }
//! assert_eq!(agent.bonus(0, 0), 0.0); // just tried
//! assert_eq!(agent.bonus(0, 1), 0.01 * 2.0); // never tried in 4 steps: kappa sqrt(4)
//! agent.plan(100, &mut rng);
//! // alpha = 1, gamma = 0: Q = reward + bonus.
//! assert!((agent.q().get(0, 1) - 0.02).abs() < 1e-15);
//! ```

use mbrl_core::error::{Result, check_non_negative};
use mbrl_core::mdp::{FiniteMdp, Step};
use rand::{Rng, RngExt};

use crate::agent::{Counts, Learner, TabularAgent, check_learning, impl_policy};
use crate::model::{DeterministicModel, Model};
use crate::table::QTable;

/// The parameters of [`DynaQPlus`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DynaQPlusConfig {
    /// The step size `alpha` in `(0, 1]`. Default 0.1.
    pub alpha: f64,
    /// The discount `gamma` in `[0, 1]`. Default 0.95.
    pub gamma: f64,
    /// The exploration rate `epsilon` in `[0, 1]`. Default 0.1.
    pub epsilon: f64,
    /// Planning updates `n` per real step. Default 5.
    pub planning_steps: usize,
    /// The bonus weight `kappa >= 0`. Default `1e-3` (the shortcut maze).
    pub kappa: f64,
    /// Plan on actions never tried from visited states (the book's footnote). Default
    /// `true`. With `false`, planning draws previously seen pairs as Dyna-Q does.
    pub untried_actions: bool,
}

impl Default for DynaQPlusConfig {
    fn default() -> Self {
        DynaQPlusConfig {
            alpha: 0.1,
            gamma: 0.95,
            epsilon: 0.1,
            planning_steps: 5,
            kappa: 1e-3,
            untried_actions: true,
        }
    }
}

impl DynaQPlusConfig {
    /// `Ok(())` if every parameter is in its domain; the error names the first that is
    /// not.
    ///
    /// ```
    /// use mbrl_dyna::DynaQPlusConfig;
    /// let bad = DynaQPlusConfig { kappa: -1e-3, ..Default::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("`kappa` = -0.001"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        check_learning(self.alpha, self.gamma, self.epsilon)?;
        check_non_negative("kappa", self.kappa)
    }
}

/// A Dyna-Q+ agent; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DynaQPlus<M = DeterministicModel> {
    config: DynaQPlusConfig,
    learner: Learner,
    model: M,
    /// The real step (counted from 1) at which each pair was last tried; 0 if never.
    last_tried: Vec<u64>,
}

impl DynaQPlus {
    /// A Dyna-Q+ agent with a [`DeterministicModel`] and an all-zero table.
    ///
    /// # Errors
    /// A parameter out of its domain (named in the message), or sizes a table cannot
    /// have.
    pub fn new(config: DynaQPlusConfig, n_states: usize, n_actions: usize) -> Result<Self> {
        DynaQPlus::with_model(config, DeterministicModel::new(n_states, n_actions)?)
    }

    /// [`DynaQPlus::new`] sized for `mdp`.
    ///
    /// # Errors
    /// As [`DynaQPlus::new`].
    pub fn for_mdp<E: FiniteMdp + ?Sized>(config: DynaQPlusConfig, mdp: &E) -> Result<Self> {
        DynaQPlus::new(config, mdp.n_states(), mdp.n_actions())
    }
}

impl<M: Model> DynaQPlus<M> {
    /// A Dyna-Q+ agent planning with `model`; the table is sized like the model.
    ///
    /// # Errors
    /// A parameter out of its domain (named in the message).
    pub fn with_model(config: DynaQPlusConfig, model: M) -> Result<Self> {
        config.validate()?;
        let learner = Learner::new(
            model.n_states(),
            model.n_actions(),
            config.alpha,
            config.gamma,
            config.epsilon,
        )?;
        let pairs = model.n_states() * model.n_actions();
        Ok(DynaQPlus {
            config,
            learner,
            model,
            last_tried: vec![0; pairs],
        })
    }

    /// The parameters.
    pub fn config(&self) -> &DynaQPlusConfig {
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

    /// `tau(s, a)`: real steps since the pair was last tried (all real steps so far if
    /// never).
    ///
    /// # Panics
    /// A state or action out of range.
    pub fn untried_for(&self, state: usize, action: usize) -> u64 {
        self.learner.counts.real_steps - self.last_tried[self.learner.q.pair(state, action)]
    }

    /// The planning bonus `kappa sqrt(tau(s, a))` of a pair.
    ///
    /// # Panics
    /// A state or action out of range.
    pub fn bonus(&self, state: usize, action: usize) -> f64 {
        self.config.kappa * (self.untried_for(state, action) as f64).sqrt()
    }
}

impl<M: Model> TabularAgent for DynaQPlus<M> {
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
        self.last_tried[pair] = self.learner.counts.real_steps;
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
        let n_actions = self.learner.q.n_actions();
        let now = self.learner.counts.real_steps;
        let kappa = self.config.kappa;
        for _ in 0..updates {
            let (pair, step) = if self.config.untried_actions {
                let Some(s) = self.model.sample_seen_state(rng) else {
                    return 0;
                };
                let a = rng.random_range(0..n_actions as u32) as usize;
                let pair = s * n_actions + a;
                if self.model.is_known(pair) {
                    (pair, self.model.sample(pair, rng))
                } else {
                    (
                        pair,
                        Step {
                            next: s,
                            reward: 0.0,
                            terminal: false,
                        },
                    )
                }
            } else {
                let Some(pair) = self.model.sample_seen_pair(rng) else {
                    return 0;
                };
                (pair, self.model.sample(pair, rng))
            };
            let tau = (now - self.last_tried[pair]) as f64;
            let target = self.learner.target(&step) + kappa * tau.sqrt();
            self.learner.update(pair, target);
        }
        let made = updates as u64;
        self.learner.counts.planning_updates += made;
        self.learner.counts.value_updates += made;
        updates
    }
}

impl_policy!(DynaQPlus);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_untried_actions_unseen_pairs_stay_zero_and_kappa_zero_is_dyna_q_like() {
        let config = DynaQPlusConfig {
            alpha: 0.5,
            gamma: 0.9,
            epsilon: 0.0,
            planning_steps: 0,
            kappa: 0.0,
            untried_actions: false,
        };
        let mut agent = DynaQPlus::new(config, 3, 2).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(1);
        let s = |next, reward, terminal| Step {
            next,
            reward,
            terminal,
        };
        agent.learn(0, 1, &s(1, 0.0, false), &mut rng).unwrap();
        agent.learn(1, 1, &s(2, 1.0, true), &mut rng).unwrap();
        agent.plan(2000, &mut rng);
        assert!((agent.q().get(1, 1) - 1.0).abs() < 1e-12);
        assert!((agent.q().get(0, 1) - 0.9).abs() < 1e-12);
        assert_eq!((agent.q().get(0, 0), agent.q().get(1, 0)), (0.0, 0.0));
    }

    #[test]
    fn untried_actions_lead_back_with_the_bonus_only() {
        // gamma = 0.5, alpha = 1: the untried (0, 0) is a self-loop with reward
        // kappa sqrt(tau); its fixed point under repeated planning is
        // Q = b + 0.5 max(Q(0, 0), Q(0, 1)), and Q(0, 1) = 1 + b' (terminal, tried).
        let config = DynaQPlusConfig {
            alpha: 1.0,
            gamma: 0.5,
            epsilon: 0.0,
            planning_steps: 0,
            kappa: 0.1,
            untried_actions: true,
        };
        let mut agent = DynaQPlus::new(config, 2, 2).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(2);
        let step = Step {
            next: 1,
            reward: 1.0,
            terminal: true,
        };
        for _ in 0..9 {
            agent.learn(0, 1, &step, &mut rng).unwrap();
        }
        assert_eq!(agent.untried_for(0, 0), 9);
        assert_eq!(agent.untried_for(0, 1), 0);
        agent.plan(500, &mut rng);
        let q01 = agent.q().get(0, 1);
        assert!((q01 - 1.0).abs() < 1e-12, "{q01}");
        // Q(0, 0): bonus 0.1 sqrt(9) = 0.3 back to state 0, so
        // Q00 = 0.3 + 0.5 max(Q00, Q01) = 0.3 + 0.5 * 1 = 0.8.
        assert!((agent.q().get(0, 0) - 0.8).abs() < 1e-12);
        // The untried pair is not in the model.
        assert!(!agent.model().is_known(0));
    }
}
