//! Model predictive control of the double integrator against LQR: the Riccati solution,
//! the receding-horizon gains, the worked example from (5, 0) with horizons 5 and 20, and
//! the cost ratios of every planner; writes a figure of x, v and u over time.
//!
//! ```text
//! cargo run --release --example mpc_double_integrator [-- --seed N --json --out DIR]
//! ```

#[path = "common/mod.rs"]
mod common;
#[path = "parts/mpc_double_integrator.rs"]
mod mpc_double_integrator;

fn main() {
    let args = common::Args::parse();
    let section = mpc_double_integrator::run(&args);
    common::emit(&args, &[section]);
}
