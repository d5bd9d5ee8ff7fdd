//! MDPs: the first action is optimal on the chain and on the Dyna maze (deterministic,
//! gamma = 0.95), and on a stochastic chain the value estimates converge to the
//! expected return that value iteration computes.

use mbrl_core::Error;
use mbrl_core::mdp::{Mdp, value_iteration};
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::{Chain, GridMaze};
use mbrl_mcts::tree::ROOT;
use mbrl_mcts::{MctsConfig, MdpLabel, MdpMcts, TreePolicy, Uct};

#[test]
fn chain_first_action_is_optimal_and_its_value_is_gamma() {
    let chain = Chain::new(); // deterministic, gamma = 0.99
    let exact = value_iteration(&chain, chain.discount(), 1e-12, 1000).unwrap();
    let mut mcts = MdpMcts::new(MctsConfig::uct().with_simulations(5000), chain).unwrap();
    let mut rng = rng_from_seed(1);
    for s in [Chain::S0, Chain::S1] {
        let result = mcts.search(&s, &mut rng).unwrap();
        assert_eq!(result.best_move(), exact.greedy_action(s));
        assert_eq!(result.best_move(), Chain::RIGHT);
        let q = result.best().q().unwrap();
        println!("chain: Q({s}, R) = {q:.4}, Q* = {:.4}", exact.v[s]);
        assert!((q - exact.v[s]).abs() < 0.05, "Q({s}, R) = {q}");
    }
}

#[test]
fn dyna_maze_first_action_is_optimal() {
    let maze = GridMaze::dyna_maze(); // gamma = 0.95, shortest path 14
    let exact = value_iteration(&maze, 0.95, 1e-12, 10_000).unwrap();
    let start = maze.start();
    let optimal: Vec<usize> = (0..4)
        .filter(|&a| (exact.q_row(start)[a] - exact.v[start]).abs() < 1e-12)
        .collect();
    assert_eq!(optimal, [GridMaze::DOWN, GridMaze::RIGHT]);
    // The reward is sparse (1 at the goal, 14 moves away): a smaller c than UCB1's, on
    // min-max normalised values, lets the tree follow the rollouts' weak signal; 50
    // steps bound a simulation. In our trials this picked an optimal first action in 60
    // of 60 seeds (with 50,000 simulations: 85 of 90).
    let config = MctsConfig {
        policy: TreePolicy::Uct(Uct::new(0.3)),
        max_depth: 50,
        ..MctsConfig::uct().with_simulations(100_000)
    };
    for seed in 0..3 {
        let mut mcts = MdpMcts::new(config.clone(), maze.clone()).unwrap();
        let result = mcts.search(&start, &mut rng_from_seed(seed)).unwrap();
        println!(
            "maze, seed {seed}: action {} ({:?})",
            result.best_move(),
            result
                .moves()
                .iter()
                .map(|m| (m.mv, m.visits))
                .collect::<Vec<_>>()
        );
        assert!(optimal.contains(&result.best_move()), "seed {seed}");
    }
}

#[test]
fn stochastic_chain_values_converge_to_the_expected_return() {
    let (slip, gamma) = (0.3, 0.9);
    let chain = Chain::new()
        .with_slip(slip)
        .unwrap()
        .with_discount(gamma)
        .unwrap();
    let exact = value_iteration(&chain, gamma, 1e-13, 10_000).unwrap();
    let mut rng = rng_from_seed(3);
    let mut errors = Vec::new();
    for sims in [1_000, 50_000] {
        let mut mcts = MdpMcts::new(MctsConfig::uct().with_simulations(sims), chain).unwrap();
        for s in [Chain::S0, Chain::S1] {
            let result = mcts.search(&s, &mut rng).unwrap();
            let a = result.best_move();
            assert_eq!(a, Chain::RIGHT);
            let q = result.best().q().unwrap();
            let q_star = exact.q_row(s)[a];
            println!(
                "slip {slip}, {sims} simulations: Q({s}, R) = {q:.4} (Q* = {q_star:.4}), V = {:.4} (V* = {:.4})",
                result.value(),
                exact.v[s]
            );
            errors.push((q - q_star).abs());
            if sims == 50_000 {
                assert!((q - q_star).abs() < 0.05, "Q({s}, R) = {q}, Q* = {q_star}");
                assert!((result.value() - exact.v[s]).abs() < 0.05);
            }
        }
    }
    // The estimates move towards the exact values as simulations grow.
    assert!(errors[2] < errors[0] && errors[3] < errors[1], "{errors:?}");
}

#[test]
fn chance_nodes_see_outcomes_with_their_probabilities() {
    // From S1, R reaches S2 with probability 0.7 and slips back to S0 with 0.3: the
    // outcome children of the root's R node are visited in that proportion.
    let chain = Chain::new()
        .with_slip(0.3)
        .unwrap()
        .with_discount(0.9)
        .unwrap();
    let mut mcts = MdpMcts::new(MctsConfig::uct().with_simulations(20_000), chain).unwrap();
    let result = mcts.search(&Chain::S1, &mut rng_from_seed(4)).unwrap();
    assert_eq!(result.best_move(), Chain::RIGHT);
    let tree = mcts.trees()[0].tree();
    let right = tree
        .find_child(ROOT, &MdpLabel::Action(Chain::RIGHT))
        .unwrap();
    let n = f64::from(tree.node(right).visits());
    let mut shares = [0.0; 3];
    for o in tree.children(right) {
        let MdpLabel::Outcome { state, reward } = tree.node(o).label() else {
            panic!("an action node's children are outcomes");
        };
        shares[*state] = f64::from(tree.node(o).visits()) / n;
        assert_eq!(*reward, if *state == Chain::S2 { 1.0 } else { 0.0 });
    }
    println!("outcome shares below (S1, R): {shares:?}");
    // sd of a share over ~19,000 draws is below 0.004.
    assert!((shares[Chain::S0] - 0.3).abs() < 0.015, "{shares:?}");
    assert!((shares[Chain::S2] - 0.7).abs() < 0.015, "{shares:?}");
    assert_eq!(shares[Chain::S1], 0.0);
}

#[test]
fn mdp_search_from_a_terminal_state_is_an_error() {
    let mut mcts = MdpMcts::new(MctsConfig::uct(), Chain::new()).unwrap();
    let err = mcts.search(&Chain::S2, &mut rng_from_seed(0)).unwrap_err();
    assert!(matches!(err, Error::TerminalState(_)), "{err}");
}
