//! Prioritized sweeping: plan where the values are changing, backwards from where they
//! changed.
//!
//! Uniform planning (Dyna-Q) spends most of its updates on pairs whose values cannot
//! change yet: in a maze, every pair far from the goal until the goal's value has
//! propagated to its neighbours. Prioritized sweeping (Moore & Atkeson 1993; Peng &
//! Williams 1993; Sutton & Barto 2018, section 8.4) keeps a queue of pairs keyed by how
//! much their value would change, and works backwards through the **predecessors** of
//! each state whose value it changed:
//!
//! ```text
//!     real step S --A--> R, S':
//!         Model(S, A) <- R, S';  predecessors(S') += (S, A)
//!         P <- |E_model[R + gamma max_a Q(S', a)] - Q(S, A)|;  if P > theta: queue (S, A) with P
//!     then repeat n times, while the queue is not empty:
//!         (S, A) <- pop the pair of highest priority
//!         Q(S, A) <- Q(S, A) + alpha [E_model[R + gamma max_a Q(S', a)] - Q(S, A)]
//!         for every (S-, A-) the model predicts to lead to S:
//!             P <- |E_model[R- + gamma max_a Q(S, a)] - Q(S-, A-)|;  if P > theta: queue (S-, A-) with P
//! ```
//!
//! A pair already queued keeps the higher of its two priorities
//! ([`PriorityQueue`]). As in the book's algorithm the real transition changes `Q` only
//! through the queue: every value update is a planning update. With a
//! [`DeterministicModel`] the expectation is the one remembered outcome (the book's box);
//! with a [`SampleModel`](crate::SampleModel) it is the expected update over the
//! empirical outcome distribution, as section 8.4 recommends for stochastic worlds.
//!
//! Predecessor lists grow only when the model learns a new link. In a world that
//! changes, a deterministic model's link can be overwritten; stale predecessors are
//! dropped the next time the list is walked.
//!
//! Sources: A. W. Moore and C. G. Atkeson, *Prioritized sweeping: reinforcement learning
//! with less data and less time*, Machine Learning 13, 1993; J. Peng and R. J. Williams,
//! *Efficient learning and planning within the Dyna framework*, Adaptive Behavior 1(4),
//! 1993; Sutton & Barto, *Reinforcement Learning: An Introduction*, 2nd ed., 2018,
//! section 8.4 (Example 8.4).
//!
//! ```
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_dyna::{PrioritizedSweeping, PrioritizedSweepingConfig, TabularAgent, experiment};
//! use mbrl_envs::Chain;
//!
//! let chain = Chain::new();
//! let config = PrioritizedSweepingConfig { gamma: 0.99, ..Default::default() };
//! let mut agent = PrioritizedSweeping::for_mdp(config, &chain).unwrap();
//! let mut rng = rng_from_seed(0);
//! experiment::run_episodes(&mut agent, &chain, 20, 10_000, &mut rng).unwrap();
//! assert_eq!(agent.q().argmax(Chain::S0), Chain::RIGHT);
//! // Updates were spent only where a value changed by more than theta.
//! let counts = agent.counts();
//! assert!(counts.value_updates <= 5 * counts.real_steps);
//! ```

use mbrl_core::error::{Result, check_non_negative};
use mbrl_core::mdp::{FiniteMdp, Step};
use rand::Rng;

use crate::agent::{Counts, Learner, TabularAgent, check_learning, impl_policy};
use crate::model::{DeterministicModel, Model};
use crate::queue::PriorityQueue;
use crate::table::QTable;

/// The parameters of [`PrioritizedSweeping`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PrioritizedSweepingConfig {
    /// The step size `alpha` in `(0, 1]`. Default 0.5 (Example 8.4).
    pub alpha: f64,
    /// The discount `gamma` in `[0, 1]`. Default 0.95.
    pub gamma: f64,
    /// The exploration rate `epsilon` in `[0, 1]`. Default 0.1.
    pub epsilon: f64,
    /// Updates `n` (queue pops) per real step at most. Default 5.
    pub planning_steps: usize,
    /// The threshold `theta >= 0`: a pair is queued only if its priority exceeds it.
    /// Default `1e-4` (Example 8.4).
    pub theta: f64,
}

impl Default for PrioritizedSweepingConfig {
    fn default() -> Self {
        PrioritizedSweepingConfig {
            alpha: 0.5,
            gamma: 0.95,
            epsilon: 0.1,
            planning_steps: 5,
            theta: 1e-4,
        }
    }
}

impl PrioritizedSweepingConfig {
    /// `Ok(())` if every parameter is in its domain; the error names the first that is
    /// not.
    ///
    /// ```
    /// use mbrl_dyna::PrioritizedSweepingConfig;
    /// let bad = PrioritizedSweepingConfig { theta: -1.0, ..Default::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("`theta` = -1"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        check_learning(self.alpha, self.gamma, self.epsilon)?;
        check_non_negative("theta", self.theta)
    }
}

/// A prioritized-sweeping agent; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PrioritizedSweeping<M = DeterministicModel> {
    config: PrioritizedSweepingConfig,
    learner: Learner,
    model: M,
    queue: PriorityQueue,
    /// For every state, the pairs the model predicts can lead to it.
    predecessors: Vec<Vec<u32>>,
    /// Priority evaluations made on predecessors (the work beside the updates).
    priority_evaluations: u64,
}

impl PrioritizedSweeping {
    /// A prioritized-sweeping agent with a [`DeterministicModel`] and an all-zero table.
    ///
    /// # Errors
    /// A parameter out of its domain (named in the message), or sizes a table cannot
    /// have.
    pub fn new(
        config: PrioritizedSweepingConfig,
        n_states: usize,
        n_actions: usize,
    ) -> Result<Self> {
        PrioritizedSweeping::with_model(config, DeterministicModel::new(n_states, n_actions)?)
    }

    /// [`PrioritizedSweeping::new`] sized for `mdp`.
    ///
    /// # Errors
    /// As [`PrioritizedSweeping::new`].
    pub fn for_mdp<E: FiniteMdp + ?Sized>(
        config: PrioritizedSweepingConfig,
        mdp: &E,
    ) -> Result<Self> {
        PrioritizedSweeping::new(config, mdp.n_states(), mdp.n_actions())
    }
}

impl<M: Model> PrioritizedSweeping<M> {
    /// A prioritized-sweeping agent planning with `model` (a
    /// [`SampleModel`](crate::SampleModel) gives expected updates); the table is sized
    /// like the model.
    ///
    /// # Errors
    /// A parameter out of its domain (named in the message).
    pub fn with_model(config: PrioritizedSweepingConfig, model: M) -> Result<Self> {
        config.validate()?;
        let (ns, na) = (model.n_states(), model.n_actions());
        let learner = Learner::new(ns, na, config.alpha, config.gamma, config.epsilon)?;
        Ok(PrioritizedSweeping {
            config,
            learner,
            model,
            queue: PriorityQueue::new(ns * na),
            predecessors: vec![Vec::new(); ns],
            priority_evaluations: 0,
        })
    }

    /// The parameters.
    pub fn config(&self) -> &PrioritizedSweepingConfig {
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

    /// The queue of pairs waiting for an update.
    pub fn queue(&self) -> &PriorityQueue {
        &self.queue
    }

    /// The pairs recorded as leading to `state` (stale ones are dropped lazily).
    ///
    /// # Panics
    /// `state >= n_states`.
    pub fn predecessors(&self, state: usize) -> &[u32] {
        &self.predecessors[state]
    }

    /// How many predecessor priorities were computed: the work prioritized sweeping does
    /// besides its value updates.
    pub fn priority_evaluations(&self) -> u64 {
        self.priority_evaluations
    }

    /// `|E_model[target] - Q(pair)|`.
    #[inline]
    fn priority_of(&self, pair: usize) -> f64 {
        let target = self
            .model
            .expected_target(pair, &self.learner.q, self.learner.gamma);
        (target - self.learner.q.values()[pair]).abs()
    }
}

impl<M: Model> TabularAgent for PrioritizedSweeping<M> {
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
        if self.model.observe(state, action, step) && !step.terminal {
            let preds = &mut self.predecessors[step.next];
            if !preds.contains(&(pair as u32)) {
                preds.push(pair as u32);
            }
        }
        self.learner.counts.real_steps += 1;
        let p = self.priority_of(pair);
        if p > self.config.theta {
            self.queue.push(pair, p);
        }
        self.plan(self.config.planning_steps, rng);
        Ok(())
    }

    fn plan<R: Rng + ?Sized>(&mut self, updates: usize, _rng: &mut R) -> usize {
        let theta = self.config.theta;
        let n_actions = self.learner.q.n_actions();
        let mut made = 0;
        while made < updates {
            let Some((pair, _)) = self.queue.pop() else {
                break;
            };
            let target = self
                .model
                .expected_target(pair, &self.learner.q, self.learner.gamma);
            self.learner.update(pair, target);
            made += 1;
            let state = pair / n_actions;
            let mut i = 0;
            while i < self.predecessors[state].len() {
                let pred = self.predecessors[state][i] as usize;
                if !self.model.leads_to(pred, state) {
                    // The world changed and the model with it: the link is gone.
                    self.predecessors[state].swap_remove(i);
                    continue;
                }
                let p = self.priority_of(pred);
                self.priority_evaluations += 1;
                if p > theta {
                    self.queue.push(pred, p);
                }
                i += 1;
            }
        }
        let made64 = made as u64;
        self.learner.counts.planning_updates += made64;
        self.learner.counts.value_updates += made64;
        made
    }
}

impl_policy!(PrioritizedSweeping);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SampleModel;

    fn corridor_step(s: usize, n: usize) -> Step<usize> {
        Step {
            next: s + 1,
            reward: if s + 1 == n { 1.0 } else { 0.0 },
            terminal: s + 1 == n,
        }
    }

    #[test]
    fn one_real_step_at_the_goal_sweeps_the_whole_corridor_back() {
        // A corridor 0 -> 1 -> ... -> 10 (terminal, +1), one action. Walk it once with
        // no planning: only the last pair has a priority. Then sweeping with alpha = 1
        // gives V = gamma^(9 - s) exactly, in one update per state, back to front.
        let n = 10;
        let config = PrioritizedSweepingConfig {
            alpha: 1.0,
            gamma: 0.9,
            epsilon: 0.0,
            planning_steps: 0,
            theta: 1e-9,
        };
        let mut agent = PrioritizedSweeping::new(config, n + 1, 1).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(0);
        for s in 0..n {
            agent.learn(s, 0, &corridor_step(s, n), &mut rng).unwrap();
        }
        assert_eq!(agent.queue().len(), 1);
        assert_eq!(agent.counts().value_updates, 0);
        assert_eq!(agent.plan(1000, &mut rng), n);
        for s in 0..n {
            let expect = 0.9f64.powi((n - 1 - s) as i32);
            assert!((agent.q().get(s, 0) - expect).abs() < 1e-12, "{s}");
        }
        assert!(agent.queue().is_empty());
        assert_eq!(agent.predecessors(5), &[4]);
    }

    #[test]
    fn stale_predecessors_are_dropped_when_the_model_changes() {
        let config = PrioritizedSweepingConfig {
            planning_steps: 0,
            ..Default::default()
        };
        let mut agent = PrioritizedSweeping::new(config, 4, 1).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(0);
        let go = |next: usize, reward: f64| Step {
            next,
            reward,
            terminal: false,
        };
        agent.learn(0, 0, &go(1, 0.0), &mut rng).unwrap();
        agent.learn(0, 0, &go(2, 0.0), &mut rng).unwrap(); // the world changed
        agent.learn(1, 0, &go(3, 1.0), &mut rng).unwrap();
        assert_eq!(agent.predecessors(1), &[0]);
        agent.plan(10, &mut rng); // updates (1, 0), walks predecessors(1)
        assert!(agent.predecessors(1).is_empty());
        assert_eq!(agent.predecessors(2), &[0]);
    }

    #[test]
    fn expected_updates_with_a_sample_model() {
        // Pair (0, 0): to 1 (terminal, +1) three times, to 2 (terminal, 0) once. One
        // sweep with alpha = 1 gives exactly the empirical expectation 0.75.
        let config = PrioritizedSweepingConfig {
            alpha: 1.0,
            planning_steps: 0,
            ..Default::default()
        };
        let model = SampleModel::new(3, 1).unwrap();
        let mut agent = PrioritizedSweeping::with_model(config, model).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(0);
        for (next, r) in [(1, 1.0), (2, 0.0), (1, 1.0), (1, 1.0)] {
            let s = Step {
                next,
                reward: r,
                terminal: true,
            };
            agent.learn(0, 0, &s, &mut rng).unwrap();
        }
        assert_eq!(agent.plan(10, &mut rng), 1);
        assert!((agent.q().get(0, 0) - 0.75).abs() < 1e-15);
    }
}
