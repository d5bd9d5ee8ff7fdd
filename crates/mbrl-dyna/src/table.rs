//! Tabular action values and the epsilon-greedy choice made on them.
//!
//! A [`QTable`] holds `Q(s, a)` for `s < n_states`, `a < n_actions`, row-major
//! (`q[s * n_actions + a]`, one cache-friendly row per state). Every Dyna agent of this
//! crate learns one with the one-step Q-learning update
//!
//! ```text
//!     Q(s, a) <- Q(s, a) + alpha [ r + gamma max_a' Q(s', a') - Q(s, a) ]      (no future at a terminal s')
//! ```
//!
//! and acts **epsilon-greedily** on it: with probability `epsilon` a uniformly random
//! action, otherwise an action of largest value, **ties broken uniformly at random**. The
//! random tie-break matters: with it an all-zero table (every agent's start) is a uniform
//! random walk, as in Sutton & Barto's experiments; with "first maximum" it would walk
//! into the first wall and stay there.
//!
//! ```
//! use mbrl_dyna::QTable;
//!
//! let mut q = QTable::new(2, 3).unwrap();
//! q.set(0, 2, 1.5);
//! assert_eq!(q.max(0), 1.5);
//! assert_eq!(q.argmax(0), 2);
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! // epsilon = 0: always the greedy action.
//! assert_eq!(q.epsilon_greedy(0, 0.0, &mut rng), 2);
//! // In state 1 every action ties: the choice is uniform over all three.
//! let mut seen = [0usize; 3];
//! for _ in 0..3000 {
//!     seen[q.greedy_action(1, &mut rng)] += 1;
//! }
//! assert!(seen.iter().all(|&k| (900..1100).contains(&k)), "{seen:?}");
//! ```

use mbrl_core::error::{Error, Result, check_at_least};
use rand::{Rng, RngExt};

/// Action values `Q(s, a)`, row-major; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct QTable {
    n_states: usize,
    n_actions: usize,
    values: Vec<f64>,
}

impl QTable {
    /// An all-zero table.
    ///
    /// # Errors
    /// `n_states` or `n_actions` of 0, or more than `u32::MAX` state-action pairs (the
    /// models index pairs with `u32`).
    pub fn new(n_states: usize, n_actions: usize) -> Result<Self> {
        Self::filled(n_states, n_actions, 0.0)
    }

    /// A table with every entry `value` (optimistic initial values, for instance).
    ///
    /// # Errors
    /// As [`QTable::new`], and a non-finite `value`.
    pub fn filled(n_states: usize, n_actions: usize, value: f64) -> Result<Self> {
        check_pairs(n_states, n_actions)?;
        mbrl_core::error::check_finite("value", value)?;
        Ok(QTable {
            n_states,
            n_actions,
            values: vec![value; n_states * n_actions],
        })
    }

    /// The number of states.
    #[inline]
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// The number of actions.
    #[inline]
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// All values, row-major: `values()[s * n_actions + a] = Q(s, a)`.
    #[inline]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// All values, mutable.
    #[inline]
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// The index `s * n_actions + a` of a state-action pair.
    #[inline]
    pub fn pair(&self, state: usize, action: usize) -> usize {
        debug_assert!(state < self.n_states && action < self.n_actions);
        state * self.n_actions + action
    }

    /// `Q(s, a)`.
    ///
    /// # Panics
    /// `state >= n_states` or `action >= n_actions` (as slice indexing does).
    #[inline]
    pub fn get(&self, state: usize, action: usize) -> f64 {
        assert!(
            action < self.n_actions,
            "action {action} >= {}",
            self.n_actions
        );
        self.values[state * self.n_actions + action]
    }

    /// Sets `Q(s, a)`.
    ///
    /// # Panics
    /// As [`QTable::get`].
    #[inline]
    pub fn set(&mut self, state: usize, action: usize, value: f64) {
        assert!(
            action < self.n_actions,
            "action {action} >= {}",
            self.n_actions
        );
        self.values[state * self.n_actions + action] = value;
    }

    /// `Q(s, .)`.
    ///
    /// # Panics
    /// `state >= n_states`.
    #[inline]
    pub fn row(&self, state: usize) -> &[f64] {
        &self.values[state * self.n_actions..(state + 1) * self.n_actions]
    }

    /// `max_a Q(s, a)`.
    ///
    /// # Panics
    /// `state >= n_states`.
    #[inline]
    pub fn max(&self, state: usize) -> f64 {
        let row = self.row(state);
        let mut best = row[0];
        for &v in &row[1..] {
            if v > best {
                best = v;
            }
        }
        best
    }

    /// The first action of largest value (deterministic ties: the lowest action). What a
    /// greedy *evaluation* uses, so that a path check draws nothing.
    ///
    /// # Panics
    /// `state >= n_states`.
    #[inline]
    pub fn argmax(&self, state: usize) -> usize {
        let row = self.row(state);
        let mut best = 0;
        for (a, &v) in row.iter().enumerate().skip(1) {
            if v > row[best] {
                best = a;
            }
        }
        best
    }

    /// An action of largest value, ties broken uniformly at random (one draw, and only
    /// when there is a tie).
    ///
    /// # Panics
    /// `state >= n_states`.
    #[inline]
    pub fn greedy_action<R: Rng + ?Sized>(&self, state: usize, rng: &mut R) -> usize {
        let row = self.row(state);
        let (mut best, mut best_a, mut ties) = (row[0], 0usize, 1u32);
        for (a, &v) in row.iter().enumerate().skip(1) {
            if v > best {
                (best, best_a, ties) = (v, a, 1);
            } else if v == best {
                ties += 1;
            }
        }
        if ties == 1 {
            return best_a;
        }
        let mut k = rng.random_range(0..ties);
        for (a, &v) in row.iter().enumerate() {
            if v == best {
                if k == 0 {
                    return a;
                }
                k -= 1;
            }
        }
        best_a
    }

    /// Epsilon-greedy: with probability `epsilon` a uniformly random action (all actions,
    /// the greedy one included), otherwise [`QTable::greedy_action`]. No draw decides
    /// exploration when `epsilon` is 0.
    ///
    /// `epsilon` is assumed to lie in `[0, 1]` (the agents validate it once).
    ///
    /// # Panics
    /// `state >= n_states`.
    #[inline]
    pub fn epsilon_greedy<R: Rng + ?Sized>(
        &self,
        state: usize,
        epsilon: f64,
        rng: &mut R,
    ) -> usize {
        if epsilon > 0.0 && rng.random::<f64>() < epsilon {
            rng.random_range(0..self.n_actions as u32) as usize
        } else {
            self.greedy_action(state, rng)
        }
    }

    /// `Err` naming `state` unless it is `< n_states`.
    pub fn check_state(&self, state: usize) -> Result<()> {
        if state < self.n_states {
            Ok(())
        } else {
            Err(Error::invalid(
                "state",
                state,
                format!("must be < n_states = {}", self.n_states),
            ))
        }
    }

    /// `Err` naming `action` unless it is `< n_actions`.
    pub fn check_action(&self, action: usize) -> Result<()> {
        if action < self.n_actions {
            Ok(())
        } else {
            Err(Error::invalid(
                "action",
                action,
                format!("must be < n_actions = {}", self.n_actions),
            ))
        }
    }

    /// The greedy policy as one action per state ([`QTable::argmax`]).
    pub fn greedy_policy(&self) -> Vec<usize> {
        (0..self.n_states).map(|s| self.argmax(s)).collect()
    }

    /// `max_{s,a} |Q(s, a) - other(s, a)|` over the given states (all actions), e.g. to
    /// compare with `Q*` from [`mbrl_core::mdp::value_iteration`].
    ///
    /// # Panics
    /// `other.len() != n_states * n_actions`.
    pub fn max_abs_diff(&self, other: &[f64], states: impl IntoIterator<Item = usize>) -> f64 {
        assert_eq!(other.len(), self.values.len(), "other has the wrong length");
        let mut worst: f64 = 0.0;
        for s in states {
            let r = s * self.n_actions..(s + 1) * self.n_actions;
            for (x, y) in self.values[r.clone()].iter().zip(&other[r]) {
                worst = worst.max((x - y).abs());
            }
        }
        worst
    }
}

/// `Ok(())` if a table of `n_states x n_actions` can be built.
pub(crate) fn check_pairs(n_states: usize, n_actions: usize) -> Result<()> {
    check_at_least("n_states", n_states, 1)?;
    check_at_least("n_actions", n_actions, 1)?;
    match n_states.checked_mul(n_actions) {
        Some(p) if p <= u32::MAX as usize => Ok(()),
        _ => Err(Error::invalid(
            "n_states",
            n_states,
            format!(
                "n_states * n_actions (n_actions = {n_actions}) must be at most {}",
                u32::MAX
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn greedy_ties_are_uniform_and_unique_maximum_draws_nothing() {
        let mut q = QTable::new(1, 4).unwrap();
        q.set(0, 1, 0.5);
        q.set(0, 3, 0.5);
        let mut rng = mbrl_core::seed::rng_from_seed(1);
        let mut counts = [0usize; 4];
        for _ in 0..4000 {
            counts[q.greedy_action(0, &mut rng)] += 1;
        }
        assert_eq!((counts[0], counts[2]), (0, 0));
        // Binomial(4000, 1/2): sd 32; 6 sd either way.
        assert!((1800..2200).contains(&counts[1]), "{counts:?}");
        q.set(0, 2, 0.7);
        let mut a = mbrl_core::seed::rng_from_seed(2);
        let b = a.clone();
        assert_eq!(q.greedy_action(0, &mut a), 2);
        assert_eq!(a, b, "a unique maximum must not draw");
    }

    #[test]
    fn epsilon_one_is_uniform_over_all_actions() {
        let mut q = QTable::new(1, 3).unwrap();
        q.set(0, 0, 10.0);
        let mut rng = mbrl_core::seed::rng_from_seed(3);
        let mut counts = [0usize; 3];
        for _ in 0..3000 {
            counts[q.epsilon_greedy(0, 1.0, &mut rng)] += 1;
        }
        assert!(
            counts.iter().all(|&k| (880..1120).contains(&k)),
            "{counts:?}"
        );
    }

    #[test]
    fn sizes_are_checked() {
        let e = QTable::new(0, 4).unwrap_err();
        assert!(e.to_string().contains("`n_states` = 0"), "{e}");
        let e = QTable::new(3, 0).unwrap_err();
        assert!(e.to_string().contains("`n_actions` = 0"), "{e}");
        assert!(QTable::new(1 << 31, 4).is_err());
        let e = QTable::filled(2, 2, f64::NAN).unwrap_err();
        assert!(e.to_string().contains("`value`"), "{e}");
        let q = QTable::new(2, 2).unwrap();
        assert!(
            q.check_state(2)
                .unwrap_err()
                .to_string()
                .contains("`state` = 2")
        );
        assert!(
            q.check_action(5)
                .unwrap_err()
                .to_string()
                .contains("`action` = 5")
        );
    }
}
