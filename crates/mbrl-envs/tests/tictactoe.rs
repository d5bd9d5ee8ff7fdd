//! Tic-tac-toe: the classical counts of reachable positions, and the game value by
//! exhaustive minimax.

use std::collections::{HashMap, HashSet};

use mbrl_core::game::{Game, Player};
use mbrl_envs::TicTacToe;

fn reachable(from: TicTacToe, seen: &mut HashSet<TicTacToe>) {
    if !seen.insert(from) {
        return;
    }
    let mut moves = Vec::new();
    from.legal_moves(&mut moves);
    for mv in moves {
        let mut next = from;
        next.play(mv);
        reachable(next, seen);
    }
}

#[test]
fn there_are_5478_reachable_positions_958_of_them_terminal() {
    let mut seen = HashSet::new();
    reachable(TicTacToe::new(), &mut seen);
    assert_eq!(seen.len(), 5478);
    assert_eq!(seen.iter().filter(|g| g.is_over()).count(), 958);
    // The key identifies a position: as many keys as positions.
    let keys: HashSet<u32> = seen.iter().map(|g| g.key()).collect();
    assert_eq!(keys.len(), 5478);
}

/// Negamax value from the view of the player to move, memoised on the position key.
fn negamax(g: TicTacToe, memo: &mut HashMap<u32, f64>) -> f64 {
    if let Some(outcome) = g.outcome() {
        return outcome.score(g.to_move());
    }
    if let Some(&v) = memo.get(&g.key()) {
        return v;
    }
    let mut moves = Vec::new();
    g.legal_moves(&mut moves);
    let mut best = f64::NEG_INFINITY;
    for mv in moves {
        let mut next = g;
        next.play(mv);
        best = best.max(-negamax(next, memo));
    }
    memo.insert(g.key(), best);
    best
}

#[test]
fn minimax_value_of_the_empty_board_is_a_draw() {
    let mut memo = HashMap::new();
    assert_eq!(negamax(TicTacToe::new(), &mut memo), 0.0);
    // Known values: after X takes a corner and O an adjacent edge, X wins; and X to
    // move with two in a row and the third cell free wins at once.
    let g = TicTacToe::from_moves(&[1, 2]).unwrap();
    assert_eq!(negamax(g, &mut memo), 1.0);
    // O's only non-losing reply to a corner opening is the centre.
    let mut moves = Vec::new();
    TicTacToe::from_moves(&[1]).unwrap().legal_moves(&mut moves);
    let drawing: Vec<u8> = moves
        .into_iter()
        .filter(|&mv| {
            let mut g = TicTacToe::from_moves(&[1]).unwrap();
            g.play(mv);
            negamax(g, &mut memo) == 0.0
        })
        .collect();
    assert_eq!(drawing, [5]);
    assert_eq!(g.to_move(), Player::First);
}

#[test]
fn display_draws_the_board_with_cell_numbers() {
    let g = TicTacToe::from_moves(&[1, 5, 9]).unwrap();
    let expected = " X | 2 | 3 \n---+---+---\n 4 | O | 6 \n---+---+---\n 7 | 8 | X ";
    assert_eq!(g.to_string(), expected);
}
