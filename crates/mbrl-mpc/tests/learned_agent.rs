//! The model-based agent: saving and resuming mid-run gives the same returns as not
//! stopping; the observer sees every episode; the agent is a policy; bad input is an
//! error that names it.

use mbrl_core::control::{Bounds, Dynamics};
use mbrl_core::data::Dataset;
use mbrl_core::descent::LearningRate;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::optim::{Control, NoObserver};
use mbrl_core::policy::{Policy, rollout};
use mbrl_core::replay::Transition;
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::{DoubleIntegrator, Pendulum};
use mbrl_mpc::rollout::{ParticleConfig, TrajectorySampling};
use mbrl_mpc::{
    Agent, AgentConfig, AgentState, ControlTask, Episode, LearnedConfig, MpcConfig, Planning,
    ShootingCem, ShootingCemConfig,
};
use mbrl_uncertainty::blr::BlrConfig;
use mbrl_uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl_uncertainty::features::IdentityBias;
use mbrl_uncertainty::nn::{Layer, Pnn, PnnConfig};
use rand::Rng;

const H: usize = 10;

fn planner() -> ShootingCem {
    ShootingCem::new(
        H,
        ShootingCemConfig {
            population: 30,
            elites: 3,
            ..ShootingCemConfig::default()
        },
    )
    .unwrap()
}

/// PETS's probabilistic ensemble, small: 3 networks of 2 x 16 SiLU units, warm-started
/// between episodes (so the saved weights matter to what follows).
fn ensemble() -> Ensemble<Pnn> {
    let net = PnnConfig {
        max_epochs: 20,
        batch_size: 32,
        learning_rate: LearningRate::Constant(3e-3),
        warm_start: true,
        ..PnnConfig::with_hidden(vec![Layer::silu(16); 2])
    }
    .build()
    .unwrap();
    Ensemble::new(
        EnsembleConfig {
            members: 3,
            ..EnsembleConfig::default()
        },
        net,
    )
    .unwrap()
}

fn config(planning: Planning) -> AgentConfig {
    AgentConfig {
        random_episodes: 1,
        episode_steps: 30,
        mpc: MpcConfig {
            horizon: H,
            iterations: 2,
            ..MpcConfig::default()
        },
        planning,
        learned: LearnedConfig {
            angles: vec![0],
            ..LearnedConfig::default()
        },
    }
}

fn particles() -> Planning {
    Planning::Particles(ParticleConfig {
        particles: 3,
        sampling: TrajectorySampling::Infinity,
        risk: 0.5,
    })
}

fn pendulum_task() -> ControlTask<Pendulum, Pendulum> {
    let p = Pendulum::new();
    ControlTask::new(p.clone(), p, Pendulum::hanging_down().to_vec())
        .unwrap()
        .with_noise(0.01)
        .unwrap()
}

type PetsAgent = Agent<Ensemble<Pnn>, Pendulum, ShootingCem>;

fn pets_agent(seed: u64) -> PetsAgent {
    let p = Pendulum::new();
    Agent::for_dynamics(
        config(particles()),
        &p,
        ensemble(),
        p.clone(),
        planner(),
        &mut rng_from_seed(seed),
    )
    .unwrap()
}

#[test]
fn saving_and_resuming_mid_run_gives_the_same_returns_as_not_stopping() {
    let task = pendulum_task();
    let mut straight = pets_agent(3);
    let records = straight.run(&task, 4, &mut NoObserver).unwrap();
    assert_eq!(records.len(), 4);

    let mut first = pets_agent(3);
    first.run(&task, 2, &mut NoObserver).unwrap();
    let json = serde_json::to_string(first.state()).unwrap();
    drop(first);
    let state: AgentState<Ensemble<Pnn>> = serde_json::from_str(&json).unwrap();
    assert_eq!(state.history().len(), 2);
    let mut resumed = Agent::from_state(state, Pendulum::new(), planner()).unwrap();
    resumed.run(&task, 4, &mut NoObserver).unwrap();

    let returns = |a: &PetsAgent| {
        a.history()
            .iter()
            .map(|r| r.total_return)
            .collect::<Vec<_>>()
    };
    println!(
        "straight {:?}\nresumed  {:?}",
        returns(&straight),
        returns(&resumed)
    );
    for (a, b) in straight.history().iter().zip(resumed.history()) {
        assert_eq!(a.total_return.to_bits(), b.total_return.to_bits());
        assert_eq!(
            a.one_step_rmse.map(f64::to_bits),
            b.one_step_rmse.map(f64::to_bits)
        );
        assert_eq!(a.data_size, b.data_size);
    }
    assert_eq!(resumed.history().len(), 4);
    assert_eq!(straight.data(), resumed.data());
    assert_eq!(straight.model(), resumed.model());
    // The episodes differ from each other (the test would pass trivially otherwise).
    let r = returns(&straight);
    assert!(r.windows(2).all(|w| w[0] != w[1]), "{r:?}");
}

#[test]
fn the_observer_sees_each_episode_and_can_stop_the_run() {
    let plant = DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(-1.0, 1.0)
        .unwrap();
    let cost = plant.cost().clone();
    let task = ControlTask::new(plant.clone(), cost.clone(), vec![1.0, 0.0]).unwrap();
    let mut config = config(Planning::Mean);
    config.learned.angles.clear();
    config.random_episodes = 2;
    let mut agent = Agent::for_dynamics(
        config,
        &plant,
        BlrConfig::new(IdentityBias::new()).build().unwrap(),
        cost,
        planner(),
        &mut rng_from_seed(0),
    )
    .unwrap();
    let mut seen = Vec::new();
    let mut observer = |e: &Episode| {
        seen.push((
            e.record.episode,
            e.record.random,
            e.transitions.len(),
            e.record.data_size,
        ));
        if e.record.episode == 2 {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let records = agent.run(&task, 10, &mut observer).unwrap();
    assert_eq!(
        seen,
        [(0, true, 30, 30), (1, true, 30, 60), (2, false, 30, 90)]
    );
    assert_eq!(records.len(), 3);
    assert!(records[0].one_step_rmse.is_none() && records[0].fit_seconds == 0.0);
    // A linear model of the (noise-free) double integrator is exact.
    assert!(records[2].one_step_rmse.unwrap() < 1e-9);
    assert!(records[2].total_return > records[0].total_return);
    // The run goes on from where it stopped.
    agent.run(&task, 4, &mut NoObserver).unwrap();
    assert_eq!(agent.history().len(), 4);
    assert_eq!(agent.data().len(), 120);
}

#[test]
fn the_agent_is_a_policy_random_until_fitted_then_planning() {
    let plant = DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(-0.5, 0.5)
        .unwrap();
    let cost = plant.cost().clone();
    let task = ControlTask::new(plant.clone(), cost.clone(), vec![2.0, 0.0]).unwrap();
    let mut c = config(Planning::Mean);
    c.learned.angles.clear();
    let mut agent = Agent::for_dynamics(
        c,
        &plant,
        BlrConfig::new(IdentityBias::new()).build().unwrap(),
        cost,
        planner(),
        &mut rng_from_seed(1),
    )
    .unwrap();
    let mut rng = rng_from_seed(2);
    assert!(agent.controller().is_none());
    let random = rollout(&task, &mut agent, 40, &mut rng).unwrap();
    assert!(random.iter().all(|t| t.action[0].abs() <= 0.5));
    let spread = random
        .iter()
        .map(|t| t.action[0])
        .fold(0.0f64, |a, u| a.max(u.abs()));
    assert!(spread > 0.3, "uniform in [-0.5, 0.5]: {spread}");
    agent.add_transitions(&random).unwrap();
    agent.fit(&mut rng).unwrap();
    assert!(agent.controller().is_some());
    // From x = (2, 0) the plan pushes back hard (the bound is 0.5).
    let u = Policy::<[f64]>::act(&mut agent, &[2.0, 0.0], &mut rng).unwrap();
    assert!(u[0] < -0.3 && u[0] >= -0.5, "{u:?}");
    let planned = rollout(&task, &mut agent, 40, &mut rng).unwrap();
    let ret = |ts: &[Transition<Vec<f64>, Vec<f64>>]| ts.iter().map(|t| t.reward).sum::<f64>();
    assert!(ret(&planned) > ret(&random));
}

/// A regressor that claims to be an ensemble of no members.
#[derive(Debug, Clone)]
struct NoMembers;

impl Regressor for NoMembers {
    fn fit<R: Rng + ?Sized>(&mut self, _: &Dataset, _: &mut R) -> mbrl_core::Result<()> {
        Ok(())
    }
    fn input_dim(&self) -> usize {
        3
    }
    fn output_dim(&self) -> usize {
        2
    }
    fn predict_into(&self, _: &[f64], mean: &mut [f64]) -> mbrl_core::Result<()> {
        mean.fill(0.0);
        Ok(())
    }
}

impl ProbabilisticRegressor for NoMembers {
    fn predict_var_into(
        &self,
        _: &[f64],
        mean: &mut [f64],
        e: &mut [f64],
        a: &mut [f64],
    ) -> mbrl_core::Result<()> {
        mean.fill(0.0);
        e.fill(0.0);
        a.fill(0.0);
        Ok(())
    }
    fn n_members(&self) -> usize {
        0
    }
}

#[test]
fn bad_input_is_an_error_that_names_it() {
    let p = Pendulum::new();
    let mut rng = rng_from_seed(0);
    let make = |c: AgentConfig, rng: &mut rand_chacha::ChaCha8Rng| {
        Agent::for_dynamics(c, &p, ensemble(), p.clone(), planner(), rng)
    };
    // Zero particles.
    let e = make(
        config(Planning::Particles(ParticleConfig {
            particles: 0,
            ..ParticleConfig::default()
        })),
        &mut rng,
    )
    .unwrap_err();
    assert!(e.to_string().contains("`particles` = 0"), "{e}");
    // An ensemble of 0 members.
    let e = Ensemble::new(
        EnsembleConfig {
            members: 0,
            ..EnsembleConfig::default()
        },
        ensemble(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("`members` = 0"), "{e}");
    let e = Agent::for_dynamics(
        config(particles()),
        &p,
        NoMembers,
        p.clone(),
        planner(),
        &mut rng,
    )
    .unwrap_err();
    assert!(e.to_string().contains("`n_members` = 0"), "{e}");
    // Other configuration errors.
    let e = make(
        AgentConfig {
            episode_steps: 0,
            ..config(particles())
        },
        &mut rng,
    )
    .unwrap_err();
    assert!(e.to_string().contains("`episode_steps` = 0"), "{e}");
    let mut c = config(particles());
    c.learned.angles = vec![5];
    assert!(
        make(c, &mut rng)
            .unwrap_err()
            .to_string()
            .contains("`angles` = 5")
    );
    let wrong_planner = ShootingCem::new(H + 1, ShootingCemConfig::default()).unwrap();
    let e = Agent::for_dynamics(
        config(particles()),
        &p,
        ensemble(),
        p.clone(),
        wrong_planner,
        &mut rng,
    )
    .unwrap_err();
    assert!(e.to_string().contains("optimizer dimension"), "{e}");
    let unbounded = Bounds::uniform(1, f64::NEG_INFINITY, f64::INFINITY).unwrap();
    let e = Agent::new(
        config(particles()),
        2,
        unbounded,
        ensemble(),
        p.clone(),
        planner(),
        &mut rng,
    )
    .unwrap_err();
    assert!(e.to_string().contains("`bounds`"), "{e}");
    let free = DoubleIntegrator::new(0.1).unwrap();
    let e = Agent::for_dynamics(
        config(particles()),
        &free,
        ensemble(),
        p.clone(),
        planner(),
        &mut rng,
    )
    .unwrap_err();
    assert!(e.to_string().contains("`bounds`"), "{e}");

    let mut agent = make(config(particles()), &mut rng).unwrap();
    // Fitting without data.
    let e = agent.fit(&mut rng).unwrap_err();
    assert!(e.to_string().contains("is empty"), "{e}");
    // A dataset whose state dimension does not match the environment's.
    let three = Dataset::new(vec![0.0; 4], vec![0.0; 3], 4, 3).unwrap();
    let e = agent.add_dataset(&three).unwrap_err();
    assert!(e.to_string().contains("dataset state dimension"), "{e}");
    assert!(e.to_string().contains("expected 2, got 3"), "{e}");
    // NaN in the data.
    let mut ts = vec![
        Transition {
            state: vec![0.0, 0.0],
            action: vec![0.5],
            reward: 0.0,
            next_state: vec![0.0, 0.1],
            terminal: false
        };
        3
    ];
    ts[2].next_state[1] = f64::NAN;
    let e = agent.add_transitions(&ts).unwrap_err();
    assert!(
        e.to_string()
            .contains("non-finite value in `transition next_state` at index 1"),
        "{e}"
    );
    ts[2].next_state = vec![0.0];
    let e = agent.add_transitions(&ts).unwrap_err();
    assert!(
        e.to_string().contains("transition next_state dimension"),
        "{e}"
    );
    assert!(agent.data().is_empty(), "nothing is appended on an error");
    // An environment of another dimension.
    let di = DoubleIntegrator::new(0.1).unwrap();
    let other = ControlTask::new(di.clone(), di.cost().clone(), vec![0.0, 0.0]).unwrap();
    assert!(
        agent.run_episode(&other).is_ok(),
        "2 states and 1 action: fits"
    );
    let cost3 = mbrl_core::control::QuadraticCost::diagonal(&[1.0; 3], &[1.0]).unwrap();
    let three_d = ControlTask::new(Three, cost3, vec![0.0; 3]).unwrap();
    let e = agent.run_episode(&three_d).unwrap_err();
    assert!(
        e.to_string()
            .contains("dimension mismatch in `state`: expected 2, got 3"),
        "{e}"
    );
    assert_eq!(
        agent.history().len(),
        1,
        "the failed episode is not recorded"
    );
}

/// A 3-dimensional system, for the dimension checks.
struct Three;

impl Dynamics for Three {
    fn state_dim(&self) -> usize {
        3
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn step(&self, s: &[f64], _: &[f64], next: &mut [f64]) {
        next.copy_from_slice(s);
    }
}
