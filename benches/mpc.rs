//! Benchmarks of `mbrl-mpc`, on the task of the numpy peer
//! (`../shared/peers/python/cem_bench.py`, part (b)); the figures and the side-by-side
//! comparison are in `docs/BENCHMARKS.md` (section `mbrl-mpc`).
//!
//! ```text
//! cargo bench --bench mpc                                   # one thread
//! cargo bench --bench mpc --features parallel               # adds the 1- and 2-thread pools
//! cargo bench --bench mpc -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! The peer's problem: the Euler double integrator `x' = x + dt v`, `v' = v + dt u`,
//! `dt = 0.1`, `|u| <= 1`, stage cost `x^2 + v^2 + 0.01 u^2`, from `(5, 0)`, 100
//! closed-loop steps, horizon 20, CEM with 500 samples, 50 elites, 5 iterations, the
//! spread reset to 1 at every step (as the peer does), the mean warm-started by shifting.
//! The peer scores a sequence by `sum_{t<H} c(x_{t+1}, u_t)`; planning with the terminal
//! weight `Q_f = Q` scores it by the same sum plus the constant `c(x_0)`, so both rank
//! candidates alike. One benchmark iteration is one closed-loop run of 100 plans;
//! criterion's throughput is in plans per second.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mbrl::core::control::{Cost, Dynamics, QuadraticCost};
use mbrl::core::optim::AskTell;
use mbrl::core::seed::rng_from_seed;
use mbrl::envs::{DoubleIntegrator, Pendulum};
use mbrl::mpc::noise::NoiseRng;
use mbrl::mpc::rollout::{Evaluator, Rollout};
use mbrl::mpc::{Mpc, MpcConfig, ShootingCem, ShootingCemConfig, Spread};
use mbrl::optim::{Cem, CemConfig};
use rand_distr::{Distribution, StandardNormal};

const STEPS: usize = 100;
const H: usize = 20;

/// The peer's plant: Euler, `dt = 0.1`, `|u| <= 1`, `Q = I`, `R = 0.01`.
fn peer_plant() -> DoubleIntegrator {
    DoubleIntegrator::euler(0.1)
        .unwrap()
        .with_action_bounds(-1.0, 1.0)
        .unwrap()
        .with_weights([1.0, 0.0, 0.0, 1.0], 0.01)
        .unwrap()
}

/// The peer's planning cost (see the module docs): the stage cost with `Q_f = Q`.
fn peer_planning_cost() -> QuadraticCost {
    QuadraticCost::new(
        vec![1.0, 0.0, 0.0, 1.0],
        vec![0.01],
        Some(vec![1.0, 0.0, 0.0, 1.0]),
    )
    .unwrap()
}

fn peer_config() -> MpcConfig {
    MpcConfig {
        horizon: H,
        iterations: 5,
        spread: Spread::Absolute(1.0),
        initial_spread: Spread::Absolute(1.0),
        ..MpcConfig::default()
    }
}

fn shooting_cem() -> ShootingCem {
    ShootingCem::new(H, ShootingCemConfig::default()).unwrap()
}

fn optim_cem() -> Cem {
    Cem::isotropic(CemConfig::plain(500, 50), &[0.0; H], 1.0).unwrap()
}

/// One closed-loop run of the peer's task; returns its cost.
fn closed_loop<O: AskTell>(
    mpc: &mut Mpc<Rollout<DoubleIntegrator, QuadraticCost>, O>,
    seed: u64,
) -> f64 {
    let plant = peer_plant();
    let mut rng = rng_from_seed(seed);
    mpc.reset_plan();
    let (mut x, mut next, mut u) = ([5.0, 0.0], [0.0; 2], [0.0]);
    let mut cost = 0.0;
    for _ in 0..STEPS {
        mpc.act_into(&x, &mut u, &mut rng).unwrap();
        cost += plant.stage_cost(&x, &u);
        plant.step(&x, &u, &mut next);
        x = next;
    }
    cost
}

/// The peer's own protocol: the best (and the median) of `runs` timed closed-loop runs of
/// 100 plans, as plans per second.
fn best_of(runs: usize, mut run: impl FnMut() -> f64) -> (f64, f64) {
    let mut rates: Vec<f64> = (0..runs)
        .map(|_| {
            let t = std::time::Instant::now();
            black_box(run());
            STEPS as f64 / t.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    (rates[runs - 1], rates[runs / 2])
}

fn report_costs() {
    let mut a = Mpc::new(
        peer_plant(),
        peer_planning_cost(),
        shooting_cem(),
        peer_config(),
    )
    .unwrap();
    let mut b = Mpc::new(
        peer_plant(),
        peer_planning_cost(),
        optim_cem(),
        peer_config(),
    )
    .unwrap();
    let ca: Vec<f64> = (0..5).map(|s| closed_loop(&mut a, s)).collect();
    let cb: Vec<f64> = (0..5).map(|s| closed_loop(&mut b, s)).collect();
    eprintln!(
        "closed-loop cost over 100 steps (peer 530.5, clipped LQR 530.4), seeds 0..5: \
         ShootingCem {ca:.2?}, mbrl-optim Cem {cb:.2?}"
    );
    // The numpy peer reports the best of 3 runs; the best and the median of 9 here.
    let (best, median) = best_of(9, || closed_loop(&mut a, 0));
    eprintln!("ShootingCem, best / median of 9 runs: {best:.0} / {median:.0} plans/s");
    let (best, median) = best_of(9, || closed_loop(&mut b, 0));
    eprintln!("mbrl-optim Cem, best / median of 9 runs: {best:.0} / {median:.0} plans/s");
    #[cfg(feature = "parallel")]
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let (best, median) = pool.install(|| best_of(9, || closed_loop(&mut a, 0)));
        eprintln!(
            "ShootingCem, {threads} thread(s), best / median of 9 runs: {best:.0} / {median:.0} plans/s"
        );
    }
}

fn double_integrator(c: &mut Criterion) {
    report_costs();
    let mut group = c.benchmark_group("mpc_double_integrator");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.sample_size(20);
    let mut shoot = Mpc::new(
        peer_plant(),
        peer_planning_cost(),
        shooting_cem(),
        peer_config(),
    )
    .unwrap();
    group.bench_function("shooting_cem", |b| {
        b.iter(|| black_box(closed_loop(&mut shoot, 0)))
    });
    let mut optim = Mpc::new(
        peer_plant(),
        peer_planning_cost(),
        optim_cem(),
        peer_config(),
    )
    .unwrap();
    group.bench_function("optim_cem", |b| {
        b.iter(|| black_box(closed_loop(&mut optim, 0)))
    });
    #[cfg(feature = "parallel")]
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        group.bench_function(format!("shooting_cem_parallel_{threads}_threads"), |b| {
            pool.install(|| b.iter(|| black_box(closed_loop(&mut shoot, 0))))
        });
    }
    group.finish();
}

/// Pendulum swing-up planning: horizon 30 (1.5 s), the same budget (500 x 5).
fn pendulum(c: &mut Criterion) {
    let mut group = c.benchmark_group("mpc_pendulum");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.sample_size(20);
    let h = 30;
    let config = MpcConfig {
        horizon: h,
        ..MpcConfig::default()
    };
    let p = Pendulum::new();
    let run = |mpc: &mut Mpc<Rollout<Pendulum, Pendulum>, ShootingCem>| {
        let mut rng = rng_from_seed(0);
        mpc.reset_plan();
        let (mut x, mut next, mut u) = (Pendulum::hanging_down(), [0.0; 2], [0.0]);
        let mut cost = 0.0;
        for _ in 0..STEPS {
            mpc.act_into(&x, &mut u, &mut rng).unwrap();
            cost += p.stage_cost(&x, &u);
            p.step(&x, &u, &mut next);
            x = next;
        }
        cost
    };
    let cem = ShootingCem::new(h, ShootingCemConfig::default()).unwrap();
    let mut mpc = Mpc::new(Pendulum::new(), Pendulum::new(), cem, config.clone()).unwrap();
    eprintln!(
        "pendulum closed-loop cost over 100 steps from hanging down (numpy peer: 355.2): {:.2}",
        run(&mut mpc)
    );
    let (best, median) = best_of(5, || run(&mut mpc));
    eprintln!("pendulum, best / median of 5 runs: {best:.0} / {median:.0} plans/s");
    group.bench_function("shooting_cem", |b| b.iter(|| black_box(run(&mut mpc))));
    #[cfg(feature = "parallel")]
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let (best, median) = pool.install(|| best_of(5, || run(&mut mpc)));
        eprintln!(
            "pendulum, {threads} thread(s), best / median of 5 runs: {best:.0} / {median:.0} plans/s"
        );
        group.bench_function(format!("shooting_cem_parallel_{threads}_threads"), |b| {
            pool.install(|| b.iter(|| black_box(run(&mut mpc))))
        });
    }
    group.finish();
}

/// Where a plan's time goes: its 50,000 normals, and its 5 x 500 rollouts of 20 steps.
fn parts(c: &mut Criterion) {
    let mut group = c.benchmark_group("mpc_parts");
    group.throughput(Throughput::Elements(50_000));
    let mut buf = vec![0.0; 50_000];
    group.bench_function("normals_noise_rng", |b| {
        let mut g = NoiseRng::seed_from_u64(0);
        b.iter(|| {
            g.fill_standard_normal(&mut buf);
            black_box(buf[0])
        })
    });
    group.bench_function("normals_chacha8_rand_distr", |b| {
        let mut g = rng_from_seed(0);
        b.iter(|| {
            for v in buf.iter_mut() {
                *v = StandardNormal.sample(&mut g);
            }
            black_box(buf[0])
        })
    });
    let mut rollout = Rollout::new(peer_plant(), peer_planning_cost());
    rollout.prepare(500, H).unwrap();
    let mut g = NoiseRng::seed_from_u64(1);
    let mut pop: Vec<f64> = (0..500 * H).map(|_| g.uniform01() * 2.0 - 1.0).collect();
    let bounds = mbrl::core::control::Bounds::uniform(1, -1.0, 1.0).unwrap();
    let mut costs = vec![0.0; 500];
    group.bench_function("rollouts_5x500x20", |b| {
        let mut rng = rng_from_seed(0);
        b.iter(|| {
            for _ in 0..5 {
                rollout.evaluate(&[5.0, 0.0], &mut pop, Some(&bounds), &mut costs, &mut rng);
            }
            black_box(costs[0])
        })
    });
    group.finish();
}

criterion_group!(benches, double_integrator, pendulum, parts);
criterion_main!(benches);
