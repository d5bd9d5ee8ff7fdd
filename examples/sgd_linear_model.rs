//! SGD fits the transition model `s' = w0 + w1 s + w2 a`: the two worked iterations, then
//! the fit on 100 transitions of `LinearSystem1D`.
//!
//! ```text
//! cargo run --release --example sgd_linear_model [-- --seed N --json --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/sgd.rs"]
mod sgd;

fn main() {
    let args = common::Args::parse();
    let section = sgd::run(&args);
    common::emit(&args, &[section]);
}
