//! Pendulum swing-up by the model-based loop, from hanging down, 200-step episodes, the
//! first one with random actions: within 10 episodes an episode keeps the pendulum
//! upright (`|angle| < 0.1` rad) for its last 50 steps, for at least 4 of 5 seeds. The
//! true-model MPC with the same planner is the upper bound beside it.
//!
//! The model: one probabilistic network (`mbrl-uncertainty`'s `Pnn`: 2 hidden layers of
//! 32 SiLU units, a Gaussian head, Adam with learning rate `3e-3`, batches of 32, at most
//! 100 epochs with early stopping on 10% held out), learning `s' - s` from
//! `(theta, omega, u)` standardised, with `theta` wrapped into `[-pi, pi)` in the input
//! (the state says which coordinate is an angle; no other feature is given: the network
//! has to find `sin theta`, the torque gain and the speed clip itself). Planning: CEM
//! (population 100, 10 elites, 3 iterations per step), horizon 25, deterministic
//! rollouts of the network's mean. This is the cheapest setting that met the target
//! reliably within the test's budget: PETS's probabilistic ensemble (5 such networks on
//! bootstraps, TS-infinity with 5 particles) also succeeds for 5 of 5 seeds (at
//! episodes 3 to 6, measured) but costs about 6 times more per episode (90 s for the five
//! seeds under load); the example `pets_pendulum` runs it.
//!
//! Measured (release, 2 shared cores under a load of 4 to 5): every seed succeeds, at
//! episodes 3 to 5 over the runs made while writing it (the printout), in 11 to 13 s for
//! the whole test.

use mbrl_core::descent::LearningRate;
use mbrl_core::optim::Control;
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::Pendulum;
use mbrl_envs::pendulum::wrap_angle;
use mbrl_mpc::{
    Agent, AgentConfig, ControlTask, Episode, LearnedConfig, Mpc, MpcConfig, Planning, ShootingCem,
    ShootingCemConfig, simulate,
};
use mbrl_uncertainty::nn::{Layer, Pnn, PnnConfig};

const H: usize = 25;
const EPISODES: usize = 10;

fn planner() -> ShootingCem {
    ShootingCem::new(
        H,
        ShootingCemConfig {
            population: 100,
            elites: 10,
            ..ShootingCemConfig::default()
        },
    )
    .unwrap()
}

fn mpc_config() -> MpcConfig {
    MpcConfig {
        horizon: H,
        iterations: 3,
        ..MpcConfig::default()
    }
}

fn network() -> Pnn {
    PnnConfig {
        max_epochs: 100,
        batch_size: 32,
        learning_rate: LearningRate::Constant(3e-3),
        ..PnnConfig::with_hidden(vec![Layer::silu(32); 2])
    }
    .build()
    .unwrap()
}

/// `true` if the wrapped angle stays within 0.1 rad over the last 50 states.
fn upright_at_the_end<'a>(states: impl Iterator<Item = &'a [f64]>) -> bool {
    let angles: Vec<f64> = states.map(|s| wrap_angle(s[0])).collect();
    angles[angles.len() - 50..].iter().all(|a| a.abs() < 0.1)
}

#[test]
fn the_loop_swings_the_pendulum_up_within_ten_episodes_for_four_of_five_seeds() {
    let pendulum = Pendulum::new();
    let task = ControlTask::new(
        pendulum.clone(),
        pendulum.clone(),
        Pendulum::hanging_down().to_vec(),
    )
    .unwrap();
    let mut successes = 0;
    let mut true_returns = Vec::new();
    let mut success_returns = Vec::new();
    for seed in 0..5u64 {
        // The upper bound: the same planner through the true model.
        let mut mpc =
            Mpc::new(pendulum.clone(), pendulum.clone(), planner(), mpc_config()).unwrap();
        let run = simulate(
            &pendulum,
            &pendulum,
            &mut mpc,
            &Pendulum::hanging_down(),
            200,
            &mut rng_from_seed(1000 + seed),
        )
        .unwrap();
        assert!(
            upright_at_the_end((151..=200).map(|t| run.state(t))),
            "true-model MPC, seed {seed}"
        );
        true_returns.push(-run.stage_cost());

        let config = AgentConfig {
            random_episodes: 1,
            episode_steps: 200,
            mpc: mpc_config(),
            planning: Planning::Mean,
            learned: LearnedConfig {
                angles: vec![0],
                ..LearnedConfig::default()
            },
        };
        let mut rng = rng_from_seed(seed);
        let mut agent = Agent::for_dynamics(
            config,
            &pendulum,
            network(),
            pendulum.clone(),
            planner(),
            &mut rng,
        )
        .unwrap();
        let mut success = None;
        let mut stop_when_upright = |e: &Episode| {
            if upright_at_the_end(e.next_states()) {
                success = Some((e.record.episode, e.record.total_return));
                Control::Stop
            } else {
                Control::Continue
            }
        };
        let records = agent.run(&task, EPISODES, &mut stop_when_upright).unwrap();
        assert!(records[0].random && records[1..].iter().all(|r| !r.random));
        let returns: Vec<String> = records
            .iter()
            .map(|r| format!("{:.0}", r.total_return))
            .collect();
        let errors: Vec<String> = records[1..]
            .iter()
            .map(|r| format!("{:.3}", r.one_step_rmse.unwrap()))
            .collect();
        match success {
            Some((episode, total)) => {
                successes += 1;
                success_returns.push(total);
                println!(
                    "seed {seed}: upright at the end of episode {episode} (return {total:.1}; \
                     true-model MPC {:.1}); returns per episode {returns:?}; one-step RMSE {errors:?}",
                    true_returns[seed as usize]
                );
            }
            None => {
                println!("seed {seed}: not upright within {EPISODES} episodes; returns {returns:?}")
            }
        }
        // The data grows by one episode at a time, and the model's one-step error once
        // it has seen the swing is far below the first fit's.
        assert_eq!(agent.data().len(), 200 * records.len());
        let first = records[1].one_step_rmse.unwrap();
        let last = records.last().unwrap().one_step_rmse.unwrap();
        if success.is_some() {
            assert!(last < 0.5 * first, "seed {seed}: RMSE {first} -> {last}");
        }
    }
    assert!(successes >= 4, "{successes} of 5 seeds succeeded");
    // Once upright, the learned loop's episode costs about what the true model's does:
    // a random episode costs over 1600.
    let mean_true = true_returns.iter().sum::<f64>() / 5.0;
    for r in &success_returns {
        assert!(
            *r > 1.25 * mean_true,
            "return {r} vs true-model mean {mean_true}"
        );
    }
}
