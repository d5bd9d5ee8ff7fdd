//! UCT: the UCB1 bandit rule applied at every node of the tree.
//!
//! At a node `s` visited `N(s)` times, selection moves to the child `a` that maximises
//!
//! ```text
//!     UCT(s, a) = Q(s, a) + c sqrt( ln N(s) / N(s, a) ),
//! ```
//!
//! the mean value of the move plus an exploration bonus that grows slowly with the
//! visits of the parent and shrinks with the visits of the move. A move that has not been
//! tried has no mean and an infinite bonus: by default every move is tried once before
//! any is tried twice ([`Fpu::Infinite`](crate::Fpu::Infinite)); a *first-play urgency*
//! value can be given instead ([`Fpu`](crate::Fpu), Gelly & Wang, 2006).
//!
//! **The scale of `Q`.** UCB1's regret bound (Auer, Cesa-Bianchi & Fischer, 2002) is
//! proved for rewards in `[0, 1]` with `c = sqrt(2)`; the bonus is in units of `Q`. This
//! crate therefore keeps game values in `[0, 1]`: a win is 1, a draw 1/2 and a loss 0,
//! seen from the player who made the move into the node. With values in `[-1, 1]` (a
//! network's tanh head) the same exploration needs `c = 2 sqrt(2)`; for MDP returns in
//! `[a, b]`, scale `c` by `b - a`.
//!
//! Source: L. Kocsis and C. Szepesvári, *Bandit based Monte-Carlo planning*, ECML 2006;
//! the survey of C. Browne et al., *A survey of Monte Carlo tree search methods*, IEEE
//! TCIAIG 4(1), 2012, gives the four-phase algorithm this crate follows.
//!
//! ```
//! use mbrl_mcts::Uct;
//!
//! let uct = Uct::default(); // c = sqrt(2)
//! // A move tried 10 times out of 100 with mean 0.6:
//! let score = uct.score(0.6, 100, 10);
//! let expected = 0.6 + 2f64.sqrt() * (100f64.ln() / 10.0).sqrt();
//! assert!((score - expected).abs() < 1e-12);
//! // An untried move has an infinite score.
//! assert_eq!(uct.score(0.0, 100, 0), f64::INFINITY);
//! ```

use mbrl_core::error::{Result, check_non_negative};

/// The UCT tree policy with exploration constant `c`; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Uct {
    /// The exploration constant `c >= 0`. Default: `sqrt(2)`, UCB1's constant for values
    /// in `[0, 1]`.
    pub c: f64,
}

impl Default for Uct {
    fn default() -> Self {
        Uct {
            c: std::f64::consts::SQRT_2,
        }
    }
}

impl Uct {
    /// UCT with exploration constant `c`.
    pub fn new(c: f64) -> Self {
        Uct { c }
    }

    /// `Q + c sqrt(ln N(s) / N(s, a))`; infinite when `n_child = 0`.
    pub fn score(&self, q: f64, n_parent: u32, n_child: u32) -> f64 {
        if n_child == 0 {
            return f64::INFINITY;
        }
        q + self.c * (f64::from(n_parent).ln() / f64::from(n_child)).sqrt()
    }

    /// Checks `c >= 0` and finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](mbrl_core::Error::InvalidParameter) for `c`.
    pub fn validate(&self) -> Result<()> {
        check_non_negative("c", self.c)
    }
}
