//! Sutton & Barto's Dyna maze (Example 8.1, Figure 8.2): 6 x 9, 47 free cells, start
//! (2, 0), goal (0, 8), shortest path 14. Dyna-Q with alpha = 0.1, epsilon = 0.1,
//! gamma = 0.95, 50 episodes, 30 runs, n = 0, 5, 50 planning steps.

use mbrl_core::mdp::{FiniteMdp, Mdp, value_iteration};
use mbrl_core::seed::{rng_from_seed, task_seeds};
use mbrl_dyna::experiment::{greedy_path_len, mean_curve, run_episodes};
use mbrl_dyna::{DynaQ, DynaQConfig, Model};
use mbrl_envs::GridMaze;

const EPISODES: usize = 50;
const RUNS: usize = 30;

fn config(n: usize) -> DynaQConfig {
    DynaQConfig {
        alpha: 0.1,
        gamma: 0.95,
        epsilon: 0.1,
        planning_steps: n,
    }
}

/// The length of the shortest path from the start to the goal through the transitions
/// the agent's model knows (breadth-first search over the model).
fn model_shortest_path(agent: &DynaQ, maze: &GridMaze) -> Option<usize> {
    let model = agent.model();
    let mut dist = vec![None; maze.n_states()];
    dist[maze.start()] = Some(0);
    let mut queue = std::collections::VecDeque::from([maze.start()]);
    let mut branches = Vec::new();
    while let Some(s) = queue.pop_front() {
        for a in 0..maze.n_actions() {
            model.branches(s * maze.n_actions() + a, &mut branches);
            for b in &branches {
                if dist[b.step.next].is_none() {
                    dist[b.step.next] = dist[s].map(|d: usize| d + 1);
                    if !b.step.terminal {
                        queue.push_back(b.step.next);
                    }
                }
            }
        }
    }
    dist[maze.goal()]
}

/// Steps per episode of every run, and the greedy path length after the last episode.
/// With n = 50, checks in every run that the greedy path is a shortest path of the
/// agent's own model: planning has solved the model it has, and a run whose greedy path
/// is longer than 14 is one whose model never saw the 14-step way.
fn experiment(
    n: usize,
    runs: usize,
    episodes: usize,
    seed: u64,
) -> (Vec<Vec<f64>>, Vec<Option<usize>>) {
    let maze = GridMaze::dyna_maze();
    let seeds = task_seeds(&mut rng_from_seed(seed), runs);
    let mut curves = Vec::new();
    let mut paths = Vec::new();
    for s in seeds {
        let mut rng = rng_from_seed(s);
        let mut agent = DynaQ::for_mdp(config(n), &maze).unwrap();
        let curve = run_episodes(&mut agent, &maze, episodes, 1_000_000, &mut rng).unwrap();
        curves.push(curve.steps_per_episode.iter().map(|&k| k as f64).collect());
        let greedy = greedy_path_len(agent.q(), &maze, 1000, &mut rng).unwrap();
        if n == 50 {
            assert_eq!(greedy, model_shortest_path(&agent, &maze), "n = {n}");
        }
        paths.push(greedy);
    }
    (curves, paths)
}

#[test]
fn figure_8_2_learning_curves() {
    for (n, from_episode) in [(50usize, 4usize), (5, 8), (0, 35)] {
        let (curves, paths) = experiment(n, RUNS, EPISODES, 2018);
        let mean = mean_curve(curves.iter().map(|c| c.as_slice()));
        let late = mean[40..50].iter().sum::<f64>() / 10.0;
        let worst = mean[from_episode - 1..]
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max);
        let fourteen = paths.iter().filter(|p| **p == Some(14)).count();
        println!(
            "n = {n}: mean steps per episode {:?}",
            mean.iter()
                .map(|m| (m * 10.0).round() / 10.0)
                .collect::<Vec<_>>()
        );
        println!(
            "n = {n}: max of the mean from episode {from_episode} on = {worst:.2}, \
             mean over episodes 41-50 = {late:.2}, greedy path of 14 steps in {fourteen}/{RUNS} runs"
        );
        assert!(
            worst <= 20.0,
            "n = {n}: {worst} > 20 from episode {from_episode}"
        );
        assert!((15.5..=19.0).contains(&late), "n = {n}: {late}");
        if n == 50 {
            assert!(
                fourteen > RUNS / 2,
                "greedy 14-step path in only {fourteen}/{RUNS} runs"
            );
        }
    }
}

/// The expected number of steps of a uniform random walk from the start to the goal,
/// from the linear system `E[T_s] = 1 + (1/4) sum_a E[T_{next(s, a)}]`, `T_goal = 0`,
/// over the free non-goal cells, solved by Gaussian elimination with partial pivoting.
fn random_walk_hitting_time(maze: &GridMaze) -> f64 {
    let cells: Vec<usize> = maze.free_states().filter(|&s| s != maze.goal()).collect();
    let index = |s: usize| cells.iter().position(|&c| c == s);
    let n = cells.len();
    // Row i: E_i - (1/4) sum_a E_next = 1.
    let mut a = vec![vec![0.0f64; n + 1]; n];
    for (i, &s) in cells.iter().enumerate() {
        a[i][i] += 1.0;
        a[i][n] = 1.0;
        for action in 0..4 {
            let next = maze.move_from(s, action);
            if let Some(j) = index(next) {
                a[i][j] -= 0.25;
            }
        }
    }
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
            .unwrap();
        a.swap(col, pivot);
        let pivot_row = a[col].clone();
        for (row, r) in a.iter_mut().enumerate() {
            if row != col && r[col] != 0.0 {
                let f = r[col] / pivot_row[col];
                for (x, p) in r[col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= f * p;
                }
            }
        }
    }
    let i = index(maze.start()).unwrap();
    a[i][n] / a[i][i]
}

#[test]
fn the_first_episode_is_a_uniform_random_walk() {
    let maze = GridMaze::dyna_maze();
    let exact = random_walk_hitting_time(&maze);
    println!("exact expected first-episode length: {exact:.4}");
    assert!((exact - 868.7).abs() < 0.05, "{exact}");

    // 400 runs of the first episode (n = 5; the table stays all zero until the goal is
    // reached, so n does not matter).
    let seeds = task_seeds(&mut rng_from_seed(869), 400);
    let lengths: Vec<f64> = seeds
        .iter()
        .map(|&s| {
            let mut rng = rng_from_seed(s);
            let mut agent = DynaQ::for_mdp(config(5), &maze).unwrap();
            let c = run_episodes(&mut agent, &maze, 1, 1_000_000, &mut rng).unwrap();
            c.steps_per_episode[0] as f64
        })
        .collect();
    let mean = lengths.iter().sum::<f64>() / 400.0;
    let sd = (lengths.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / 399.0).sqrt();
    println!(
        "first episode over 400 runs: mean {mean:.1}, sd {sd:.1}, standard error {:.1}",
        sd / 20.0
    );
    assert!((mean - 868.7).abs() <= 120.0, "{mean}");
}

#[test]
fn value_iteration_gives_gamma_to_the_13() {
    let maze = GridMaze::dyna_maze();
    let values = value_iteration(&maze, maze.discount(), 1e-12, 1000).unwrap();
    let v = values.v[maze.start()];
    println!("V*(start) = {v:.9}, 0.95^13 = {:.9}", 0.95f64.powi(13));
    assert!((v - 0.513342).abs() < 1e-6);
    assert!((v - 0.95f64.powi(13)).abs() < 1e-12);
    assert_eq!(maze.n_states(), 54);
    let mut rng = rng_from_seed(0);
    assert_eq!(maze.initial_state(&mut rng), maze.start());
}
