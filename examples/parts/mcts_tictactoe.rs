//! Monte Carlo tree search on tic-tac-toe (mbrl-mcts): simulations followed phase by
//! phase (selection, expansion, simulation, backpropagation) with `N`, `W` and `Q` of
//! the nodes after each, then a game of UCT against a uniformly random player with the
//! board and the root statistics at every move, and UCT's results against the random
//! player next to the plain Python UCT's.
//!
//! Values are in `[0, 1]`: win 1, draw 1/2, loss 0 (the worked example's +1 / 0 / -1
//! rescaled), and `W`, `Q` of a node are seen from the player who made the move into it.

use mbrl::core::game::{Game, Outcome, Player};
use mbrl::core::policy::Policy;
use mbrl::core::seed::{SeedRng, rng_from_seed};
use mbrl::envs::TicTacToe;
use mbrl::mcts::tree::ROOT;
use mbrl::mcts::{Evaluator, Mcts, MctsConfig, SearchTree, Selection, Uct};
use rand::{Rng, RngExt};

use crate::common::figure::{Series, board_heatmap, line_chart};
use crate::common::{Args, Section};

/// The default evaluator (uniform priors, one uniformly random playout), keeping its
/// last playout so that the walk-through can show it.
#[derive(Clone, Default)]
struct RecordedRollout {
    playout: Vec<u8>,
    buf: Vec<u8>,
}

impl Evaluator<TicTacToe> for RecordedRollout {
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &TicTacToe,
        moves: &[u8],
        _priors: &mut Vec<f64>,
        rng: &mut R,
    ) -> f64 {
        let me = state.to_move();
        let mut s = *state;
        self.playout.clear();
        let mut mv = moves[rng.random_range(0..moves.len())];
        loop {
            s.play(mv);
            self.playout.push(mv);
            if let Some(outcome) = s.outcome() {
                return outcome.unit_score(me);
            }
            s.legal_moves(&mut self.buf);
            mv = self.buf[rng.random_range(0..self.buf.len())];
        }
    }
}

fn mark(p: Player) -> char {
    match p {
        Player::First => 'X',
        Player::Second => 'O',
    }
}

fn outcome_text(o: Outcome) -> String {
    match o {
        Outcome::Win(p) => format!("{} wins", mark(p)),
        Outcome::Draw => "draw".to_string(),
    }
}

fn indent(text: &str, by: &str) -> Vec<String> {
    text.lines().map(|l| format!("{by}{l}")).collect()
}

/// One simulation, phase by phase, with the lines that explain it.
fn walk_simulation(
    s: &mut Section,
    tree: &mut SearchTree<TicTacToe, RecordedRollout>,
    root: &TicTacToe,
    k: usize,
    rng: &mut SeedRng,
    detail: bool,
) -> (u8, f64) {
    let c = std::f64::consts::SQRT_2;
    if detail {
        s.line(format!("simulation {k}"));
        // The UCT scores the selection compares at the root.
        let t = tree.tree();
        let root_node = t.node(ROOT);
        if root_node.n_children() == root_node.n_legal() {
            let uct = Uct::new(c);
            let mut scores: Vec<(u8, u32, f64, f64)> = t
                .children(ROOT)
                .map(|id| {
                    let n = t.node(id);
                    let q = n.mean().unwrap_or(0.0);
                    (
                        n.label().unwrap(),
                        n.visits(),
                        q,
                        uct.score(q, root_node.visits(), n.visits()),
                    )
                })
                .collect();
            scores.sort_by_key(|x| x.0);
            s.line(format!(
                "  selection: every root move has been tried; UCT = Q + {c:.3} sqrt(ln {} / N):",
                root_node.visits()
            ));
            for (mv, n, q, score) in scores {
                s.line(format!(
                    "    move {mv}: N = {n}, Q = {q:.3}, UCT = {score:.3}"
                ));
            }
        }
    }
    let mut state = *root;
    let selection = tree.select(&mut state);
    let path: Vec<u8> = tree.path()[1..]
        .iter()
        .filter_map(|&id| *tree.tree().node(id).label())
        .collect();
    let leaf = match selection {
        Selection::Leaf(id) => id,
        Selection::Expand(parent) => {
            if detail {
                let untried =
                    tree.tree().node(parent).n_legal() - tree.tree().node(parent).n_children();
                let at = if path.is_empty() {
                    "stops at the root".to_string()
                } else {
                    format!("follows {path:?} (the largest UCT; ties go to the child created last)")
                };
                s.line(format!(
                    "  selection: {at}, which has {untried} untried moves (an untried move scores +infinity)"
                ));
            }
            let id = tree.expand(parent, &mut state);
            if detail {
                let node = tree.tree().node(id);
                s.line(format!(
                    "  expansion: add the child of move {} (the first untried move in cell order), P = 1/{} = {:.3}",
                    node.label().unwrap(),
                    tree.tree().node(parent).n_legal(),
                    node.prior()
                ));
            }
            id
        }
    };
    let value = tree
        .simulate(leaf, &state, rng)
        .expect("the rollout's value is in [0, 1]");
    let playout = tree.evaluator().playout.clone();
    let mut end = state;
    for &m in &playout {
        end.play(m);
    }
    let to_move = state.to_move();
    let leaf_move = tree.tree().node(leaf).label().unwrap_or(0);
    if detail {
        s.line(format!(
            "  simulation: random playout {playout:?} from there: {}; value {value} for {} (to move at the new node)",
            outcome_text(end.outcome().expect("a playout ends the game")),
            mark(to_move)
        ));
    }
    let before: Vec<(u32, f64)> = tree
        .path()
        .iter()
        .map(|&id| {
            (
                tree.tree().node(id).visits(),
                tree.tree().node(id).value_sum(),
            )
        })
        .collect();
    tree.backpropagate(value);
    if detail {
        s.line(
            "  backpropagation (each node gets the value for the player who moved into it):"
                .to_string(),
        );
        for (i, &id) in tree.path().iter().enumerate().rev() {
            let node = tree.tree().node(id);
            let name = match node.label() {
                Some(m) => format!("node {m}"),
                None => "root".to_string(),
            };
            s.line(format!(
                "    {name}: N {} -> {}, W {:.1} -> {:.1}, Q = {:.3}",
                before[i].0,
                node.visits(),
                before[i].1,
                node.value_sum(),
                node.mean().unwrap()
            ));
        }
        s.line("  tree:".to_string());
        for l in indent(&tree.dump(2, 9), "    ") {
            s.line(l);
        }
    }
    (leaf_move, value)
}

/// `games` games of UCT (as `side`, `sims` simulations a move) against a uniformly
/// random player: (wins, draws, losses).
fn vs_random(side: Player, sims: u32, games: usize, seed: u64) -> (usize, usize, usize) {
    let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(sims)).expect("valid config");
    let mut rng = rng_from_seed(seed);
    let mut opp = rng_from_seed(seed ^ 0xabc);
    let (mut w, mut d, mut l) = (0, 0, 0);
    let mut moves = Vec::new();
    for _ in 0..games {
        let mut g = TicTacToe::new();
        mcts.reset();
        while g.outcome().is_none() {
            let mv = if g.to_move() == side {
                mcts.act(&g, &mut rng).expect("a game in progress")
            } else {
                g.legal_moves(&mut moves);
                moves[opp.random_range(0..moves.len())]
            };
            g.play(mv);
        }
        match g.outcome().unwrap() {
            Outcome::Draw => d += 1,
            o if o == Outcome::Win(side) => w += 1,
            _ => l += 1,
        }
    }
    (w, d, l)
}

/// The MCTS section of the tour.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new(
        "mcts",
        "MCTS: UCT on tic-tac-toe, the four phases by hand (mbrl-mcts)",
    );
    let mut rng = rng_from_seed(args.seed);

    // ---- The walk-through. ----
    let root = TicTacToe::from_moves(&[5, 1]).expect("legal moves");
    s.line("position (X to move; X has the centre, O the corner 1):".to_string());
    for l in indent(&root.to_string(), "    ") {
        s.line(l);
    }
    let config = MctsConfig::uct();
    let mut tree = SearchTree::new(&config, RecordedRollout::default()).expect("valid config");
    tree.set_root(&root).expect("the game is in progress");
    tree.prepare_root(&mut rng).expect("the root is evaluated");
    s.line(format!(
        "before the first simulation the root is evaluated: {} legal moves, uniform priors 1/{}",
        tree.tree().node(ROOT).n_legal(),
        tree.tree().node(ROOT).n_legal()
    ));
    let mut first_two = Vec::new();
    for k in 1..=2 {
        first_two.push(walk_simulation(&mut s, &mut tree, &root, k, &mut rng, true));
    }
    for k in 3..=7 {
        walk_simulation(&mut s, &mut tree, &root, k, &mut rng, false);
    }
    s.line(
        "simulations 3 to 7 try the other five root moves once each, in the same way".to_string(),
    );
    walk_simulation(&mut s, &mut tree, &root, 8, &mut rng, true);
    tree.tree()
        .check_invariants(0.0, 1.0)
        .expect("N, Q and P are consistent");
    s.value(
        "walkthrough_first_two",
        first_two
            .iter()
            .map(|&(m, v)| serde_json::json!({"move": m, "value": v}))
            .collect::<Vec<_>>(),
    );
    s.value("walkthrough_root_visits", tree.tree().node(ROOT).visits());

    // ---- A full game against a random player. ----
    s.line(String::new());
    s.line(
        "a game: UCT (X, 1000 simulations a move, tree reuse) against a uniformly random O"
            .to_string(),
    );
    let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(1000)).expect("valid config");
    let mut opp = rng_from_seed(args.seed ^ 0x5eed);
    let mut g = TicTacToe::new();
    let mut moves = Vec::new();
    let mut game = Vec::new();
    // The root visit counts of X's first search (the empty board) by cell 1..=9, for the
    // board figure.
    let mut first_visits: Option<[u64; 9]> = None;
    while g.outcome().is_none() {
        let mv = if g.to_move() == Player::First {
            let result = mcts.search(&g, &mut rng).expect("a game in progress");
            if first_visits.is_none() {
                let mut by_cell = [0; 9];
                for m in result.moves() {
                    by_cell[usize::from(m.mv) - 1] = m.visits;
                }
                first_visits = Some(by_cell);
            }
            let stats: Vec<String> = result
                .moves()
                .iter()
                .map(|m| format!("{}:{}/{:.2}", m.mv, m.visits, m.q().unwrap_or(f64::NAN)))
                .collect();
            s.line(format!(
                "  X plays {} (value {:.3}); root N/Q by cell: {}; expected line {:?}",
                result.best_move(),
                result.value(),
                stats.join(" "),
                result.principal_variation()
            ));
            result.best_move()
        } else {
            g.legal_moves(&mut moves);
            let mv = moves[opp.random_range(0..moves.len())];
            s.line(format!("  O plays {mv} (at random)"));
            mv
        };
        g.play(mv);
        game.push(mv);
        for l in indent(&g.to_string(), "      ") {
            s.line(l);
        }
    }
    let outcome = g.outcome().unwrap();
    s.line(format!("  result: {}", outcome_text(outcome)));
    s.value("game", game);
    s.value("game_result", outcome_text(outcome));

    if let Some(visits) = first_visits {
        let total: u64 = visits.iter().sum();
        let max = visits.iter().copied().max().unwrap_or(1).max(1);
        let cells: Vec<(String, f64)> = (1..=9)
            .zip(visits)
            .map(|(cell, n)| (format!("{cell}: N = {n}"), n as f64 / max as f64))
            .collect();
        s.value("first_move_visits", visits.to_vec());
        let path = args.figure_path("mcts_root_visits.svg");
        if board_heatmap(
            &path,
            &format!("UCT root visit counts, empty board ({total} simulations)"),
            "root visits N(s, a) by cell (darker = more)",
            3,
            3,
            &cells,
        )
        .is_ok()
        {
            s.figure(path);
        }
    }

    // ---- Against the random player, next to the plain Python UCT. ----
    let (xw, xd, xl) = vs_random(Player::First, 1000, 100, args.seed + 1);
    let (ow, od, ol) = vs_random(Player::Second, 1000, 100, args.seed + 2);
    s.line(format!(
        "UCT, 1000 simulations a move, 100 games vs random as X: {xw} / {xd} / {xl} (win / draw / loss; reference: Python UCT 98 / 2 / 0)"
    ));
    s.line(format!(
        "                                           as O: {ow} / {od} / {ol} (reference: Python UCT 88 / 11 / 1)"
    ));
    s.value("vs_random_as_x", vec![xw, xd, xl]);
    s.value("vs_random_as_o", vec![ow, od, ol]);

    // ---- The figure: results as O against random vs the budget. ----
    let budgets = [1u32, 3, 10, 30, 100, 300, 1000];
    let mut win = Vec::new();
    let mut loss = Vec::new();
    for (i, &sims) in budgets.iter().enumerate() {
        let (w, _, l) = vs_random(Player::Second, sims, 50, args.seed + 10 + i as u64);
        win.push(((sims as f64).log10(), w as f64 / 50.0));
        loss.push(((sims as f64).log10(), l as f64 / 50.0));
    }
    s.value(
        "as_o_win_share_by_budget",
        win.iter().map(|p| p.1).collect::<Vec<_>>(),
    );
    s.value(
        "as_o_loss_share_by_budget",
        loss.iter().map(|p| p.1).collect::<Vec<_>>(),
    );
    s.line(format!(
        "as O vs random, 50 games per budget {budgets:?}: wins {:?}, losses {:?}",
        win.iter().map(|p| p.1).collect::<Vec<_>>(),
        loss.iter().map(|p| p.1).collect::<Vec<_>>()
    ));
    let path = args.figure_path("mcts_tictactoe.svg");
    if line_chart(
        &path,
        "UCT as O against a random player (50 games per budget)",
        "log10(simulations per move)",
        "share of games",
        &[Series::line("won", win), Series::line("lost", loss)],
        None,
    )
    .is_ok()
    {
        s.figure(path);
    }
    s
}
