//! Pendulum swing-up by CEM-MPC with the true model; writes a figure of the angle.
//!
//! ```text
//! cargo run --release --example mpc_pendulum [-- --seed N --json --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/mpc_pendulum.rs"]
mod mpc_pendulum;

fn main() {
    let args = common::Args::parse();
    let section = mpc_pendulum::run(&args);
    common::emit(&args, &[section]);
}
