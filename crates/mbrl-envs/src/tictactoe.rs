//! Tic-tac-toe on bitboards.
//!
//! The cells are numbered 1..=9 row by row, and a move is the number of the cell:
//!
//! ```text
//!      1 | 2 | 3
//!     ---+---+---
//!      4 | 5 | 6
//!     ---+---+---
//!      7 | 8 | 9
//! ```
//!
//! A position is two 9-bit masks, one per player (bit `k - 1` set when cell `k` holds that
//! player's mark), and the player to move: 6 bytes, `Copy`, so a tree search clones it
//! for free. A player has won when one of the eight lines (three rows, three columns,
//! two diagonals) is a subset of its mask, `mask & line == line`; the game is drawn when
//! all nine cells are full without a line. [`Player::First`] plays X and moves first.
//!
//! From the empty board, 5,478 distinct positions are reachable (958 of them terminal),
//! and perfect play by both sides draws (value 0): the figures the tests of this crate
//! check by exhaustive enumeration and minimax (von Neumann & Morgenstern, 1944, for
//! minimax; the position counts are the classical enumeration, e.g. Schaefer's).
//!
//! ```
//! use mbrl_envs::TicTacToe;
//! use mbrl_core::game::{Game, Outcome, Player};
//!
//! // X takes the top row while O plays 4 and 5.
//! let game = TicTacToe::from_moves(&[1, 4, 2, 5, 3]).unwrap();
//! assert_eq!(game.outcome(), Some(Outcome::Win(Player::First)));
//! assert_eq!(
//!     game.to_string(),
//!     " X | X | X \n---+---+---\n O | O | 6 \n---+---+---\n 7 | 8 | 9 "
//! );
//! assert!(TicTacToe::from_moves(&[5, 5]).is_err()); // cell 5 is taken
//! ```

use std::fmt;

use mbrl_core::error::{Error, Result};
use mbrl_core::game::{Game, Outcome, Player};

/// The eight lines of three, as masks over bits 0..9 (bit `k - 1` is cell `k`).
pub const LINES: [u16; 8] = [
    0b000_000_111, // row 1: cells 1 2 3
    0b000_111_000, // row 2
    0b111_000_000, // row 3
    0b001_001_001, // column 1: cells 1 4 7
    0b010_010_010, // column 2
    0b100_100_100, // column 3
    0b100_010_001, // diagonal 1 5 9
    0b001_010_100, // diagonal 3 5 7
];

/// All nine cells.
const FULL: u16 = 0b111_111_111;

/// A tic-tac-toe position; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TicTacToe {
    /// The marks of `Player::First` (X) and `Player::Second` (O).
    masks: [u16; 2],
    to_move: Player,
    outcome: Option<Outcome>,
}

impl Default for TicTacToe {
    fn default() -> Self {
        TicTacToe::new()
    }
}

impl TicTacToe {
    /// The empty board, X to move.
    pub fn new() -> Self {
        TicTacToe {
            masks: [0, 0],
            to_move: Player::First,
            outcome: None,
        }
    }

    /// The position after playing `moves` (cells 1..=9) from the empty board.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `moves`, naming the offending move and its index,
    /// when a cell is outside 1..=9, already taken, or played after the game ended.
    ///
    /// ```
    /// use mbrl_envs::TicTacToe;
    /// let e = TicTacToe::from_moves(&[1, 2, 1]).unwrap_err();
    /// assert!(e.to_string().contains("move 1 at index 2"), "{e}");
    /// assert!(TicTacToe::from_moves(&[10]).is_err());
    /// ```
    pub fn from_moves(moves: &[u8]) -> Result<Self> {
        let mut game = TicTacToe::new();
        for (i, &mv) in moves.iter().enumerate() {
            let problem = if !(1..=9).contains(&mv) {
                Some("is not a cell: cells are numbered 1..=9".to_string())
            } else if let Some(outcome) = game.outcome {
                Some(format!("comes after the game ended ({outcome:?})"))
            } else if game.occupied() & (1 << (mv - 1)) != 0 {
                Some(format!("plays cell {mv}, which is already taken"))
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(Error::invalid(
                    "moves",
                    format!("{moves:?}"),
                    format!("move {mv} at index {i} {problem}"),
                ));
            }
            game.play(mv);
        }
        Ok(game)
    }

    /// The mark in cell `cell` (1..=9): `Some(player)` or `None` when empty (or when
    /// `cell` is not a cell).
    pub fn cell(&self, cell: u8) -> Option<Player> {
        if !(1..=9).contains(&cell) {
            return None;
        }
        let bit = 1u16 << (cell - 1);
        if self.masks[0] & bit != 0 {
            Some(Player::First)
        } else if self.masks[1] & bit != 0 {
            Some(Player::Second)
        } else {
            None
        }
    }

    /// The mask of `player`'s marks (bit `k - 1` for cell `k`).
    pub fn mask(&self, player: Player) -> u16 {
        self.masks[player.index()]
    }

    /// The mask of the occupied cells.
    #[inline]
    pub fn occupied(&self) -> u16 {
        self.masks[0] | self.masks[1]
    }

    /// The number of marks on the board.
    pub fn n_moves(&self) -> u32 {
        self.occupied().count_ones()
    }

    /// A number in `0..2^18` that identifies the position (X's mask, then O's), for
    /// tables and transposition maps.
    pub fn key(&self) -> u32 {
        u32::from(self.masks[0]) | (u32::from(self.masks[1]) << 9)
    }

    /// `true` if `mask` holds a line of three.
    #[inline]
    pub fn has_line(mask: u16) -> bool {
        for &line in &LINES {
            if mask & line == line {
                return true;
            }
        }
        false
    }
}

impl Game for TicTacToe {
    type Move = u8;

    #[inline]
    fn to_move(&self) -> Player {
        self.to_move
    }

    /// The empty cells in increasing order; none once the game is over.
    fn legal_moves(&self, out: &mut Vec<u8>) {
        out.clear();
        if self.outcome.is_some() {
            return;
        }
        let mut free = !self.occupied() & FULL;
        while free != 0 {
            out.push(free.trailing_zeros() as u8 + 1);
            free &= free - 1;
        }
    }

    /// Marks cell `mv` (1..=9) for the player to move. Panics (in debug builds) on an
    /// occupied cell or a finished game; use [`Game::try_play`] for unchecked input.
    #[inline]
    fn play(&mut self, mv: u8) {
        debug_assert!((1..=9).contains(&mv), "cell {mv} outside 1..=9");
        debug_assert!(self.outcome.is_none(), "the game is over");
        let bit = 1u16 << (mv - 1);
        debug_assert!(self.occupied() & bit == 0, "cell {mv} is taken");
        let p = self.to_move;
        let mask = self.masks[p.index()] | bit;
        self.masks[p.index()] = mask;
        if Self::has_line(mask) {
            self.outcome = Some(Outcome::Win(p));
        } else if self.occupied() == FULL {
            self.outcome = Some(Outcome::Draw);
        }
        self.to_move = p.opponent();
    }

    #[inline]
    fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }
}

impl fmt::Display for TicTacToe {
    /// Three rows like ` X | 2 | 3 ` separated by `---+---+---`; an empty cell shows its
    /// number. No newline after the last row.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for row in 0..3u8 {
            if row > 0 {
                f.write_str("\n---+---+---\n")?;
            }
            for col in 0..3u8 {
                let cell = 3 * row + col + 1;
                let mark = match self.cell(cell) {
                    Some(Player::First) => 'X',
                    Some(Player::Second) => 'O',
                    None => char::from(b'0' + cell),
                };
                if col > 0 {
                    f.write_str("|")?;
                }
                write!(f, " {mark} ")?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_position_is_six_bytes() {
        assert_eq!(std::mem::size_of::<TicTacToe>(), 6);
    }

    #[test]
    fn lines_are_the_eight_triples() {
        // Each line has three cells, each cell is on the expected number of lines
        // (corners 3, edges 2, centre 4).
        assert!(LINES.iter().all(|l| l.count_ones() == 3));
        let on = |cell: u8| {
            LINES
                .iter()
                .filter(|&&l| l & (1 << (cell - 1)) != 0)
                .count()
        };
        assert_eq!(
            (1..=9).map(on).collect::<Vec<_>>(),
            [3, 2, 3, 2, 4, 2, 3, 2, 3]
        );
    }

    #[test]
    fn column_and_diagonal_wins_and_a_draw() {
        let g = TicTacToe::from_moves(&[2, 1, 3, 4, 5, 7]).unwrap();
        assert_eq!(g.outcome(), Some(Outcome::Win(Player::Second)));
        let g = TicTacToe::from_moves(&[3, 1, 5, 2, 7]).unwrap();
        assert_eq!(g.outcome(), Some(Outcome::Win(Player::First)));
        // X O X / X O O / O X X: full, no line.
        let g = TicTacToe::from_moves(&[1, 2, 3, 5, 4, 6, 8, 7, 9]).unwrap();
        assert_eq!(g.outcome(), Some(Outcome::Draw));
        let mut moves = Vec::new();
        g.legal_moves(&mut moves);
        assert!(moves.is_empty());
    }

    #[test]
    fn errors_name_moves_index_and_reason() {
        let e = TicTacToe::from_moves(&[1, 4, 2, 5, 3, 6]).unwrap_err();
        assert!(e.to_string().contains("`moves`"), "{e}");
        assert!(
            e.to_string().contains("move 6 at index 5 comes after"),
            "{e}"
        );
        let e = TicTacToe::from_moves(&[0]).unwrap_err();
        assert!(
            e.to_string().contains("move 0 at index 0 is not a cell"),
            "{e}"
        );
        let e = TicTacToe::from_moves(&[5, 5]).unwrap_err();
        assert!(e.to_string().contains("already taken"), "{e}");
    }

    #[test]
    fn legal_moves_are_the_empty_cells_and_key_is_injective_on_small_cases() {
        let g = TicTacToe::from_moves(&[5, 1]).unwrap();
        let mut moves = Vec::new();
        g.legal_moves(&mut moves);
        assert_eq!(moves, [2, 3, 4, 6, 7, 8, 9]);
        assert_eq!(g.to_move(), Player::First);
        assert_eq!(g.n_moves(), 2);
        assert_ne!(
            TicTacToe::from_moves(&[1, 2]).unwrap().key(),
            TicTacToe::from_moves(&[2, 1]).unwrap().key()
        );
        assert_eq!(g.cell(5), Some(Player::First));
        assert_eq!(g.cell(1), Some(Player::Second));
        assert_eq!(g.cell(0), None);
    }
}
