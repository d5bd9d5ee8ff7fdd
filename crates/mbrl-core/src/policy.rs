//! Policies: what chooses an action in a state.
//!
//! A [`Policy`] maps a state to an action, possibly drawing from the caller's generator.
//! Planners are policies: a model predictive controller plans and returns the first
//! action, a tree search searches and returns its move, a Dyna agent acts
//! epsilon-greedily on its table. `act` takes `&mut self` because planners keep state
//! between calls (a warm-started plan, a reused tree). [`Policy::reset`] forgets it at the
//! start of an episode.
//!
//! ```
//! use mbrl_core::policy::{Policy, rollout};
//! use mbrl_core::mdp::{Mdp, Step};
//! use mbrl_core::Result;
//! use rand::Rng;
//!
//! /// Always +1.
//! struct Right;
//! impl Policy<i32> for Right {
//!     type Action = i32;
//!     fn act<R: Rng + ?Sized>(&mut self, _state: &i32, _rng: &mut R) -> Result<i32> { Ok(1) }
//! }
//!
//! /// Walk to 3 (+1 there).
//! struct Walk;
//! impl Mdp for Walk {
//!     type State = i32;
//!     type Action = i32;
//!     fn initial_state<R: Rng + ?Sized>(&self, _: &mut R) -> i32 { 0 }
//!     fn step<R: Rng + ?Sized>(&self, s: &i32, a: &i32, _: &mut R) -> Step<i32> {
//!         Step { next: s + a, reward: if s + a == 3 { 1.0 } else { 0.0 }, terminal: s + a == 3 }
//!     }
//! }
//!
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let episode = rollout(&Walk, &mut Right, 100, &mut rng).unwrap();
//! assert_eq!(episode.len(), 3);
//! assert_eq!(episode.iter().map(|t| t.reward).sum::<f64>(), 1.0);
//! ```

use rand::Rng;

use crate::error::Result;
use crate::mdp::Mdp;
use crate::replay::Transition;

/// A rule that chooses an action in a state.
pub trait Policy<S: ?Sized> {
    /// The action chosen.
    type Action;

    /// Chooses an action in `state`.
    ///
    /// # Errors
    /// Method-specific: a terminal state, a state of the wrong dimension, a failed plan.
    fn act<R: Rng + ?Sized>(&mut self, state: &S, rng: &mut R) -> Result<Self::Action>;

    /// Forgets what was kept between calls (a warm start, a search tree). Default: nothing.
    fn reset(&mut self) {}
}

/// Runs `policy` on `mdp` for one episode from an initial state, for at most `max_steps`
/// steps or until a terminal state, and returns the transitions.
///
/// # Errors
/// An error of the policy.
pub fn rollout<M, P, R>(
    mdp: &M,
    policy: &mut P,
    max_steps: usize,
    rng: &mut R,
) -> Result<Vec<Transition<M::State, M::Action>>>
where
    M: Mdp + ?Sized,
    P: Policy<M::State, Action = M::Action> + ?Sized,
    R: Rng + ?Sized,
{
    policy.reset();
    let mut state = mdp.initial_state(rng);
    let mut out = Vec::new();
    for _ in 0..max_steps {
        if mdp.is_terminal(&state) {
            break;
        }
        let action = policy.act(&state, rng)?;
        let step = mdp.step(&state, &action, rng);
        let terminal = step.terminal;
        out.push(Transition {
            state,
            action,
            reward: step.reward,
            next_state: step.next.clone(),
            terminal,
        });
        state = step.next;
        if terminal {
            break;
        }
    }
    Ok(out)
}
