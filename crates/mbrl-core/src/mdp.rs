//! Markov decision processes: simulators that planning and tabular learning speak to.
//!
//! An MDP is a tuple `(S, A, P, r, gamma)`: from state `s`, action `a` leads to a next
//! state `s' ~ P(. | s, a)` with reward `r(s, a, s')`, and the agent maximises the
//! discounted return `G = sum_t gamma^t r_t`. The traits here are layered:
//!
//! - [`Mdp`]: a simulator that can be stepped from *any* state (what planning needs);
//! - [`DiscreteActions`]: the legal actions of a state are a finite list (tree search);
//! - [`FiniteMdp`]: states and actions are `0..n` (tabular methods such as Dyna-Q);
//! - [`TabularModel`]: the transition distribution itself is known, so that dynamic
//!   programming ([`value_iteration`]) gives exact optimal values to test learners against.
//!
//! ```
//! use mbrl_core::mdp::{Mdp, Step};
//! use rand::Rng;
//!
//! /// A coin: action 0 stops (reward 0), action 1 flips (reward +1 or -1, then stops).
//! struct Coin;
//!
//! impl Mdp for Coin {
//!     type State = bool; // true once the episode is over
//!     type Action = u8;
//!     fn initial_state<R: Rng + ?Sized>(&self, _rng: &mut R) -> bool { false }
//!     fn step<R: Rng + ?Sized>(&self, _s: &bool, a: &u8, rng: &mut R) -> Step<bool> {
//!         let reward = if *a == 1 { if rng.next_u32() % 2 == 0 { 1.0 } else { -1.0 } } else { 0.0 };
//!         Step { next: true, reward, terminal: true }
//!     }
//!     fn is_terminal(&self, s: &bool) -> bool { *s }
//! }
//!
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let s0 = Coin.initial_state(&mut rng);
//! let step = Coin.step(&s0, &1, &mut rng);
//! assert!(step.terminal && step.reward.abs() == 1.0);
//! ```

use rand::Rng;

use crate::error::{Error, Result, check_positive, check_unit_interval};

/// The result of one transition: the next state, the reward received, and whether the
/// next state ends the episode.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Step<S> {
    /// The state reached.
    pub next: S,
    /// The reward of the transition.
    pub reward: f64,
    /// `true` if `next` is terminal (no further reward can be collected).
    pub terminal: bool,
}

/// A simulator of a Markov decision process that can be stepped from any state.
///
/// `step` takes `&self`: stepping never mutates the simulator, so planners can branch
/// from any state they stored. Randomness comes from the caller's generator only.
pub trait Mdp {
    /// A state. Cloned by planners that store states.
    type State: Clone;
    /// An action.
    type Action: Clone;

    /// Draws the initial state of an episode.
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State;

    /// Samples one transition from `state` under `action`.
    fn step<R: Rng + ?Sized>(
        &self,
        state: &Self::State,
        action: &Self::Action,
        rng: &mut R,
    ) -> Step<Self::State>;

    /// The discount factor `gamma` in `[0, 1]`. Default: 1 (undiscounted).
    fn discount(&self) -> f64 {
        1.0
    }

    /// `true` if `state` is terminal. Default: no state is.
    fn is_terminal(&self, _state: &Self::State) -> bool {
        false
    }
}

/// An [`Mdp`] whose legal actions in a state form a finite list.
///
/// ```
/// use mbrl_core::mdp::{DiscreteActions, Mdp, Step};
/// use rand::Rng;
///
/// /// Walk on 0..=3; actions -1 and +1, but no -1 from 0.
/// struct Walk;
/// impl Mdp for Walk {
///     type State = i32;
///     type Action = i32;
///     fn initial_state<R: Rng + ?Sized>(&self, _: &mut R) -> i32 { 0 }
///     fn step<R: Rng + ?Sized>(&self, s: &i32, a: &i32, _: &mut R) -> Step<i32> {
///         let next = s + a;
///         Step { next, reward: if next == 3 { 1.0 } else { 0.0 }, terminal: next == 3 }
///     }
/// }
/// impl DiscreteActions for Walk {
///     fn legal_actions(&self, s: &i32, out: &mut Vec<i32>) {
///         out.clear();
///         if *s > 0 { out.push(-1); }
///         out.push(1);
///     }
/// }
///
/// let mut actions = Vec::new();
/// Walk.legal_actions(&0, &mut actions);
/// assert_eq!(actions, [1]);
/// ```
pub trait DiscreteActions: Mdp {
    /// Clears `out` and fills it with the legal actions of `state` (at least one for a
    /// non-terminal state).
    fn legal_actions(&self, state: &Self::State, out: &mut Vec<Self::Action>);
}

/// An [`Mdp`] with states `0..n_states()` and actions `0..n_actions()`: what tabular
/// methods need. Every action is legal in every state.
///
/// ```
/// use mbrl_core::mdp::{FiniteMdp, Mdp, Step};
/// use rand::Rng;
///
/// /// Two states; action 1 moves to state 1 (terminal, reward 1), action 0 stays.
/// struct Switch;
/// impl Mdp for Switch {
///     type State = usize;
///     type Action = usize;
///     fn initial_state<R: Rng + ?Sized>(&self, _: &mut R) -> usize { 0 }
///     fn step<R: Rng + ?Sized>(&self, s: &usize, a: &usize, _: &mut R) -> Step<usize> {
///         if *a == 1 { Step { next: 1, reward: 1.0, terminal: true } }
///         else { Step { next: *s, reward: 0.0, terminal: false } }
///     }
/// }
/// impl FiniteMdp for Switch {
///     fn n_states(&self) -> usize { 2 }
///     fn n_actions(&self) -> usize { 2 }
/// }
/// assert_eq!(Switch.n_states() * Switch.n_actions(), 4);
/// ```
pub trait FiniteMdp: Mdp<State = usize, Action = usize> {
    /// The number of states; states are `0..n_states()`.
    fn n_states(&self) -> usize;
    /// The number of actions; actions are `0..n_actions()`.
    fn n_actions(&self) -> usize;
}

/// One possible outcome of a transition with its probability.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Branch {
    /// The probability of this outcome.
    pub probability: f64,
    /// The outcome.
    pub step: Step<usize>,
}

/// A [`FiniteMdp`] that can state its transition distribution exactly, for dynamic
/// programming and for tests that compare learners with optimal values.
///
/// ```
/// use mbrl_core::mdp::{Branch, FiniteMdp, Mdp, Step, TabularModel, value_iteration};
/// use rand::Rng;
///
/// /// From state 0, action 0 pays 1 and ends; action 1 pays 0 and ends.
/// struct Choice;
/// impl Mdp for Choice {
///     type State = usize;
///     type Action = usize;
///     fn initial_state<R: Rng + ?Sized>(&self, _: &mut R) -> usize { 0 }
///     fn step<R: Rng + ?Sized>(&self, _: &usize, a: &usize, _: &mut R) -> Step<usize> {
///         Step { next: 1, reward: if *a == 0 { 1.0 } else { 0.0 }, terminal: true }
///     }
///     fn is_terminal(&self, s: &usize) -> bool { *s == 1 }
/// }
/// impl FiniteMdp for Choice {
///     fn n_states(&self) -> usize { 2 }
///     fn n_actions(&self) -> usize { 2 }
/// }
/// impl TabularModel for Choice {
///     fn branches(&self, s: usize, a: usize, out: &mut Vec<Branch>) {
///         out.clear();
///         let mut rng = mbrl_core::seed::rng_from_seed(0); // deterministic: any generator
///         out.push(Branch { probability: 1.0, step: self.step(&s, &a, &mut rng) });
///     }
/// }
/// let values = value_iteration(&Choice, 1.0, 1e-12, 100).unwrap();
/// assert_eq!(values.v[0], 1.0);
/// assert_eq!(values.greedy_action(0), 0);
/// ```
pub trait TabularModel: FiniteMdp {
    /// Clears `out` and fills it with every outcome of `action` from `state`; the
    /// probabilities sum to 1.
    fn branches(&self, state: usize, action: usize, out: &mut Vec<Branch>);
}

/// Optimal state and action values of a [`TabularModel`], from [`value_iteration`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Values {
    /// `V*(s)` for every state (0 for terminal states).
    pub v: Vec<f64>,
    /// `Q*(s, a)`, row-major: `q[s * n_actions + a]`.
    pub q: Vec<f64>,
    /// The number of actions (the row length of `q`).
    pub n_actions: usize,
    /// Sweeps made until the largest change fell below the tolerance.
    pub sweeps: usize,
}

impl Values {
    /// `Q*(s, .)` as a slice.
    pub fn q_row(&self, state: usize) -> &[f64] {
        &self.q[state * self.n_actions..(state + 1) * self.n_actions]
    }

    /// The first action of largest `Q*(s, a)`.
    pub fn greedy_action(&self, state: usize) -> usize {
        let row = self.q_row(state);
        let mut best = 0;
        for (a, &q) in row.iter().enumerate() {
            if q > row[best] {
                best = a;
            }
        }
        best
    }
}

/// Value iteration: repeats the Bellman optimality backup
/// `V(s) <- max_a sum_{s'} P(s' | s, a) [r + gamma (1 - terminal) V(s')]`
/// in place (Gauss-Seidel) until the largest change in a sweep is below `tolerance`.
///
/// Terminal states (per [`Mdp::is_terminal`]) keep the value 0.
///
/// # Errors
/// `gamma` outside `[0, 1]`, `tolerance <= 0`, or no convergence within `max_sweeps`.
pub fn value_iteration<M: TabularModel + ?Sized>(
    mdp: &M,
    gamma: f64,
    tolerance: f64,
    max_sweeps: usize,
) -> Result<Values> {
    check_unit_interval("gamma", gamma)?;
    check_positive("tolerance", tolerance)?;
    let (ns, na) = (mdp.n_states(), mdp.n_actions());
    let mut v = vec![0.0; ns];
    let mut q = vec![0.0; ns * na];
    let mut branches = Vec::new();
    for sweep in 1..=max_sweeps {
        let mut delta: f64 = 0.0;
        for s in 0..ns {
            if mdp.is_terminal(&s) {
                continue;
            }
            let mut best = f64::NEG_INFINITY;
            for a in 0..na {
                mdp.branches(s, a, &mut branches);
                let value: f64 = branches
                    .iter()
                    .map(|b| {
                        let future = if b.step.terminal { 0.0 } else { v[b.step.next] };
                        b.probability * (b.step.reward + gamma * future)
                    })
                    .sum();
                q[s * na + a] = value;
                best = best.max(value);
            }
            delta = delta.max((best - v[s]).abs());
            v[s] = best;
        }
        if delta < tolerance {
            return Ok(Values {
                v,
                q,
                n_actions: na,
                sweeps: sweep,
            });
        }
    }
    Err(Error::numerical(format!(
        "value iteration did not converge to tolerance {tolerance} within {max_sweeps} sweeps"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A corridor 0 - 1 - 2 - 3 (3 terminal, +1 on entering); actions 0 = left, 1 = right;
    /// with probability `slip` the move goes the other way.
    struct Corridor {
        slip: f64,
    }

    impl Mdp for Corridor {
        type State = usize;
        type Action = usize;
        fn initial_state<R: Rng + ?Sized>(&self, _: &mut R) -> usize {
            0
        }
        fn step<R: Rng + ?Sized>(&self, _: &usize, _: &usize, _: &mut R) -> Step<usize> {
            unreachable!("only the model is used in these tests")
        }
        fn is_terminal(&self, s: &usize) -> bool {
            *s == 3
        }
    }
    impl FiniteMdp for Corridor {
        fn n_states(&self) -> usize {
            4
        }
        fn n_actions(&self) -> usize {
            2
        }
    }
    impl TabularModel for Corridor {
        fn branches(&self, s: usize, a: usize, out: &mut Vec<Branch>) {
            out.clear();
            let go = |dir: bool| {
                let next = if dir { s + 1 } else { s.saturating_sub(1) };
                Step {
                    next,
                    reward: if next == 3 { 1.0 } else { 0.0 },
                    terminal: next == 3,
                }
            };
            out.push(Branch {
                probability: 1.0 - self.slip,
                step: go(a == 1),
            });
            out.push(Branch {
                probability: self.slip,
                step: go(a != 1),
            });
        }
    }

    #[test]
    fn deterministic_corridor_values_are_powers_of_gamma() {
        let values = value_iteration(&Corridor { slip: 0.0 }, 0.9, 1e-12, 1000).unwrap();
        // V(2) = 1, V(1) = 0.9, V(0) = 0.81.
        approx::assert_abs_diff_eq!(values.v[2], 1.0, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(values.v[1], 0.9, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(values.v[0], 0.81, epsilon = 1e-12);
        assert_eq!(values.v[3], 0.0);
        assert!((0..3).all(|s| values.greedy_action(s) == 1));
    }

    #[test]
    fn slippery_corridor_satisfies_bellman_equation() {
        let (slip, gamma) = (0.2, 0.95);
        let values = value_iteration(&Corridor { slip }, gamma, 1e-13, 10_000).unwrap();
        let v = &values.v;
        // V(2) = 0.8 * 1 + 0.2 * gamma * V(1), V(1) = 0.8 gamma V(2) + 0.2 gamma V(0),
        // V(0) = 0.8 gamma V(1) + 0.2 gamma V(0).
        approx::assert_abs_diff_eq!(v[2], 0.8 + 0.2 * gamma * v[1], epsilon = 1e-10);
        approx::assert_abs_diff_eq!(
            v[1],
            0.8 * gamma * v[2] + 0.2 * gamma * v[0],
            epsilon = 1e-10
        );
        approx::assert_abs_diff_eq!(
            v[0],
            0.8 * gamma * v[1] + 0.2 * gamma * v[0],
            epsilon = 1e-10
        );
    }

    #[test]
    fn bad_arguments_are_errors() {
        let m = Corridor { slip: 0.0 };
        assert!(value_iteration(&m, 1.5, 1e-9, 10).is_err());
        assert!(value_iteration(&m, 0.9, 0.0, 10).is_err());
        let err = value_iteration(&m, 0.9, 1e-300, 1).unwrap_err();
        assert!(matches!(err, Error::Numerical(_)));
    }
}
