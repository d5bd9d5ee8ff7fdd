//! Grid mazes: Sutton & Barto's Dyna maze, its scaled versions, and the blocking and
//! shortcut mazes whose walls change.
//!
//! A maze is a `rows x cols` grid of free cells and walls with a start and a goal. The
//! agent moves [`GridMaze::UP`], [`GridMaze::DOWN`], [`GridMaze::LEFT`] or
//! [`GridMaze::RIGHT`]; a move into a wall or off the edge leaves it where it is.
//! Entering the goal pays `+1` and ends the episode (the next one starts again at the
//! start); every other move pays 0. With discount `gamma` (0.95 by default) the optimal
//! value of a cell at distance `d` from the goal is therefore
//!
//! ```text
//!     V*(s) = gamma^(d(s) - 1),
//! ```
//!
//! and a greedy policy on `V*` walks a shortest path. States are numbered over *all*
//! cells, `state = row * cols + col` with rows counted from the top; walls are states
//! that are never visited.
//!
//! The mazes of Sutton & Barto, *Reinforcement Learning: An Introduction* (2nd ed.,
//! 2018):
//!
//! - [`GridMaze::dyna_maze`] (Figure 8.2, Example 8.1): 6 x 9, start (2, 0), goal
//!   (0, 8), walls at (1,2), (2,2), (3,2), (0,7), (1,7), (2,7), (4,5); 47 free cells, a
//!   shortest path of 14 moves.
//! - [`GridMaze::scaled_dyna_maze`] (as in Example 8.4, prioritized sweeping on mazes
//!   of growing size): every cell becomes a `k x k` block, `47 k^2` free cells; start and
//!   goal are the single cells `(2k, 0)` and `(0, 8k)`, and the shortest path has `14 k`
//!   moves.
//! - [`ChangingMaze::blocking`] (Figure 8.4): 6 x 9, start (5, 3), goal (0, 8), a wall on
//!   row 3 over columns 0..=7 for the first 1000 steps (shortest path 10), then over
//!   columns 1..=8 (shortest path 16).
//! - [`ChangingMaze::shortcut`] (Figure 8.5): the wall covers columns 1..=8 (shortest
//!   path 16), and after 3000 steps only 1..=7, opening a shortcut (shortest path 10).
//!
//! ```
//! use mbrl_envs::GridMaze;
//! use mbrl_core::mdp::{FiniteMdp, Mdp};
//!
//! let maze = GridMaze::dyna_maze();
//! assert_eq!((maze.n_states(), maze.n_free_cells()), (54, 47));
//! assert_eq!(maze.shortest_path_len(), Some(14));
//! println!("{maze}");
//! assert!(maze.to_string().starts_with(".......#G\n..#....#."));
//!
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let s = maze.initial_state(&mut rng);
//! assert_eq!(maze.cell(s), (2, 0));
//! // Left is the edge: the agent stays.
//! assert_eq!(maze.step(&s, &GridMaze::LEFT, &mut rng).next, s);
//! ```

use std::collections::VecDeque;
use std::fmt;

use mbrl_core::error::{Error, Result, check_at_least, check_unit_interval};
use mbrl_core::mdp::{Branch, DiscreteActions, FiniteMdp, Mdp, Step, TabularModel};
use rand::Rng;

/// A grid maze; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GridMaze {
    rows: usize,
    cols: usize,
    walls: Vec<bool>,
    start: usize,
    goal: usize,
    discount: f64,
    n_free: usize,
}

/// The walls of the Dyna maze (row, column), rows from the top.
const DYNA_WALLS: [(usize, usize); 7] = [(1, 2), (2, 2), (3, 2), (0, 7), (1, 7), (2, 7), (4, 5)];

impl GridMaze {
    /// Move one row up (towards row 0).
    pub const UP: usize = 0;
    /// Move one row down.
    pub const DOWN: usize = 1;
    /// Move one column left.
    pub const LEFT: usize = 2;
    /// Move one column right.
    pub const RIGHT: usize = 3;
    /// The number of actions.
    pub const N_ACTIONS: usize = 4;
    /// The default discount, `0.95` (as in Sutton & Barto's Example 8.1).
    pub const DEFAULT_DISCOUNT: f64 = 0.95;

    /// A maze from its size, its walls, its start and its goal (`(row, col)`, rows from
    /// the top), with discount 0.95.
    ///
    /// # Errors
    /// `rows` or `cols` of 0; a wall, the `start` or the `goal` off the grid; the `start`
    /// or the `goal` on a wall; a goal equal to the start. The message names the
    /// parameter and the cell.
    ///
    /// ```
    /// use mbrl_envs::GridMaze;
    /// let e = GridMaze::new(2, 2, &[(0, 0)], (0, 0), (1, 1)).unwrap_err();
    /// assert_eq!(
    ///     e.to_string(),
    ///     "invalid parameter `start` = (0, 0): the start is on a wall"
    /// );
    /// ```
    pub fn new(
        rows: usize,
        cols: usize,
        walls: &[(usize, usize)],
        start: (usize, usize),
        goal: (usize, usize),
    ) -> Result<Self> {
        check_at_least("rows", rows, 1)?;
        check_at_least("cols", cols, 1)?;
        let on_grid = |name: &'static str, (r, c): (usize, usize)| {
            if r < rows && c < cols {
                Ok(r * cols + c)
            } else {
                Err(Error::invalid(
                    name,
                    format!("({r}, {c})"),
                    format!("off the {rows} x {cols} grid"),
                ))
            }
        };
        let mut wall = vec![false; rows * cols];
        for &w in walls {
            wall[on_grid("walls", w)?] = true;
        }
        let s = on_grid("start", start)?;
        let g = on_grid("goal", goal)?;
        if wall[s] {
            return Err(Error::invalid(
                "start",
                format!("({}, {})", start.0, start.1),
                "the start is on a wall",
            ));
        }
        if wall[g] {
            return Err(Error::invalid(
                "goal",
                format!("({}, {})", goal.0, goal.1),
                "the goal is on a wall",
            ));
        }
        if s == g {
            return Err(Error::invalid(
                "goal",
                format!("({}, {})", goal.0, goal.1),
                "the goal must differ from the start",
            ));
        }
        let n_free = wall.iter().filter(|w| !**w).count();
        Ok(GridMaze {
            rows,
            cols,
            walls: wall,
            start: s,
            goal: g,
            discount: Self::DEFAULT_DISCOUNT,
            n_free,
        })
    }

    /// Sutton & Barto's Dyna maze (Figure 8.2): 6 x 9, start (2, 0), goal (0, 8), seven
    /// walls, 47 free cells.
    pub fn dyna_maze() -> Self {
        GridMaze::new(6, 9, &DYNA_WALLS, (2, 0), (0, 8)).expect("the Dyna maze is valid")
    }

    /// The Dyna maze with every cell replaced by a `k x k` block: `6k x 9k` cells,
    /// `47 k^2` of them free; the start is the cell `(2k, 0)` and the goal the cell
    /// `(0, 8k)` (the top-left cells of their blocks). `k = 1` is the Dyna maze.
    ///
    /// # Errors
    /// `k = 0`.
    ///
    /// ```
    /// use mbrl_envs::GridMaze;
    /// let maze = GridMaze::scaled_dyna_maze(2).unwrap();
    /// assert_eq!((maze.rows(), maze.cols(), maze.n_free_cells()), (12, 18, 188));
    /// assert!(GridMaze::scaled_dyna_maze(0).is_err());
    /// ```
    pub fn scaled_dyna_maze(k: usize) -> Result<Self> {
        check_at_least("k", k, 1)?;
        let mut walls = Vec::with_capacity(DYNA_WALLS.len() * k * k);
        for &(r, c) in &DYNA_WALLS {
            for i in 0..k {
                for j in 0..k {
                    walls.push((r * k + i, c * k + j));
                }
            }
        }
        GridMaze::new(6 * k, 9 * k, &walls, (2 * k, 0), (0, 8 * k))
    }

    /// A maze drawn in text: one line per row, `.` a free cell, `#` a wall, `S` the start
    /// and `G` the goal (both free). Blank lines and the whitespace around each line are
    /// ignored.
    ///
    /// # Errors
    /// Any other character, rows of different lengths, no rows, or not exactly one `S`
    /// and one `G` (the message says which and where).
    ///
    /// ```
    /// use mbrl_envs::GridMaze;
    /// let maze = GridMaze::from_ascii("
    ///     S.#
    ///     ..G
    /// ").unwrap();
    /// assert_eq!(maze.shortest_path_len(), Some(3));
    /// assert_eq!(maze.to_string(), "S.#\n..G");
    /// assert!(GridMaze::from_ascii("S..\n.G").is_err()); // not rectangular
    /// ```
    pub fn from_ascii(text: &str) -> Result<Self> {
        let lines: Vec<&str> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        if lines.is_empty() {
            return Err(Error::Empty { name: "ascii" });
        }
        let cols = lines[0].chars().count();
        let (mut walls, mut starts, mut goals) = (Vec::new(), Vec::new(), Vec::new());
        for (r, line) in lines.iter().enumerate() {
            let len = line.chars().count();
            if len != cols {
                return Err(Error::invalid(
                    "ascii",
                    format!("row {r} {line:?} of {len} cells"),
                    format!("rows must have equal lengths; row 0 has {cols}"),
                ));
            }
            for (c, ch) in line.chars().enumerate() {
                match ch {
                    '.' => {}
                    '#' => walls.push((r, c)),
                    'S' => starts.push((r, c)),
                    'G' => goals.push((r, c)),
                    other => {
                        return Err(Error::invalid(
                            "ascii",
                            format!("{other:?} at ({r}, {c})"),
                            "cells are '.' (free), '#' (wall), 'S' (start) or 'G' (goal)",
                        ));
                    }
                }
            }
        }
        for (name, found) in [("S", &starts), ("G", &goals)] {
            if found.len() != 1 {
                return Err(Error::invalid(
                    "ascii",
                    format!("{} '{name}' cells {found:?}", found.len()),
                    format!("exactly one '{name}' is required"),
                ));
            }
        }
        GridMaze::new(lines.len(), cols, &walls, starts[0], goals[0])
    }

    /// The same maze with discount `gamma`.
    ///
    /// # Errors
    /// `gamma` outside `[0, 1]`.
    pub fn with_discount(self, gamma: f64) -> Result<Self> {
        check_unit_interval("discount", gamma)?;
        Ok(GridMaze {
            discount: gamma,
            ..self
        })
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The number of cells that are not walls (start and goal included).
    pub fn n_free_cells(&self) -> usize {
        self.n_free
    }

    /// The `(row, col)` of a state.
    #[inline]
    pub fn cell(&self, state: usize) -> (usize, usize) {
        (state / self.cols, state % self.cols)
    }

    /// The state of the cell `(row, col)`: `row * cols + col`.
    #[inline]
    pub fn state(&self, row: usize, col: usize) -> usize {
        debug_assert!(row < self.rows && col < self.cols);
        row * self.cols + col
    }

    /// The start state.
    pub fn start(&self) -> usize {
        self.start
    }

    /// The goal state.
    pub fn goal(&self) -> usize {
        self.goal
    }

    /// `true` if `state` is a wall.
    #[inline]
    pub fn is_wall(&self, state: usize) -> bool {
        self.walls[state]
    }

    /// The free states (start and goal included), in increasing order.
    pub fn free_states(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.walls.len()).filter(|&s| !self.walls[s])
    }

    /// The cell a move leads to, ignoring the goal's terminality: the neighbour in the
    /// direction of `action`, or `state` itself when that neighbour is a wall or off the
    /// grid (or when `action` is not one of the four moves).
    #[inline]
    pub fn move_from(&self, state: usize, action: usize) -> usize {
        let (r, c) = self.cell(state);
        let target = match action {
            Self::UP if r > 0 => state - self.cols,
            Self::DOWN if r + 1 < self.rows => state + self.cols,
            Self::LEFT if c > 0 => state - 1,
            Self::RIGHT if c + 1 < self.cols => state + 1,
            _ => return state,
        };
        if self.walls[target] { state } else { target }
    }

    /// The transition of `action` from `state` (deterministic).
    #[inline]
    fn transition(&self, state: usize, action: usize) -> Step<usize> {
        if state == self.goal {
            return Step {
                next: state,
                reward: 0.0,
                terminal: true,
            };
        }
        let next = self.move_from(state, action);
        let terminal = next == self.goal;
        Step {
            next,
            reward: if terminal { 1.0 } else { 0.0 },
            terminal,
        }
    }

    /// The number of moves from every state to the goal by breadth-first search (`None`
    /// for walls and for cells from which the goal cannot be reached; 0 at the goal).
    pub fn distances_to_goal(&self) -> Vec<Option<usize>> {
        // Moves are symmetric between free neighbours, so the search runs from the goal.
        let mut dist = vec![None; self.walls.len()];
        let mut queue = VecDeque::new();
        dist[self.goal] = Some(0);
        queue.push_back(self.goal);
        while let Some(s) = queue.pop_front() {
            let d = dist[s].unwrap_or(0);
            for a in 0..Self::N_ACTIONS {
                let n = self.move_from(s, a);
                if dist[n].is_none() {
                    dist[n] = Some(d + 1);
                    queue.push_back(n);
                }
            }
        }
        dist
    }

    /// The length of a shortest path from the start to the goal in moves, by
    /// breadth-first search; `None` when the goal cannot be reached.
    pub fn shortest_path_len(&self) -> Option<usize> {
        self.distances_to_goal()[self.start]
    }

    /// The maze with each free cell drawn as an arrow of the action `action_of(state)`
    /// chooses there (`↑ ↓ ← →`, `?` for anything else), `#` for walls and `G` for the
    /// goal. One line per row, no newline after the last.
    ///
    /// ```
    /// use mbrl_envs::GridMaze;
    /// let maze = GridMaze::from_ascii("S.G").unwrap();
    /// assert_eq!(maze.render_policy(|_| GridMaze::RIGHT), "→→G");
    /// ```
    pub fn render_policy(&self, action_of: impl Fn(usize) -> usize) -> String {
        let mut out = String::with_capacity(self.walls.len() * 3 + self.rows);
        for r in 0..self.rows {
            if r > 0 {
                out.push('\n');
            }
            for c in 0..self.cols {
                let s = self.state(r, c);
                out.push(if self.walls[s] {
                    '#'
                } else if s == self.goal {
                    'G'
                } else {
                    match action_of(s) {
                        Self::UP => '↑',
                        Self::DOWN => '↓',
                        Self::LEFT => '←',
                        Self::RIGHT => '→',
                        _ => '?',
                    }
                });
            }
        }
        out
    }
}

impl fmt::Display for GridMaze {
    /// One line per row: `S` start, `G` goal, `#` wall, `.` free; no newline after the
    /// last row. [`GridMaze::from_ascii`] reads it back.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for r in 0..self.rows {
            if r > 0 {
                f.write_str("\n")?;
            }
            for c in 0..self.cols {
                let s = self.state(r, c);
                let ch = if s == self.start {
                    'S'
                } else if s == self.goal {
                    'G'
                } else if self.walls[s] {
                    '#'
                } else {
                    '.'
                };
                write!(f, "{ch}")?;
            }
        }
        Ok(())
    }
}

impl Mdp for GridMaze {
    type State = usize;
    type Action = usize;

    /// The start.
    fn initial_state<R: Rng + ?Sized>(&self, _rng: &mut R) -> usize {
        self.start
    }

    /// One deterministic move (no random draw). From the goal the agent stays, with
    /// reward 0 and `terminal` set.
    fn step<R: Rng + ?Sized>(&self, state: &usize, action: &usize, _rng: &mut R) -> Step<usize> {
        self.transition(*state, *action)
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    fn is_terminal(&self, state: &usize) -> bool {
        *state == self.goal
    }
}

impl FiniteMdp for GridMaze {
    /// `rows * cols`: every cell, walls included.
    fn n_states(&self) -> usize {
        self.walls.len()
    }
    fn n_actions(&self) -> usize {
        Self::N_ACTIONS
    }
}

impl DiscreteActions for GridMaze {
    /// The four moves in every state.
    fn legal_actions(&self, _state: &usize, out: &mut Vec<usize>) {
        out.clear();
        out.extend_from_slice(&[Self::UP, Self::DOWN, Self::LEFT, Self::RIGHT]);
    }
}

impl TabularModel for GridMaze {
    fn branches(&self, state: usize, action: usize, out: &mut Vec<Branch>) {
        out.clear();
        out.push(Branch {
            probability: 1.0,
            step: self.transition(state, action),
        });
    }
}

/// A maze whose walls change once, after `change_at` real steps: the blocking and
/// shortcut mazes of Sutton & Barto (Figures 8.4 and 8.5), on which Dyna-Q+ is compared
/// with Dyna-Q. Both mazes have the same shape, so states mean the same cells in both.
///
/// ```
/// use mbrl_envs::ChangingMaze;
/// let blocking = ChangingMaze::blocking();
/// assert_eq!(blocking.maze_at(999).shortest_path_len(), Some(10));
/// assert_eq!(blocking.maze_at(1000).shortest_path_len(), Some(16));
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ChangingMaze {
    /// The maze during real steps `0..change_at`.
    pub before: GridMaze,
    /// The maze from real step `change_at` on.
    pub after: GridMaze,
    /// The first real step (counted from 0) on which `after` applies.
    pub change_at: u64,
}

impl ChangingMaze {
    /// The change step of the blocking maze, 1000.
    pub const BLOCKING_CHANGE_AT: u64 = 1000;
    /// The change step of the shortcut maze, 3000.
    pub const SHORTCUT_CHANGE_AT: u64 = 3000;

    /// Two mazes of one shape and the step at which the second replaces the first.
    ///
    /// # Errors
    /// Mazes of different sizes.
    pub fn new(before: GridMaze, after: GridMaze, change_at: u64) -> Result<Self> {
        mbrl_core::error::check_dim("after.rows", before.rows, after.rows)?;
        mbrl_core::error::check_dim("after.cols", before.cols, after.cols)?;
        Ok(ChangingMaze {
            before,
            after,
            change_at,
        })
    }

    /// A 6 x 9 maze, start (5, 3), goal (0, 8), with a wall on row 3 over `columns`.
    fn wall_on_row_3(columns: std::ops::RangeInclusive<usize>) -> GridMaze {
        let walls: Vec<(usize, usize)> = columns.map(|c| (3, c)).collect();
        GridMaze::new(6, 9, &walls, (5, 3), (0, 8)).expect("the maze is valid")
    }

    /// The blocking maze (Figure 8.4): the wall on row 3 covers columns 0..=7 (the way
    /// round is on the right, 10 moves) for the first 1000 steps, then columns 1..=8
    /// (the way round is on the left, 16 moves).
    pub fn blocking() -> Self {
        ChangingMaze {
            before: Self::wall_on_row_3(0..=7),
            after: Self::wall_on_row_3(1..=8),
            change_at: Self::BLOCKING_CHANGE_AT,
        }
    }

    /// The shortcut maze (Figure 8.5): the wall on row 3 covers columns 1..=8 (16 moves
    /// round on the left) for the first 3000 steps, then columns 1..=7, opening a
    /// shortcut on the right (10 moves).
    pub fn shortcut() -> Self {
        ChangingMaze {
            before: Self::wall_on_row_3(1..=8),
            after: Self::wall_on_row_3(1..=7),
            change_at: Self::SHORTCUT_CHANGE_AT,
        }
    }

    /// The same mazes with the change at real step `change_at`.
    pub fn with_change_at(self, change_at: u64) -> Self {
        ChangingMaze { change_at, ..self }
    }

    /// The maze in force at real step `real_step` (counted from 0): `before` while
    /// `real_step < change_at`, `after` from then on.
    #[inline]
    pub fn maze_at(&self, real_step: u64) -> &GridMaze {
        if real_step < self.change_at {
            &self.before
        } else {
            &self.after
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_stay_put_at_walls_and_edges() {
        let m = GridMaze::dyna_maze();
        // (2, 1) -> right is the wall (2, 2).
        let s = m.state(2, 1);
        assert_eq!(m.move_from(s, GridMaze::RIGHT), s);
        assert_eq!(m.move_from(s, GridMaze::UP), m.state(1, 1));
        assert_eq!(m.move_from(m.state(5, 8), GridMaze::DOWN), m.state(5, 8));
        assert_eq!(m.move_from(m.state(5, 8), GridMaze::RIGHT), m.state(5, 8));
        assert_eq!(m.move_from(s, 7), s);
        // Entering the goal pays 1 and ends; from the goal nothing more is paid.
        let mut rng = mbrl_core::seed::rng_from_seed(0);
        let step = m.step(&m.state(1, 8), &GridMaze::UP, &mut rng);
        assert_eq!(
            (step.next, step.reward, step.terminal),
            (m.goal(), 1.0, true)
        );
        let step = m.step(&m.goal(), &GridMaze::DOWN, &mut rng);
        assert_eq!((step.reward, step.terminal), (0.0, true));
    }

    #[test]
    fn ascii_round_trip_and_errors() {
        let m = GridMaze::dyna_maze();
        let back = GridMaze::from_ascii(&m.to_string()).unwrap();
        assert_eq!(back, m);
        for (text, needle) in [
            ("S.x\n..G", "'x' at (0, 2)"),
            ("S..\n..G\n.S.", "2 'S' cells"),
            ("S..\n...", "0 'G' cells"),
            ("S..\n..G.", "row 1"),
        ] {
            let e = GridMaze::from_ascii(text).unwrap_err();
            assert!(e.to_string().contains("`ascii`"), "{e}");
            assert!(e.to_string().contains(needle), "{e}");
        }
        assert!(GridMaze::from_ascii("\n  \n").is_err());
    }

    #[test]
    fn constructor_errors_name_the_parameter() {
        let e = GridMaze::new(6, 9, &DYNA_WALLS, (1, 2), (0, 8)).unwrap_err();
        assert!(e.to_string().contains("`start` = (1, 2)"), "{e}");
        let e = GridMaze::new(6, 9, &DYNA_WALLS, (2, 0), (0, 7)).unwrap_err();
        assert!(e.to_string().contains("`goal` = (0, 7)"), "{e}");
        let e = GridMaze::new(6, 9, &[(6, 0)], (2, 0), (0, 8)).unwrap_err();
        assert!(e.to_string().contains("`walls` = (6, 0)"), "{e}");
        let e = GridMaze::new(6, 9, &[], (2, 9), (0, 8)).unwrap_err();
        assert!(e.to_string().contains("`start` = (2, 9)"), "{e}");
        let e = GridMaze::new(6, 9, &[], (2, 0), (2, 0)).unwrap_err();
        assert!(e.to_string().contains("differ from the start"), "{e}");
        assert!(GridMaze::new(0, 9, &[], (0, 0), (0, 1)).is_err());
        let e = GridMaze::dyna_maze().with_discount(1.5).unwrap_err();
        assert!(e.to_string().contains("`discount` = 1.5"), "{e}");
        let e = ChangingMaze::new(
            GridMaze::dyna_maze(),
            GridMaze::scaled_dyna_maze(2).unwrap(),
            5,
        )
        .unwrap_err();
        assert!(e.to_string().contains("after.rows"), "{e}");
    }

    #[test]
    fn policy_rendering_uses_arrows() {
        let m = GridMaze::dyna_maze();
        let d = m.distances_to_goal();
        // Greedy on the distance: the move that decreases it.
        let greedy = |s: usize| {
            (0..4)
                .find(|&a| {
                    let n = m.move_from(s, a);
                    d[n].is_some() && d[n] < d[s]
                })
                .unwrap_or(9)
        };
        let text = m.render_policy(greedy);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 6);
        assert!(lines.iter().all(|l| l.chars().count() == 9));
        assert_eq!(lines[0].chars().nth(8), Some('G'));
        assert_eq!(lines[1].chars().nth(8), Some('↑'));
        assert_eq!(lines[1].chars().nth(2), Some('#'));
        assert!(!text.contains('?'));
    }
}
