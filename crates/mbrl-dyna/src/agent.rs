//! What every Dyna agent of this crate does: act on its table, learn from a real
//! transition, plan with its model, and count what it did.
//!
//! [`TabularAgent`] is the interface the experiment runners of [`crate::experiment`]
//! drive, and the one to implement for a new variant. Each agent also implements
//! [`mbrl_core::policy::Policy`] (epsilon-greedy on its table, without learning), so it
//! can be handed to anything that runs a policy.
//!
//! One real step of a Dyna agent, in Sutton & Barto's words (2018, section 8.2): *acting*
//! (choose `A` epsilon-greedily in `S`), *direct reinforcement learning* (update `Q` from
//! the real `S, A, R, S'`), *model learning* (update `Model(S, A)`), and *planning* (`n`
//! updates from simulated experience). [`TabularAgent::learn`] does the last three.

use mbrl_core::error::{
    Error, Result, check_finite, check_open_unit_interval, check_unit_interval,
};
use mbrl_core::mdp::Step;
use rand::Rng;

use crate::table::QTable;

/// What an agent has done so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Counts {
    /// Real transitions learned from ([`TabularAgent::learn`] calls).
    pub real_steps: u64,
    /// Value updates of every kind: assignments
    /// `Q(s, a) <- Q(s, a) + alpha (target - Q(s, a))`, from real experience or from the
    /// model. The measure of computation of Sutton & Barto's Example 8.4.
    pub value_updates: u64,
    /// The part of `value_updates` made from the model (planning).
    pub planning_updates: u64,
}

/// A tabular Dyna agent; see the [module docs](self).
pub trait TabularAgent {
    /// The action values.
    fn q(&self) -> &QTable;

    /// The exploration rate of [`TabularAgent::choose`].
    fn epsilon(&self) -> f64;

    /// What the agent has done so far.
    fn counts(&self) -> Counts;

    /// The epsilon-greedy action in `state`, ties broken at random.
    ///
    /// # Panics
    /// `state >= n_states` (the runners check every state they pass; [`Policy::act`]
    /// returns an error instead).
    ///
    /// [`Policy::act`]: mbrl_core::policy::Policy::act
    #[inline]
    fn choose<R: Rng + ?Sized>(&self, state: usize, rng: &mut R) -> usize {
        self.q().epsilon_greedy(state, self.epsilon(), rng)
    }

    /// Learns from one real transition `state --action--> step` (direct update, model
    /// update) and then plans (the agent's `planning_steps` updates).
    ///
    /// # Errors
    /// A `state`, `action` or `step.next` out of range, or a non-finite `step.reward`.
    fn learn<R: Rng + ?Sized>(
        &mut self,
        state: usize,
        action: usize,
        step: &Step<usize>,
        rng: &mut R,
    ) -> Result<()>;

    /// Makes up to `updates` planning updates from the model and returns how many were
    /// made (fewer when there is nothing to plan with: an empty model, an empty priority
    /// queue). Allocates nothing.
    fn plan<R: Rng + ?Sized>(&mut self, updates: usize, rng: &mut R) -> usize;
}

/// The part every agent shares: the table, the step sizes and the counters.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct Learner {
    pub(crate) q: QTable,
    pub(crate) alpha: f64,
    pub(crate) gamma: f64,
    pub(crate) epsilon: f64,
    pub(crate) counts: Counts,
}

impl Learner {
    /// Validates the step sizes (the errors name the parameter) and builds a zero table.
    pub(crate) fn new(
        n_states: usize,
        n_actions: usize,
        alpha: f64,
        gamma: f64,
        epsilon: f64,
    ) -> Result<Self> {
        check_learning(alpha, gamma, epsilon)?;
        Ok(Learner {
            q: QTable::new(n_states, n_actions)?,
            alpha,
            gamma,
            epsilon,
            counts: Counts::default(),
        })
    }

    /// `Err` unless the transition fits the table and its reward is finite.
    #[inline]
    pub(crate) fn check(&self, state: usize, action: usize, step: &Step<usize>) -> Result<()> {
        let n = self.q.n_states();
        if state < n && action < self.q.n_actions() && step.next < n && step.reward.is_finite() {
            Ok(())
        } else {
            self.explain(state, action, step)
        }
    }

    /// The error of a transition [`Learner::check`] rejected (kept out of the hot path).
    #[cold]
    #[inline(never)]
    fn explain(&self, state: usize, action: usize, step: &Step<usize>) -> Result<()> {
        self.q.check_state(state)?;
        self.q.check_action(action)?;
        if step.next >= self.q.n_states() {
            return Err(Error::invalid(
                "step.next",
                step.next,
                format!("must be < n_states = {}", self.q.n_states()),
            ));
        }
        check_finite("step.reward", step.reward)
    }

    /// `r + gamma max_a Q(s', a)`, or `r` when `s'` is terminal.
    #[inline]
    pub(crate) fn target(&self, step: &Step<usize>) -> f64 {
        if step.terminal {
            step.reward
        } else {
            step.reward + self.gamma * self.q.max(step.next)
        }
    }

    /// `Q(pair) += alpha (target - Q(pair))`.
    #[inline]
    pub(crate) fn update(&mut self, pair: usize, target: f64) {
        let v = &mut self.q.values_mut()[pair];
        *v += self.alpha * (target - *v);
    }
}

/// Checks the parameters every agent has: `alpha` in `(0, 1]`, `gamma` and `epsilon` in
/// `[0, 1]`.
pub(crate) fn check_learning(alpha: f64, gamma: f64, epsilon: f64) -> Result<()> {
    check_open_unit_interval("alpha", alpha)?;
    check_unit_interval("gamma", gamma)?;
    check_unit_interval("epsilon", epsilon)
}

/// Implements [`mbrl_core::policy::Policy`] for an agent type: epsilon-greedy on its
/// table, `Err` for a state out of range.
macro_rules! impl_policy {
    ($agent:ident) => {
        impl<M: $crate::model::Model> mbrl_core::policy::Policy<usize> for $agent<M> {
            type Action = usize;

            /// The epsilon-greedy action on the agent's table (no learning).
            ///
            /// # Errors
            /// `state >= n_states`.
            fn act<R: rand::Rng + ?Sized>(
                &mut self,
                state: &usize,
                rng: &mut R,
            ) -> mbrl_core::Result<usize> {
                use $crate::agent::TabularAgent;
                self.q().check_state(*state)?;
                Ok(self.choose(*state, rng))
            }
        }
    };
}
pub(crate) use impl_policy;
