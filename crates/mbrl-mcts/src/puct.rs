//! PUCT: selection guided by prior probabilities (AlphaGo, AlphaZero).
//!
//! Every edge carries a prior `P(s, a)` from the evaluator (a policy network, a
//! heuristic, or the uniform `1/k`). Selection moves to the child that maximises
//!
//! ```text
//!     PUCT(s, a) = Q(s, a) + C(s) P(s, a) sqrt(N(s)) / (1 + N(s, a)),
//! ```
//!
//! so that moves the prior likes are tried first and the bonus decays like `1/N(s, a)`
//! rather than UCT's `1/sqrt(N(s, a))`. `C(s)` is either a constant or, as in
//! AlphaZero, slowly growing with the visits of the node:
//!
//! ```text
//!     C(s) = ln( (1 + N(s) + c_base) / c_base ) + c_init,   c_base = 19652, c_init = 1.25.
//! ```
//!
//! `N(s)` is the visit count of the node: the sum of its children's visits plus its own
//! evaluation (the root of a search is evaluated without a visit; its `N(s)` is read as
//! at least 1, so the prior already orders the first simulation). An unvisited child has no `Q`; its first-play urgency
//! ([`Fpu`](crate::Fpu)) stands in for it, and the prior term still ranks unvisited
//! children among themselves.
//!
//! **The scale of `Q`.** Game values here lie in `[0, 1]` (win 1, draw 1/2, loss 0);
//! AlphaZero's constants were chosen for values in `[-1, 1]`, where the same prior term
//! weighs half as much relative to `Q`. Halve `c_init` (or a constant `C`) to reproduce
//! AlphaZero's balance exactly.
//!
//! Sources: C. D. Rosin, *Multi-armed bandits with episode context*, AMAI 61, 2011 (the
//! PUCB rule); D. Silver et al., *Mastering the game of Go without human knowledge*,
//! Nature 550, 2017, and *A general reinforcement learning algorithm that masters chess,
//! shogi, and Go through self-play*, Science 362, 2018 (the form above and `C(s)`).
//!
//! ```
//! use mbrl_mcts::{Puct, PuctC};
//!
//! let puct = Puct::alphazero();
//! let c = puct.c_of(800);
//! assert!((c - ((1.0 + 800.0 + 19652.0) / 19652.0f64).ln() - 1.25).abs() < 1e-12);
//! // Q = 0.5, P = 0.2, N(s) = 800, N(s, a) = 9.
//! let score = puct.score(0.5, 0.2, 800, 9);
//! assert!((score - (0.5 + c * 0.2 * 800f64.sqrt() / 10.0)).abs() < 1e-12);
//!
//! let constant = Puct { c: PuctC::Constant(1.0) };
//! assert_eq!(constant.c_of(1_000_000), 1.0);
//! ```

use mbrl_core::error::{Result, check_non_negative, check_positive};

/// The exploration coefficient `C(s)` of PUCT.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum PuctC {
    /// A constant `C >= 0`.
    Constant(f64),
    /// AlphaZero's `C(s) = ln((1 + N(s) + c_base) / c_base) + c_init`.
    AlphaZero {
        /// `c_base > 0`; AlphaZero: 19652.
        c_base: f64,
        /// `c_init >= 0`; AlphaZero: 1.25.
        c_init: f64,
    },
}

/// The PUCT tree policy; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Puct {
    /// The coefficient `C(s)`. Default: AlphaZero's, `c_base = 19652`, `c_init = 1.25`.
    pub c: PuctC,
}

impl Default for Puct {
    fn default() -> Self {
        Puct::alphazero()
    }
}

impl Puct {
    /// AlphaZero's `c_base`.
    pub const C_BASE: f64 = 19652.0;
    /// AlphaZero's `c_init`.
    pub const C_INIT: f64 = 1.25;

    /// PUCT with AlphaZero's `C(s)`.
    pub fn alphazero() -> Self {
        Puct {
            c: PuctC::AlphaZero {
                c_base: Self::C_BASE,
                c_init: Self::C_INIT,
            },
        }
    }

    /// PUCT with a constant `C`.
    pub fn constant(c: f64) -> Self {
        Puct {
            c: PuctC::Constant(c),
        }
    }

    /// `C(s)` at a node visited `n_parent` times.
    #[inline]
    pub fn c_of(&self, n_parent: u32) -> f64 {
        match self.c {
            PuctC::Constant(c) => c,
            PuctC::AlphaZero { c_base, c_init } => {
                ((1.0 + f64::from(n_parent) + c_base) / c_base).ln() + c_init
            }
        }
    }

    /// `Q + C(s) P sqrt(N(s)) / (1 + N(s, a))`.
    pub fn score(&self, q: f64, prior: f64, n_parent: u32, n_child: u32) -> f64 {
        q + self.c_of(n_parent) * prior * f64::from(n_parent).sqrt() / (1.0 + f64::from(n_child))
    }

    /// Checks `C >= 0`, or `c_base > 0` and `c_init >= 0`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](mbrl_core::Error::InvalidParameter) naming `c`,
    /// `c_base` or `c_init`.
    pub fn validate(&self) -> Result<()> {
        match self.c {
            PuctC::Constant(c) => check_non_negative("c", c),
            PuctC::AlphaZero { c_base, c_init } => {
                check_positive("c_base", c_base)?;
                check_non_negative("c_init", c_init)
            }
        }
    }
}
