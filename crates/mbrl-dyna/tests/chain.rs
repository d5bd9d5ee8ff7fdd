//! The worked example's three-state chain `S0 <-> S1 -> S2` (+1 on reaching S2), Dyna-Q
//! with alpha = 0.1, gamma = 0.99, epsilon = 0.1 and k = 5 planning steps per real step.

use mbrl_core::mdp::{Mdp, value_iteration};
use mbrl_core::seed::{rng_from_seed, task_seeds};
use mbrl_dyna::{DynaQ, DynaQConfig, QTable, TabularAgent};
use mbrl_envs::Chain;

const SEEDS: usize = 100;
const EPISODES: usize = 200;

fn right_right(q: &QTable) -> bool {
    q.get(Chain::S0, Chain::RIGHT) > q.get(Chain::S0, Chain::LEFT)
        && q.get(Chain::S1, Chain::RIGHT) > q.get(Chain::S1, Chain::LEFT)
}

/// One run of `EPISODES` episodes: the episode after which the greedy policy is first
/// right, right (strictly), the real steps taken until then (checked after every real
/// step), whether it stayed right, right to the end, and the final table.
struct Run {
    episodes: usize,
    real_steps: usize,
    stayed: bool,
    q: QTable,
}

fn run(k: usize, seed: u64) -> Run {
    let chain = Chain::new();
    let config = DynaQConfig {
        alpha: 0.1,
        gamma: 0.99,
        epsilon: 0.1,
        planning_steps: k,
    };
    let mut agent = DynaQ::for_mdp(config, &chain).unwrap();
    let mut rng = rng_from_seed(seed);
    let (mut episodes, mut real_steps, mut stayed, mut t) = (None, None, true, 0);
    for episode in 1..=EPISODES {
        let mut s = chain.initial_state(&mut rng);
        loop {
            let a = agent.choose(s, &mut rng);
            let step = chain.step(&s, &a, &mut rng);
            agent.learn(s, a, &step, &mut rng).unwrap();
            t += 1;
            if real_steps.is_none() && right_right(agent.q()) {
                real_steps = Some(t);
            }
            if step.terminal {
                break;
            }
            s = step.next;
        }
        match (episodes, right_right(agent.q())) {
            (None, true) => episodes = Some(episode),
            (Some(_), false) => stayed = false,
            _ => {}
        }
    }
    Run {
        episodes: episodes.expect("right, right within 200 episodes"),
        real_steps: real_steps.unwrap(),
        stayed,
        q: agent.q().clone(),
    }
}

fn runs(k: usize) -> Vec<Run> {
    task_seeds(&mut rng_from_seed(0), SEEDS)
        .into_iter()
        .map(|s| run(k, s))
        .collect()
}

#[test]
fn greedy_policy_is_right_right_and_planning_saves_real_steps() {
    let with = runs(5);
    let without = runs(0);
    let histogram = |rs: &[Run]| {
        let mut h = std::collections::BTreeMap::new();
        for r in rs {
            *h.entry(r.episodes).or_insert(0usize) += 1;
        }
        h
    };
    let mean_steps =
        |rs: &[Run]| rs.iter().map(|r| r.real_steps as f64).sum::<f64>() / rs.len() as f64;
    let (h5, h0) = (histogram(&with), histogram(&without));
    let (m5, m0) = (mean_steps(&with), mean_steps(&without));
    println!("k = 5: episodes until right, right (episodes: runs) {h5:?}; mean real steps {m5:.2}");
    println!("k = 0: episodes until right, right (episodes: runs) {h0:?}; mean real steps {m0:.2}");

    // Right, right in every run, and it stays so for the remaining episodes.
    assert!(with.iter().chain(&without).all(|r| r.stayed));
    // With k = 5 most runs have it after the first episode; Q-learning alone cannot
    // (Q(S0, R) can only grow once Q(S1, R) > 0, i.e. after the first reward): it needs
    // at least two.
    let after_one = h5.get(&1).copied().unwrap_or(0);
    assert!(after_one > SEEDS / 2, "{h5:?}");
    assert!(with.iter().all(|r| r.episodes <= 2), "{h5:?}");
    assert!(without.iter().all(|r| r.episodes >= 2), "{h0:?}");
    // Fewer real steps with planning, averaged over 100 seeds.
    assert!(m5 < m0, "{m5} >= {m0}");

    // After 200 episodes the learned values approach V*: Q(S1, R) -> 1 and
    // Q(S0, R) -> 0.99 (alpha = 0.1 with planning has long converged on this model).
    let v = value_iteration(&Chain::new(), 0.99, 1e-12, 100).unwrap();
    for r in &with {
        assert!((r.q.get(Chain::S1, Chain::RIGHT) - v.v[Chain::S1]).abs() < 1e-6);
        assert!((r.q.get(Chain::S0, Chain::RIGHT) - v.v[Chain::S0]).abs() < 1e-6);
    }
}

#[test]
fn same_seed_same_table() {
    let a = run(5, 42);
    let b = run(5, 42);
    assert_eq!(a.q, b.q);
    assert_eq!((a.episodes, a.real_steps), (b.episodes, b.real_steps));
}
