//! The cross-entropy method on `max_a -(a - 2)^2`: the table of generation, mean and std,
//! the success rates of the plain and regularised updates, and the two-peak function.
//!
//! ```text
//! cargo run --release --example cem_1d [-- --seed N --json --out DIR]
//! ```

#[path = "parts/cem.rs"]
mod cem;
#[path = "common/mod.rs"]
mod common;

fn main() {
    let args = common::Args::parse();
    let section = cem::run(&args);
    common::emit(&args, &[section]);
}
