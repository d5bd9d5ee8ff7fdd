//! The tour of mbrl: every worked example in order, each with the numbers it is about and
//! their reference values.
//!
//! ```text
//! cargo run --release --example tour              # readable summary, figures as SVG
//! cargo run --release --example tour -- --json    # one JSON object, for scripts
//! ```

#[path = "../parts/anneal_tsp.rs"]
mod anneal_tsp;
#[path = "../parts/cem.rs"]
mod cem;
#[path = "../parts/cmaes_rosenbrock.rs"]
mod cmaes_rosenbrock;
#[path = "../common/mod.rs"]
mod common;
#[path = "../parts/dyna.rs"]
mod dyna;
#[path = "../parts/envs.rs"]
mod envs;
#[path = "../parts/gp.rs"]
mod gp;
#[path = "../parts/mcts_tictactoe.rs"]
mod mcts_tictactoe;
#[path = "../parts/mpc_double_integrator.rs"]
mod mpc_double_integrator;
#[path = "../parts/mpc_pendulum.rs"]
mod mpc_pendulum;
#[path = "../parts/pets_pendulum.rs"]
mod pets_pendulum;
#[path = "../parts/sgd.rs"]
mod sgd;

fn main() {
    let args = common::Args::parse();
    let start = std::time::Instant::now();
    let sections = vec![
        sgd::run(&args),
        cem::run(&args),
        mcts_tictactoe::run(&args),
        mpc_double_integrator::run(&args),
        mpc_pendulum::run(&args),
        anneal_tsp::run(&args),
        cmaes_rosenbrock::run(&args),
        envs::run(&args),
        gp::run(&args),
        pets_pendulum::run_small(&args),
        dyna::run(&args),
    ];
    common::emit(&args, &sections);
    if !args.json {
        println!(
            "tour finished in {:.1} s; figures in {}",
            start.elapsed().as_secs_f64(),
            args.out_dir.display()
        );
    }
}
