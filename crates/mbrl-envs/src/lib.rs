//! # mbrl-envs
//!
//! The environments and games of the mbrl worked examples, written against the traits of
//! [`mbrl_core`].
//!
//! (Work in progress: the table of environments is completed as they land.)
//!
//! ```
//! use mbrl_envs::LinearSystem1D;
//! let env = LinearSystem1D::new();
//! assert_eq!(env.noise_std(), 0.1);
//! ```

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod chain;
pub mod connect_four;
pub mod double_integrator;
pub mod linear;
pub mod maze;
pub mod pendulum;
pub mod quadratic;
pub mod tictactoe;

pub use chain::Chain;
pub use connect_four::ConnectFour;
pub use double_integrator::{Discretization, DoubleIntegrator};
pub use linear::LinearSystem1D;
pub use maze::{ChangingMaze, GridMaze};
pub use pendulum::{Pendulum, PendulumConfig};
pub use quadratic::OneStepQuadratic;
pub use tictactoe::TicTacToe;
