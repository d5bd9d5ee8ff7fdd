//! Helpers shared by the integration tests: a perfect tic-tac-toe player (memoised
//! negamax over all positions), match loops.

#![allow(dead_code)]

use mbrl_core::game::{Game, Outcome, Player};
use mbrl_envs::TicTacToe;
use rand::{Rng, RngExt};

/// Exact negamax values of every tic-tac-toe position, from the player to move:
/// +1 win, 0 draw, -1 loss; indexed by `TicTacToe::key`.
pub struct Perfect {
    values: Vec<i8>,
}

const UNKNOWN: i8 = i8::MIN;

impl Perfect {
    pub fn new() -> Self {
        let mut p = Perfect {
            values: vec![UNKNOWN; 1 << 18],
        };
        p.value(&TicTacToe::new());
        p
    }

    /// The value of `g` for the player to move.
    pub fn value(&mut self, g: &TicTacToe) -> i8 {
        let k = g.key() as usize;
        if self.values[k] != UNKNOWN {
            return self.values[k];
        }
        let v = match g.outcome() {
            Some(o) => o.score(g.to_move()) as i8,
            None => {
                let mut moves = Vec::new();
                g.legal_moves(&mut moves);
                moves
                    .iter()
                    .map(|&m| {
                        let mut h = *g;
                        h.play(m);
                        -self.value(&h)
                    })
                    .max()
                    .unwrap()
            }
        };
        self.values[k] = v;
        v
    }

    /// The optimal moves of `g`.
    pub fn best_moves(&mut self, g: &TicTacToe) -> Vec<u8> {
        let mut moves = Vec::new();
        g.legal_moves(&mut moves);
        let vals: Vec<i8> = moves
            .iter()
            .map(|&m| {
                let mut h = *g;
                h.play(m);
                -self.value(&h)
            })
            .collect();
        let best = *vals.iter().max().unwrap();
        moves
            .into_iter()
            .zip(vals)
            .filter(|&(_, v)| v == best)
            .map(|(m, _)| m)
            .collect()
    }

    /// A uniformly random optimal move.
    pub fn play<R: Rng + ?Sized>(&mut self, g: &TicTacToe, rng: &mut R) -> u8 {
        let best = self.best_moves(g);
        best[rng.random_range(0..best.len())]
    }
}

/// A uniformly random legal move.
pub fn random_move<G: Game, R: Rng + ?Sized>(g: &G, rng: &mut R) -> G::Move {
    let mut moves = Vec::new();
    g.legal_moves(&mut moves);
    moves[rng.random_range(0..moves.len())]
}

/// Plays one game from the empty board; `choose(player, position)` picks the moves.
pub fn play_game<G: Game>(mut g: G, mut choose: impl FnMut(Player, &G) -> G::Move) -> Outcome {
    loop {
        if let Some(o) = g.outcome() {
            return o;
        }
        let mv = choose(g.to_move(), &g);
        g.play(mv);
    }
}

/// Wins, draws and losses of `me` over `outcomes`.
pub fn tally(outcomes: &[Outcome], me: Player) -> (usize, usize, usize) {
    let w = outcomes.iter().filter(|o| **o == Outcome::Win(me)).count();
    let d = outcomes.iter().filter(|o| **o == Outcome::Draw).count();
    (w, d, outcomes.len() - w - d)
}
