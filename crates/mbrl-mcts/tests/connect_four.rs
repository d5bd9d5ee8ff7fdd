//! Connect four: with 20,000 simulations, UCT takes an immediate win when one exists and
//! blocks the opponent's immediate win.
//!
//! The positions are move strings (`ConnectFour::from_moves`). Each was checked by hand
//! on its board (a few are drawn in the comments) and is checked again here by brute
//! force: for a "win" position, the expected columns are exactly the mover's winning
//! drops; for a "block" position, the mover has no winning drop and the opponent exactly
//! one, the expected column, and blocking it does not open another.

use mbrl_core::game::{Game, Player};
use mbrl_envs::ConnectFour;
use mbrl_mcts::{Mcts, MctsConfig};

/// The columns where `player` would complete four if it dropped a disc now.
fn winning_drops(g: &ConnectFour, player: Player) -> Vec<u8> {
    (1..=7u8)
        .filter(|&c| g.can_play(c))
        .filter(|&c| {
            let bit = 1u64 << (usize::from(c - 1) * 7 + g.height(c));
            ConnectFour::has_four(g.mask(player) | bit)
        })
        .collect()
}

/// Positions where the player to move can win at once, with its winning columns.
/// Several also hold a threat of the opponent, so that blocking would be the wrong
/// instinct.
const WINS: [(&str, &[u8]); 14] = [
    // . . . . . . .
    // X . . . . . .  X has three in column 1; O three in column 2.
    ("121212", &[1]),
    ("445566", &[3, 7]), // X: 4 5 6 on the bottom row, open at both ends
    ("443322", &[1, 5]), // X: 2 3 4 on the bottom row
    ("343434", &[3]),    // X: three in column 3 (O's three in column 4 comes second)
    // O . . . . . .
    // O . . . . . X
    // O . . . . . X
    // X . . X . O X   O to move: 1 wins (X threatens 7).
    ("761171417", &[1]),
    ("2561465736641632213171", &[3]),
    // . . . . O . .
    // O . . . O . .
    // X X . X O X .   X to move: 3 completes the bottom row (O threatens 5).
    ("25451165", &[3]),
    ("732232523357376", &[2]),
    ("15157213", &[1]),
    // . . . . . O .
    // O X . X . O .
    // O X X X . O X   O to move: 6 wins (X threatens 5).
    ("41214626367", &[6]),
    ("43254525723614665", &[3]),
    ("356541133213726513", &[1]),
    ("1613323513", &[1]),
    ("22774744152336676", &[7]),
];

/// Positions where the player to move must block the opponent's only immediate win.
const BLOCKS: [(&str, u8); 15] = [
    ("71717", 7),   // X: three in column 7
    ("5454533", 5), // X: three in column 5
    ("12121", 1),   // X: three in column 1
    // . . . . . . X
    // O . . . . O X
    // X X X . . O O   O to move: 4 stops the bottom row.
    ("113726767", 4),
    ("5614517221135", 5),
    ("33413457561", 2),
    ("613122214625", 1),
    ("5312574135265", 4),
    ("2246247377562446", 6),
    ("124446321354", 5),
    ("46246563137333673", 6),
    ("3344123421132", 4),
    // . X O . . . X
    // O O X . X X O   O to move: 4 stops X's 3 _ 5 6.
    ("336751722", 4),
    // . . . X X . .
    // . . . O O O .
    // . O . X X O X   X to move: 7 stops O's second row (3 is not playable yet).
    ("5556447642", 7),
    ("1632212461376417", 5),
];

#[test]
fn the_positions_are_what_they_claim() {
    for (moves, wins) in WINS {
        let g = ConnectFour::from_moves(moves).unwrap();
        assert!(!g.is_over(), "{moves}");
        assert_eq!(winning_drops(&g, g.to_move()), wins, "{moves}");
    }
    for (moves, block) in BLOCKS {
        let g = ConnectFour::from_moves(moves).unwrap();
        assert!(!g.is_over(), "{moves}");
        let me = g.to_move();
        assert!(winning_drops(&g, me).is_empty(), "{moves}");
        assert_eq!(winning_drops(&g, me.opponent()), [block], "{moves}");
        let mut after = g;
        after.play(block);
        assert!(winning_drops(&after, me.opponent()).is_empty(), "{moves}");
    }
    assert!(WINS.len() + BLOCKS.len() >= 20);
}

#[test]
fn uct_takes_immediate_wins() {
    let mut rng = mbrl_core::seed::rng_from_seed(41);
    let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(20_000)).unwrap();
    for (moves, wins) in WINS {
        let g = ConnectFour::from_moves(moves).unwrap();
        let result = mcts.search(&g, &mut rng).unwrap();
        assert!(
            wins.contains(&result.best_move()),
            "{moves}: played {} instead of {wins:?}\n{}",
            result.best_move(),
            mcts.dump(1, 7)
        );
        // The winning move is a proven win: Q = 1 for the mover.
        assert_eq!(result.best().q(), Some(1.0), "{moves}");
    }
}

#[test]
fn uct_blocks_immediate_threats() {
    let mut rng = mbrl_core::seed::rng_from_seed(42);
    let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(20_000)).unwrap();
    for (moves, block) in BLOCKS {
        let g = ConnectFour::from_moves(moves).unwrap();
        let result = mcts.search(&g, &mut rng).unwrap();
        assert_eq!(
            result.best_move(),
            block,
            "{moves}\n{g}\n{}",
            mcts.dump(1, 7)
        );
    }
}
