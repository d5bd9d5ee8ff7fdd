//! Worlds that change: Sutton & Barto's shortcut maze (Example 8.3, Figure 8.5) and
//! blocking maze (Example 8.2, Figure 8.4), Dyna-Q against Dyna-Q+ (epsilon = 0.1,
//! gamma = 0.95). The agents keep their tables and models across the change and are
//! stepped in the new maze from the change on.

use mbrl_core::seed::{rng_from_seed, task_seeds};
use mbrl_dyna::experiment::{greedy_path_len, run_steps};
use mbrl_dyna::{DynaQ, DynaQConfig, DynaQPlus, DynaQPlusConfig, TabularAgent};
use mbrl_envs::ChangingMaze;

struct Outcome {
    /// Mean cumulative reward at the last step.
    mean_total: f64,
    /// Mean cumulative reward just before the change.
    mean_at_change: f64,
    /// Runs whose final greedy path in the new maze has the given length.
    greedy_lengths: Vec<Option<usize>>,
}

fn experiment<A: TabularAgent>(
    world: &ChangingMaze,
    make: impl Fn() -> A,
    steps: usize,
    runs: usize,
    seed: u64,
) -> Outcome {
    let (mut total, mut at_change, mut lengths) = (0.0, 0.0, Vec::new());
    for s in task_seeds(&mut rng_from_seed(seed), runs) {
        let mut rng = rng_from_seed(s);
        let mut agent = make();
        let curve = run_steps(&mut agent, |t| world.maze_at(t), steps, &mut rng).unwrap();
        assert_eq!(curve.real_steps(), steps);
        total += curve.total_reward();
        at_change += curve.cumulative_reward[world.change_at as usize - 1];
        lengths.push(greedy_path_len(agent.q(), &world.after, 200, &mut rng).unwrap());
    }
    Outcome {
        mean_total: total / runs as f64,
        mean_at_change: at_change / runs as f64,
        greedy_lengths: lengths,
    }
}

fn dyna_q(n: usize) -> DynaQ {
    let config = DynaQConfig {
        alpha: 1.0,
        gamma: 0.95,
        epsilon: 0.1,
        planning_steps: n,
    };
    DynaQ::new(config, 54, 4).unwrap()
}

fn dyna_q_plus(n: usize, kappa: f64) -> DynaQPlus {
    let config = DynaQPlusConfig {
        alpha: 1.0,
        gamma: 0.95,
        epsilon: 0.1,
        planning_steps: n,
        kappa,
        untried_actions: true,
    };
    DynaQPlus::new(config, 54, 4).unwrap()
}

#[test]
fn shortcut_maze_dyna_q_plus_finds_the_shortcut() {
    // alpha = 1, n = 50, kappa = 1e-3, 6000 steps, the wall opens after 3000, 10 runs.
    let world = ChangingMaze::shortcut();
    assert_eq!(world.change_at, 3000);
    assert_eq!(world.after.shortest_path_len(), Some(10));
    let (steps, runs, seed) = (6000, 10, 85);
    let q = experiment(&world, || dyna_q(50), steps, runs, seed);
    let plus = experiment(&world, || dyna_q_plus(50, 1e-3), steps, runs, seed);
    let shortcut = |o: &Outcome| o.greedy_lengths.iter().filter(|l| **l == Some(10)).count();
    println!(
        "shortcut maze, mean cumulative reward at 3000 / 6000 steps: Dyna-Q {:.1} / {:.1}, \
         Dyna-Q+ {:.1} / {:.1}; greedy path 10 (the shortcut) at the end: Dyna-Q {}/{runs}, \
         Dyna-Q+ {}/{runs}",
        q.mean_at_change,
        q.mean_total,
        plus.mean_at_change,
        plus.mean_total,
        shortcut(&q),
        shortcut(&plus),
    );
    println!(
        "greedy path lengths at the end: Dyna-Q {:?}, Dyna-Q+ {:?}",
        q.greedy_lengths, plus.greedy_lengths
    );
    assert!(
        plus.mean_total >= q.mean_total + 30.0,
        "{} < {} + 30",
        plus.mean_total,
        q.mean_total
    );
    // Dyna-Q+ takes the shortcut in most runs; Dyna-Q, whose model says the shortcut
    // is a wall and has no reason to look again, keeps the long way round.
    assert!(shortcut(&plus) >= 8, "{:?}", plus.greedy_lengths);
    assert!(shortcut(&q) <= 2, "{:?}", q.greedy_lengths);
}

#[test]
fn blocking_maze_dyna_q_plus_recovers_faster() {
    // alpha = 1, n = 10, kappa = 1e-4, 3000 steps, the wall moves after 1000, 20 runs.
    let world = ChangingMaze::blocking();
    assert_eq!(world.change_at, 1000);
    let (steps, runs, seed) = (3000, 20, 84);
    let q = experiment(&world, || dyna_q(10), steps, runs, seed);
    let plus = experiment(&world, || dyna_q_plus(10, 1e-4), steps, runs, seed);
    println!(
        "blocking maze, mean cumulative reward at 1000 / 3000 steps: Dyna-Q {:.1} / {:.1}, \
         Dyna-Q+ {:.1} / {:.1}",
        q.mean_at_change, q.mean_total, plus.mean_at_change, plus.mean_total
    );
    assert!(plus.mean_total >= 110.0, "{}", plus.mean_total);
    assert!(plus.mean_total > q.mean_total);
    // Both found the new way round (16 steps) in most runs by the end.
    let found = |o: &Outcome| o.greedy_lengths.iter().filter(|l| **l == Some(16)).count();
    println!(
        "greedy path 16 in the new maze at the end: Dyna-Q {}/{runs}, Dyna-Q+ {}/{runs}",
        found(&q),
        found(&plus)
    );
    assert!(found(&plus) > runs / 2);
}
