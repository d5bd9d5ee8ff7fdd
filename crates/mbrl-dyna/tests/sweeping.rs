//! Prioritized sweeping against Dyna-Q on the Dyna maze and its scaled versions (Sutton &
//! Barto 2018, Example 8.4): theta = 1e-4, alpha = 0.5, gamma = 0.95, epsilon = 0.1,
//! n = 5, on 47, 188 and 423 free cells, 10 runs each.
//!
//! **What is counted.** A value update is one assignment
//! `Q(s, a) <- Q(s, a) + alpha (target - Q(s, a))` ([`Counts::value_updates`]). Dyna-Q
//! makes `1 + n` per real step (the direct update and `n` planning updates, whatever
//! their effect); prioritized sweeping makes one per queue pop (at most `n` per real
//! step, none while the queue is empty). The predecessor priorities prioritized
//! sweeping computes are not updates; they are reported beside.
//!
//! **The check.** After every real step, the greedy path is followed from the start with
//! [`QTable::argmax`] (lowest action among ties, no exploration): it passes if it reaches
//! the goal within `floor(1.2 x shortest)` steps (16, 33 and 50 moves for shortest
//! paths of 14, 28 and 42). The count is the agent's value-update count at the first
//! real step after which the check passes.
//!
//! [`Counts::value_updates`]: mbrl_dyna::Counts::value_updates
//! [`QTable::argmax`]: mbrl_dyna::QTable::argmax

use mbrl_core::mdp::Mdp;
use mbrl_core::seed::{SeedRng, rng_from_seed, task_seeds};
use mbrl_dyna::experiment::greedy_path_len;
use mbrl_dyna::{DynaQ, DynaQConfig, PrioritizedSweeping, PrioritizedSweepingConfig, TabularAgent};
use mbrl_envs::GridMaze;

const RUNS: usize = 10;

/// (value updates, real steps) until the greedy path is within `limit` steps.
fn updates_until_near_optimal<A: TabularAgent>(
    agent: &mut A,
    maze: &GridMaze,
    limit: usize,
    rng: &mut SeedRng,
) -> (u64, u64) {
    loop {
        let mut s = maze.initial_state(rng);
        loop {
            let a = agent.choose(s, rng);
            let step = maze.step(&s, &a, rng);
            agent.learn(s, a, &step, rng).unwrap();
            if greedy_path_len(agent.q(), maze, limit, rng)
                .unwrap()
                .is_some()
            {
                let c = agent.counts();
                return (c.value_updates, c.real_steps);
            }
            assert!(
                agent.counts().real_steps < 2_000_000,
                "no near-optimal path"
            );
            if step.terminal {
                break;
            }
            s = step.next;
        }
    }
}

#[test]
fn prioritized_sweeping_needs_fewer_updates_than_dyna_q() {
    let ps_config = PrioritizedSweepingConfig {
        alpha: 0.5,
        gamma: 0.95,
        epsilon: 0.1,
        planning_steps: 5,
        theta: 1e-4,
    };
    let dq_config = DynaQConfig {
        alpha: 0.5,
        gamma: 0.95,
        epsilon: 0.1,
        planning_steps: 5,
    };
    for (k, free) in [(1, 47), (2, 188), (3, 423)] {
        let maze = GridMaze::scaled_dyna_maze(k).unwrap();
        assert_eq!(maze.n_free_cells(), free);
        let shortest = maze.shortest_path_len().unwrap();
        assert_eq!(shortest, 14 * k);
        let limit = (1.2 * shortest as f64).floor() as usize;
        let (mut ps_updates, mut dq_updates) = (0u64, 0u64);
        let (mut ps_real, mut dq_real, mut ps_evals) = (0u64, 0u64, 0u64);
        for seed in task_seeds(&mut rng_from_seed(84), RUNS) {
            let mut rng = rng_from_seed(seed);
            let mut ps = PrioritizedSweeping::for_mdp(ps_config, &maze).unwrap();
            let (u, r) = updates_until_near_optimal(&mut ps, &maze, limit, &mut rng);
            ps_updates += u;
            ps_real += r;
            ps_evals += ps.priority_evaluations();
            // Every update of prioritized sweeping is a planning update.
            assert_eq!(ps.counts().planning_updates, ps.counts().value_updates);

            let mut rng = rng_from_seed(seed);
            let mut dq = DynaQ::for_mdp(dq_config, &maze).unwrap();
            let (u, r) = updates_until_near_optimal(&mut dq, &maze, limit, &mut rng);
            assert_eq!(u, 6 * r);
            dq_updates += u;
            dq_real += r;
        }
        let runs = RUNS as f64;
        let (ps_mean, dq_mean) = (ps_updates as f64 / runs, dq_updates as f64 / runs);
        println!(
            "{free} states (path <= {limit}): prioritized sweeping {ps_mean:.0} updates \
             ({:.0} real steps, {:.0} predecessor priorities), Dyna-Q {dq_mean:.0} updates \
             ({:.0} real steps); ratio {:.2}",
            ps_real as f64 / runs,
            ps_evals as f64 / runs,
            dq_real as f64 / runs,
            dq_mean / ps_mean
        );
        assert!(
            dq_mean >= 1.5 * ps_mean,
            "{free} states: Dyna-Q {dq_mean} vs prioritized sweeping {ps_mean}"
        );
    }
}
