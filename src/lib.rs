//! # mbrl
//!
//! Model-based reinforcement learning in Rust: learn a model of the world, plan with it.
//!
//! This facade re-exports the crates of the workspace, one feature per crate, so that a
//! project can depend on `mbrl` alone. Projects that need one method depend on its crate
//! directly (`mbrl-mcts`, `mbrl-mpc`, ...), which pulls in `mbrl-core` and nothing else.
//!
//! | module | crate | feature |
//! | --- | --- | --- |
//! | [`core`] | `mbrl-core`: MDPs, games, dynamics, models, optimizers, policies | always |
//! | `envs` | `mbrl-envs`: the environments of the worked examples | `envs` |
//! | `optim` | `mbrl-optim`: SGD, cross-entropy method, annealing, GA, CMA-ES | `optim` |
//! | `mcts` | `mbrl-mcts`: Monte Carlo tree search, UCT and PUCT | `mcts` |
//! | `mpc` | `mbrl-mpc`: model predictive control, MPPI, LQR | `mpc` |
//! | `uncertainty` | `mbrl-uncertainty`: Gaussian processes, Bayesian linear regression, ensembles | `uncertainty` |
//! | `dyna` | `mbrl-dyna`: Dyna-Q, Dyna-Q+, prioritized sweeping | `dyna` |
//!
//! Every feature is on by default. `parallel` turns on rayon where a crate offers it and
//! `serde` derives serialisation everywhere.
//!
//! ```
//! use mbrl::core::seed::rng_from_seed;
//! use mbrl::core::mdp::Mdp;
//! # #[cfg(feature = "envs")] {
//! use mbrl::envs::Chain;
//!
//! let chain = Chain::new();
//! let mut rng = rng_from_seed(0);
//! let s0 = chain.initial_state(&mut rng);
//! assert_eq!(s0, 0);
//! # }
//! ```

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub use mbrl_core as core;

#[cfg(feature = "envs")]
pub use mbrl_envs as envs;

#[cfg(feature = "optim")]
pub use mbrl_optim as optim;

#[cfg(feature = "mcts")]
pub use mbrl_mcts as mcts;

#[cfg(feature = "mpc")]
pub use mbrl_mpc as mpc;

#[cfg(feature = "uncertainty")]
pub use mbrl_uncertainty as uncertainty;

#[cfg(feature = "dyna")]
pub use mbrl_dyna as dyna;

/// The code of the guides in `docs/guides/`, compiled and run as doctests, so that what
/// the guides teach stays the API as it is.
#[cfg(all(
    doctest,
    feature = "envs",
    feature = "optim",
    feature = "mcts",
    feature = "mpc",
    feature = "uncertainty",
    feature = "dyna"
))]
mod guides {
    #[doc = include_str!("../docs/guides/01-sgd.md")]
    struct Sgd;
    #[doc = include_str!("../docs/guides/02-cem.md")]
    struct Cem;
    #[doc = include_str!("../docs/guides/03-annealing-and-evolution.md")]
    struct AnnealingAndEvolution;
    #[doc = include_str!("../docs/guides/04-mcts.md")]
    struct Mcts;
    #[doc = include_str!("../docs/guides/05-mpc.md")]
    struct Mpc;
    #[doc = include_str!("../docs/guides/06-uncertainty.md")]
    struct Uncertainty;
    #[doc = include_str!("../docs/guides/07-model-based-loop.md")]
    struct ModelBasedLoop;
    #[doc = include_str!("../docs/guides/08-dyna.md")]
    struct Dyna;
}
