//! The model-based loop on the pendulum swing-up: learn the dynamics from the agent's own
//! data, plan through them with CEM-MPC, act, refit (PETS: Chua et al., NeurIPS 2018).
//!
//! One episode of random torques from hanging down, then episode after episode: fit the
//! model on every transition so far, swing up with MPC through it, add the episode's
//! 200 transitions. Printed per episode: the return, the model's one-step error on the
//! transitions it met, the data size and the wall times; beside them the same MPC through
//! the true model (the upper bound). The figure is the return per episode.
//!
//! Two models: PETS's probabilistic ensemble (5 networks of 2 x 32 SiLU units, each on
//! its bootstrap of the data, particles that keep one member for the whole horizon:
//! TS-infinity), and a single network planned through its mean (the model of the
//! crate's swing-up test, several times cheaper). The network sees `(theta, omega, u)`
//! standardised, the angle wrapped into `[-pi, pi)`; it is told nothing else about the
//! physics.
//!
//! [`run`] is the worked example's budget (both models, at most 8 episodes: about 30 s
//! on 2 busy cores, most of it the ensemble's particles); [`run_small`] is the tour's
//! (the single network only, at most 6 episodes: a few seconds).

use mbrl::core::descent::LearningRate;
use mbrl::core::model::ProbabilisticRegressor;
use mbrl::core::optim::Control;
use mbrl::core::seed::rng_from_seed;
use mbrl::envs::Pendulum;
use mbrl::envs::pendulum::wrap_angle;
use mbrl::mpc::rollout::{ParticleConfig, TrajectorySampling};
use mbrl::mpc::{
    Agent, AgentConfig, ControlTask, Episode, EpisodeRecord, LearnedConfig, Mpc, MpcConfig,
    Planning, ShootingCem, ShootingCemConfig, simulate,
};
use mbrl::uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl::uncertainty::nn::{Layer, Pnn, PnnConfig};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

/// How much work a run does.
struct Budget {
    /// Episodes in all, the random one included (a run stops early once upright).
    episodes: usize,
    population: usize,
    iterations: usize,
    horizon: usize,
    /// Run the probabilistic ensemble with particles too.
    ensemble: bool,
}

const FULL: Budget = Budget {
    episodes: 8,
    population: 100,
    iterations: 3,
    horizon: 25,
    ensemble: true,
};

const SMALL: Budget = Budget {
    episodes: 6,
    population: 100,
    iterations: 3,
    horizon: 25,
    ensemble: false,
};

/// The worked example's budget.
#[allow(dead_code)]
pub fn run(args: &Args) -> Section {
    run_with(args, &FULL, "pets_pendulum.svg")
}

/// The tour's budget: the single network only, at most 6 episodes.
#[allow(dead_code)]
pub fn run_small(args: &Args) -> Section {
    run_with(args, &SMALL, "pets_pendulum_tour.svg")
}

fn network() -> Pnn {
    PnnConfig {
        max_epochs: 100,
        batch_size: 32,
        learning_rate: LearningRate::Constant(3e-3),
        ..PnnConfig::with_hidden(vec![Layer::silu(32); 2])
    }
    .build()
    .expect("valid network")
}

fn planner(b: &Budget) -> ShootingCem {
    ShootingCem::new(
        b.horizon,
        ShootingCemConfig {
            population: b.population,
            elites: b.population / 10,
            ..ShootingCemConfig::default()
        },
    )
    .expect("valid CEM")
}

fn mpc_config(b: &Budget) -> MpcConfig {
    MpcConfig {
        horizon: b.horizon,
        iterations: b.iterations,
        ..MpcConfig::default()
    }
}

fn upright_at_the_end(e: &Episode) -> bool {
    let angles: Vec<f64> = e.next_states().map(|s| wrap_angle(s[0])).collect();
    angles[angles.len() - 50..].iter().all(|a| a.abs() < 0.1)
}

/// Runs the loop with `model` until upright at the end of an episode or `b.episodes`.
fn learn<M: ProbabilisticRegressor + Clone + Sync>(
    s: &mut Section,
    label: &str,
    model: M,
    planning: Planning,
    b: &Budget,
    seed: u64,
) -> (Vec<EpisodeRecord>, Option<usize>) {
    let p = Pendulum::new();
    let task = ControlTask::new(p.clone(), p.clone(), Pendulum::hanging_down().to_vec())
        .expect("valid task");
    let config = AgentConfig {
        random_episodes: 1,
        episode_steps: 200,
        mpc: mpc_config(b),
        planning,
        learned: LearnedConfig {
            angles: vec![0],
            ..LearnedConfig::default()
        },
    };
    let mut rng = rng_from_seed(seed);
    let mut agent = Agent::for_dynamics(config, &p, model, p.clone(), planner(b), &mut rng)
        .expect("valid agent");
    s.line(format!("{label}:"));
    s.line("  episode   return   one-step RMSE   data   fit (s)   act (s)   upright at the end");
    let mut success = None;
    let mut lines = Vec::new();
    let mut observer = |e: &Episode| {
        let r = &e.record;
        let up = upright_at_the_end(e);
        lines.push(format!(
            "  {:>7} {:>8.1}   {:>13}   {:>4}   {:>7.2}   {:>7.2}   {}",
            r.episode,
            r.total_return,
            r.one_step_rmse
                .map_or("(random)".to_string(), |v| format!("{v:.4}")),
            r.data_size,
            r.fit_seconds,
            r.act_seconds,
            if up { "yes" } else { "no" }
        ));
        if up {
            success = Some(r.episode);
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let records = agent
        .run(&task, b.episodes, &mut observer)
        .expect("the loop runs");
    for l in lines {
        s.line(l);
    }
    s.line(format!(
        "  upright (|angle| < 0.1) over the last 50 steps: {}",
        success.map_or(format!("not within {} episodes", b.episodes), |k| {
            format!("at episode {k} (episode 0 is random)")
        })
    ));
    (records, success)
}

fn run_with(args: &Args, b: &Budget, figure: &str) -> Section {
    let mut s = Section::new(
        "pets_pendulum",
        "The model-based loop: pendulum swing-up from the agent's own data (mbrl-mpc + mbrl-uncertainty)",
    );
    let p = Pendulum::new();
    s.line("Pendulum-v1 from hanging down, 200-step episodes, return = -sum of wrap(theta)^2 + 0.1 omega^2 + 0.001 u^2");
    s.line(format!(
        "CEM-MPC: horizon {}, {} candidates, {} elites, {} iterations per step; models of s' - s from (theta, omega, u)",
        b.horizon,
        b.population,
        b.population / 10,
        b.iterations
    ));
    // The upper bound: the same planner through the true model.
    let mut mpc = Mpc::new(p.clone(), p.clone(), planner(b), mpc_config(b)).expect("valid MPC");
    let t0 = std::time::Instant::now();
    let truth = simulate(
        &p,
        &p,
        &mut mpc,
        &Pendulum::hanging_down(),
        200,
        &mut rng_from_seed(args.seed),
    )
    .expect("finite plans");
    let true_return = -truth.stage_cost();
    let true_up = (151..=200).all(|k| wrap_angle(truth.state(k)[0]).abs() < 0.1);
    s.metric(
        "true_model_return",
        "true-model MPC return (the upper bound)",
        true_return,
        Some("one episode, no learning"),
    );
    s.line(format!(
        "  upright at the end: {true_up}; {:.2} s",
        t0.elapsed().as_secs_f64()
    ));

    let mut series = Vec::new();
    let mut curves = Vec::new();
    if b.ensemble {
        let pe = Ensemble::new(EnsembleConfig::default(), network()).expect("5 members");
        let planning = Planning::Particles(ParticleConfig {
            particles: 5,
            sampling: TrajectorySampling::Infinity,
            risk: 0.0,
        });
        let label =
            "PETS: probabilistic ensemble of 5 networks (2 x 32 SiLU), 5 particles, TS-infinity";
        let (records, success) = learn(&mut s, label, pe, planning, b, args.seed);
        s.value(
            "ensemble_returns",
            records.iter().map(|r| r.total_return).collect::<Vec<_>>(),
        );
        s.value("ensemble_success_episode", success.map_or(-1, |k| k as i64));
        curves.push(("probabilistic ensemble, TS-infinity", records));
    }
    let label = "one probabilistic network (2 x 32 SiLU) planned through its mean";
    let (records, success) = learn(&mut s, label, network(), Planning::Mean, b, args.seed);
    s.value(
        "network_returns",
        records.iter().map(|r| r.total_return).collect::<Vec<_>>(),
    );
    s.value("network_success_episode", success.map_or(-1, |k| k as i64));
    curves.push(("one network, mean", records));
    s.line(
        "The tests check the single network over 5 seeds: upright within 10 episodes for every seed (episodes 3-5).",
    );

    let episodes = curves.iter().map(|c| c.1.len()).max().unwrap_or(1);
    for (name, records) in &curves {
        series.push(Series::line(
            name,
            records
                .iter()
                .map(|r| (r.episode as f64, r.total_return))
                .collect(),
        ));
    }
    series.push(Series::line(
        "true-model MPC",
        vec![(0.0, true_return), ((episodes - 1) as f64, true_return)],
    ));
    let path = args.figure_path(figure);
    match line_chart(
        &path,
        "Pendulum swing-up: return per episode of the model-based loop",
        "episode (0 = random actions)",
        "return",
        &series,
        None,
    ) {
        Ok(()) => s.figure(path),
        Err(e) => s.line(format!("figure not written: {e}")),
    }
    s
}
