//! The mazes of Sutton & Barto, chapter 8: sizes, shortest paths, and optimal values.

use mbrl_core::mdp::{FiniteMdp, Mdp, TabularModel, value_iteration};
use mbrl_envs::{ChangingMaze, GridMaze};

#[test]
fn dyna_maze_has_47_free_cells_and_a_shortest_path_of_14() {
    let m = GridMaze::dyna_maze();
    assert_eq!((m.rows(), m.cols()), (6, 9));
    assert_eq!(m.n_free_cells(), 47);
    assert_eq!(m.free_states().count(), 47);
    assert_eq!(m.cell(m.start()), (2, 0));
    assert_eq!(m.cell(m.goal()), (0, 8));
    for (r, c) in [(1, 2), (2, 2), (3, 2), (0, 7), (1, 7), (2, 7), (4, 5)] {
        assert!(m.is_wall(m.state(r, c)), "({r}, {c})");
    }
    assert_eq!(m.shortest_path_len(), Some(14));
    let expected = "\
.......#G
..#....#.
S.#....#.
..#......
.....#...
.........";
    assert_eq!(m.to_string(), expected);
}

#[test]
fn value_iteration_gives_gamma_to_the_13_at_the_start() {
    let m = GridMaze::dyna_maze();
    assert_eq!(m.discount(), 0.95);
    let values = value_iteration(&m, 0.95, 1e-13, 1000).unwrap();
    assert!((values.v[m.start()] - 0.95f64.powi(13)).abs() < 1e-9);
    // Every free cell: V* = gamma^(d - 1) with d its BFS distance to the goal.
    let d = m.distances_to_goal();
    for s in m.free_states().filter(|&s| s != m.goal()) {
        let expected = 0.95f64.powi(d[s].unwrap() as i32 - 1);
        assert!((values.v[s] - expected).abs() < 1e-9, "state {s}");
    }
    // A greedy walk on Q* reaches the goal in 14 moves.
    let mut rng = mbrl_core::seed::rng_from_seed(0);
    let mut s = m.initial_state(&mut rng);
    let mut moves = 0;
    while !m.is_terminal(&s) && moves < 100 {
        s = m.step(&s, &values.greedy_action(s), &mut rng).next;
        moves += 1;
    }
    assert_eq!((s, moves), (m.goal(), 14));
}

#[test]
fn blocking_maze_is_10_moves_before_the_change_and_16_after() {
    let b = ChangingMaze::blocking();
    assert_eq!(b.change_at, 1000);
    assert_eq!(b.before.cell(b.before.start()), (5, 3));
    assert_eq!(b.before.cell(b.before.goal()), (0, 8));
    assert_eq!(b.maze_at(0).shortest_path_len(), Some(10));
    assert_eq!(b.maze_at(999).shortest_path_len(), Some(10));
    assert_eq!(b.maze_at(1000).shortest_path_len(), Some(16));
    assert_eq!(b.maze_at(u64::MAX).shortest_path_len(), Some(16));
    // The wall: row 3, columns 0..=7, then 1..=8.
    let row3 = |m: &GridMaze| (0..9).map(|c| m.is_wall(m.state(3, c))).collect::<Vec<_>>();
    assert_eq!(
        row3(&b.before),
        [true, true, true, true, true, true, true, true, false]
    );
    assert_eq!(
        row3(&b.after),
        [false, true, true, true, true, true, true, true, true]
    );
}

#[test]
fn shortcut_maze_is_16_moves_before_the_change_and_10_after() {
    let s = ChangingMaze::shortcut();
    assert_eq!(s.change_at, 3000);
    assert_eq!(s.maze_at(2999).shortest_path_len(), Some(16));
    assert_eq!(s.maze_at(3000).shortest_path_len(), Some(10));
    let s = s.with_change_at(5);
    assert_eq!(s.maze_at(4).shortest_path_len(), Some(16));
    assert_eq!(s.maze_at(5).shortest_path_len(), Some(10));
    assert!(ChangingMaze::new(s.before.clone(), s.after.clone(), 7).is_ok());
}

#[test]
fn scaled_mazes_have_47_k_squared_free_cells_and_paths_of_14_k() {
    assert_eq!(
        GridMaze::scaled_dyna_maze(1).unwrap(),
        GridMaze::dyna_maze()
    );
    for (k, free) in [(1, 47), (2, 188), (3, 423), (6, 47 * 36)] {
        let m = GridMaze::scaled_dyna_maze(k).unwrap();
        assert_eq!(m.n_free_cells(), free, "k = {k}");
        assert_eq!(m.n_states(), 54 * k * k);
        assert_eq!(m.cell(m.start()), (2 * k, 0));
        assert_eq!(m.cell(m.goal()), (0, 8 * k));
        // Down to row 4k under the first wall block, right to column 8k above the
        // (4, 5) block, up to row 0: 2k + 8k + 4k moves.
        assert_eq!(m.shortest_path_len(), Some(14 * k), "k = {k}");
    }
    let e = GridMaze::scaled_dyna_maze(0).unwrap_err();
    assert!(e.to_string().contains("`k` = 0"), "{e}");
}

#[test]
fn an_unreachable_goal_has_no_path() {
    let m = GridMaze::from_ascii("S#G").unwrap();
    assert_eq!(m.shortest_path_len(), None);
    let values = value_iteration(&m, 0.9, 1e-12, 100).unwrap();
    assert_eq!(values.v[m.start()], 0.0);
}

#[test]
fn the_tabular_model_agrees_with_the_simulator() {
    let m = GridMaze::dyna_maze();
    let mut rng = mbrl_core::seed::rng_from_seed(0);
    let mut branches = Vec::new();
    for s in 0..m.n_states() {
        for a in 0..m.n_actions() {
            m.branches(s, a, &mut branches);
            assert_eq!(branches.len(), 1);
            assert_eq!(branches[0].probability, 1.0);
            assert_eq!(branches[0].step, m.step(&s, &a, &mut rng));
        }
    }
}

#[test]
fn start_on_a_wall_is_an_error_naming_the_start() {
    let e = GridMaze::new(6, 9, &[(2, 0)], (2, 0), (0, 8)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid parameter `start` = (2, 0): the start is on a wall"
    );
}
