//! Simulated annealing over permutations: the 30-city travelling salesman on a circle,
//! initial and final tour lengths beside the known optimum, figures of the cost and the tour.
//!
//! ```text
//! cargo run --release --example anneal_tsp [-- --seed N --json --out DIR]
//! ```

#[path = "parts/anneal_tsp.rs"]
mod anneal_tsp;
#[path = "common/mod.rs"]
mod common;

fn main() {
    let args = common::Args::parse();
    let section = anneal_tsp::run(&args);
    common::emit(&args, &[section]);
}
