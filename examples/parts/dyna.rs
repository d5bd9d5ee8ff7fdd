//! Dyna: planning with a learned model (Sutton & Barto 2018, chapter 8).
//!
//! - [`chain`]: the worked example's tabular Dyna-Q pseudocode written out as a program on
//!   the three-state chain, printing `Q` after each episode, and checked against the
//!   library's `DynaQ` agent (same seed, same table).
//! - [`maze`]: Figure 8.2, steps per episode on the Dyna maze for n = 0, 5 and 50
//!   planning steps (30 runs), as an SVG figure, and the greedy policy drawn on the maze.
//! - [`run`]: both, as the Dyna part of the tour.

#![allow(dead_code)]

use mbrl::core::mdp::{Mdp, value_iteration};
use mbrl::core::seed::{rng_from_seed, task_seeds};
use mbrl::dyna::experiment::{greedy_path, greedy_path_len, mean_curve, run_episodes};
use mbrl::dyna::{DeterministicModel, DynaQ, DynaQConfig, Model, QTable, TabularAgent};
use mbrl::envs::{Chain, GridMaze};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

/// The parameters of the chain example: alpha = 0.1, gamma = 0.99, epsilon = 0.1, k = 5.
const CHAIN: DynaQConfig = DynaQConfig {
    alpha: 0.1,
    gamma: 0.99,
    epsilon: 0.1,
    planning_steps: 5,
};

fn right_right(q: &QTable) -> bool {
    q.get(Chain::S0, Chain::RIGHT) > q.get(Chain::S0, Chain::LEFT)
        && q.get(Chain::S1, Chain::RIGHT) > q.get(Chain::S1, Chain::LEFT)
}

/// Tabular Dyna-Q as in the book's box (section 8.2), step by step, on the chain, for
/// `episodes` episodes. Returns the table after each episode and the real steps of each.
///
/// ```text
/// Initialize Q(s, a) and Model(s, a) for all s, a
/// Loop for each episode, S <- S0, until S is terminal:
///   (b) A <- epsilon-greedy(S, Q)                     (ties broken at random)
///   (c) take A; observe R, S'
///   (d) Q(S, A) <- Q(S, A) + alpha [R + gamma max_a Q(S', a) - Q(S, A)]
///   (e) Model(S, A) <- R, S'
///   (f) repeat k times:
///         S~, A~ <- a previously observed pair, uniformly
///         R~, S~' <- Model(S~, A~)
///         Q(S~, A~) <- Q(S~, A~) + alpha [R~ + gamma max_a Q(S~', a) - Q(S~, A~)]
///   S <- S'
/// ```
///
/// (The book's box draws a random observed state and then a random action taken there;
/// like the numpy peer, this draws a pair uniformly, which is what `DynaQ` does.)
fn dyna_q_by_hand(seed: u64, episodes: usize) -> (Vec<QTable>, Vec<usize>) {
    let chain = Chain::new();
    let (alpha, gamma, epsilon, k) = (CHAIN.alpha, CHAIN.gamma, CHAIN.epsilon, 5);
    let mut q = QTable::new(3, 2).expect("a 3 x 2 table");
    let mut model = DeterministicModel::new(3, 2).expect("a 3 x 2 model");
    let mut rng = rng_from_seed(seed);
    let (mut tables, mut lengths) = (Vec::new(), Vec::new());
    let target = |q: &QTable, r: f64, next: usize, terminal: bool| {
        if terminal { r } else { r + gamma * q.max(next) }
    };
    for _ in 0..episodes {
        let mut s = chain.initial_state(&mut rng); // (a)
        let mut steps = 0;
        loop {
            let a = q.epsilon_greedy(s, epsilon, &mut rng); // (b)
            let step = chain.step(&s, &a, &mut rng); // (c)
            let t = target(&q, step.reward, step.next, step.terminal); // (d)
            let v = q.get(s, a);
            q.set(s, a, v + alpha * (t - v));
            model.observe(s, a, &step); // (e)
            for _ in 0..k {
                // (f)
                let pair = model.sample_seen_pair(&mut rng).expect("one pair seen");
                let sim = model.sample(pair, &mut rng);
                let t = target(&q, sim.reward, sim.next, sim.terminal);
                let v = q.values()[pair];
                q.values_mut()[pair] = v + alpha * (t - v);
            }
            steps += 1;
            if step.terminal {
                break;
            }
            s = step.next;
        }
        tables.push(q.clone());
        lengths.push(steps);
    }
    (tables, lengths)
}

/// The chain part into `s`, with the table of the first `shown` episodes.
fn chain_into(s: &mut Section, args: &Args, shown: usize) {
    let episodes = 10;
    let (tables, lengths) = dyna_q_by_hand(args.seed, episodes);
    s.line(format!(
        "chain S0 <-> S1 -> S2 (+1), Dyna-Q by hand: alpha = 0.1, gamma = 0.99, epsilon = 0.1, \
         k = 5, seed {}",
        args.seed
    ));
    s.line("episode  steps   Q(S0,L)   Q(S0,R)   Q(S1,L)   Q(S1,R)   greedy");
    for (i, (q, n)) in tables.iter().zip(&lengths).enumerate().take(shown) {
        let greedy = |st: usize| {
            if q.argmax(st) == Chain::RIGHT {
                'R'
            } else {
                'L'
            }
        };
        s.line(format!(
            "{:>7} {:>6} {:>9.5} {:>9.5} {:>9.5} {:>9.5}   {}{}",
            i + 1,
            n,
            q.get(0, 0),
            q.get(0, 1),
            q.get(1, 0),
            q.get(1, 1),
            greedy(Chain::S0),
            greedy(Chain::S1)
        ));
    }
    let first = tables.iter().position(right_right).map(|i| i + 1);
    match first {
        Some(e) => s.line(format!(
            "greedy policy right, right (strictly) after episode {e} (reference: episode 1 \
             in 83 of 100 seeds, 2 in the rest)"
        )),
        None => s.line("greedy policy not yet right, right".to_string()),
    }
    s.value("chain_episodes_until_right_right", first.unwrap_or(0));

    // The library's agent, same seed: the same table, draw for draw.
    let chain = Chain::new();
    let mut agent = DynaQ::for_mdp(CHAIN, &chain).expect("valid config");
    let mut rng = rng_from_seed(args.seed);
    run_episodes(&mut agent, &chain, episodes, 10_000, &mut rng).expect("the chain is valid");
    let same = agent.q() == tables.last().expect("10 episodes");
    s.line(format!(
        "the program's table equals DynaQ's after {episodes} episodes (same seed): {same}"
    ));
    s.value("chain_matches_agent", same);

    // Real steps until right, right, k = 5 against k = 0, over 100 seeds.
    let mean_steps = |k: usize| {
        let config = DynaQConfig {
            planning_steps: k,
            ..CHAIN
        };
        let seeds = task_seeds(&mut rng_from_seed(args.seed), 100);
        let total: u64 = seeds
            .iter()
            .map(|&seed| {
                let mut rng = rng_from_seed(seed);
                let mut agent = DynaQ::for_mdp(config, &chain).expect("valid config");
                let mut st = chain.initial_state(&mut rng);
                while !right_right(agent.q()) {
                    let a = agent.choose(st, &mut rng);
                    let step = chain.step(&st, &a, &mut rng);
                    agent.learn(st, a, &step, &mut rng).expect("valid step");
                    st = if step.terminal {
                        chain.initial_state(&mut rng)
                    } else {
                        step.next
                    };
                }
                agent.counts().real_steps
            })
            .sum();
        total as f64 / 100.0
    };
    let (with, without) = (mean_steps(5), mean_steps(0));
    s.line(format!(
        "mean real steps until right, right over 100 seeds: k = 5 {with:.2}, k = 0 {without:.2} \
         (reference: fewer with k = 5; the test's seeds, as with --seed 0: 6.21 and 8.16)"
    ));
    s.value("chain_real_steps_k5", with);
    s.value("chain_real_steps_k0", without);
}

/// The mean steps per episode of `runs` runs of Dyna-Q on `maze`, the greedy path length
/// of every run after the last episode, and the table of the first run.
fn maze_runs(
    maze: &GridMaze,
    n: usize,
    runs: usize,
    seed: u64,
) -> (Vec<f64>, Vec<Option<usize>>, QTable) {
    let config = DynaQConfig {
        alpha: 0.1,
        gamma: 0.95,
        epsilon: 0.1,
        planning_steps: n,
    };
    let mut curves: Vec<Vec<f64>> = Vec::new();
    let mut paths = Vec::new();
    let mut first_q = None;
    for seed in task_seeds(&mut rng_from_seed(seed), runs) {
        let mut rng = rng_from_seed(seed);
        let mut agent = DynaQ::for_mdp(config, maze).expect("valid config");
        let curve = run_episodes(&mut agent, maze, 50, 1_000_000, &mut rng).expect("valid maze");
        curves.push(curve.steps_per_episode.iter().map(|&k| k as f64).collect());
        paths.push(greedy_path_len(agent.q(), maze, 1000, &mut rng).expect("valid maze"));
        first_q.get_or_insert_with(|| agent.q().clone());
    }
    let mean = mean_curve(curves.iter().map(|c| c.as_slice()));
    (mean, paths, first_q.expect("at least one run"))
}

/// The expected length of the first episode (a uniform random walk from the start), from
/// the linear system of expected hitting times, by Gauss-Jordan elimination.
fn random_walk_hitting_time(maze: &GridMaze) -> f64 {
    let cells: Vec<usize> = maze.free_states().filter(|&c| c != maze.goal()).collect();
    let index = |c: usize| cells.iter().position(|&x| x == c);
    let n = cells.len();
    let mut a = vec![vec![0.0f64; n + 1]; n];
    for (i, &c) in cells.iter().enumerate() {
        a[i][i] += 1.0;
        a[i][n] = 1.0;
        for action in 0..4 {
            if let Some(j) = index(maze.move_from(c, action)) {
                a[i][j] -= 0.25;
            }
        }
    }
    for col in 0..n {
        let p = (col..n)
            .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
            .expect("non-empty");
        a.swap(col, p);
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
    let i = index(maze.start()).expect("the start is free");
    a[i][n] / a[i][i]
}

/// The first episode (1-based) from which `mean` stays at or below `bound`.
fn settles(mean: &[f64], bound: f64) -> Option<usize> {
    (0..mean.len())
        .find(|&i| mean[i..].iter().all(|&m| m <= bound))
        .map(|i| i + 1)
}

/// The maze part into `s`.
fn maze_into(s: &mut Section, args: &Args) {
    let maze = GridMaze::dyna_maze();
    let runs = 30;
    s.line(format!(
        "Dyna maze (6 x 9, 47 free cells, shortest path 14): Dyna-Q, alpha = 0.1, \
         epsilon = 0.1, gamma = 0.95, {runs} runs x 50 episodes, seed {}",
        args.seed
    ));
    let values = value_iteration(&maze, 0.95, 1e-12, 1000).expect("converges");
    s.metric(
        "maze_v_star_start",
        "V*(start) by value iteration",
        values.v[maze.start()],
        Some("0.95^13 = 0.513342"),
    );
    let exact = random_walk_hitting_time(&maze);
    s.metric(
        "maze_random_walk_expectation",
        "expected first-episode length (uniform random walk, exact)",
        exact,
        Some("868.7"),
    );

    let mut series_points = Vec::new();
    let mut q50 = None;
    for (n, reference) in [(0usize, 35usize), (5, 8), (50, 4)] {
        let (mean, paths, q) = maze_runs(&maze, n, runs, args.seed.wrapping_add(n as u64));
        let late = mean[40..].iter().sum::<f64>() / 10.0;
        let from = settles(&mean, 20.0);
        let fourteen = paths.iter().filter(|p| **p == Some(14)).count();
        s.line(format!(
            "n = {n:>2}: first episode {:.0} steps, episode 2 {:.1}; mean <= 20 from episode {} \
             on (reference: by episode {reference}); mean over episodes 41-50 {late:.2} (reference: \
             [15.5, 19]); greedy path of 14 steps in {fourteen}/{runs} runs",
            mean[0],
            mean[1],
            from.map_or("-".to_string(), |e| e.to_string()),
        ));
        s.value(&format!("maze_n{n}_mean_steps"), mean.clone());
        s.value(&format!("maze_n{n}_settles_at"), from.unwrap_or(0));
        s.value(&format!("maze_n{n}_late_mean"), late);
        s.value(&format!("maze_n{n}_greedy_14"), fourteen);
        // Figure 8.2 plots episodes 2 to 50 (the first is a random walk for every n).
        let points: Vec<(f64, f64)> = mean
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, &m)| ((i + 1) as f64, m))
            .collect();
        series_points.push((n, points));
        if n == 50 {
            q50 = Some(q);
        }
    }
    let names: Vec<String> = series_points
        .iter()
        .map(|(n, _)| format!("{n} planning steps"))
        .collect();
    let series: Vec<Series<'_>> = series_points
        .iter()
        .zip(&names)
        .map(|((_, p), name)| Series::line(name, p.clone()))
        .collect();
    let path = args.figure_path("dyna_maze_steps_per_episode.svg");
    line_chart(
        &path,
        "Dyna maze: steps per episode (Sutton & Barto, Figure 8.2)",
        "episode",
        "steps per episode (mean of 30 runs)",
        &series,
        None,
    )
    .expect("the figure is written");
    s.figure(path);

    // The greedy policy of the first n = 50 run, drawn on the maze, and its greedy path.
    let q = q50.expect("the n = 50 runs");
    let mut rng = rng_from_seed(args.seed);
    let path = greedy_path(&q, &maze, 1000, &mut rng).expect("valid maze");
    let reached = path.last() == Some(&maze.goal());
    s.line(format!(
        "greedy policy of the first n = 50 run after 50 episodes (? = nothing learned there), \
         and its greedy path from S ({}):",
        if reached {
            format!("{} steps", path.len() - 1)
        } else {
            "does not reach the goal".to_string()
        }
    ));
    let policy = maze.render_policy(|c| {
        if q.row(c).iter().all(|&v| v == 0.0) {
            usize::MAX
        } else {
            q.argmax(c)
        }
    });
    let on_path = maze.render_policy(|c| {
        if path[..path.len() - 1].contains(&c) {
            q.argmax(c)
        } else {
            usize::MAX
        }
    });
    for (l1, l2) in policy.lines().zip(on_path.lines()) {
        s.line(format!("    {l1}      {}", l2.replace('?', ".")));
    }
    s.value("maze_policy", policy);
    s.value("maze_greedy_path", path);
}

/// The chain example on its own.
pub fn chain(args: &Args) -> Section {
    let mut s = Section::new("dyna_chain", "Dyna-Q on the three-state chain (mbrl-dyna)");
    chain_into(&mut s, args, 10);
    s
}

/// Figure 8.2 on its own.
pub fn maze(args: &Args) -> Section {
    let mut s = Section::new(
        "dyna_maze",
        "Dyna-Q on the Dyna maze, Figure 8.2 (mbrl-dyna)",
    );
    maze_into(&mut s, args);
    s
}

/// The Dyna part of the tour: the chain (first 5 episodes shown) and the maze.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new("dyna", "Dyna: planning with a learned model (mbrl-dyna)");
    chain_into(&mut s, args, 5);
    maze_into(&mut s, args);
    s
}
