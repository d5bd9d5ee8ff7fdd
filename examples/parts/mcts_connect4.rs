//! Connect four, UCT against UCT (mbrl-mcts): X searches 20,000 simulations a move, O
//! 2,000; both reuse their trees between moves. Every move prints the board, the visits
//! and Q of each column, and the line the searcher expects; the figure follows X's value
//! estimate through the game.

use mbrl::core::game::{Game, Outcome, Player};
use mbrl::core::seed::rng_from_seed;
use mbrl::envs::ConnectFour;
use mbrl::mcts::{Mcts, MctsConfig};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

/// The connect-four section.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new(
        "mcts_connect4",
        "MCTS: connect four, UCT (20,000 simulations) against UCT (2,000) (mbrl-mcts)",
    );
    let mut rng = rng_from_seed(args.seed);
    let mut strong = Mcts::new(MctsConfig::uct().with_simulations(20_000)).expect("valid config");
    let mut weak = Mcts::new(MctsConfig::uct().with_simulations(2_000)).expect("valid config");
    let mut g = ConnectFour::new();
    let mut record = String::new();
    let mut x_value = Vec::new();
    let mut total_sims = 0u64;
    let start = std::time::Instant::now();
    while g.outcome().is_none() {
        let player = g.to_move();
        let mcts = if player == Player::First {
            &mut strong
        } else {
            &mut weak
        };
        let result = mcts.search(&g, &mut rng).expect("a game in progress");
        total_sims += result.simulations();
        let mv = result.best_move();
        let stats: Vec<String> = result
            .moves()
            .iter()
            .map(|m| format!("{}:{}/{:.2}", m.mv, m.visits, m.q().unwrap_or(f64::NAN)))
            .collect();
        let value_x = if player == Player::First {
            result.value()
        } else {
            1.0 - result.value()
        };
        x_value.push((g.n_moves() as f64 + 1.0, value_x));
        s.line(format!(
            "move {:2}: {} plays {mv}; value for X {value_x:.3}; column N/Q {}; line {:?}",
            g.n_moves() + 1,
            if player == Player::First { 'X' } else { 'O' },
            stats.join(" "),
            result.principal_variation()
        ));
        g.play(mv);
        record.push(char::from(b'0' + mv));
    }
    for l in g.to_string().lines() {
        s.line(format!("    {l}"));
    }
    let outcome = g.outcome().unwrap();
    let text = match outcome {
        Outcome::Win(Player::First) => "X (20,000 simulations) wins",
        Outcome::Win(Player::Second) => "O (2,000 simulations) wins",
        Outcome::Draw => "draw",
    };
    s.line(format!("result: {text}; moves {record}"));
    let secs = start.elapsed().as_secs_f64();
    let rate = total_sims as f64 / secs;
    s.line(format!(
        "{total_sims} simulations in {secs:.2} s: {rate:.0} a second over the game (both players, one thread)"
    ));
    s.value("simulations_per_second", rate);
    s.value("moves", record);
    s.value("result", text);
    let path = args.figure_path("mcts_connect4.svg");
    if line_chart(
        &path,
        "Connect four: the searchers' value of the position for X",
        "move",
        "expected score of X",
        &[
            Series::points("value for X (searcher to move)", x_value.clone()),
            Series::line("draw", x_value.iter().map(|p| (p.0, 0.5)).collect()),
        ],
        None,
    )
    .is_ok()
    {
        s.figure(path);
    }
    s
}
