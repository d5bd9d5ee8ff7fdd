//! The double integrator with a learned linear model: after one random episode of 50
//! steps, MPC through the learned model costs within 5% of MPC through the true model.
//!
//! The plant is the exact (zero-order hold) double integrator, `dt = 0.1`, `|u| <= 1`,
//! cost `x'x + u^2`. The agent's first episode draws uniform random actions from
//! `x = (1, 0)` for 50 steps, on the plant itself and on the plant with process noise
//! `N(0, 0.001^2)` on both coordinates (so that the fit is not exact); Bayesian linear regression with identity
//! plus bias features (evidence-maximised `alpha`, `beta`) learns `s' - s` from those 50
//! transitions. Then the agent's controller (CEM, population 500, 50 elites, 5
//! iterations, `H = 20`, deterministic rollouts of the model's mean) and the same
//! controller through the true model each drive the noise-free plant from `(1, 0)` for
//! 200 steps, with the same seeds. Without noise the learned model is the true one to
//! rounding, and so are the costs (measured ratio 1.00000 for seeds 0, 1, 2); with noise
//! the ratios measured 1.00000, 1.00043, 1.01267 (and with noise 0.01, which is as large
//! as the change of position in a step, 1.017, 1.024, 1.58: 50 steps are then too few).

use mbrl_core::control::Dynamics;
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::DoubleIntegrator;
use mbrl_mpc::{
    Agent, AgentConfig, ControlTask, Mpc, MpcConfig, Mppi, MppiConfig, Planning, ShootingCem,
    ShootingCemConfig, Spread, simulate,
};
use mbrl_uncertainty::blr::BlrConfig;
use mbrl_uncertainty::features::IdentityBias;

const H: usize = 20;

fn cem() -> ShootingCem {
    ShootingCem::new(H, ShootingCemConfig::default()).unwrap()
}

#[test]
fn mpc_through_a_linear_model_learned_from_one_random_episode_is_within_five_percent() {
    let plant = DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(-1.0, 1.0)
        .unwrap();
    let cost = plant.cost().clone();
    let x0 = [1.0, 0.0];
    let mpc_config = MpcConfig {
        horizon: H,
        ..MpcConfig::default()
    };
    for (noise, seed) in [0.0, 1e-3]
        .into_iter()
        .flat_map(|n| (0..3).map(move |s| (n, s)))
    {
        let task = ControlTask::new(plant.clone(), cost.clone(), x0.to_vec())
            .unwrap()
            .with_noise(noise)
            .unwrap();
        let config = AgentConfig {
            random_episodes: 1,
            episode_steps: 50,
            mpc: mpc_config.clone(),
            planning: Planning::Mean,
            ..AgentConfig::default()
        };
        let blr = BlrConfig::new(IdentityBias::new()).build().unwrap();
        let mut rng = rng_from_seed(seed);
        let mut agent =
            Agent::for_dynamics(config, &plant, blr, cost.clone(), cem(), &mut rng).unwrap();
        let random = agent.run_episode(&task).unwrap();
        assert!(random.record.random);
        assert_eq!(agent.data().len(), 50);
        agent.fit(&mut rng).unwrap();

        // The learned one-step map against the true A and B (ZOH, dt = 0.1).
        let model = agent.model();
        let mut next = [0.0; 2];
        let (a, b) = (plant.a_matrix(), plant.b_matrix());
        let mut worst: f64 = 0.0;
        for (s, u) in [([1.0, 0.0], 0.0), ([0.0, 1.0], 0.0), ([0.0, 0.0], 1.0)] {
            model.step(&s, &[u], &mut next);
            let truth = [
                a[0] * s[0] + a[1] * s[1] + b[0] * u,
                a[2] * s[0] + a[3] * s[1] + b[1] * u,
            ];
            worst = worst.max((next[0] - truth[0]).abs().max((next[1] - truth[1]).abs()));
        }

        let mut learned_rng = rng_from_seed(100 + seed);
        let learned = simulate(&plant, &cost, &mut agent, &x0, 200, &mut learned_rng).unwrap();
        let mut true_mpc =
            Mpc::new(plant.clone(), cost.clone(), cem(), mpc_config.clone()).unwrap();
        let mut true_rng = rng_from_seed(100 + seed);
        let truth = simulate(&plant, &cost, &mut true_mpc, &x0, 200, &mut true_rng).unwrap();
        let ratio = learned.cost() / truth.cost();
        println!(
            "noise {noise}, seed {seed}: largest one-step error of the learned map {worst:.2e}; closed-loop cost \
             through the learned model {:.4}, through the true model {:.4}, ratio {ratio:.5}",
            learned.cost(),
            truth.cost()
        );
        if noise == 0.0 {
            assert!(worst < 1e-10, "{worst}");
            assert!((ratio - 1.0).abs() < 1e-6, "{ratio}");
        }
        assert!(worst < 5e-3, "{worst}");
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "noise {noise}, seed {seed}: learned {} vs true {}",
            learned.cost(),
            truth.cost()
        );
    }
}

#[test]
fn mppi_through_the_learned_model_plans_as_through_the_true_one() {
    // MPPI (population 500, lambda 1, noise std 0.3, its own covariance as the spread)
    // through the linear model learned from one noise-free random episode: the model is
    // the true one to rounding, so the closed loop is too. (With lambda = 0.1 the weights
    // exp(-(S - min S) / lambda) magnify the rounding differences about tenfold per step,
    // measured, and the two runs part after some 10 steps, at costs 0.4% apart.)
    let plant = DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(-1.0, 1.0)
        .unwrap();
    let cost = plant.cost().clone();
    let x0 = [1.0, 0.0];
    let mpc_config = MpcConfig {
        horizon: H,
        spread: Spread::Optimizer,
        initial_spread: Spread::Optimizer,
        ..MpcConfig::default()
    };
    let mppi = || {
        Mppi::new(
            H,
            1,
            MppiConfig {
                lambda: 1.0,
                noise_std: 0.3,
                ..MppiConfig::default()
            },
        )
        .unwrap()
    };
    let config = AgentConfig {
        episode_steps: 50,
        mpc: mpc_config.clone(),
        planning: Planning::Mean,
        ..AgentConfig::default()
    };
    let blr = BlrConfig::new(IdentityBias::new()).build().unwrap();
    let mut rng = rng_from_seed(7);
    let mut agent =
        Agent::for_dynamics(config, &plant, blr, cost.clone(), mppi(), &mut rng).unwrap();
    let task = ControlTask::new(plant.clone(), cost.clone(), x0.to_vec()).unwrap();
    agent.run_episode(&task).unwrap();
    agent.fit(&mut rng).unwrap();
    let learned = simulate(&plant, &cost, &mut agent, &x0, 200, &mut rng_from_seed(8)).unwrap();
    let mut true_mpc = Mpc::new(plant.clone(), cost.clone(), mppi(), mpc_config).unwrap();
    let truth = simulate(
        &plant,
        &cost,
        &mut true_mpc,
        &x0,
        200,
        &mut rng_from_seed(8),
    )
    .unwrap();
    println!(
        "MPPI: learned {:.6}, true {:.6}",
        learned.cost(),
        truth.cost()
    );
    assert!((learned.cost() / truth.cost() - 1.0).abs() < 1e-6);
    let end = learned.final_state();
    assert!(end[0].abs() < 0.05 && end[1].abs() < 0.05, "{end:?}");
}
