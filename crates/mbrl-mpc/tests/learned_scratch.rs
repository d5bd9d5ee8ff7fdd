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
