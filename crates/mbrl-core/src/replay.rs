//! Transitions and a replay buffer of bounded size.
//!
//! A [`Transition`] is one step of experience `(s, a, r, s', terminal)`. A
//! [`ReplayBuffer`] keeps the last `capacity` of them in a ring (the oldest is overwritten
//! first) and draws uniform mini-batches of indices. [`dynamics_dataset`] turns
//! continuous transitions into the training data of a dynamics model: inputs `(s, a)`,
//! targets `s'` or the change `s' - s`.
//!
//! ```
//! use mbrl_core::replay::{ReplayBuffer, Transition};
//!
//! let mut buffer = ReplayBuffer::new(2).unwrap();
//! for i in 0..3 {
//!     buffer.push(Transition { state: i, action: 0, reward: i as f64, next_state: i + 1,
//!                              terminal: false });
//! }
//! assert_eq!(buffer.len(), 2); // the first transition was overwritten
//! assert_eq!(buffer.iter().map(|t| t.state).collect::<Vec<_>>(), [1, 2]);
//! ```

use rand::{Rng, RngExt};

use crate::data::Dataset;
use crate::error::{Error, Result, check_at_least, check_dim};

/// One step of experience.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Transition<S, A> {
    /// The state acted in.
    pub state: S,
    /// The action taken.
    pub action: A,
    /// The reward received.
    pub reward: f64,
    /// The state reached.
    pub next_state: S,
    /// `true` if `next_state` ended the episode.
    pub terminal: bool,
}

/// A ring buffer of the last `capacity` items.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReplayBuffer<T> {
    items: Vec<T>,
    capacity: usize,
    next: usize,
}

impl<T> ReplayBuffer<T> {
    /// An empty buffer that keeps at most `capacity` items.
    ///
    /// # Errors
    /// `capacity == 0`.
    pub fn new(capacity: usize) -> Result<Self> {
        check_at_least("capacity", capacity, 1)?;
        Ok(ReplayBuffer {
            items: Vec::new(),
            capacity,
            next: 0,
        })
    }

    /// Adds an item, overwriting the oldest when full.
    pub fn push(&mut self, item: T) {
        if self.items.len() < self.capacity {
            self.items.push(item);
        } else {
            self.items[self.next] = item;
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// The number of items held.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// `true` if empty.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The `i`-th item from the oldest (`0`) to the newest (`len() - 1`).
    pub fn get(&self, i: usize) -> Option<&T> {
        if i >= self.items.len() {
            return None;
        }
        let start = if self.items.len() < self.capacity {
            0
        } else {
            self.next
        };
        self.items.get((start + i) % self.items.len())
    }

    /// The items from the oldest to the newest.
    pub fn iter(&self) -> impl Iterator<Item = &T> + '_ {
        (0..self.items.len()).filter_map(move |i| self.get(i))
    }

    /// Fills `out` with `k` indices drawn uniformly with replacement (for [`get`](Self::get)).
    ///
    /// # Errors
    /// An empty buffer.
    pub fn sample_indices<R: Rng + ?Sized>(
        &self,
        k: usize,
        rng: &mut R,
        out: &mut Vec<usize>,
    ) -> Result<()> {
        if self.items.is_empty() {
            return Err(Error::Empty {
                name: "replay buffer",
            });
        }
        out.clear();
        out.extend((0..k).map(|_| rng.random_range(0..self.items.len())));
        Ok(())
    }

    /// Removes every item.
    pub fn clear(&mut self) {
        self.items.clear();
        self.next = 0;
    }
}

/// What a dynamics model learns to predict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum DynamicsTarget {
    /// The next state `s'`.
    NextState,
    /// The change `s' - s` (usually easier to learn).
    #[default]
    Delta,
}

/// A dataset with inputs `(s, a)` and targets `s'` or `s' - s`, from transitions of
/// continuous states and actions.
///
/// # Errors
/// No transitions, inconsistent dimensions, or a non-finite value.
///
/// ```
/// use mbrl_core::replay::{DynamicsTarget, Transition, dynamics_dataset};
/// let t = Transition { state: vec![1.0], action: vec![0.5], reward: 0.0,
///                      next_state: vec![1.25], terminal: false };
/// let d = dynamics_dataset(&[t], DynamicsTarget::Delta).unwrap();
/// assert_eq!(d.input(0), &[1.0, 0.5]);
/// assert_eq!(d.target(0), &[0.25]);
/// ```
pub fn dynamics_dataset<S, A>(
    transitions: &[Transition<S, A>],
    target: DynamicsTarget,
) -> Result<Dataset>
where
    S: AsRef<[f64]>,
    A: AsRef<[f64]>,
{
    let first = transitions.first().ok_or(Error::Empty {
        name: "transitions",
    })?;
    let (n, m) = (first.state.as_ref().len(), first.action.as_ref().len());
    let mut inputs = Vec::with_capacity(transitions.len() * (n + m));
    let mut targets = Vec::with_capacity(transitions.len() * n);
    for t in transitions {
        let (s, a, s1) = (t.state.as_ref(), t.action.as_ref(), t.next_state.as_ref());
        check_dim("state", n, s.len())?;
        check_dim("action", m, a.len())?;
        check_dim("next_state", n, s1.len())?;
        inputs.extend_from_slice(s);
        inputs.extend_from_slice(a);
        match target {
            DynamicsTarget::NextState => targets.extend_from_slice(s1),
            DynamicsTarget::Delta => targets.extend(s1.iter().zip(s).map(|(x1, x)| x1 - x)),
        }
    }
    Dataset::new(inputs, targets, n + m, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_order_after_wraparound() {
        let mut b = ReplayBuffer::new(3).unwrap();
        for i in 0..7 {
            b.push(i);
        }
        assert_eq!(b.iter().copied().collect::<Vec<_>>(), [4, 5, 6]);
        assert_eq!(b.get(0), Some(&4));
        assert_eq!(b.get(3), None);
        assert!(ReplayBuffer::<u8>::new(0).is_err());
        let mut rng = crate::seed::rng_from_seed(0);
        let mut idx = Vec::new();
        b.sample_indices(100, &mut rng, &mut idx).unwrap();
        assert!(idx.iter().all(|&i| i < 3));
        b.clear();
        assert!(b.sample_indices(1, &mut rng, &mut idx).is_err());
    }

    #[test]
    fn dataset_from_transitions_checks_dimensions() {
        let t = |s: Vec<f64>| Transition {
            state: s.clone(),
            action: vec![0.0],
            reward: 0.0,
            next_state: s,
            terminal: false,
        };
        assert!(
            dynamics_dataset(&[t(vec![1.0]), t(vec![1.0, 2.0])], DynamicsTarget::Delta).is_err()
        );
        let empty: [Transition<Vec<f64>, Vec<f64>>; 0] = [];
        assert!(dynamics_dataset(&empty, DynamicsTarget::Delta).is_err());
        let d = dynamics_dataset(&[t(vec![2.0])], DynamicsTarget::NextState).unwrap();
        assert_eq!(d.target(0), &[2.0]);
    }
}
