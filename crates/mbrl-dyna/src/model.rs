//! Learned models of the environment: what Dyna plans with.
//!
//! A model remembers, for every state-action pair tried so far, what the world did, and
//! answers the questions planning asks:
//!
//! - *sample*: an outcome `(r, s', terminal) ~ P_hat(. | s, a)`, for the sample updates of
//!   Dyna-Q;
//! - *expectation*: the expected one-step target
//!   `sum_{s'} P_hat(s' | s, a) [ r_hat(s, a, s') + gamma max_a' Q(s', a') ]`, for the
//!   expected updates of prioritized sweeping;
//! - *which pairs were seen* (a list, so that a uniform draw is `O(1)`), which states were
//!   visited, and whether a pair can lead to a given state (for predecessor lists).
//!
//! Two models are provided:
//!
//! - [`DeterministicModel`]: `Model(s, a) = (r, s')`, the **last** outcome observed, as in
//!   Sutton & Barto's tabular Dyna-Q (2018, section 8.2). Right for deterministic worlds,
//!   including worlds that change (the blocking and shortcut mazes): a new observation
//!   overwrites the old one.
//! - [`SampleModel`]: the empirical distribution of outcomes,
//!   `P_hat(s' | s, a) = N(s, a, s') / N(s, a)`, with the mean reward of each outcome,
//!   `r_hat(s, a, s')`. Right for stochastic worlds (the slippery chain); sampling walks
//!   the few distinct outcomes of a pair.
//!
//! Both store their tables in flat arrays sized once, when the model is built; a real
//! step may append to the list of seen pairs (and, for [`SampleModel`], to the arena of
//! outcomes), a planning query allocates nothing.
//!
//! ```
//! use mbrl_core::mdp::Step;
//! use mbrl_dyna::{DeterministicModel, Model, QTable};
//!
//! let mut model = DeterministicModel::new(3, 2).unwrap();
//! let step = Step { next: 1, reward: 0.0, terminal: false };
//! assert!(model.observe(0, 1, &step)); // a new link 0 --1--> 1
//! assert!(!model.observe(0, 1, &step)); // nothing new
//! assert_eq!(model.seen_pairs(), &[1]); // pair index 0 * 2 + 1
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! assert_eq!(model.sample(1, &mut rng), step);
//!
//! let mut q = QTable::new(3, 2).unwrap();
//! q.set(1, 0, 2.0);
//! assert_eq!(model.expected_target(1, &q, 0.5), 1.0); // 0 + 0.5 * max Q(1, .)
//! ```

use mbrl_core::error::Result;
use mbrl_core::mdp::{Branch, Step};
use rand::{Rng, RngExt};

use crate::table::{QTable, check_pairs};

/// "No entry" in the `u32` index arrays.
pub(crate) const NONE: u32 = u32::MAX;

/// A learned model of a finite MDP; see the [module docs](self).
///
/// Pairs are indexed `pair = state * n_actions + action`, as in [`QTable`]. Methods that
/// take a `pair` expect one the model has seen ([`Model::is_known`]); the agents of this
/// crate only ask about those. The indices given to [`Model::observe`] are checked by
/// the agents before the call.
pub trait Model {
    /// The number of states.
    fn n_states(&self) -> usize;

    /// The number of actions.
    fn n_actions(&self) -> usize;

    /// Records one real transition from `state` under `action`. Returns `true` if the
    /// model did not predict `step.next` from this pair before (a new link, which a
    /// predecessor list must learn).
    ///
    /// # Panics
    /// `state >= n_states` or `action >= n_actions`.
    fn observe(&mut self, state: usize, action: usize, step: &Step<usize>) -> bool;

    /// `true` once the pair has been observed.
    fn is_known(&self, pair: usize) -> bool;

    /// The pairs observed so far, in the order they were first observed.
    fn seen_pairs(&self) -> &[u32];

    /// The states from which an action has been observed, in the order of the first.
    fn seen_states(&self) -> &[u32];

    /// One outcome of a known pair, drawn from the model (a deterministic model returns
    /// its one outcome and draws nothing).
    fn sample<R: Rng + ?Sized>(&self, pair: usize, rng: &mut R) -> Step<usize>;

    /// The expected one-step target of a known pair,
    /// `sum P_hat(s' | s, a) [r_hat + gamma (1 - terminal) max_a' Q(s', a')]`.
    fn expected_target(&self, pair: usize, q: &QTable, gamma: f64) -> f64;

    /// `true` if the model predicts that the pair can lead to `state`.
    fn leads_to(&self, pair: usize, state: usize) -> bool;

    /// Clears `out` and fills it with the model's outcomes of a pair and their
    /// probabilities (empty for a pair never observed).
    fn branches(&self, pair: usize, out: &mut Vec<Branch>);

    /// A pair drawn uniformly from the pairs seen so far (`O(1)`), or `None` before the
    /// first observation.
    #[inline]
    fn sample_seen_pair<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<usize> {
        let seen = self.seen_pairs();
        if seen.is_empty() {
            None
        } else {
            Some(seen[rng.random_range(0..seen.len() as u32) as usize] as usize)
        }
    }

    /// A state drawn uniformly from the states visited so far (`O(1)`), or `None` before
    /// the first observation.
    #[inline]
    fn sample_seen_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<usize> {
        let seen = self.seen_states();
        if seen.is_empty() {
            None
        } else {
            Some(seen[rng.random_range(0..seen.len() as u32) as usize] as usize)
        }
    }
}

/// The bookkeeping every model shares: sizes and the lists of seen pairs and states.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Seen {
    n_states: usize,
    n_actions: usize,
    pairs: Vec<u32>,
    states: Vec<u32>,
    state_seen: Vec<bool>,
}

impl Seen {
    fn new(n_states: usize, n_actions: usize) -> Result<Self> {
        check_pairs(n_states, n_actions)?;
        Ok(Seen {
            n_states,
            n_actions,
            pairs: Vec::new(),
            states: Vec::new(),
            state_seen: vec![false; n_states],
        })
    }

    #[inline]
    fn first_visit(&mut self, state: usize, pair: usize) {
        self.pairs.push(pair as u32);
        if !self.state_seen[state] {
            self.state_seen[state] = true;
            self.states.push(state as u32);
        }
    }
}

/// One remembered outcome of a [`DeterministicModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Entry {
    reward: f64,
    /// `NONE` until the pair is observed.
    next: u32,
    terminal: bool,
}

/// `Model(s, a) = (r, s', terminal)`: the last outcome observed; see the
/// [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DeterministicModel {
    seen: Seen,
    entries: Vec<Entry>,
}

impl DeterministicModel {
    /// An empty model of `n_states x n_actions` pairs.
    ///
    /// # Errors
    /// `n_states` or `n_actions` of 0, or more than `u32::MAX` pairs.
    pub fn new(n_states: usize, n_actions: usize) -> Result<Self> {
        let seen = Seen::new(n_states, n_actions)?;
        Ok(DeterministicModel {
            entries: vec![
                Entry {
                    reward: 0.0,
                    next: NONE,
                    terminal: false,
                };
                n_states * n_actions
            ],
            seen,
        })
    }
}

impl Model for DeterministicModel {
    #[inline]
    fn n_states(&self) -> usize {
        self.seen.n_states
    }

    #[inline]
    fn n_actions(&self) -> usize {
        self.seen.n_actions
    }

    #[inline]
    fn observe(&mut self, state: usize, action: usize, step: &Step<usize>) -> bool {
        assert!(action < self.seen.n_actions && step.next < self.seen.n_states);
        let pair = state * self.seen.n_actions + action;
        let e = &mut self.entries[pair];
        let new_link = e.next != step.next as u32;
        if e.next == NONE {
            self.seen.first_visit(state, pair);
        }
        *e = Entry {
            reward: step.reward,
            next: step.next as u32,
            terminal: step.terminal,
        };
        new_link
    }

    #[inline]
    fn is_known(&self, pair: usize) -> bool {
        self.entries[pair].next != NONE
    }

    #[inline]
    fn seen_pairs(&self) -> &[u32] {
        &self.seen.pairs
    }

    #[inline]
    fn seen_states(&self) -> &[u32] {
        &self.seen.states
    }

    #[inline]
    fn sample<R: Rng + ?Sized>(&self, pair: usize, _rng: &mut R) -> Step<usize> {
        let e = self.entries[pair];
        Step {
            next: e.next as usize,
            reward: e.reward,
            terminal: e.terminal,
        }
    }

    #[inline]
    fn expected_target(&self, pair: usize, q: &QTable, gamma: f64) -> f64 {
        let e = self.entries[pair];
        if e.terminal {
            e.reward
        } else {
            e.reward + gamma * q.max(e.next as usize)
        }
    }

    #[inline]
    fn leads_to(&self, pair: usize, state: usize) -> bool {
        self.entries[pair].next == state as u32
    }

    fn branches(&self, pair: usize, out: &mut Vec<Branch>) {
        out.clear();
        let e = self.entries[pair];
        if e.next != NONE {
            out.push(Branch {
                probability: 1.0,
                step: Step {
                    next: e.next as usize,
                    reward: e.reward,
                    terminal: e.terminal,
                },
            });
        }
    }
}

/// One distinct outcome `(s', terminal)` of a pair in a [`SampleModel`], a node of a
/// singly linked list per pair inside one arena.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Node {
    /// The mean of the rewards observed with this outcome.
    reward: f64,
    /// How many times this outcome was observed.
    count: u64,
    next: u32,
    terminal: bool,
    /// The next node of the same pair, or `NONE`.
    link: u32,
}

/// The empirical distribution of outcomes, `P_hat(s' | s, a) = N(s, a, s') / N(s, a)`,
/// with the mean reward of each outcome; see the [module docs](self).
///
/// Outcomes are told apart by `(s', terminal)`; rewards are averaged, so a noisy reward
/// does not make every observation a new outcome. Sampling and expectations walk the
/// distinct outcomes of a pair (`O(k)` for `k` outcomes: 2 on the slippery chain, 1 on
/// a deterministic world).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SampleModel {
    seen: Seen,
    /// The first node of every pair, `NONE` if never observed.
    head: Vec<u32>,
    /// `N(s, a)`.
    total: Vec<u64>,
    nodes: Vec<Node>,
}

impl SampleModel {
    /// An empty model of `n_states x n_actions` pairs.
    ///
    /// # Errors
    /// `n_states` or `n_actions` of 0, or more than `u32::MAX` pairs.
    pub fn new(n_states: usize, n_actions: usize) -> Result<Self> {
        let seen = Seen::new(n_states, n_actions)?;
        let pairs = n_states * n_actions;
        Ok(SampleModel {
            seen,
            head: vec![NONE; pairs],
            total: vec![0; pairs],
            nodes: Vec::new(),
        })
    }

    /// `N(s, a)`: how many times the pair was observed.
    pub fn count(&self, pair: usize) -> u64 {
        self.total[pair]
    }

    /// Iterates over the nodes of a pair.
    #[inline]
    fn nodes_of(&self, pair: usize) -> impl Iterator<Item = &Node> {
        let mut i = self.head[pair];
        std::iter::from_fn(move || {
            if i == NONE {
                None
            } else {
                let n = &self.nodes[i as usize];
                i = n.link;
                Some(n)
            }
        })
    }
}

impl Model for SampleModel {
    #[inline]
    fn n_states(&self) -> usize {
        self.seen.n_states
    }

    #[inline]
    fn n_actions(&self) -> usize {
        self.seen.n_actions
    }

    fn observe(&mut self, state: usize, action: usize, step: &Step<usize>) -> bool {
        assert!(action < self.seen.n_actions && step.next < self.seen.n_states);
        let pair = state * self.seen.n_actions + action;
        let (next, terminal) = (step.next as u32, step.terminal);
        if self.head[pair] == NONE {
            self.seen.first_visit(state, pair);
        }
        self.total[pair] += 1;
        // Find the outcome, remembering the last node to append after.
        let (mut i, mut last) = (self.head[pair], NONE);
        while i != NONE {
            let n = &mut self.nodes[i as usize];
            if n.next == next && n.terminal == terminal {
                n.count += 1;
                n.reward += (step.reward - n.reward) / n.count as f64;
                return false;
            }
            last = i;
            i = n.link;
        }
        let index = self.nodes.len() as u32;
        self.nodes.push(Node {
            reward: step.reward,
            count: 1,
            next,
            terminal,
            link: NONE,
        });
        if last == NONE {
            self.head[pair] = index;
        } else {
            self.nodes[last as usize].link = index;
        }
        // A new (s', terminal) outcome; a new link unless s' was already an outcome with
        // the other terminal flag.
        !self
            .nodes_of(pair)
            .any(|n| n.next == next && n.terminal != terminal)
    }

    #[inline]
    fn is_known(&self, pair: usize) -> bool {
        self.head[pair] != NONE
    }

    #[inline]
    fn seen_pairs(&self) -> &[u32] {
        &self.seen.pairs
    }

    #[inline]
    fn seen_states(&self) -> &[u32] {
        &self.seen.states
    }

    #[inline]
    fn sample<R: Rng + ?Sized>(&self, pair: usize, rng: &mut R) -> Step<usize> {
        let head = &self.nodes[self.head[pair] as usize];
        let total = self.total[pair];
        let mut k = if head.count == total {
            0 // one outcome: no draw
        } else {
            rng.random_range(0..total)
        };
        let mut node = head;
        loop {
            if k < node.count || node.link == NONE {
                return Step {
                    next: node.next as usize,
                    reward: node.reward,
                    terminal: node.terminal,
                };
            }
            k -= node.count;
            node = &self.nodes[node.link as usize];
        }
    }

    #[inline]
    fn expected_target(&self, pair: usize, q: &QTable, gamma: f64) -> f64 {
        let total = self.total[pair] as f64;
        let mut sum = 0.0;
        for n in self.nodes_of(pair) {
            let future = if n.terminal {
                0.0
            } else {
                gamma * q.max(n.next as usize)
            };
            sum += n.count as f64 * (n.reward + future);
        }
        sum / total
    }

    #[inline]
    fn leads_to(&self, pair: usize, state: usize) -> bool {
        self.nodes_of(pair).any(|n| n.next == state as u32)
    }

    fn branches(&self, pair: usize, out: &mut Vec<Branch>) {
        out.clear();
        let total = self.total[pair] as f64;
        out.extend(self.nodes_of(pair).map(|n| Branch {
            probability: n.count as f64 / total,
            step: Step {
                next: n.next as usize,
                reward: n.reward,
                terminal: n.terminal,
            },
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(next: usize, reward: f64, terminal: bool) -> Step<usize> {
        Step {
            next,
            reward,
            terminal,
        }
    }

    #[test]
    fn deterministic_model_keeps_the_last_outcome_and_reports_new_links() {
        let mut m = DeterministicModel::new(4, 2).unwrap();
        assert!(m.observe(1, 0, &step(2, 0.0, false)));
        assert!(!m.observe(1, 0, &step(2, 0.0, false)));
        // The world changed: the same pair now leads elsewhere.
        assert!(m.observe(1, 0, &step(3, 1.0, true)));
        assert!(m.leads_to(2, 3) && !m.leads_to(2, 2));
        assert_eq!(m.seen_pairs(), &[2]);
        assert_eq!(m.seen_states(), &[1]);
        let q = QTable::filled(4, 2, 5.0).unwrap();
        assert_eq!(m.expected_target(2, &q, 0.9), 1.0); // terminal: no future
        let mut b = Vec::new();
        m.branches(2, &mut b);
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].step, step(3, 1.0, true));
        m.branches(0, &mut b);
        assert!(b.is_empty());
    }

    #[test]
    fn sample_model_counts_outcomes_and_averages_rewards() {
        let mut m = SampleModel::new(3, 1).unwrap();
        assert!(m.observe(0, 0, &step(1, 1.0, false)));
        assert!(!m.observe(0, 0, &step(1, 3.0, false)));
        assert!(m.observe(0, 0, &step(2, 0.0, true)));
        assert!(!m.observe(0, 0, &step(1, 2.0, false)));
        assert_eq!(m.count(0), 4);
        let mut b = Vec::new();
        m.branches(0, &mut b);
        assert_eq!(b.len(), 2);
        assert_eq!((b[0].probability, b[0].step.reward), (0.75, 2.0));
        assert_eq!((b[1].probability, b[1].step.terminal), (0.25, true));
        // Expected target with Q(1, 0) = 4, gamma = 0.5: 0.75 (2 + 2) + 0.25 * 0 = 3.
        let mut q = QTable::new(3, 1).unwrap();
        q.set(1, 0, 4.0);
        assert!((m.expected_target(0, &q, 0.5) - 3.0).abs() < 1e-15);
        // Sampling frequencies follow the counts: 3/4 to state 1.
        let mut rng = mbrl_core::seed::rng_from_seed(5);
        let to_1 = (0..8000)
            .filter(|_| m.sample(0, &mut rng).next == 1)
            .count();
        // Binomial(8000, 0.75): sd 39; 5 sd.
        assert!((5800..6200).contains(&to_1), "{to_1}");
        assert!(m.leads_to(0, 2) && !m.leads_to(0, 0));
    }

    #[test]
    fn uniform_sampling_of_seen_pairs() {
        let mut m = DeterministicModel::new(10, 2).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(6);
        assert_eq!(m.sample_seen_pair(&mut rng), None);
        for s in [3, 7, 9] {
            m.observe(s, 1, &step(0, 0.0, false));
        }
        let mut counts = [0usize; 20];
        for _ in 0..3000 {
            counts[m.sample_seen_pair(&mut rng).unwrap()] += 1;
        }
        for (p, &c) in counts.iter().enumerate() {
            if [7, 15, 19].contains(&p) {
                assert!((880..1120).contains(&c), "{counts:?}");
            } else {
                assert_eq!(c, 0);
            }
        }
        assert_eq!(m.sample_seen_state(&mut rng).map(|s| s % 2), Some(1));
    }
}
