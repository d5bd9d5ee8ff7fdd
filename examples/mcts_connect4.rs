//! Monte Carlo tree search on connect four: UCT against UCT, the board and the root
//! statistics at every move.
//!
//! ```text
//! cargo run --release --example mcts_connect4 [-- --seed N --json --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/mcts_connect4.rs"]
mod mcts_connect4;

fn main() {
    let args = common::Args::parse();
    let section = mcts_connect4::run(&args);
    common::emit(&args, &[section]);
}
