//! The model-based loop on the pendulum: PETS's probabilistic ensemble and a single
//! network learn the dynamics from the agent's own episodes and swing the pendulum up
//! through CEM-MPC; prints the return per episode beside the true-model MPC and writes a
//! figure of it.
//!
//! ```text
//! cargo run --release --example pets_pendulum [-- --seed N --json --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/pets_pendulum.rs"]
mod pets_pendulum;

fn main() {
    let args = common::Args::parse();
    let section = pets_pendulum::run(&args);
    common::emit(&args, &[section]);
}
