//! Epistemic against aleatoric uncertainty on a toy problem, with a bootstrapped
//! ensemble of Bayesian linear regressions.
//!
//! ```text
//! cargo run --release --example ensemble_uncertainty [-- --json --seed N --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/ensemble.rs"]
mod ensemble;

fn main() {
    let args = common::Args::parse();
    let section = ensemble::run(&args);
    common::emit(&args, &[section]);
}
