//! Two-player, turn-based, deterministic, zero-sum games (tic-tac-toe, connect four).
//!
//! A value of a [`Game`] type *is* a position: cloning it copies the position, and
//! [`Game::play`] advances it by one move. Tree search clones the root position for every
//! simulation, so positions should be small and cheap to copy (bitboards).
//!
//! A finished game has an [`Outcome`]: a win of one [`Player`] or a draw. Seen from a
//! player, its [`Outcome::score`] is `+1` (win), `0` (draw) or `-1` (loss); tree search
//! backs scores up negamax-style, each node from the view of the player who moved into it.
//!
//! ```
//! use mbrl_core::game::{Game, Outcome, Player};
//!
//! /// Nim with one heap: take 1 or 2; who takes the last stone wins.
//! #[derive(Clone, Debug)]
//! struct Nim { stones: u8, to_move: Player, last: Option<Player> }
//!
//! impl Game for Nim {
//!     type Move = u8;
//!     fn to_move(&self) -> Player { self.to_move }
//!     fn legal_moves(&self, out: &mut Vec<u8>) {
//!         out.clear();
//!         out.extend((1..=2).filter(|&k| k <= self.stones));
//!     }
//!     fn play(&mut self, mv: u8) {
//!         self.stones -= mv;
//!         self.last = Some(self.to_move);
//!         self.to_move = self.to_move.opponent();
//!     }
//!     fn outcome(&self) -> Option<Outcome> {
//!         (self.stones == 0).then(|| Outcome::Win(self.last.unwrap()))
//!     }
//! }
//!
//! let mut g = Nim { stones: 3, to_move: Player::First, last: None };
//! g.play(2);
//! g.play(1);
//! assert_eq!(g.outcome(), Some(Outcome::Win(Player::Second)));
//! assert_eq!(g.outcome().unwrap().score(Player::First), -1.0);
//! assert!(g.try_play(1).is_err()); // the game is over
//! ```

use std::fmt::Debug;

use crate::error::{Error, Result};

/// One of the two players. `First` moves first (X in tic-tac-toe).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Player {
    /// The player who moves first.
    First,
    /// The player who moves second.
    Second,
}

impl Player {
    /// The other player.
    #[inline]
    pub fn opponent(self) -> Player {
        match self {
            Player::First => Player::Second,
            Player::Second => Player::First,
        }
    }

    /// `0` for `First`, `1` for `Second`: an index into per-player arrays.
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }
}

/// How a finished game ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Outcome {
    /// The given player won.
    Win(Player),
    /// Nobody won.
    Draw,
}

impl Outcome {
    /// The outcome from `player`'s view: `+1` win, `0` draw, `-1` loss.
    #[inline]
    pub fn score(self, player: Player) -> f64 {
        match self {
            Outcome::Draw => 0.0,
            Outcome::Win(p) if p == player => 1.0,
            Outcome::Win(_) => -1.0,
        }
    }

    /// The outcome from `player`'s view rescaled to `[0, 1]`: win 1, draw 1/2, loss 0.
    #[inline]
    pub fn unit_score(self, player: Player) -> f64 {
        0.5 * (self.score(player) + 1.0)
    }

    /// `true` if `player` lost.
    pub fn is_loss_for(self, player: Player) -> bool {
        matches!(self, Outcome::Win(p) if p != player)
    }
}

/// A position of a two-player, alternating-move, deterministic, zero-sum game.
///
/// Implementations keep `play` fast and unchecked: it assumes a legal move of a game in
/// progress (tree search only plays moves that `legal_moves` gave). [`Game::try_play`]
/// is the checked form for user input.
pub trait Game: Clone {
    /// A move. Small and `Copy`: trees store one per edge.
    type Move: Copy + Eq + Debug;

    /// The player whose turn it is.
    fn to_move(&self) -> Player;

    /// Clears `out` and fills it with the legal moves (empty when the game is over).
    fn legal_moves(&self, out: &mut Vec<Self::Move>);

    /// Plays a legal move of the player to move. Behaviour for an illegal move or a
    /// finished game is unspecified (it must not be undefined, but may panic).
    fn play(&mut self, mv: Self::Move);

    /// `Some` once the game is over, `None` while it is in progress.
    fn outcome(&self) -> Option<Outcome>;

    /// `true` once the game is over.
    fn is_over(&self) -> bool {
        self.outcome().is_some()
    }

    /// Plays `mv` after checking that the game is in progress and the move is legal.
    ///
    /// # Errors
    /// [`Error::TerminalState`] if the game is over, [`Error::IllegalMove`] if `mv` is not
    /// among [`Game::legal_moves`].
    fn try_play(&mut self, mv: Self::Move) -> Result<()> {
        if let Some(outcome) = self.outcome() {
            return Err(Error::TerminalState(format!(
                "the game is over ({outcome:?})"
            )));
        }
        let mut moves = Vec::new();
        self.legal_moves(&mut moves);
        if !moves.contains(&mv) {
            return Err(Error::IllegalMove(format!(
                "{mv:?} is not legal here; legal moves: {moves:?}"
            )));
        }
        self.play(mv);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_are_antisymmetric() {
        for outcome in [
            Outcome::Win(Player::First),
            Outcome::Win(Player::Second),
            Outcome::Draw,
        ] {
            assert_eq!(outcome.score(Player::First), -outcome.score(Player::Second));
            let u = outcome.unit_score(Player::First) + outcome.unit_score(Player::Second);
            assert_eq!(u, 1.0);
        }
        assert!(Outcome::Win(Player::Second).is_loss_for(Player::First));
        assert!(!Outcome::Draw.is_loss_for(Player::First));
        assert_eq!(Player::First.opponent().opponent(), Player::First);
        assert_eq!(Player::Second.index(), 1);
    }
}
