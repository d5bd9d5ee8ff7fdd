//! Learning next-state dynamics `s' = g(s) + e` with a Gaussian process: mean, standard
//! deviation, and a figure of the mean with a 2-std band over the data.
//!
//! ```text
//! cargo run --release --example gp_next_state [-- --json --seed N --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/gp.rs"]
mod gp;

fn main() {
    let args = common::Args::parse();
    let section = gp::run(&args);
    common::emit(&args, &[section]);
}
