//! Monte Carlo tree search on tic-tac-toe: two simulations phase by phase (selection,
//! expansion, simulation, backpropagation) with N, W, Q per node, then a game of UCT
//! against a uniformly random player with the board and the root statistics at every
//! move.
//!
//! ```text
//! cargo run --release --example mcts_tictactoe [-- --seed N --json --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/mcts_tictactoe.rs"]
mod mcts_tictactoe;

fn main() {
    let args = common::Args::parse();
    let section = mcts_tictactoe::run(&args);
    common::emit(&args, &[section]);
}
