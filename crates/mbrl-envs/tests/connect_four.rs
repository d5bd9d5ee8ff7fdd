//! Connect four: wins in every direction, full columns, move strings, and the bitboard
//! win test against a naive scan of the grid.

use mbrl_core::game::{Game, Outcome, Player};
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::ConnectFour;
use rand::RngExt;

/// Four in a line by scanning every cell and direction of the grid (the reference).
fn naive_winner(g: &ConnectFour) -> Option<Player> {
    let at = |c: i32, r: i32| {
        if (1..=7).contains(&c) && (1..=6).contains(&r) {
            g.cell(c as u8, r as u8)
        } else {
            None
        }
    };
    for c in 1..=7 {
        for r in 1..=6 {
            let Some(p) = at(c, r) else { continue };
            for (dc, dr) in [(1, 0), (0, 1), (1, 1), (1, -1)] {
                if (1..4).all(|k| at(c + k * dc, r + k * dr) == Some(p)) {
                    return Some(p);
                }
            }
        }
    }
    None
}

fn won_on_last_move(moves: &str, winner: Player) {
    let g = ConnectFour::from_moves(moves).unwrap();
    assert_eq!(g.outcome(), Some(Outcome::Win(winner)), "{moves}\n{g}");
    let before = ConnectFour::from_moves(&moves[..moves.len() - 1]).unwrap();
    assert_eq!(before.outcome(), None, "{moves} ended early");
    assert_eq!(naive_winner(&g), Some(winner));
}

#[test]
fn wins_along_rows_columns_and_both_diagonals_are_found() {
    won_on_last_move("1122334", Player::First); // bottom row, columns 1..=4
    won_on_last_move("71122334", Player::Second); // O's bottom row
    won_on_last_move("4545454", Player::First); // column 4
    won_on_last_move("12234334744", Player::First); // (1,1) (2,2) (3,3) (4,4): /
    won_on_last_move("76654554144", Player::First); // (7,1) (6,2) (5,3) (4,4): \
}

#[test]
fn bitboard_wins_agree_with_a_naive_scan_over_random_games() {
    let mut rng = rng_from_seed(17);
    let mut moves = Vec::new();
    let (mut wins, mut draws) = (0, 0);
    for _ in 0..2000 {
        let mut g = ConnectFour::new();
        loop {
            let naive = naive_winner(&g);
            match g.outcome() {
                Some(Outcome::Win(p)) => {
                    assert_eq!(naive, Some(p), "\n{g}");
                    wins += 1;
                    break;
                }
                Some(Outcome::Draw) => {
                    assert_eq!(naive, None);
                    assert_eq!(g.n_moves(), 42);
                    draws += 1;
                    break;
                }
                None => assert_eq!(naive, None, "missed a win:\n{g}"),
            }
            g.legal_moves(&mut moves);
            let mv = moves[rng.random_range(0..moves.len())];
            g.play(mv);
        }
    }
    assert_eq!(wins + draws, 2000);
    assert!(wins > 1900, "random play rarely draws: {wins} wins");
}

#[test]
fn a_full_column_is_not_a_legal_move() {
    let g = ConnectFour::from_moves("444444").unwrap();
    assert_eq!(g.height(4), 6);
    assert!(!g.can_play(4));
    let mut moves = Vec::new();
    g.legal_moves(&mut moves);
    assert_eq!(moves, [1, 2, 3, 5, 6, 7]);
    let mut h = g;
    assert!(h.try_play(4).is_err());
    assert_eq!(h, g);
    let e = ConnectFour::from_moves("4444444").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("`moves`"), "{msg}");
    assert!(
        msg.contains("move '4' at index 6: column 4 is full"),
        "{msg}"
    );
}

#[test]
fn moves_4455_leave_the_expected_board() {
    let g = ConnectFour::from_moves("4455").unwrap();
    assert_eq!(g.cell(4, 1), Some(Player::First));
    assert_eq!(g.cell(4, 2), Some(Player::Second));
    assert_eq!(g.cell(5, 1), Some(Player::First));
    assert_eq!(g.cell(5, 2), Some(Player::Second));
    let discs = (1..=7)
        .flat_map(|c| (1..=6).map(move |r| (c, r)))
        .filter(|&(c, r)| g.cell(c, r).is_some())
        .count();
    assert_eq!(discs, 4);
    assert_eq!(g.to_move(), Player::First);
    assert_eq!(g.outcome(), None);
    let expected = "\
. . . . . . .
. . . . . . .
. . . . . . .
. . . . . . .
. . . O O . .
. . . X X . .
1 2 3 4 5 6 7";
    assert_eq!(g.to_string(), expected);
}

#[test]
fn bad_move_strings_are_errors_naming_the_move_and_its_index() {
    for (moves, needle) in [
        ("408", "move '0' at index 1"),
        ("8", "move '8' at index 0"),
        ("44a", "move 'a' at index 2"),
        (
            "11223344",
            "move '4' at index 7: the game has already ended",
        ),
    ] {
        let e = ConnectFour::from_moves(moves).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("`moves`") && msg.contains(needle), "{msg}");
    }
    assert!(ConnectFour::from_moves("").unwrap() == ConnectFour::new());
}

#[test]
fn keys_tell_positions_apart() {
    use std::collections::HashMap;
    // Every position reachable in 6 plies: the key is a perfect hash of the position.
    let mut by_key: HashMap<u64, ConnectFour> = HashMap::new();
    let mut frontier = vec![ConnectFour::new()];
    let mut moves = Vec::new();
    for _ in 0..6 {
        let mut next = Vec::new();
        for g in frontier {
            g.legal_moves(&mut moves);
            for &mv in &moves {
                let mut h = g;
                h.play(mv);
                if let Some(old) = by_key.insert(h.key(), h) {
                    assert_eq!(old, h, "two positions share a key");
                } else {
                    next.push(h);
                }
            }
        }
        frontier = next;
    }
    // 7 + 49 + 238 + 1120 + 4263 + 16422 distinct positions after 1..=6 plies (OEIS A212693).
    assert_eq!(by_key.len(), 7 + 49 + 238 + 1120 + 4263 + 16422);
}
