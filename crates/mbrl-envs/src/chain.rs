//! A three-state chain: the MDP of the Dyna-Q example.
//!
//! ```text
//!       L         R         R
//!     (S0) <---> (S1) ----> [S2]  +1, terminal
//!      ^ L
//! ```
//!
//! States `S0 = 0`, `S1 = 1`, `S2 = 2`; actions [`Chain::LEFT`] `= 0` and
//! [`Chain::RIGHT`] `= 1`. `R` moves one state right, `L` one state left (`L` in `S0`
//! stays). Reaching `S2` pays `+1` and ends the episode; every other transition pays 0.
//! Episodes start in `S0`; the discount is `gamma = 0.99` by default.
//!
//! The optimal policy is `R` everywhere, with `V*(S1) = 1`, `V*(S0) = gamma`.
//!
//! A slip probability `p` (default 0) makes the chain stochastic: with probability `p`
//! the agent moves the other way,
//!
//! ```text
//!     P(s + 1 | s, R) = 1 - p,   P(max(s - 1, 0) | s, R) = p,   and mirrored for L,
//! ```
//!
//! so that tree search and Dyna can be checked on a stochastic MDP whose values have a
//! closed form. With `p > 0`, `V*(S1) = (1 - p) + p gamma V*(S0)` and
//! `V*(S0) = (1 - p) gamma V*(S1) + p gamma V*(S0)`.
//!
//! This is the smallest instance of the tabular planning problems of Sutton & Barto,
//! *Reinforcement Learning: An Introduction* (2nd ed., 2018), section 8.2 (Dyna-Q).
//!
//! ```
//! use mbrl_envs::Chain;
//! use mbrl_core::mdp::{Mdp, value_iteration};
//!
//! let chain = Chain::new();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let s = chain.initial_state(&mut rng);
//! let s = chain.step(&s, &Chain::RIGHT, &mut rng).next;
//! let last = chain.step(&s, &Chain::RIGHT, &mut rng);
//! assert_eq!((last.next, last.reward, last.terminal), (Chain::S2, 1.0, true));
//!
//! let values = value_iteration(&chain, chain.discount(), 1e-12, 100).unwrap();
//! assert!((values.v[Chain::S0] - 0.99).abs() < 1e-12);
//! ```

use mbrl_core::error::{Result, check_unit_interval};
use mbrl_core::mdp::{Branch, DiscreteActions, FiniteMdp, Mdp, Step, TabularModel};
use rand::{Rng, RngExt};

/// The three-state chain; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Chain {
    discount: f64,
    slip: f64,
}

impl Default for Chain {
    fn default() -> Self {
        Chain::new()
    }
}

impl Chain {
    /// State `S0`, the start.
    pub const S0: usize = 0;
    /// State `S1`.
    pub const S1: usize = 1;
    /// State `S2`, terminal.
    pub const S2: usize = 2;
    /// Action `L`.
    pub const LEFT: usize = 0;
    /// Action `R`.
    pub const RIGHT: usize = 1;
    /// The default discount, `0.99`.
    pub const DEFAULT_DISCOUNT: f64 = 0.99;

    /// The deterministic chain with discount 0.99.
    pub fn new() -> Self {
        Chain {
            discount: Self::DEFAULT_DISCOUNT,
            slip: 0.0,
        }
    }

    /// The same chain with discount `gamma`.
    ///
    /// # Errors
    /// `gamma` outside `[0, 1]`.
    pub fn with_discount(self, gamma: f64) -> Result<Self> {
        check_unit_interval("discount", gamma)?;
        Ok(Chain {
            discount: gamma,
            ..self
        })
    }

    /// The same chain where a move goes the other way with probability `slip`.
    ///
    /// # Errors
    /// `slip` outside `[0, 1]`.
    ///
    /// ```
    /// use mbrl_envs::Chain;
    /// let chain = Chain::new().with_slip(0.1).unwrap();
    /// assert_eq!(chain.slip(), 0.1);
    /// assert!(Chain::new().with_slip(1.5).is_err());
    /// ```
    pub fn with_slip(self, slip: f64) -> Result<Self> {
        check_unit_interval("slip", slip)?;
        Ok(Chain { slip, ..self })
    }

    /// The slip probability.
    pub fn slip(&self) -> f64 {
        self.slip
    }

    /// The state one move in the direction of `action` takes `state` to (ignoring slip).
    #[inline]
    fn shift(state: usize, right: bool) -> Step<usize> {
        let next = if right {
            (state + 1).min(Self::S2)
        } else {
            state.saturating_sub(1)
        };
        let terminal = next == Self::S2;
        Step {
            next,
            reward: if terminal { 1.0 } else { 0.0 },
            terminal,
        }
    }

    /// The optimal values `(V*(S0), V*(S1))` in closed form (see the module docs, with
    /// `p` replaced by `min(p, 1 - p)`: when `p > 1/2` the best action is `L`, which
    /// moves right with probability `p`).
    pub fn optimal_values(&self) -> (f64, f64) {
        let (p, g) = (self.slip.min(1.0 - self.slip), self.discount);
        // V1 = (1 - p) + p g V0 and V0 = a V1 with a = (1 - p) g / (1 - p g).
        let a = (1.0 - p) * g / (1.0 - p * g);
        let v1 = (1.0 - p) / (1.0 - p * g * a);
        (a * v1, v1)
    }
}

impl Mdp for Chain {
    type State = usize;
    type Action = usize;

    /// `S0`.
    fn initial_state<R: Rng + ?Sized>(&self, _rng: &mut R) -> usize {
        Self::S0
    }

    /// One move; with slip probability `p > 0` one uniform draw decides whether the move
    /// goes the other way (no draw when `p = 0`). From the terminal `S2` the chain stays
    /// with reward 0.
    fn step<R: Rng + ?Sized>(&self, state: &usize, action: &usize, rng: &mut R) -> Step<usize> {
        if *state >= Self::S2 {
            return Step {
                next: Self::S2,
                reward: 0.0,
                terminal: true,
            };
        }
        let mut right = *action == Self::RIGHT;
        if self.slip > 0.0 && rng.random_bool(self.slip) {
            right = !right;
        }
        Self::shift(*state, right)
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    fn is_terminal(&self, state: &usize) -> bool {
        *state == Self::S2
    }
}

impl FiniteMdp for Chain {
    fn n_states(&self) -> usize {
        3
    }
    fn n_actions(&self) -> usize {
        2
    }
}

impl DiscreteActions for Chain {
    /// `[L, R]` in every state.
    fn legal_actions(&self, _state: &usize, out: &mut Vec<usize>) {
        out.clear();
        out.extend_from_slice(&[Self::LEFT, Self::RIGHT]);
    }
}

impl TabularModel for Chain {
    fn branches(&self, state: usize, action: usize, out: &mut Vec<Branch>) {
        out.clear();
        if state >= Self::S2 {
            out.push(Branch {
                probability: 1.0,
                step: Step {
                    next: Self::S2,
                    reward: 0.0,
                    terminal: true,
                },
            });
            return;
        }
        let right = action == Self::RIGHT;
        if self.slip < 1.0 {
            out.push(Branch {
                probability: 1.0 - self.slip,
                step: Self::shift(state, right),
            });
        }
        if self.slip > 0.0 {
            out.push(Branch {
                probability: self.slip,
                step: Self::shift(state, !right),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbrl_core::mdp::value_iteration;

    #[test]
    fn moves_and_rewards() {
        let c = Chain::new();
        let mut rng = mbrl_core::seed::rng_from_seed(0);
        assert_eq!(c.step(&0, &Chain::LEFT, &mut rng).next, 0);
        assert_eq!(c.step(&1, &Chain::LEFT, &mut rng).next, 0);
        let s = c.step(&0, &Chain::RIGHT, &mut rng);
        assert_eq!((s.next, s.reward, s.terminal), (1, 0.0, false));
        assert!(c.is_terminal(&2) && !c.is_terminal(&1));
        assert_eq!(c.discount(), 0.99);
        let e = Chain::new().with_discount(-0.5).unwrap_err();
        assert!(e.to_string().contains("`discount` = -0.5"), "{e}");
    }

    #[test]
    fn value_iteration_matches_the_closed_form_with_and_without_slip() {
        for slip in [0.0, 0.1, 0.3, 0.8, 1.0] {
            let c = Chain::new()
                .with_slip(slip)
                .unwrap()
                .with_discount(0.9)
                .unwrap();
            let v = value_iteration(&c, 0.9, 1e-13, 10_000).unwrap();
            let (v0, v1) = c.optimal_values();
            approx::assert_abs_diff_eq!(v.v[0], v0, epsilon = 1e-10);
            approx::assert_abs_diff_eq!(v.v[1], v1, epsilon = 1e-10);
            let best = if slip <= 0.5 {
                Chain::RIGHT
            } else {
                Chain::LEFT
            };
            assert_eq!(v.greedy_action(0), best);
            assert_eq!(v.greedy_action(1), best);
            let mut b = Vec::new();
            c.branches(1, Chain::RIGHT, &mut b);
            approx::assert_abs_diff_eq!(b.iter().map(|b| b.probability).sum::<f64>(), 1.0);
        }
    }

    #[test]
    fn slip_frequency_matches_its_probability() {
        // 10,000 steps R from S1 with slip 0.3: the share of left moves is within
        // 4 standard errors (sqrt(0.21 / 10000) = 0.0046) of 0.3.
        let c = Chain::new().with_slip(0.3).unwrap();
        let mut rng = mbrl_core::seed::rng_from_seed(9);
        let n = 10_000;
        let left = (0..n)
            .filter(|_| c.step(&1, &Chain::RIGHT, &mut rng).next == 0)
            .count() as f64
            / n as f64;
        assert!((left - 0.3).abs() < 4.0 * 0.0046, "{left}");
    }
}
