//! CMA-ES on 10-D Rosenbrock: evaluations and cost per generation, a convergence figure,
//! and the evaluations to 1e-8 over ten seeds beside the `cmaes` crate.
//!
//! ```text
//! cargo run --release --example cmaes_rosenbrock [-- --seed N --json --out DIR]
//! ```

#[path = "parts/cmaes_rosenbrock.rs"]
mod cmaes_rosenbrock;
#[path = "common/mod.rs"]
mod common;

fn main() {
    let args = common::Args::parse();
    let section = cmaes_rosenbrock::run(&args);
    common::emit(&args, &[section]);
}
