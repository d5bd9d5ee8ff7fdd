//! One iteration of the model-based loop (`mbrl-mpc`'s `Agent`): fit the model on the
//! data so far, then a 200-step pendulum episode planned through it, for each model type.
//! The figures are in `docs/BENCHMARKS.md` (section `mbrl-mpc`, "The model-based loop").
//!
//! ```text
//! cargo bench --bench mbrl_loop
//! cargo bench --bench mbrl_loop -- --warm-up-time 1 --measurement-time 5 blr
//! ```
//!
//! The setting is the swing-up test's (`crates/mbrl-mpc/tests/learned_pendulum.rs`):
//! Pendulum-v1 from hanging down, 200 steps, CEM-MPC with 100 candidates, 10 elites,
//! 3 iterations per step, horizon 25: 7,500 model rows per plan, 1.5 million per
//! episode (7.5 million with 5 particles). The agent has run one random episode and one
//! episode through a first model (400 transitions); a measured iteration is the next
//! episode (the fit on those 400 transitions, then 200 planned steps), from a clone of
//! that agent, so every iteration does the same work. The models:
//!
//! - `blr_rff`: Bayesian linear regression on 100 random Fourier features (length scale
//!   1 in standardised units), evidence-maximised, planned through its mean;
//! - `gp`: a Gaussian process, kernel `c * RBF(ARD) + white`, hyperparameters fitted by
//!   L-BFGS (no restarts), planned through its mean;
//! - `pnn`: one probabilistic network, 2 x 32 SiLU, planned through its mean;
//! - `pets`: PETS's probabilistic ensemble, 5 such networks on bootstraps, 5 particles per
//!   candidate with TS-infinity (one member per particle).
//!
//! After each benchmark the fit and act times of one iteration are printed apart.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use mbrl::core::descent::LearningRate;
use mbrl::core::model::ProbabilisticRegressor;
use mbrl::core::optim::NoObserver;
use mbrl::core::seed::rng_from_seed;
use mbrl::envs::Pendulum;
use mbrl::mpc::rollout::{ParticleConfig, TrajectorySampling};
use mbrl::mpc::{
    Agent, AgentConfig, ControlTask, LearnedConfig, MpcConfig, Planning, ShootingCem,
    ShootingCemConfig,
};
use mbrl::uncertainty::blr::BlrConfig;
use mbrl::uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl::uncertainty::features::RandomFourier;
use mbrl::uncertainty::gp::{GpConfig, Rbf, White};
use mbrl::uncertainty::nn::{Layer, Pnn, PnnConfig};

const H: usize = 25;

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

/// An agent with `model` that has run the random episode and one planned episode.
fn prepared<M: ProbabilisticRegressor + Clone + Sync>(
    model: M,
    planning: Planning,
    task: &ControlTask<Pendulum, Pendulum>,
) -> Agent<M, Pendulum, ShootingCem> {
    let p = Pendulum::new();
    let config = AgentConfig {
        random_episodes: 1,
        episode_steps: 200,
        mpc: MpcConfig {
            horizon: H,
            iterations: 3,
            ..MpcConfig::default()
        },
        planning,
        learned: LearnedConfig {
            angles: vec![0],
            ..LearnedConfig::default()
        },
    };
    let cem = ShootingCem::new(
        H,
        ShootingCemConfig {
            population: 100,
            elites: 10,
            ..ShootingCemConfig::default()
        },
    )
    .unwrap();
    let mut agent =
        Agent::for_dynamics(config, &p, model, p.clone(), cem, &mut rng_from_seed(0)).unwrap();
    agent.run(task, 2, &mut NoObserver).unwrap();
    agent
}

fn bench_one<M: ProbabilisticRegressor + Clone + Sync>(
    c: &mut Criterion,
    name: &str,
    model: M,
    planning: Planning,
) {
    let p = Pendulum::new();
    let task = ControlTask::new(p.clone(), p, Pendulum::hanging_down().to_vec()).unwrap();
    let agent = prepared(model, planning, &task);
    let mut group = c.benchmark_group("mbrl_loop");
    group.sample_size(10);
    group.bench_function(name, |b| {
        b.iter_batched(
            || agent.clone(),
            |mut a| black_box(a.run_episode(&task).unwrap().record.total_return),
            BatchSize::PerIteration,
        )
    });
    group.finish();
    let mut a = agent.clone();
    let r = a.run_episode(&task).unwrap().record;
    println!(
        "mbrl_loop/{name}: one iteration = fit {:.3} s on {} transitions + act {:.3} s (200 plans); \
         return {:.1}, one-step RMSE {:.2e}",
        r.fit_seconds,
        r.data_size - 200,
        r.act_seconds,
        r.total_return,
        r.one_step_rmse.unwrap_or(f64::NAN)
    );
}

fn mbrl_loop(c: &mut Criterion) {
    bench_one(
        c,
        "blr_rff",
        BlrConfig::new(RandomFourier::new(100, 1.0))
            .build()
            .unwrap(),
        Planning::Mean,
    );
    bench_one(
        c,
        "gp",
        GpConfig::new(1.0 * Rbf::ard(vec![1.0; 3]) + White::new(1e-2))
            .build()
            .unwrap(),
        Planning::Mean,
    );
    bench_one(c, "pnn", network(), Planning::Mean);
    bench_one(
        c,
        "pets",
        Ensemble::new(EnsembleConfig::default(), network()).unwrap(),
        Planning::Particles(ParticleConfig {
            particles: 5,
            sampling: TrajectorySampling::Infinity,
            risk: 0.0,
        }),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    targets = mbrl_loop
}
criterion_main!(benches);
