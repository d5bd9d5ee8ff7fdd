//! Any `FiniteMdp`, stochastic ones included: a random MDP of our own and the slippery
//! chain, against the optimal values from value iteration.

use mbrl_core::mdp::{Branch, FiniteMdp, Mdp, Step, TabularModel, value_iteration};
use mbrl_core::seed::rng_from_seed;
use mbrl_dyna::experiment::run_steps;
use mbrl_dyna::{
    DynaQ, DynaQConfig, Model, PrioritizedSweeping, PrioritizedSweepingConfig, SampleModel,
};
use mbrl_envs::Chain;
use rand::{Rng, RngExt};

/// A random continuing MDP: 8 states, 3 actions, each pair has 3 successors with random
/// probabilities and a reward in [0, 1] per successor; no terminal state.
struct RandomMdp {
    /// `outcomes[s * 3 + a]` = [(probability, next, reward); 3].
    outcomes: Vec<[(f64, usize, f64); 3]>,
}

const NS: usize = 8;
const NA: usize = 3;

impl RandomMdp {
    fn new(seed: u64) -> Self {
        let mut rng = rng_from_seed(seed);
        let outcomes = (0..NS * NA)
            .map(|_| {
                let w: [f64; 3] = [0.0; 3].map(|_| 0.2 + rng.random::<f64>());
                let total: f64 = w.iter().sum();
                [0, 1, 2].map(|i| (w[i] / total, rng.random_range(0..NS), rng.random::<f64>()))
            })
            .collect();
        RandomMdp { outcomes }
    }
}

impl Mdp for RandomMdp {
    type State = usize;
    type Action = usize;
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        rng.random_range(0..NS)
    }
    fn step<R: Rng + ?Sized>(&self, s: &usize, a: &usize, rng: &mut R) -> Step<usize> {
        let mut u: f64 = rng.random();
        let o = &self.outcomes[s * NA + a];
        for &(p, next, reward) in o {
            if u < p {
                return Step {
                    next,
                    reward,
                    terminal: false,
                };
            }
            u -= p;
        }
        let (_, next, reward) = o[2];
        Step {
            next,
            reward,
            terminal: false,
        }
    }
    fn discount(&self) -> f64 {
        0.9
    }
}

impl FiniteMdp for RandomMdp {
    fn n_states(&self) -> usize {
        NS
    }
    fn n_actions(&self) -> usize {
        NA
    }
}

impl TabularModel for RandomMdp {
    fn branches(&self, s: usize, a: usize, out: &mut Vec<Branch>) {
        out.clear();
        // Successors may repeat: merge them (the learned model sees them as one).
        for &(probability, next, reward) in &self.outcomes[s * NA + a] {
            out.push(Branch {
                probability,
                step: Step {
                    next,
                    reward,
                    terminal: false,
                },
            });
        }
    }
}

#[test]
fn sample_model_learns_the_transition_probabilities() {
    let mdp = RandomMdp::new(1);
    let mut rng = rng_from_seed(2);
    // A uniformly random behaviour (epsilon = 1) visits every pair.
    let config = DynaQConfig {
        epsilon: 1.0,
        planning_steps: 0,
        ..Default::default()
    };
    let mut agent = DynaQ::with_model(config, SampleModel::new(NS, NA).unwrap()).unwrap();
    let steps = 48_000;
    run_steps(&mut agent, |_| &mdp, steps, &mut rng).unwrap();
    let model = agent.model();
    assert_eq!(model.seen_pairs().len(), NS * NA);
    let (mut learned, mut truth) = (Vec::new(), Vec::new());
    let mut worst: f64 = 0.0;
    for pair in 0..NS * NA {
        model.branches(pair, &mut learned);
        mdp.branches(pair / NA, pair % NA, &mut truth);
        let n = model.count(pair) as f64;
        for next in 0..NS {
            let p_hat: f64 = learned
                .iter()
                .filter(|b| b.step.next == next)
                .map(|b| b.probability)
                .sum();
            let p: f64 = truth
                .iter()
                .filter(|b| b.step.next == next)
                .map(|b| b.probability)
                .sum();
            // Within 5 binomial standard errors.
            let se = (p * (1.0 - p) / n).sqrt().max(1e-12);
            worst = worst.max((p_hat - p).abs() / se);
            if p == 0.0 {
                assert_eq!(p_hat, 0.0);
            }
        }
    }
    println!("largest deviation of P_hat from P: {worst:.2} standard errors");
    assert!(worst < 5.0, "{worst}");
}

#[test]
fn prioritized_sweeping_with_expected_updates_reaches_q_star() {
    let mdp = RandomMdp::new(1);
    let q_star = value_iteration(&mdp, 0.9, 1e-12, 10_000).unwrap();
    let mut rng = rng_from_seed(3);
    let config = PrioritizedSweepingConfig {
        alpha: 0.5,
        gamma: 0.9,
        epsilon: 1.0,
        planning_steps: 20,
        theta: 1e-6,
    };
    let model = SampleModel::new(NS, NA).unwrap();
    let mut agent = PrioritizedSweeping::with_model(config, model).unwrap();
    run_steps(&mut agent, |_| &mdp, 48_000, &mut rng).unwrap();
    // Sweep the rest of the queue: Q is then the optimal value of the learned model.
    let mut more = 0;
    while !agent.queue().is_empty() {
        more += mbrl_dyna::TabularAgent::plan(&mut agent, 1000, &mut rng);
    }
    let err = agent.q().max_abs_diff(&q_star.q, 0..NS);
    let scale = q_star.q.iter().cloned().fold(0.0, f64::max);
    println!(
        "prioritized sweeping (sample model): max |Q - Q*| = {err:.4} (Q* up to {scale:.2}); \
         {more} updates to empty the queue"
    );
    // Each pair was tried about 2000 times, so P_hat is within about 0.01 of P, and
    // Q* of the learned model within about gamma / (1 - gamma) * 0.01 = 0.09 of Q*.
    assert!(err < 0.1, "{err}");
    for s in 0..NS {
        let a = agent.q().argmax(s);
        assert!(q_star.q[s * NA + a] >= q_star.v[s] - 0.1, "state {s}");
    }
}

#[test]
fn dyna_q_on_the_slippery_chain() {
    // slip 0.2, gamma 0.9: Dyna-Q with a sample model (sample updates) and with a
    // deterministic model (the last outcome only, wrong here). The sample model's Q
    // ends near Q*; the deterministic model's is biased by whichever outcome came last.
    let chain = Chain::new()
        .with_slip(0.2)
        .unwrap()
        .with_discount(0.9)
        .unwrap();
    let q_star = value_iteration(&chain, 0.9, 1e-12, 10_000).unwrap();
    let config = DynaQConfig {
        alpha: 0.02,
        gamma: 0.9,
        epsilon: 0.5,
        planning_steps: 10,
    };
    let mut errs = Vec::new();
    for with_counts in [true, false] {
        let mut rng = rng_from_seed(4);
        let err = if with_counts {
            let model = SampleModel::new(3, 2).unwrap();
            let mut agent = DynaQ::with_model(config, model).unwrap();
            run_steps(&mut agent, |_| &chain, 20_000, &mut rng).unwrap();
            assert_eq!(agent.q().argmax(0), Chain::RIGHT);
            assert_eq!(agent.q().argmax(1), Chain::RIGHT);
            agent.q().max_abs_diff(&q_star.q, 0..2)
        } else {
            let mut agent = DynaQ::new(config, 3, 2).unwrap();
            run_steps(&mut agent, |_| &chain, 20_000, &mut rng).unwrap();
            agent.q().max_abs_diff(&q_star.q, 0..2)
        };
        errs.push(err);
    }
    println!(
        "slippery chain: max |Q - Q*| with counts {:.4}, last outcome only {:.4}",
        errs[0], errs[1]
    );
    assert!(errs[0] < 0.05, "{errs:?}");
    assert!(errs[1] > errs[0], "{errs:?}");
}
