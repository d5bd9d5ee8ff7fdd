//! The environments: a look at the worlds the later examples plan in, with the figures
//! that pin each one down (position counts, shortest paths, a closed-form step).

use std::collections::HashSet;

use mbrl::core::control::{Cost, Dynamics};
use mbrl::core::game::Game;
use mbrl::core::mdp::value_iteration;
use mbrl::envs::{ChangingMaze, ConnectFour, DoubleIntegrator, GridMaze, Pendulum, TicTacToe};

use crate::common::{Args, Section};

/// Every position reachable from `from` (itself included).
fn reachable(from: TicTacToe, seen: &mut HashSet<TicTacToe>, moves: &mut Vec<Vec<u8>>) {
    if !seen.insert(from) {
        return;
    }
    let depth = from.n_moves() as usize;
    let mut buf = std::mem::take(&mut moves[depth]);
    from.legal_moves(&mut buf);
    for &mv in &buf {
        let mut next = from;
        next.play(mv);
        reachable(next, seen, moves);
    }
    moves[depth] = buf;
}

fn indented(text: &str) -> impl Iterator<Item = String> + '_ {
    text.lines().map(|l| format!("    {l}"))
}

/// The environments section of the tour. Deterministic: `--seed` does not change it.
pub fn run(_args: &Args) -> Section {
    let mut s = Section::new("envs", "Environments (mbrl-envs)");

    // Tic-tac-toe: a position, and the size of the game.
    let position = TicTacToe::from_moves(&[1, 5, 9]).expect("a legal game");
    s.line("tic-tac-toe after X 1, O 5, X 9:");
    indented(&position.to_string()).for_each(|l| s.line(l));
    let mut seen = HashSet::new();
    reachable(TicTacToe::new(), &mut seen, &mut vec![Vec::new(); 10]);
    let terminal = seen.iter().filter(|g| g.is_over()).count();
    s.line(format!(
        "positions reachable from the empty board: {} (reference: 5478), {terminal} terminal (reference: 958)",
        seen.len()
    ));
    s.value("tictactoe_positions", seen.len());
    s.value("tictactoe_terminal", terminal);

    // Connect four from a move string.
    let c4 = ConnectFour::from_moves("4455").expect("a legal game");
    s.line("connect four after \"4455\":");
    indented(&c4.to_string()).for_each(|l| s.line(l));

    // The Dyna maze, its shortest path, and the greedy policy of value iteration.
    let maze = GridMaze::dyna_maze();
    s.line("Dyna maze (Sutton & Barto, Figure 8.2):");
    indented(&maze.to_string()).for_each(|l| s.line(l));
    let shortest = maze.shortest_path_len().expect("the goal is reachable");
    s.line(format!(
        "free cells: {} (reference: 47); shortest path from start to goal: {shortest} moves (reference: 14)",
        maze.n_free_cells()
    ));
    s.value("dyna_maze_free_cells", maze.n_free_cells());
    s.value("dyna_maze_shortest_path", shortest);
    let values = value_iteration(&maze, 0.95, 1e-12, 1000).expect("value iteration converges");
    s.metric(
        "dyna_maze_v_start",
        "V*(start) by value iteration, gamma 0.95",
        values.v[maze.start()],
        Some(&format!("0.95^13 = {:.6}", 0.95f64.powi(13))),
    );
    s.line("greedy policy on Q*:");
    indented(&maze.render_policy(|st| values.greedy_action(st))).for_each(|l| s.line(l));
    let blocking = ChangingMaze::blocking();
    let shortcut = ChangingMaze::shortcut();
    let path = |m: &GridMaze| m.shortest_path_len().expect("the goal is reachable");
    let (b0, b1) = (path(&blocking.before), path(&blocking.after));
    let (c0, c1) = (path(&shortcut.before), path(&shortcut.after));
    s.line(format!(
        "blocking maze: {b0} moves, {b1} after step 1000 (reference: 10, 16); \
         shortcut maze: {c0}, {c1} after step 3000 (reference: 16, 10)"
    ));
    s.value("blocking_maze_paths", vec![b0, b1]);
    s.value("shortcut_maze_paths", vec![c0, c1]);
    for k in [2, 3] {
        let scaled = GridMaze::scaled_dyna_maze(k).expect("k >= 1");
        s.line(format!(
            "Dyna maze scaled by {k}: {} free cells (reference: {}), shortest path {} (reference: {})",
            scaled.n_free_cells(),
            47 * k * k,
            path(&scaled),
            14 * k
        ));
        s.value(
            &format!("scaled_maze_{k}_free_cells"),
            scaled.n_free_cells(),
        );
    }

    // One double-integrator step, exact (zero-order hold) and Euler.
    let (x0, u) = ([1.0, 0.0], [1.0]);
    let (mut zoh, mut euler) = ([0.0; 2], [0.0; 2]);
    DoubleIntegrator::new(0.1)
        .expect("dt > 0")
        .step(&x0, &u, &mut zoh);
    DoubleIntegrator::euler(0.1)
        .expect("dt > 0")
        .step(&x0, &u, &mut euler);
    s.line(format!(
        "double integrator, x0 = [1, 0], u = 1, dt = 0.1: ZOH [{:.6}, {:.6}] (reference: [1.005, 0.1]), \
         Euler [{:.6}, {:.6}] (reference: [1.0, 0.1])",
        zoh[0], zoh[1], euler[0], euler[1]
    ));
    s.value("double_integrator_zoh", zoh.to_vec());
    s.value("double_integrator_euler", euler.to_vec());

    // The pendulum's cost hanging down and its worst case.
    let pendulum = Pendulum::new();
    s.metric(
        "pendulum_cost_hanging_down",
        "pendulum stage cost hanging down at rest",
        pendulum.stage_cost(&Pendulum::hanging_down(), &[0.0]),
        Some("pi^2 = 9.869604"),
    );
    s.metric(
        "pendulum_cost_max",
        "pendulum largest stage cost",
        pendulum.stage_cost(&[std::f64::consts::PI, 8.0], &[2.0]),
        Some("16.2736044 (Pendulum-v1)"),
    );
    s
}
