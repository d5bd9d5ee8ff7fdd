//! The configuration of a search: tree policy, first-play urgency, budgets, root noise,
//! the final move, tree reuse and root parallelism.
//!
//! A [`MctsConfig`] is a plain struct with documented defaults; it is validated once,
//! when a search is built ([`Mcts::new`](crate::Mcts::new),
//! [`MdpMcts::new`](crate::MdpMcts::new)), and a bad field is an error naming it:
//!
//! ```
//! use mbrl_mcts::{DirichletNoise, MctsConfig, Uct, TreePolicy};
//!
//! let config = MctsConfig { policy: TreePolicy::Uct(Uct::new(-1.0)), ..MctsConfig::default() };
//! let err = config.validate().unwrap_err();
//! assert_eq!(err.to_string(), "invalid parameter `c` = -1: must be non-negative and finite");
//!
//! let config = MctsConfig { simulations: 0, ..MctsConfig::default() };
//! assert!(config.validate().unwrap_err().to_string().contains("`simulations` = 0"));
//!
//! let noisy = MctsConfig {
//!     root_noise: Some(DirichletNoise { alpha: 0.0, epsilon: 0.25 }),
//!     ..MctsConfig::puct()
//! };
//! assert!(noisy.validate().unwrap_err().to_string().contains("`alpha` = 0"));
//! ```

use std::time::Duration;

use mbrl_core::error::{Error, Result, check_at_least, check_finite, check_positive};

use crate::puct::Puct;
use crate::uct::Uct;

/// The rule that picks a child during selection.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TreePolicy {
    /// UCB1 at every node ([`crate::uct`]).
    Uct(Uct),
    /// Prior-guided selection ([`crate::puct`]).
    Puct(Puct),
}

impl Default for TreePolicy {
    fn default() -> Self {
        TreePolicy::Uct(Uct::default())
    }
}

/// First-play urgency: the value that stands in for `Q` (UCT: for the whole score) of a
/// child that has not been visited yet.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Fpu {
    /// An unvisited child comes before every visited one: all moves are tried once before
    /// any is tried twice (classic UCT).
    Infinite,
    /// A fixed value (UCT: the score of an unvisited child; PUCT: its `Q`). In `[0, 1]`
    /// for games: 1 is optimistic, 0 pessimistic.
    Value(f64),
    /// The value of the parent for the player choosing, minus `reduction` (Leela Zero's
    /// rule; `reduction = 0` is "as good as the position so far").
    ParentValue {
        /// Subtracted from the parent's value, `>= 0`.
        reduction: f64,
    },
}

/// Dirichlet noise mixed into the priors of the root: `P <- (1 - epsilon) P + epsilon eta`
/// with `eta ~ Dir(alpha, ..., alpha)`, drawn afresh at every search (AlphaZero's
/// exploration during self-play). It changes the priors, so it acts on PUCT only.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DirichletNoise {
    /// The concentration `alpha > 0`; AlphaZero used 0.3 (chess), 0.15 (shogi), 0.03
    /// (Go), roughly `10 / (typical number of legal moves)`.
    pub alpha: f64,
    /// The weight of the noise, in `[0, 1]`; AlphaZero: 0.25.
    pub epsilon: f64,
}

impl DirichletNoise {
    /// AlphaZero's weight `epsilon = 0.25`.
    pub const EPSILON: f64 = 0.25;

    /// Noise of concentration `alpha` with AlphaZero's weight 0.25.
    pub fn new(alpha: f64) -> Self {
        DirichletNoise {
            alpha,
            epsilon: Self::EPSILON,
        }
    }

    /// Checks `alpha > 0` and `epsilon` in `[0, 1]`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `alpha` or `epsilon`.
    pub fn validate(&self) -> Result<()> {
        check_positive("alpha", self.alpha)?;
        mbrl_core::error::check_unit_interval("epsilon", self.epsilon)
    }
}

/// The configuration of a search; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MctsConfig {
    /// The tree policy. Default: UCT with `c = sqrt(2)`.
    pub policy: TreePolicy,
    /// First-play urgency. Default: [`Fpu::Infinite`] (every move once first).
    pub fpu: Fpu,
    /// Simulations per search (split between the trees), at least 1. Default: 1000.
    /// Set it to `u32::MAX` to search by time alone.
    pub simulations: u32,
    /// Stop a search after this wall-clock time even if simulations remain. Default:
    /// none. (A time budget makes the result depend on the machine's speed.)
    pub time_limit: Option<Duration>,
    /// The most nodes a tree may hold, at least 1; once reached, simulations go on
    /// without adding nodes (they end where the tree would grow, and evaluate there).
    /// Default: `u32::MAX - 1` (no cap).
    pub max_nodes: u32,
    /// Dirichlet noise at the root. Default: none.
    pub root_noise: Option<DirichletNoise>,
    /// The final move: 0 plays the most visited root move (ties: the larger `Q`);
    /// `T > 0` samples a root move with probability proportional to `N^(1/T)`.
    /// Default: 0.
    pub temperature: f64,
    /// Keep the subtree of the position reached when the next search starts from a
    /// position one or two moves below the last root. Default: true.
    pub reuse_tree: bool,
    /// Root parallelism: the number of independent trees, at least 1, whose root
    /// statistics are merged. With the `parallel` feature they are searched on rayon's
    /// threads; the result depends on `trees` and on the seed, never on the number of
    /// threads. Default: 1.
    pub trees: u32,
    /// MDPs: the most steps a simulation takes from the root, tree and rollout together
    /// (the depth limit); at least 1. Games are played to the end. Default: 100.
    pub max_depth: u32,
    /// MDPs: rescale every `Q` to `[0, 1]` by the smallest and largest `Q` of the tree
    /// before the tree policy reads it (MuZero's min-max normalisation), so that `c` is
    /// in units of the return range actually seen, whatever the scale of the rewards.
    /// A first-play urgency value is then read on the same `[0, 1]` scale. Games ignore
    /// it (their values lie in `[0, 1]`). Default: true.
    pub normalize_values: bool,
}

impl Default for MctsConfig {
    fn default() -> Self {
        MctsConfig::uct()
    }
}

impl MctsConfig {
    /// UCT with `c = sqrt(2)`, infinite first-play urgency, 1000 simulations.
    pub fn uct() -> Self {
        MctsConfig {
            policy: TreePolicy::Uct(Uct::default()),
            fpu: Fpu::Infinite,
            simulations: 1000,
            time_limit: None,
            max_nodes: u32::MAX - 1,
            root_noise: None,
            temperature: 0.0,
            reuse_tree: true,
            trees: 1,
            max_depth: 100,
            normalize_values: true,
        }
    }

    /// PUCT with AlphaZero's `C(s)` and the parent's value as first-play urgency
    /// (`Fpu::ParentValue { reduction: 0 }`), 1000 simulations, no noise.
    pub fn puct() -> Self {
        MctsConfig {
            policy: TreePolicy::Puct(Puct::alphazero()),
            fpu: Fpu::ParentValue { reduction: 0.0 },
            ..MctsConfig::uct()
        }
    }

    /// The same configuration with `simulations` simulations per search.
    pub fn with_simulations(self, simulations: u32) -> Self {
        MctsConfig {
            simulations,
            ..self
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad field: `c` (UCT or constant
    /// PUCT) `< 0`, `c_base <= 0`, `c_init < 0`, a non-finite first-play urgency or a
    /// negative `reduction`, `simulations = 0`, `max_nodes = 0`, `alpha <= 0`, `epsilon`
    /// outside `[0, 1]`, a negative or non-finite `temperature`, `trees = 0`,
    /// `max_depth = 0`, a zero `time_limit`.
    pub fn validate(&self) -> Result<()> {
        match &self.policy {
            TreePolicy::Uct(u) => u.validate()?,
            TreePolicy::Puct(p) => p.validate()?,
        }
        match self.fpu {
            Fpu::Infinite => {}
            Fpu::Value(v) => check_finite("fpu", v)?,
            Fpu::ParentValue { reduction } => {
                mbrl_core::error::check_non_negative("reduction", reduction)?
            }
        }
        check_at_least("simulations", self.simulations as usize, 1)?;
        check_at_least("max_nodes", self.max_nodes as usize, 1)?;
        if self.max_nodes == u32::MAX {
            return Err(Error::invalid(
                "max_nodes",
                self.max_nodes,
                "must be at most u32::MAX - 1 (node ids are u32)",
            ));
        }
        if let Some(noise) = &self.root_noise {
            noise.validate()?;
        }
        mbrl_core::error::check_non_negative("temperature", self.temperature)?;
        check_at_least("trees", self.trees as usize, 1)?;
        check_at_least("max_depth", self.max_depth as usize, 1)?;
        if let Some(t) = self.time_limit
            && t.is_zero()
        {
            return Err(Error::invalid(
                "time_limit",
                format!("{t:?}"),
                "must be positive",
            ));
        }
        Ok(())
    }
}

/// The configuration checked and reduced to what the inner loop reads.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings {
    pub(crate) policy: TreePolicy,
    pub(crate) fpu: Fpu,
    pub(crate) max_nodes: u32,
    pub(crate) noise: Option<DirichletNoise>,
    pub(crate) max_depth: u32,
    pub(crate) normalize: bool,
}

impl Settings {
    pub(crate) fn new(config: &MctsConfig) -> Result<Self> {
        config.validate()?;
        Ok(Settings {
            policy: config.policy,
            fpu: config.fpu,
            max_nodes: config.max_nodes,
            noise: config.root_noise,
            max_depth: config.max_depth,
            normalize: config.normalize_values,
        })
    }
}
