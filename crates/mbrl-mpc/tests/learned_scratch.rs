use mbrl_core::seed::rng_from_seed;
use mbrl_envs::Pendulum;
use mbrl_envs::pendulum::wrap_angle;
use mbrl_mpc::*;
use std::time::Instant;

fn upright_last(states: &[f64]) -> bool {
    let n = states.len() / 2;
    (n - 50..n).all(|t| wrap_angle(states[2 * t]).abs() < 0.1)
}

#[test]
fn true_model_budget() {
    let p = Pendulum::new();
    for (pop, el, it, h) in [
        (100, 10, 3, 20),
        (100, 10, 5, 20),
        (200, 20, 3, 20),
        (100, 10, 3, 30),
        (60, 6, 3, 25),
        (100, 10, 2, 25),
    ] {
        let t0 = Instant::now();
        let mut ok = 0;
        let mut costs = vec![];
        for seed in 0..5 {
            let cem = ShootingCem::new(
                h,
                ShootingCemConfig {
                    population: pop,
                    elites: el,
                    ..Default::default()
                },
            )
            .unwrap();
            let config = MpcConfig {
                horizon: h,
                iterations: it,
                ..MpcConfig::default()
            };
            let mut mpc = Mpc::new(p.clone(), p.clone(), cem, config).unwrap();
            let mut rng = rng_from_seed(seed);
            let run = simulate(&p, &p, &mut mpc, &Pendulum::hanging_down(), 200, &mut rng).unwrap();
            if upright_last(&run.states) {
                ok += 1;
            }
            costs.push(run.cost());
        }
        println!(
            "pop {pop} el {el} it {it} h {h}: ok {ok}/5 costs {:?} time/ep {:.3}s",
            costs.iter().map(|c| c.round()).collect::<Vec<_>>(),
            t0.elapsed().as_secs_f64() / 5.0
        );
    }
}

use mbrl_core::model::ProbabilisticRegressor;
use mbrl_core::optim::Control;
use mbrl_uncertainty::blr::BlrConfig;
use mbrl_uncertainty::features::RandomFourier;
use mbrl_uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl_uncertainty::nn::{Layer, PnnConfig};

fn run_seed<M: ProbabilisticRegressor + Clone + Sync>(model: M, planning: Planning, seed: u64, pop: usize, it: usize, h: usize) -> (Option<usize>, Vec<f64>, Vec<f64>, f64) {
    let p = Pendulum::new();
    let task = ControlTask::new(p.clone(), p.clone(), Pendulum::hanging_down().to_vec()).unwrap();
    let config = AgentConfig {
        mpc: MpcConfig { horizon: h, iterations: it, ..MpcConfig::default() },
        planning,
        learned: LearnedConfig { angles: vec![0], ..LearnedConfig::default() },
        ..AgentConfig::default()
    };
    let cem = ShootingCem::new(h, ShootingCemConfig { population: pop, elites: pop / 10, ..Default::default() }).unwrap();
    let mut rng = rng_from_seed(seed);
    let mut agent = Agent::for_dynamics(config, &p, model, p.clone(), cem, &mut rng).unwrap();
    let mut success = None;
    let t0 = Instant::now();
    let mut obs = |e: &Episode| {
        let last: Vec<&[f64]> = e.next_states().collect();
        let ok = last[last.len() - 50..].iter().all(|s| wrap_angle(s[0]).abs() < 0.1);
        if ok && success.is_none() { success = Some(e.record.episode); return Control::Stop; }
        Control::Continue
    };
    let recs = agent.run(&task, 10, &mut obs).unwrap();
    let t = t0.elapsed().as_secs_f64();
    (success, recs.iter().map(|r| r.total_return.round()).collect(), recs.iter().map(|r| r.one_step_rmse.unwrap_or(f64::NAN)).collect(), t)
}

fn report<M: ProbabilisticRegressor + Clone + Sync>(name: &str, make: impl Fn() -> M, planning: Planning, pop: usize, it: usize, h: usize) {
    let t0 = Instant::now();
    let mut ok = 0;
    for seed in 0..5 {
        let (s, r, e, t) = run_seed(make(), planning.clone(), seed, pop, it, h);
        if s.is_some() { ok += 1; }
        println!("{name} seed {seed}: success {s:?} returns {r:?} rmse {:?} {t:.1}s", e.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>());
    }
    println!("{name}: {ok}/5 in {:.1}s", t0.elapsed().as_secs_f64());
}

#[test]
fn rff_blr() {
    for (d, l) in [(100, 1.0), (200, 1.0)] {
        report(&format!("rff{d} l{l} mean"), || BlrConfig::new(RandomFourier::new(d, l)).build().unwrap(), Planning::Mean, 100, 3, 25);
    }
}

#[test]
fn pe_small() {
    let make = || {
        let net = PnnConfig { max_epochs: 100, batch_size: 32, learning_rate: mbrl_core::descent::LearningRate::Constant(3e-3), ..PnnConfig::with_hidden(vec![Layer::silu(32); 2]) }.build().unwrap();
        Ensemble::new(EnsembleConfig::default(), net).unwrap()
    };
    report("pe 2x32 p5", make, Planning::Particles(ParticleConfig { particles: 5, ..Default::default() }), 100, 3, 25);
}

use mbrl_core::control::{Dynamics, SampledDynamics};
use mbrl_core::replay::{DynamicsTarget, dynamics_dataset, Transition};
use rand::RngExt;

fn pend_data(n: usize) -> mbrl_core::data::Dataset {
    let p = Pendulum::new();
    let mut rng = rng_from_seed(1);
    let mut ts = vec![];
    for _ in 0..n {
        let s = vec![rng.random_range(-3.14..3.14), rng.random_range(-8.0..8.0)];
        let a = vec![rng.random_range(-2.0..2.0)];
        let mut nx = vec![0.0; 2];
        p.step(&s, &a, &mut nx);
        ts.push(Transition { state: s, action: a, reward: 0.0, next_state: nx, terminal: false });
    }
    dynamics_dataset(&ts, DynamicsTarget::Delta).unwrap()
}

fn time_model<M: ProbabilisticRegressor + Clone + Sync>(name: &str, model: M) {
    let data = pend_data(600);
    let mut ld = LearnedDynamics::new(model, 2, 1, LearnedConfig { angles: vec![0], ..Default::default() }).unwrap();
    let t0 = Instant::now();
    ld.fit(&data, &mut rng_from_seed(0)).unwrap();
    let fit = t0.elapsed().as_secs_f64();
    let rows = 640;
    let states: Vec<f64> = (0..rows * 2).map(|i| (i as f64 * 0.37).sin() * 2.0).collect();
    let actions: Vec<f64> = (0..rows).map(|i| (i as f64 * 0.11).cos()).collect();
    let mut next = vec![0.0; rows * 2];
    let members: Vec<usize> = (0..rows).map(|i| i % ld.n_members()).collect();
    let reps = 200;
    let t0 = Instant::now();
    for _ in 0..reps { ld.step_batch(&states, &actions, &mut next); }
    let mean_ns = t0.elapsed().as_secs_f64() / (reps * rows) as f64 * 1e9;
    let mut rng = rng_from_seed(3);
    let t0 = Instant::now();
    for _ in 0..reps { ld.sample_step_batch(&members, &states, &actions, &mut next, &mut rng); }
    let samp_ns = t0.elapsed().as_secs_f64() / (reps * rows) as f64 * 1e9;
    let rmse = ld.one_step_rmse(&pend_data(300)).unwrap();
    println!("{name}: fit {fit:.3}s mean {mean_ns:.0} ns/row sample {samp_ns:.0} ns/row rmse {rmse:.4}");
}

#[test]
fn model_costs() {
    let p = Pendulum::new();
    let rows = 640;
    let states: Vec<f64> = (0..rows * 2).map(|i| (i as f64 * 0.37).sin() * 2.0).collect();
    let actions: Vec<f64> = (0..rows).map(|i| (i as f64 * 0.11).cos()).collect();
    let mut next = vec![0.0; rows * 2];
    let t0 = Instant::now();
    for _ in 0..2000 { p.step_batch(&states, &actions, &mut next); }
    println!("true: {:.1} ns/row", t0.elapsed().as_secs_f64() / (2000 * rows) as f64 * 1e9);
    time_model("rff50", BlrConfig::new(RandomFourier::new(50, 1.0)).build().unwrap());
    time_model("rff100", BlrConfig::new(RandomFourier::new(100, 1.0)).build().unwrap());
    let net = |w: usize| PnnConfig { max_epochs: 100, batch_size: 32, learning_rate: mbrl_core::descent::LearningRate::Constant(3e-3), ..PnnConfig::with_hidden(vec![Layer::silu(w); 2]) }.build().unwrap();
    time_model("pnn 2x32", net(32));
    time_model("pnn 2x64", net(64));
    time_model("pe5 2x32", Ensemble::new(EnsembleConfig::default(), net(32)).unwrap());
    use mbrl_uncertainty::gp::{GpConfig, Rbf, White};
    time_model("gp", GpConfig::new(1.0 * Rbf::ard(vec![1.0; 3]) + White::new(1e-2)).build().unwrap());
}

#[test]
fn pnn_single_mean() {
    let make = || PnnConfig { max_epochs: 100, batch_size: 32, learning_rate: mbrl_core::descent::LearningRate::Constant(3e-3), ..PnnConfig::with_hidden(vec![Layer::silu(32); 2]) }.build().unwrap();
    report("pnn 2x32 mean", make, Planning::Mean, 100, 3, 25);
}
