//! Monte Carlo tree search (placeholder docs, rewritten below).

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod config;
pub mod evaluator;
pub mod mcts;
pub mod mdp;
mod noise;
pub mod puct;
mod select;
pub mod tree;
pub mod uct;

pub use config::{DirichletNoise, Fpu, MctsConfig, TreePolicy};
pub use evaluator::{Evaluator, MdpEvaluator, RandomRollout};
pub use mcts::{Mcts, MoveStats, SearchResult, SearchTree, Selection};
pub use mdp::{MdpLabel, MdpMcts, MdpSearchTree, MdpSelection};
pub use puct::{Puct, PuctC};
pub use uct::Uct;
