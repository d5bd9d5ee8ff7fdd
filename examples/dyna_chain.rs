//! The worked example's tabular Dyna-Q pseudocode as a program, on the three-state chain
//! `S0 <-> S1 -> S2` (+1 on reaching S2): alpha = 0.1, gamma = 0.99, epsilon = 0.1,
//! k = 5 planning steps. Prints `Q` after each episode, the episode after which the greedy
//! policy is right, right, and the real steps saved by planning over 100 seeds.
//!
//! ```text
//! cargo run --release --example dyna_chain [-- --seed N --json]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/dyna.rs"]
mod dyna;

fn main() {
    let args = common::Args::parse();
    let section = dyna::chain(&args);
    common::emit(&args, &[section]);
}
