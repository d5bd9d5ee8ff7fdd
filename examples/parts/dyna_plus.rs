//! Dyna-Q+ against Dyna-Q on worlds that change (Sutton & Barto 2018, section 8.3): the
//! blocking maze (Figure 8.4; alpha = 1, n = 10, kappa = 1e-4, 3000 steps, the wall
//! moves after 1000, 20 runs) and the shortcut maze (Figure 8.5; alpha = 1, n = 50,
//! kappa = 1e-3, 6000 steps, the wall opens after 3000, 10 runs), epsilon = 0.1,
//! gamma = 0.95. Cumulative reward per step, averaged over runs, as SVG figures.

use mbrl::core::seed::{rng_from_seed, task_seeds};
use mbrl::dyna::experiment::{greedy_path_len, mean_curve, run_steps};
use mbrl::dyna::{DynaQ, DynaQConfig, DynaQPlus, DynaQPlusConfig, TabularAgent};
use mbrl::envs::ChangingMaze;

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

/// The mean cumulative reward per step over `runs` runs, and the final greedy path
/// length of every run in the maze after the change.
fn runs<A: TabularAgent>(
    world: &ChangingMaze,
    make: impl Fn() -> A,
    steps: usize,
    runs: usize,
    seed: u64,
) -> (Vec<f64>, Vec<Option<usize>>) {
    let mut curves = Vec::new();
    let mut paths = Vec::new();
    for s in task_seeds(&mut rng_from_seed(seed), runs) {
        let mut rng = rng_from_seed(s);
        let mut agent = make();
        let curve = run_steps(&mut agent, |t| world.maze_at(t), steps, &mut rng)
            .expect("the mazes are valid");
        curves.push(curve.cumulative_reward);
        paths.push(greedy_path_len(agent.q(), &world.after, 200, &mut rng).expect("valid"));
    }
    (mean_curve(curves.iter().map(|c| c.as_slice())), paths)
}

/// One maze: both agents, the figure, the lines.
#[allow(clippy::too_many_arguments)]
fn compare(
    s: &mut Section,
    args: &Args,
    key: &str,
    title: &str,
    world: &ChangingMaze,
    (n, kappa, steps, n_runs): (usize, f64, usize, usize),
    new_path: usize,
    reference: &str,
) {
    let q_config = DynaQConfig {
        alpha: 1.0,
        gamma: 0.95,
        epsilon: 0.1,
        planning_steps: n,
    };
    let plus_config = DynaQPlusConfig {
        alpha: 1.0,
        gamma: 0.95,
        epsilon: 0.1,
        planning_steps: n,
        kappa,
        untried_actions: true,
    };
    let (q, q_paths) = runs(
        world,
        || DynaQ::new(q_config, 54, 4).expect("valid config"),
        steps,
        n_runs,
        args.seed,
    );
    let (plus, plus_paths) = runs(
        world,
        || DynaQPlus::new(plus_config, 54, 4).expect("valid config"),
        steps,
        n_runs,
        args.seed,
    );
    let at = world.change_at as usize - 1;
    let count = |p: &[Option<usize>]| p.iter().filter(|l| **l == Some(new_path)).count();
    s.line(format!(
        "{title}: n = {n}, kappa = {kappa}, {steps} steps, change after {}, {n_runs} runs",
        world.change_at
    ));
    s.line(format!(
        "  mean cumulative reward at {} / {steps} steps: Dyna-Q {:.1} / {:.1}, Dyna-Q+ {:.1} / \
         {:.1} (reference: {reference})",
        world.change_at,
        q[at],
        q[steps - 1],
        plus[at],
        plus[steps - 1],
    ));
    s.line(format!(
        "  greedy path of {new_path} steps (the best path after the change) at the end: Dyna-Q \
         {}/{n_runs}, Dyna-Q+ {}/{n_runs}",
        count(&q_paths),
        count(&plus_paths)
    ));
    s.value(&format!("{key}_dyna_q_total"), q[steps - 1]);
    s.value(&format!("{key}_dyna_q_plus_total"), plus[steps - 1]);
    s.value(&format!("{key}_dyna_q_new_path_runs"), count(&q_paths));
    s.value(
        &format!("{key}_dyna_q_plus_new_path_runs"),
        count(&plus_paths),
    );
    // Every 10th step is plenty for the figure.
    let thin = |c: &[f64]| -> Vec<(f64, f64)> {
        c.iter()
            .enumerate()
            .filter(|(i, _)| (i + 1) % 10 == 0)
            .map(|(i, &v)| ((i + 1) as f64, v))
            .collect()
    };
    let path = args.figure_path(&format!("dyna_plus_{key}.svg"));
    line_chart(
        &path,
        title,
        "time steps",
        &format!("cumulative reward (mean of {n_runs} runs)"),
        &[
            Series::line("Dyna-Q+", thin(&plus)),
            Series::line("Dyna-Q", thin(&q)),
        ],
        None,
    )
    .expect("the figure is written");
    s.figure(path);
}

/// The Dyna-Q+ example: the blocking and the shortcut maze.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new("dyna_plus", "Dyna-Q+ on changing mazes (mbrl-dyna)");
    compare(
        &mut s,
        args,
        "blocking",
        "Blocking maze (Sutton & Barto, Figure 8.4)",
        &ChangingMaze::blocking(),
        (10, 1e-4, 3000, 20),
        16,
        "Dyna-Q+ at least 110 and above Dyna-Q",
    );
    compare(
        &mut s,
        args,
        "shortcut",
        "Shortcut maze (Sutton & Barto, Figure 8.5)",
        &ChangingMaze::shortcut(),
        (50, 1e-3, 6000, 10),
        10,
        "Dyna-Q+ at least Dyna-Q + 30, taking the shortcut",
    );
    s
}
