//! The search itself: tree invariants after any search, bad input, determinism (also
//! across thread counts), tree reuse, the budgets, root noise, the temperature, the
//! principal variation and the dump.

use std::collections::HashMap;
use std::fmt::Debug;
use std::time::Duration;

use mbrl_core::Error;
use mbrl_core::game::Game;
use mbrl_core::policy::Policy;
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::{Chain, ConnectFour, TicTacToe};
use mbrl_mcts::tree::{NodeId, ROOT, Tree};
use mbrl_mcts::{
    DirichletNoise, Evaluator, Fpu, Mcts, MctsConfig, MdpMcts, MdpSearchTree, Puct, PuctC,
    RandomRollout, SearchTree, TreePolicy, Uct,
};
use rand::{Rng, RngExt};

/// Where simulations ended, keyed by the labels of the path from the root (node ids
/// change when the arena grows: it is rebuilt in breadth-first order).
#[derive(Default)]
struct Ends(HashMap<Vec<String>, u32>);

impl Ends {
    /// Records the end of a simulation whose path is `path`.
    fn record<L: Debug>(&mut self, tree: &Tree<L>, path: &[NodeId]) {
        let key = path
            .iter()
            .map(|&id| format!("{:?}", tree.node(id).label()))
            .collect();
        *self.0.entry(key).or_insert(0) += 1;
    }

    /// The number of simulations that ended at each node, in arena order.
    fn per_node<L: Debug>(&self, tree: &Tree<L>) -> Vec<u32> {
        let mut out = vec![0; tree.len()];
        let mut stack = vec![(ROOT, vec![format!("{:?}", tree.node(ROOT).label())])];
        while let Some((id, key)) = stack.pop() {
            out[id as usize] = self.0.get(&key).copied().unwrap_or(0);
            for c in tree.children(id) {
                let mut k = key.clone();
                k.push(format!("{:?}", tree.node(c).label()));
                stack.push((c, k));
            }
        }
        out
    }
}

/// Checks `N(x) = sum of N(children) + (simulations that ended at x)` at every node,
/// with the end points recorded by the caller.
fn check_visit_identity<L>(tree: &Tree<L>, ends: &[u32]) {
    for id in 0..tree.len() as NodeId {
        let children: u32 = tree.children(id).map(|c| tree.node(c).visits()).sum();
        let ended = ends.get(id as usize).copied().unwrap_or(0);
        assert_eq!(
            tree.node(id).visits(),
            children + ended,
            "node {id}: N = {}, children {children}, ended here {ended}",
            tree.node(id).visits()
        );
    }
}

/// A heuristic evaluator with non-uniform priors (the centre and corners first) and a
/// rollout value: its children are created at once, with priors.
#[derive(Clone)]
struct Shaped(RandomRollout<u8>);

impl Evaluator<TicTacToe> for Shaped {
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &TicTacToe,
        moves: &[u8],
        priors: &mut Vec<f64>,
        rng: &mut R,
    ) -> f64 {
        priors.extend(moves.iter().map(|&m| match m {
            5 => 3.0,
            1 | 3 | 7 | 9 => 2.0,
            _ => 1.0,
        }));
        let value = self.0.evaluate(state, moves, &mut Vec::new(), rng);
        0.9 * value + 0.05 // stays in [0, 1]
    }
}

fn game_invariants<E: Evaluator<TicTacToe> + Clone>(config: MctsConfig, evaluator: E, sims: u32) {
    let mut tree = SearchTree::new(&config, evaluator).unwrap();
    let root = TicTacToe::from_moves(&[5]).unwrap();
    tree.set_root(&root).unwrap();
    let mut rng = rng_from_seed(7);
    // The root is evaluated without a visit: no simulation ends there.
    tree.prepare_root(&mut rng).unwrap();
    let mut record = Ends::default();
    for _ in 0..sims {
        let leaf = tree.simulation(&mut rng).unwrap();
        assert_eq!(tree.path().last(), Some(&leaf));
        record.record(tree.tree(), tree.path());
    }
    let ends = record.per_node(tree.tree());
    assert_eq!(tree.tree().node(ROOT).visits(), sims);
    check_visit_identity(tree.tree(), &ends);
    tree.tree().check_invariants(0.0, 1.0).unwrap();
    // Every visited non-terminal node was the end of exactly one simulation (its
    // evaluation); terminal nodes end every simulation that reaches them; children
    // created with their priors may be unvisited.
    for (id, node) in tree.tree().nodes().iter().enumerate() {
        let expected = if id == 0 {
            0
        } else if node.is_terminal() {
            node.visits()
        } else {
            node.visits().min(1)
        };
        assert_eq!(ends[id], expected, "node {id}");
    }
    // Expanded nodes: the priors of a node with all its children sum to 1.
    let full = tree
        .tree()
        .nodes()
        .iter()
        .filter(|n| n.is_fully_expanded() && n.n_legal() > 0)
        .count();
    assert!(full > 10, "{full} fully expanded nodes");
}

#[test]
fn invariants_hold_for_uct_with_lazy_children() {
    game_invariants(MctsConfig::uct(), RandomRollout::new(), 3000);
}

#[test]
fn invariants_hold_for_puct_with_priors_and_finite_fpu() {
    for fpu in [
        Fpu::Value(0.3),
        Fpu::ParentValue { reduction: 0.1 },
        Fpu::Infinite,
    ] {
        game_invariants(
            MctsConfig {
                fpu,
                ..MctsConfig::puct()
            },
            Shaped(RandomRollout::new()),
            3000,
        );
        game_invariants(
            MctsConfig {
                fpu,
                ..MctsConfig::puct()
            },
            RandomRollout::new(),
            3000,
        );
    }
}

#[test]
fn invariants_hold_under_a_node_cap_and_the_cap_is_kept() {
    let config = MctsConfig {
        max_nodes: 50,
        ..MctsConfig::uct()
    };
    let mut tree = SearchTree::new(&config, RandomRollout::new()).unwrap();
    tree.set_root(&TicTacToe::new()).unwrap();
    let mut rng = rng_from_seed(8);
    let mut record = Ends::default();
    for _ in 0..5000 {
        tree.simulation(&mut rng).unwrap();
        record.record(tree.tree(), tree.path());
    }
    let ends = record.per_node(tree.tree());
    assert_eq!(tree.tree().len(), 50);
    check_visit_identity(tree.tree(), &ends);
    tree.tree().check_invariants(0.0, 1.0).unwrap();
    // Capped, the search still finds a win in one.
    let mut mcts = Mcts::new(MctsConfig {
        max_nodes: 30,
        ..MctsConfig::uct().with_simulations(5000)
    })
    .unwrap();
    let g = TicTacToe::from_moves(&[1, 4, 2, 5]).unwrap();
    let result = mcts.search(&g, &mut rng).unwrap();
    assert_eq!(result.best_move(), 3);
    assert!(result.nodes() <= 30);
}

#[test]
fn invariants_hold_in_mdp_trees_with_chance_nodes() {
    let chain = Chain::new()
        .with_slip(0.3)
        .unwrap()
        .with_discount(0.9)
        .unwrap();
    for config in [MctsConfig::uct(), MctsConfig::puct()] {
        let mut tree = MdpSearchTree::new(&config, RandomRollout::new(), Chain::S0).unwrap();
        tree.set_root(&chain, &Chain::S0).unwrap();
        let mut rng = rng_from_seed(9);
        let mut record = Ends::default();
        for _ in 0..4000 {
            tree.simulation(&chain, &mut rng).unwrap();
            record.record(tree.tree(), tree.path());
        }
        let ends = record.per_node(tree.tree());
        check_visit_identity(tree.tree(), &ends);
        // One reward of 1 at most, discounted: returns lie in [0, 1].
        tree.tree().check_invariants(0.0, 1.0).unwrap();
        // Simulations end at decision nodes only.
        for (id, node) in tree.tree().nodes().iter().enumerate() {
            if node.is_chance() {
                assert_eq!(ends[id], 0);
            }
        }
    }
}

#[test]
fn bad_input_is_an_error_naming_the_parameter() {
    let over = TicTacToe::from_moves(&[1, 4, 2, 5, 3]).unwrap();
    let mut mcts = Mcts::new(MctsConfig::uct()).unwrap();
    let err = mcts.search(&over, &mut rng_from_seed(0)).unwrap_err();
    assert!(matches!(err, Error::TerminalState(_)), "{err}");

    let cases: Vec<(MctsConfig, &str)> = vec![
        (MctsConfig::uct().with_simulations(0), "`simulations` = 0"),
        (
            MctsConfig {
                policy: TreePolicy::Uct(Uct::new(-0.5)),
                ..MctsConfig::uct()
            },
            "`c` = -0.5",
        ),
        (
            MctsConfig {
                policy: TreePolicy::Uct(Uct::new(f64::NAN)),
                ..MctsConfig::uct()
            },
            "`c` = NaN",
        ),
        (
            MctsConfig {
                policy: TreePolicy::Puct(Puct::constant(-1.0)),
                ..MctsConfig::puct()
            },
            "`c` = -1",
        ),
        (
            MctsConfig {
                policy: TreePolicy::Puct(Puct {
                    c: PuctC::AlphaZero {
                        c_base: 0.0,
                        c_init: 1.25,
                    },
                }),
                ..MctsConfig::puct()
            },
            "`c_base` = 0",
        ),
        (
            MctsConfig {
                root_noise: Some(DirichletNoise {
                    alpha: 0.0,
                    epsilon: 0.25,
                }),
                ..MctsConfig::puct()
            },
            "`alpha` = 0",
        ),
        (
            MctsConfig {
                root_noise: Some(DirichletNoise {
                    alpha: -0.3,
                    epsilon: 0.25,
                }),
                ..MctsConfig::puct()
            },
            "`alpha` = -0.3",
        ),
        (
            MctsConfig {
                root_noise: Some(DirichletNoise {
                    alpha: 0.3,
                    epsilon: 1.5,
                }),
                ..MctsConfig::puct()
            },
            "`epsilon` = 1.5",
        ),
        (
            MctsConfig {
                root_noise: Some(DirichletNoise {
                    alpha: 0.3,
                    epsilon: -0.1,
                }),
                ..MctsConfig::puct()
            },
            "`epsilon` = -0.1",
        ),
        (
            MctsConfig {
                temperature: -1.0,
                ..MctsConfig::uct()
            },
            "`temperature` = -1",
        ),
        (
            MctsConfig {
                trees: 0,
                ..MctsConfig::uct()
            },
            "`trees` = 0",
        ),
        (
            MctsConfig {
                max_nodes: 0,
                ..MctsConfig::uct()
            },
            "`max_nodes` = 0",
        ),
        (
            MctsConfig {
                fpu: Fpu::ParentValue { reduction: -0.2 },
                ..MctsConfig::uct()
            },
            "`reduction` = -0.2",
        ),
        (
            MctsConfig {
                time_limit: Some(Duration::ZERO),
                ..MctsConfig::uct()
            },
            "`time_limit`",
        ),
        (
            MctsConfig {
                max_depth: 0,
                ..MctsConfig::uct()
            },
            "`max_depth` = 0",
        ),
    ];
    for (config, expected) in cases {
        let err = Mcts::<TicTacToe>::new(config.clone()).unwrap_err();
        assert!(err.to_string().contains(expected), "{err} vs {expected}");
        assert!(MdpMcts::new(config, Chain::new()).is_err());
    }
}

/// An evaluator that breaks the contract in a chosen way.
#[derive(Clone)]
enum Broken {
    Value(f64),
    PriorsLength,
    NegativePrior,
    ZeroPriors,
}

impl Evaluator<TicTacToe> for Broken {
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        _: &TicTacToe,
        moves: &[u8],
        priors: &mut Vec<f64>,
        _: &mut R,
    ) -> f64 {
        match self {
            Broken::Value(v) => *v,
            Broken::PriorsLength => {
                priors.push(1.0);
                priors.push(1.0);
                0.5
            }
            Broken::NegativePrior => {
                priors.extend(moves.iter().map(|_| -1.0));
                0.5
            }
            Broken::ZeroPriors => {
                priors.extend(moves.iter().map(|_| 0.0));
                0.5
            }
        }
    }
}

#[test]
fn a_broken_evaluator_is_an_error_not_a_panic() {
    let g = TicTacToe::new();
    for (evaluator, expected) in [
        (Broken::Value(1.5), "`value` = 1.5"),
        (Broken::Value(f64::NAN), "`value` = NaN"),
        (Broken::PriorsLength, "`priors`: expected 9, got 2"),
        (Broken::NegativePrior, "`priors` = -1 at index 0"),
        (Broken::ZeroPriors, "`priors` = all zero"),
    ] {
        let mut mcts = Mcts::with_evaluator(MctsConfig::puct(), evaluator).unwrap();
        let err = mcts.search(&g, &mut rng_from_seed(0)).unwrap_err();
        assert!(err.to_string().contains(expected), "{err} vs {expected}");
    }
}

/// Everything a result holds but its wall-clock time.
type Summary<M> = (Vec<mbrl_mcts::MoveStats<M>>, M, Vec<M>, u64, usize);

fn summary<M: Clone>(r: &mbrl_mcts::SearchResult<M>) -> Summary<M> {
    (
        r.moves().to_vec(),
        r.best_move(),
        r.principal_variation().to_vec(),
        r.simulations(),
        r.nodes(),
    )
}

#[test]
fn same_seed_same_result_and_trees_merge_in_a_fixed_order() {
    let g = ConnectFour::from_moves("4453").unwrap();
    for trees in [1, 3] {
        let config = MctsConfig {
            trees,
            ..MctsConfig::uct().with_simulations(3000)
        };
        let run = |seed| {
            let mut mcts = Mcts::new(config.clone()).unwrap();
            summary(mcts.search(&g, &mut rng_from_seed(seed)).unwrap())
        };
        let a = run(5);
        assert_eq!(a, run(5));
        assert_ne!(a.0, run(6).0);
        assert_eq!(a.3, 3000);
        let visits: u64 = a.0.iter().map(|m| m.visits).sum();
        // The roots are evaluated without a visit: every simulation reaches a root move.
        assert_eq!(visits, 3000);
    }
    // The merged statistics are the sums over the trees.
    let config = MctsConfig {
        trees: 2,
        ..MctsConfig::uct().with_simulations(2000)
    };
    let mut mcts = Mcts::new(config).unwrap();
    let result = mcts.search(&g, &mut rng_from_seed(5)).unwrap().clone();
    for stats in result.moves() {
        let (n, w) = mcts.trees().iter().fold((0u64, 0.0), |(n, w), t| {
            match t.tree().find_child(ROOT, &Some(stats.mv)) {
                Some(c) => (
                    n + u64::from(t.tree().node(c).visits()),
                    w + t.tree().node(c).value_sum(),
                ),
                None => (n, w),
            }
        });
        assert_eq!((stats.visits, stats.value_sum), (n, w));
    }
}

#[cfg(feature = "parallel")]
#[test]
fn root_parallel_result_does_not_depend_on_the_number_of_threads() {
    let g = TicTacToe::from_moves(&[5]).unwrap();
    let config = MctsConfig {
        trees: 4,
        ..MctsConfig::uct().with_simulations(20_000)
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut mcts = Mcts::new(config.clone()).unwrap();
            let r = mcts.search(&g, &mut rng_from_seed(11)).unwrap();
            (
                r.moves().to_vec(),
                r.best_move(),
                r.principal_variation().to_vec(),
            )
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn tree_reuse_keeps_the_subtree_of_the_position_reached() {
    let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(4000)).unwrap();
    let mut rng = rng_from_seed(12);
    let g = TicTacToe::new();
    let first = mcts.search(&g, &mut rng).unwrap().best_move();
    // The reply the opponent will play, and its node's statistics before the move.
    let tree = mcts.trees()[0].tree();
    let mine = tree.find_child(ROOT, &Some(first)).unwrap();
    let reply = tree.most_visited_child(mine).unwrap();
    let reply_move = tree.node(reply).label().unwrap();
    let kept_visits = tree.node(reply).visits();
    let kept_w = tree.node(reply).value_sum();
    assert!(kept_visits > 10);
    let mut next = g;
    next.play(first);
    next.play(reply_move);
    let result = mcts.search(&next, &mut rng).unwrap().clone();
    let root = mcts.trees()[0].tree().node(ROOT);
    assert_eq!(root.visits(), kept_visits + 4000);
    assert!(root.value_sum() >= kept_w);
    assert!(result.simulations() == 4000);
    mcts.trees()[0].tree().check_invariants(0.0, 1.0).unwrap();
    // Without reuse, the tree starts afresh.
    let mut fresh = Mcts::new(MctsConfig {
        reuse_tree: false,
        ..MctsConfig::uct().with_simulations(4000)
    })
    .unwrap();
    fresh.search(&g, &mut rng).unwrap();
    fresh.search(&next, &mut rng).unwrap();
    assert_eq!(fresh.trees()[0].tree().node(ROOT).visits(), 4000);
    // A position that is not one or two moves below the root starts afresh too.
    let far = TicTacToe::from_moves(&[1, 2, 3, 4]).unwrap();
    mcts.search(&far, &mut rng).unwrap();
    assert_eq!(mcts.trees()[0].tree().node(ROOT).visits(), 4000);
}

#[test]
fn reroot_compacts_the_arena_and_keeps_the_statistics() {
    let mut tree = SearchTree::new(&MctsConfig::uct(), RandomRollout::new()).unwrap();
    tree.set_root(&TicTacToe::new()).unwrap();
    let mut rng = rng_from_seed(13);
    for _ in 0..5000 {
        tree.simulation(&mut rng).unwrap();
    }
    let before = tree.tree().len();
    let c = tree.tree().find_child(ROOT, &Some(5)).unwrap();
    let sub: Vec<(Option<u8>, u32)> = {
        let t = tree.tree();
        let mut v: Vec<_> = t
            .children(c)
            .map(|k| (*t.node(k).label(), t.node(k).visits()))
            .collect();
        v.sort();
        v
    };
    let n5 = tree.tree().node(c).visits();
    assert!(tree.advance_to(&TicTacToe::from_moves(&[5]).unwrap()));
    let t = tree.tree();
    assert!(t.len() < before);
    assert_eq!(t.node(ROOT).visits(), n5);
    let mut after: Vec<_> = t
        .children(ROOT)
        .map(|k| (*t.node(k).label(), t.node(k).visits()))
        .collect();
    after.sort();
    assert_eq!(after, sub);
    // Every kept node is reachable from the new root.
    let mut seen = 0;
    let mut stack = vec![ROOT];
    while let Some(x) = stack.pop() {
        seen += 1;
        stack.extend(t.children(x));
    }
    assert_eq!(seen, t.len());
    t.check_invariants(0.0, 1.0).unwrap();
    // And the search goes on from there.
    for _ in 0..1000 {
        tree.simulation(&mut rng).unwrap();
    }
    tree.tree().check_invariants(0.0, 1.0).unwrap();
}

#[test]
fn a_time_budget_stops_the_search() {
    let config = MctsConfig {
        time_limit: Some(Duration::from_millis(30)),
        ..MctsConfig::uct().with_simulations(u32::MAX)
    };
    let mut mcts = Mcts::new(config).unwrap();
    let result = mcts
        .search(&ConnectFour::new(), &mut rng_from_seed(14))
        .unwrap();
    // The clock is read every 16 simulations, from the first one on.
    assert!(result.simulations() >= 16, "{}", result.simulations());
    assert!(result.simulations() < u64::from(u32::MAX));
    assert!(
        result.elapsed() < Duration::from_secs(2),
        "{:?}",
        result.elapsed()
    );
    assert!(result.elapsed() >= Duration::from_millis(30));
}

#[test]
fn root_noise_perturbs_the_root_priors_only_and_they_still_sum_to_one() {
    let g = TicTacToe::new();
    let config = MctsConfig {
        root_noise: Some(DirichletNoise::new(0.3)),
        ..MctsConfig::puct().with_simulations(500)
    };
    let mut mcts = Mcts::new(config.clone()).unwrap();
    let result = mcts.search(&g, &mut rng_from_seed(15)).unwrap();
    let priors: Vec<f64> = result.moves().iter().map(|m| m.prior).collect();
    let sum: f64 = priors.iter().sum();
    assert!((sum - 1.0).abs() < 1e-5, "{sum}");
    assert!(
        priors.iter().any(|&p| (p - 1.0 / 9.0).abs() > 0.01),
        "{priors:?}"
    );
    // Mixed with weight 0.25, no prior falls below 0.75 / 9.
    assert!(priors.iter().all(|&p| p >= 0.75 / 9.0 - 1e-6), "{priors:?}");
    mcts.trees()[0].tree().check_invariants(0.0, 1.0).unwrap();
    // A second search of the same root draws new noise on the original priors.
    let again = mcts.search(&g, &mut rng_from_seed(16)).unwrap();
    let priors2: Vec<f64> = again.moves().iter().map(|m| m.prior).collect();
    assert_ne!(priors, priors2);
    assert!(
        priors2.iter().all(|&p| p >= 0.75 / 9.0 - 1e-6),
        "{priors2:?}"
    );
    // epsilon = 0 leaves the uniform priors.
    let mut quiet = Mcts::new(MctsConfig {
        root_noise: Some(DirichletNoise {
            alpha: 0.3,
            epsilon: 0.0,
        }),
        ..config
    })
    .unwrap();
    let r = quiet.search(&g, &mut rng_from_seed(15)).unwrap();
    assert!(r.moves().iter().all(|m| (m.prior - 1.0 / 9.0).abs() < 1e-7));
}

#[test]
fn temperature_samples_root_moves_and_zero_plays_the_most_visited() {
    let g = TicTacToe::new();
    let mut rng = rng_from_seed(17);
    let mut greedy = Mcts::new(MctsConfig::uct().with_simulations(300)).unwrap();
    let mut warm = Mcts::new(MctsConfig {
        temperature: 1.0,
        ..MctsConfig::uct().with_simulations(300)
    })
    .unwrap();
    let mut chosen = std::collections::BTreeMap::new();
    for _ in 0..200 {
        let r = greedy.search(&g, &mut rng).unwrap();
        let most = r.moves().iter().map(|m| m.visits).max().unwrap();
        assert_eq!(r.best().visits, most);
        let mv = warm.search(&g, &mut rng).unwrap().best_move();
        *chosen.entry(mv).or_insert(0) += 1;
        greedy.clear();
        warm.clear();
    }
    // With T = 1 a move is played with probability N / sum N: every move comes up, and
    // the centre (the most visited) most often.
    assert_eq!(chosen.len(), 9, "{chosen:?}");
    let centre = chosen[&5];
    assert!(chosen.values().all(|&k| k <= centre), "{chosen:?}");
}

#[test]
fn principal_variation_is_a_legal_line_and_dump_shows_n_w_q() {
    let g = TicTacToe::from_moves(&[5]).unwrap();
    let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(5000)).unwrap();
    let result = mcts.search(&g, &mut rng_from_seed(18)).unwrap().clone();
    let pv = result.principal_variation().to_vec();
    assert_eq!(pv[0], result.best_move());
    assert!(pv.len() >= 3, "{pv:?}");
    let mut h = g;
    for &mv in &pv {
        h.try_play(mv).unwrap();
    }
    let dump = mcts.dump(2, 3);
    println!("{dump}");
    assert!(dump.starts_with("root  N=5000  W="), "{dump}");
    let best = result.best();
    let line = format!(
        "── {}  N={}  W={:.3}  Q={:.3}  P=0.125",
        best.mv,
        best.visits,
        best.value_sum,
        best.q().unwrap()
    );
    assert!(dump.contains(&line), "{line}\n{dump}");
    assert!(dump.contains("... 5 more"), "{dump}");
}

#[test]
fn policy_act_plays_the_search_move_and_reset_forgets() {
    let g = TicTacToe::from_moves(&[1, 5, 2]).unwrap(); // O must block at 3
    let mut mcts = Mcts::new(MctsConfig::uct().with_simulations(2000)).unwrap();
    let mut rng = rng_from_seed(19);
    assert_eq!(mcts.act(&g, &mut rng).unwrap(), 3);
    assert!(mcts.trees()[0].root_state().is_some());
    mcts.reset();
    assert!(mcts.trees()[0].root_state().is_none());
    assert_eq!(mcts.trees()[0].tree().len(), 1);
    let mut planner = MdpMcts::new(MctsConfig::uct().with_simulations(500), Chain::new()).unwrap();
    assert_eq!(planner.act(&Chain::S0, &mut rng).unwrap(), Chain::RIGHT);
    // A whole episode with the core rollout driver.
    let episode = mbrl_core::policy::rollout(&Chain::new(), &mut planner, 10, &mut rng).unwrap();
    assert_eq!(episode.len(), 2);
    let _: u64 = rng.random();
}
