//! The parts of the tour, in order: shared by `main.rs` and by `tests/tour.rs`, which
//! runs the same parts and checks their results against the reference values.

#[path = "../parts/anneal_tsp.rs"]
pub mod anneal_tsp;
#[path = "../parts/cem.rs"]
pub mod cem;
#[path = "../parts/cmaes_rosenbrock.rs"]
pub mod cmaes_rosenbrock;
#[path = "../parts/dyna.rs"]
pub mod dyna;
#[path = "../parts/dyna_plus.rs"]
pub mod dyna_plus;
#[path = "../parts/ensemble.rs"]
pub mod ensemble;
#[path = "../parts/envs.rs"]
pub mod envs;
#[path = "../parts/gp.rs"]
pub mod gp;
#[path = "../parts/mcts_tictactoe.rs"]
pub mod mcts_tictactoe;
#[path = "../parts/mpc_double_integrator.rs"]
pub mod mpc_double_integrator;
#[path = "../parts/mpc_pendulum.rs"]
pub mod mpc_pendulum;
#[path = "../parts/pets_pendulum.rs"]
pub mod pets_pendulum;
#[path = "../parts/sgd.rs"]
pub mod sgd;

/// The parts in the order of the worked examples, then the methods beyond them.
pub type Part = (
    &'static str,
    fn(&crate::common::Args) -> crate::common::Section,
);

pub const PARTS: [Part; 13] = [
    ("the environments", envs::run),
    ("SGD fit of the transition model", sgd::run),
    ("CEM on the 1-D action", cem::run),
    ("MCTS on tic-tac-toe", mcts_tictactoe::run),
    ("MPC on the double integrator", mpc_double_integrator::run),
    ("MPC swing-up of the pendulum", mpc_pendulum::run),
    ("a GP for next-state prediction", gp::run),
    (
        "the model-based loop (small budget)",
        pets_pendulum::run_small,
    ),
    ("Dyna-Q on the chain and the maze", dyna::run),
    ("Dyna-Q+ on the changing mazes", dyna_plus::run),
    ("simulated annealing on a 30-city tour", anneal_tsp::run),
    ("CMA-ES on Rosenbrock", cmaes_rosenbrock::run),
    ("an ensemble's epistemic and aleatoric parts", ensemble::run),
];

/// Runs every part in order; with `progress`, one line per part on stderr (its name,
/// then its wall time), so `--json` keeps stdout one JSON object.
pub fn run_all(args: &crate::common::Args, progress: bool) -> Vec<crate::common::Section> {
    let mut sections = Vec::with_capacity(PARTS.len());
    for (i, (name, run)) in PARTS.iter().enumerate() {
        if progress {
            eprint!("[{:>2}/{}] {name} ... ", i + 1, PARTS.len());
        }
        let t = std::time::Instant::now();
        sections.push(run(args));
        if progress {
            eprintln!("{:.1} s", t.elapsed().as_secs_f64());
        }
    }
    sections
}
