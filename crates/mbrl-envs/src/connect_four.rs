//! Connect four on bitboards.
//!
//! Seven columns of six rows; a move drops a disc into a column, numbered 1..=7 from the
//! left, and the disc falls to the lowest empty row. Whoever first has four discs in a
//! line (horizontal, vertical or diagonal) wins; a full board without a line is a draw.
//! [`Player::First`] plays X and moves first.
//!
//! The board is the usual 7 x (6 + 1) bit layout (Tromp; Pons, *Solving Connect 4*,
//! 2015): column `c` (0-based) owns bits `7c .. 7c + 6`, row 0 at the bottom, and the
//! seventh bit of every column stays empty as a sentinel so that shifts never carry a
//! line from one column into the next:
//!
//! ```text
//!      6 13 20 27 34 41 48     <- sentinel row, always 0
//!      5 12 19 26 33 40 47
//!      4 11 18 25 32 39 46
//!      3 10 17 24 31 38 45
//!      2  9 16 23 30 37 44
//!      1  8 15 22 29 36 43
//!      0  7 14 21 28 35 42     <- row 0 (bottom)
//! ```
//!
//! A mask `b` (one `u64` per player) holds four in a line of direction `d` (1 vertical,
//! 7 horizontal, 8 and 6 the two diagonals) iff `m & (m >> 2d) != 0` with `m = b & (b >> d)`.
//! The column heights are kept beside the masks, so a move is a shift and an or.
//!
//! ```
//! use mbrl_envs::ConnectFour;
//! use mbrl_core::game::{Game, Outcome, Player};
//!
//! // X stacks four discs in column 4 while O plays column 5.
//! let game = ConnectFour::from_moves("4545454").unwrap();
//! assert_eq!(game.outcome(), Some(Outcome::Win(Player::First)));
//! assert_eq!(game.cell(4, 1), Some(Player::First));
//! assert_eq!(game.cell(5, 3), Some(Player::Second));
//! assert!(ConnectFour::from_moves("48").is_err()); // there is no column 8
//! ```

use std::fmt;

use mbrl_core::error::{Error, Result};
use mbrl_core::game::{Game, Outcome, Player};

/// The number of columns.
pub const COLUMNS: usize = 7;
/// The number of rows.
pub const ROWS: usize = 6;
/// Bits per column: the rows and one sentinel.
const STRIDE: usize = ROWS + 1;
/// The bottom cell of every column.
const BOTTOM: u64 = {
    let mut b = 0u64;
    let mut c = 0;
    while c < COLUMNS {
        b |= 1 << (c * STRIDE);
        c += 1;
    }
    b
};
/// Every playable cell (no sentinels).
const BOARD: u64 = BOTTOM * ((1 << ROWS) - 1);

/// A connect-four position; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ConnectFour {
    /// The discs of `Player::First` (X) and `Player::Second` (O).
    masks: [u64; 2],
    /// The number of discs in each column.
    heights: [u8; COLUMNS],
    /// The number of discs on the board.
    n_moves: u8,
    outcome: Option<Outcome>,
}

impl Default for ConnectFour {
    fn default() -> Self {
        ConnectFour::new()
    }
}

impl ConnectFour {
    /// The empty board, X to move.
    pub fn new() -> Self {
        ConnectFour {
            masks: [0, 0],
            heights: [0; COLUMNS],
            n_moves: 0,
            outcome: None,
        }
    }

    /// The position after the moves of a string of column digits, e.g. `"4455"`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `moves`, naming the offending move and its index,
    /// for a character that is not a digit 1..=7, a move into a full column, or a move
    /// after the game ended.
    ///
    /// ```
    /// use mbrl_envs::ConnectFour;
    /// let e = ConnectFour::from_moves("1111111").unwrap_err();
    /// assert!(e.to_string().contains("move '1' at index 6: column 1 is full"), "{e}");
    /// ```
    pub fn from_moves(moves: &str) -> Result<Self> {
        let mut game = ConnectFour::new();
        for (i, ch) in moves.chars().enumerate() {
            let bad = |problem: String| {
                Error::invalid(
                    "moves",
                    format!("{moves:?}"),
                    format!("move '{ch}' at index {i}: {problem}"),
                )
            };
            let column = match ch.to_digit(10) {
                Some(d @ 1..=7) => d as u8,
                _ => return Err(bad("columns are the digits 1..=7".into())),
            };
            if let Some(outcome) = game.outcome {
                return Err(bad(format!("the game has already ended ({outcome:?})")));
            }
            if !game.can_play(column) {
                return Err(bad(format!("column {column} is full")));
            }
            game.play(column);
        }
        Ok(game)
    }

    /// `true` if a disc can be dropped into `column` (1..=7): the column exists and is
    /// not full. (It does not look at whether the game is over.)
    #[inline]
    pub fn can_play(&self, column: u8) -> bool {
        (1..=COLUMNS as u8).contains(&column)
            && (self.heights[usize::from(column - 1)] as usize) < ROWS
    }

    /// The disc at `column` (1..=7 from the left) and `row` (1..=6 from the bottom), or
    /// `None` for an empty cell or a cell off the board.
    pub fn cell(&self, column: u8, row: u8) -> Option<Player> {
        if !(1..=COLUMNS as u8).contains(&column) || !(1..=ROWS as u8).contains(&row) {
            return None;
        }
        let bit = 1u64 << (usize::from(column - 1) * STRIDE + usize::from(row - 1));
        if self.masks[0] & bit != 0 {
            Some(Player::First)
        } else if self.masks[1] & bit != 0 {
            Some(Player::Second)
        } else {
            None
        }
    }

    /// The number of discs in `column` (1..=7); 0 for a column off the board.
    pub fn height(&self, column: u8) -> usize {
        match column {
            1..=7 => usize::from(self.heights[usize::from(column - 1)]),
            _ => 0,
        }
    }

    /// The number of discs on the board.
    pub fn n_moves(&self) -> usize {
        usize::from(self.n_moves)
    }

    /// The bitboard of `player`'s discs (layout in the [module docs](self)).
    pub fn mask(&self, player: Player) -> u64 {
        self.masks[player.index()]
    }

    /// A key that identifies the position: the mover's discs plus the occupied cells
    /// plus the bottom row (Pons' key; unique because the player to move follows from
    /// the number of discs).
    pub fn key(&self) -> u64 {
        let occupied = self.masks[0] | self.masks[1];
        self.masks[self.to_move().index()] + occupied + BOTTOM
    }

    /// `true` if the bitboard `b` holds four in a line in any of the four directions.
    #[inline]
    pub fn has_four(b: u64) -> bool {
        // Vertical (1), horizontal (7), diagonal / (8), diagonal \ (6).
        for d in [1, STRIDE, STRIDE + 1, STRIDE - 1] {
            let m = b & (b >> d);
            if m & (m >> (2 * d)) != 0 {
                return true;
            }
        }
        false
    }
}

impl Game for ConnectFour {
    type Move = u8;

    #[inline]
    fn to_move(&self) -> Player {
        if self.n_moves.is_multiple_of(2) {
            Player::First
        } else {
            Player::Second
        }
    }

    /// The columns that are not full, 1..=7 in increasing order; none once the game is
    /// over.
    fn legal_moves(&self, out: &mut Vec<u8>) {
        out.clear();
        if self.outcome.is_some() {
            return;
        }
        out.extend((1..=COLUMNS as u8).filter(|&c| self.can_play(c)));
    }

    /// Drops a disc of the player to move into `column` (1..=7). Panics (in debug builds)
    /// on a full column or a finished game; use [`Game::try_play`] or
    /// [`ConnectFour::from_moves`] for unchecked input.
    #[inline]
    fn play(&mut self, column: u8) {
        debug_assert!(self.outcome.is_none(), "the game is over");
        debug_assert!(
            self.can_play(column),
            "column {column} is full or off the board"
        );
        let c = usize::from(column - 1);
        let bit = 1u64 << (c * STRIDE + usize::from(self.heights[c]));
        let p = self.to_move();
        let mask = self.masks[p.index()] | bit;
        self.masks[p.index()] = mask;
        self.heights[c] += 1;
        self.n_moves += 1;
        if Self::has_four(mask) {
            self.outcome = Some(Outcome::Win(p));
        } else if (self.masks[0] | self.masks[1]) == BOARD {
            self.outcome = Some(Outcome::Draw);
        }
    }

    #[inline]
    fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }
}

impl fmt::Display for ConnectFour {
    /// Six rows from the top, `X`, `O` or `.` per cell separated by spaces, then the
    /// column numbers. No newline after the last line.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for row in (1..=ROWS as u8).rev() {
            for column in 1..=COLUMNS as u8 {
                let mark = match self.cell(column, row) {
                    Some(Player::First) => 'X',
                    Some(Player::Second) => 'O',
                    None => '.',
                };
                if column > 1 {
                    f.write_str(" ")?;
                }
                write!(f, "{mark}")?;
            }
            f.write_str("\n")?;
        }
        f.write_str("1 2 3 4 5 6 7")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_position_is_32_bytes() {
        assert_eq!(std::mem::size_of::<ConnectFour>(), 32);
    }

    #[test]
    fn board_constants() {
        assert_eq!(BOARD.count_ones(), 42);
        assert_eq!(BOTTOM.count_ones(), 7);
        // No playable bit in a sentinel row.
        for c in 0..COLUMNS {
            assert_eq!(BOARD & (1 << (c * STRIDE + ROWS)), 0);
        }
    }

    #[test]
    fn a_line_does_not_wrap_from_the_top_of_one_column_to_the_next() {
        // Bits 4, 5 of column 1 and 0, 1 of column 2 would be four in a row without the
        // sentinel; with it they are not adjacent.
        let b: u64 = (1 << 4) | (1 << 5) | (1 << 7) | (1 << 8);
        assert!(!ConnectFour::has_four(b));
        // A horizontal line along the top row that does not exist: columns 5, 6, 7 and
        // the "eighth" column would be bits off the board.
        let top = |c: usize| 1u64 << (c * STRIDE + ROWS - 1);
        assert!(!ConnectFour::has_four(top(4) | top(5) | top(6)));
        assert!(ConnectFour::has_four(top(3) | top(4) | top(5) | top(6)));
    }

    #[test]
    fn draw_when_the_board_fills_without_a_line() {
        // Columns 1, 2, 5, 6 read X O X O X O from the bottom, columns 3, 4, 7 read
        // O X O X O X: rows alternate in pairs (X X O O X X O), columns alternate, and
        // diagonals change colour every two steps, so no line of four exists. Columns of
        // the two kinds are filled in pairs (a b b a ...) to keep the turn order.
        let moves = "133113311331244224422442577557755775666666";
        let g = ConnectFour::from_moves(moves).unwrap();
        assert_eq!(g.n_moves(), 42);
        assert_eq!(g.outcome(), Some(Outcome::Draw));
        assert_eq!(g.cell(1, 1), Some(Player::First));
        assert_eq!(g.cell(3, 1), Some(Player::Second));
        let mut moves = vec![1];
        g.legal_moves(&mut moves);
        assert!(moves.is_empty());
    }
}
