//! Benchmarks of `mbrl-optim`, on the tasks of the peers (`../shared/peers`); the figures
//! and the side-by-side comparisons are in `docs/BENCHMARKS.md` (section `mbrl-optim`).
//!
//! ```text
//! cargo bench --bench optim                       # everything
//! cargo bench --bench optim -- cem                # the CEM benchmarks only
//! cargo bench --bench optim -- --warm-up-time 1 --measurement-time 3
//! ```

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use mbrl::core::optim::{AskTell, Minimizer, ask_tell_iteration, from_fn};
use mbrl::core::seed::rng_from_seed;
use mbrl::envs::LinearSystem1D;
use mbrl::optim::test_functions::Sphere;
use mbrl::optim::{
    Cem, CemConfig, Covariance, Elites, LearningRate, LinearModel, Method, Reduction, Sgd,
    SgdConfig,
};

// ---- benchmarks of optim-a (CEM, SGD) ----

/// The 1-D worked example: minimise `(a - 2)^2` from `mu = 0`, `sigma = 2`, 20 samples,
/// 5 elites.
fn cem_1d(c: &mut Criterion) {
    let f = from_fn(1, |a: &[f64]| (a[0] - 2.0).powi(2));
    let mut group = c.benchmark_group("cem_1d");
    // One generation (ask 20, evaluate, tell), the search restarted every 10 generations
    // so that the spread does not collapse to 0.
    group.bench_function("generation", |b| {
        let mut cem = Cem::new(CemConfig::plain(20, 5), &[0.0], &[2.0]).unwrap();
        let mut rng = rng_from_seed(0);
        let (mut pop, mut costs) = (Vec::new(), Vec::new());
        let mut k = 0u32;
        b.iter(|| {
            k += 1;
            if k.is_multiple_of(10) {
                cem.warm_start(&[0.0], Some(&[2.0])).unwrap();
            }
            ask_tell_iteration(&mut cem, &f, &mut pop, &mut costs, &mut rng).unwrap();
            black_box(cem.mean()[0])
        })
    });
    // The peers' protocol (numpy `cem_bench.py` part (a)): 1000 seeds, plain update, each
    // run until |mu - 2| < 0.01 or 100 generations.
    group.bench_function("1000_seeds_plain_until_0.01", |b| {
        b.iter(|| {
            let mut converged = 0u32;
            let (mut pop, mut costs) = (Vec::new(), Vec::new());
            for seed in 0..1000 {
                let mut cem = Cem::new(CemConfig::plain(20, 5), &[0.0], &[2.0]).unwrap();
                let mut rng = rng_from_seed(seed);
                for _ in 0..100 {
                    ask_tell_iteration(&mut cem, &f, &mut pop, &mut costs, &mut rng).unwrap();
                    if (cem.mean()[0] - 2.0).abs() < 0.01 {
                        converged += 1;
                        break;
                    }
                }
            }
            black_box(converged)
        })
    });
    // 100 generations from a fresh start (the eqsolver peer runs 100 per solve).
    group.bench_function("100_generations", |b| {
        let mut seed = 0;
        b.iter(|| {
            seed += 1;
            let mut cem = Cem::new(CemConfig::plain(20, 5), &[0.0], &[2.0]).unwrap();
            let mut rng = rng_from_seed(seed);
            let (mut pop, mut costs) = (Vec::new(), Vec::new());
            for _ in 0..100 {
                ask_tell_iteration(&mut cem, &f, &mut pop, &mut costs, &mut rng).unwrap();
            }
            black_box(cem.mean()[0])
        })
    });
    group.finish();
}

/// One CEM generation on the 100-D sphere: 100 samples, 10 elites (diagonal), and 200
/// samples, 20 elites with a full covariance.
fn cem_sphere_100(c: &mut Criterion) {
    let f = Sphere::new(100).unwrap();
    let mut group = c.benchmark_group("cem_sphere100");
    for (name, config) in [
        ("diagonal_generation", CemConfig::default()),
        (
            "full_covariance_generation",
            CemConfig {
                population: 200,
                elites: Elites::Count(20),
                covariance: Covariance::Full,
                ..CemConfig::default()
            },
        ),
    ] {
        group.bench_function(name, |b| {
            let mut cem = Cem::isotropic(config.clone(), &[1.0; 100], 1.0).unwrap();
            let mut rng = rng_from_seed(0);
            let mut k = 0u32;
            b.iter(|| {
                k += 1;
                if k.is_multiple_of(50) {
                    cem.warm_start(&[1.0; 100], None).unwrap();
                }
                cem.iterate(&f, &mut rng).unwrap();
                black_box(cem.mean()[0])
            })
        });
    }
    group.finish();
}

/// SGD epochs of the linear model `s' = w0 + w1 s + w2 a` on 100 transitions of
/// `LinearSystem1D`.
fn sgd_linear_model(c: &mut Criterion) {
    let env = LinearSystem1D::new();
    let data =
        LinearSystem1D::dataset(&env.collect_random_transitions(100, 0.0, &mut rng_from_seed(0)))
            .unwrap();
    let loss = LinearModel::squared_loss(&data);
    let mut group = c.benchmark_group("sgd_linear_model_100");
    for (name, config) in [
        (
            "10_epochs_adam_batch10",
            SgdConfig {
                learning_rate: LearningRate::Exponential {
                    initial: 0.1,
                    gamma: 0.9985,
                },
                method: Method::adam(),
                batch_size: Some(10),
                track_loss: false,
                ..SgdConfig::default()
            },
        ),
        (
            "10_epochs_full_batch_sum",
            SgdConfig {
                learning_rate: LearningRate::Constant(1e-4),
                batch_size: None,
                reduction: Reduction::Sum,
                track_loss: false,
                ..SgdConfig::default()
            },
        ),
    ] {
        group.bench_function(name, |b| {
            let mut rng = rng_from_seed(1);
            b.iter_batched_ref(
                || Sgd::new(config, &[0.0; 3]).unwrap(),
                |sgd| {
                    for _ in 0..10 {
                        sgd.epoch(&loss, &mut rng).unwrap();
                    }
                    black_box(sgd.params()[0])
                },
                BatchSize::SmallInput,
            )
        });
    }
    // The fit of the test (500 epochs of Adam, loss tracked each epoch).
    group.bench_function("fit_500_epochs_adam", |b| {
        let config = SgdConfig {
            learning_rate: LearningRate::Exponential {
                initial: 0.1,
                gamma: 0.9985,
            },
            method: Method::adam(),
            batch_size: Some(10),
            ..SgdConfig::default()
        };
        let mut rng = rng_from_seed(2);
        b.iter(|| {
            let mut sgd = Sgd::new(config, &[0.0; 3]).unwrap();
            for _ in 0..500 {
                sgd.epoch(&loss, &mut rng).unwrap();
            }
            black_box(sgd.params()[0])
        })
    });
    group.finish();
}

// ---- end of optim-a benchmarks ----

// ---- benchmarks of optim-b (annealing, GA, CMA-ES): add functions below ----

/// The median of counts (the mean of the middle two for an even number).
fn median_u64(v: &[u64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_unstable();
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2] as f64
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2]) as f64
    }
}

/// The `cmaes` crate's peer task (`peers/rust` binary `cmaes_rosenbrock`): x0 = 0,
/// sigma0 = 0.5, default population (10), stop at f <= 1e-8; seeds 0..10.
fn cmaes_10d(c: &mut Criterion) {
    use mbrl::core::optim::{Objective, Stop, minimize};
    use mbrl::optim::test_functions::Rosenbrock;
    use mbrl::optim::{Cmaes, CmaesConfig};
    let config = CmaesConfig {
        sigma: 0.5,
        ..CmaesConfig::default()
    };
    let stop = Stop::new().max_evaluations(1_000_000).target_cost(1e-8);
    let rosenbrock = Rosenbrock::new(10).unwrap();
    let sphere = from_fn(10, |x: &[f64]| {
        x.iter().map(|v| (v - 1.0) * (v - 1.0)).sum()
    });
    let problems: [(&str, &dyn Objective); 2] = [("rosenbrock", &rosenbrock), ("sphere", &sphere)];
    // The evaluations to the target and the wall time of each run, timed as the peer
    // times its runs (one run per seed, the median over seeds), printed beside the
    // criterion figures.
    for (name, f) in problems {
        let mut runs: Vec<(u64, f64, bool)> = (0..10)
            .map(|seed| {
                let start = std::time::Instant::now();
                let mut es = Cmaes::new(config, vec![0.0; 10]).unwrap();
                let r = minimize(&mut es, &f, &stop, &mut rng_from_seed(seed)).unwrap();
                (r.evaluations, start.elapsed().as_secs_f64(), r.cost <= 1e-8)
            })
            .collect();
        let hits: Vec<u64> = runs.iter().filter(|r| r.2).map(|r| r.0).collect();
        let missed: Vec<u64> = runs.iter().filter(|r| !r.2).map(|r| r.0).collect();
        runs.sort_by(|a, b| a.1.total_cmp(&b.1));
        println!(
            "cmaes_10d/{name}: {} of seeds 0..10 reach 1e-8, evaluations {hits:?} (median {}); \
             runs that stopped elsewhere: {missed:?}; median wall time of a run {:.3} ms",
            hits.len(),
            median_u64(&hits),
            0.5 * (runs[4].1 + runs[5].1) * 1e3
        );
    }
    let mut group = c.benchmark_group("cmaes_10d");
    // One generation on Rosenbrock (ask 10, evaluate, tell, eigendecomposition every
    // ~3 generations), restarted every 400 generations before it converges.
    group.bench_function("rosenbrock_generation", |b| {
        let mut es = Cmaes::new(config, vec![0.0; 10]).unwrap();
        let mut rng = rng_from_seed(0);
        let (mut pop, mut costs) = (Vec::new(), Vec::new());
        let mut k = 0u32;
        b.iter(|| {
            k += 1;
            if k.is_multiple_of(400) {
                es.warm_start(&[0.0; 10], None).unwrap();
            }
            ask_tell_iteration(&mut es, &rosenbrock, &mut pop, &mut costs, &mut rng).unwrap();
            black_box(es.mean()[0])
        })
    });
    // Whole runs to 1e-8, one per seed 0..10 per iteration: divide by 10 for a run.
    for (name, f) in problems {
        group.bench_function(format!("{name}_to_1e-8_10_seeds"), |b| {
            b.iter(|| {
                let mut total = 0u64;
                for seed in 0..10 {
                    let mut es = Cmaes::new(config, vec![0.0; 10]).unwrap();
                    total += minimize(&mut es, &f, &stop, &mut rng_from_seed(seed))
                        .unwrap()
                        .evaluations;
                }
                black_box(total)
            })
        });
    }
    group.finish();
}

/// Simulated annealing: steps on 10-D Rastrigin, and the argmin peer's 2-D protocol
/// (`peers/rust` binary `anneal_rastrigin`: 100 seeds, x0 uniform in the box, at most
/// 10,000 evaluations, stop at f < 1e-3).
fn anneal_rastrigin(c: &mut Criterion) {
    use mbrl::core::control::Bounds;
    use mbrl::core::optim::{Stop, minimize};
    use mbrl::optim::test_functions::Rastrigin;
    use mbrl::optim::{AnnealConfig, Cooling, GaussianAnnealing, GaussianConfig};
    use rand::RngExt;
    let mut group = c.benchmark_group("anneal_rastrigin");
    let f10 = Rastrigin::new(10).unwrap();
    // 1000 steps (1000 evaluations) on 10-D Rastrigin, all coordinates moved per step.
    group.bench_function("10d_1000_steps", |b| {
        let config = AnnealConfig {
            initial_temperature: 10.0,
            cooling: Cooling::Exponential { rate: 0.9999 },
            restart: None,
        };
        let gaussian = GaussianConfig {
            sigma: 0.1,
            relative: true,
            ..GaussianConfig::default()
        };
        let bounds = Bounds::uniform(10, -5.12, 5.12).unwrap();
        let mut sa = GaussianAnnealing::new(config, gaussian, vec![1.0; 10], Some(bounds)).unwrap();
        let mut rng = rng_from_seed(0);
        b.iter(|| {
            for _ in 0..1000 {
                sa.step(&f10, &mut rng).unwrap();
            }
            black_box(sa.inner().best().1)
        })
    });
    let f2 = Rastrigin::new(2).unwrap();
    let protocol = || {
        let stop = Stop::new().max_evaluations(10_000).target_cost(1e-3);
        let mut successes = 0u32;
        let mut evaluations = 0u64;
        for seed in 0..100 {
            let mut rng = rng_from_seed(seed);
            let x0: Vec<f64> = (0..2).map(|_| rng.random_range(-5.12..5.12)).collect();
            let config = AnnealConfig {
                initial_temperature: 2.0,
                cooling: Cooling::Exponential { rate: 0.999 },
                restart: None,
            };
            let gaussian = GaussianConfig {
                sigma: 2.0,
                one_coordinate: true,
                ..GaussianConfig::default()
            };
            let bounds = Bounds::uniform(2, -5.12, 5.12).unwrap();
            let mut sa = GaussianAnnealing::new(config, gaussian, x0, Some(bounds)).unwrap();
            let r = minimize(&mut sa, &f2, &stop, &mut rng).unwrap();
            successes += u32::from(r.cost < 1e-3);
            evaluations += r.evaluations;
        }
        (successes, evaluations)
    };
    let (successes, evaluations) = protocol();
    println!(
        "anneal_rastrigin/2d: {successes}/100 seeds reach 1e-3, {evaluations} evaluations in all"
    );
    group.bench_function("2d_100_seeds_to_1e-3", |b| b.iter(|| black_box(protocol())));
    group.finish();
}

/// Generalized annealing to the global minimum of 10-D Rastrigin (scipy's
/// `dual_annealing` task, `peers/python/anneal_bench.py`): stop at f < 1e-8 or 1000
/// iterations; seeds 0..20, one run per seed per iteration (divide by 20).
fn gsa_rastrigin_10d(c: &mut Criterion) {
    use mbrl::core::control::Bounds;
    use mbrl::core::optim::{Stop, minimize};
    use mbrl::optim::test_functions::Rastrigin;
    use mbrl::optim::{FiniteDifference, GeneralizedAnnealing, GsaConfig};
    let f = Rastrigin::new(10).unwrap();
    let bounds = Bounds::uniform(10, -5.12, 5.12).unwrap();
    let fd = FiniteDifference::new(f).with_bounds(bounds.clone());
    let stop = Stop::new().max_iterations(1000).target_cost(1e-8);
    let run_analytic = |seed: u64| {
        let mut gsa =
            GeneralizedAnnealing::new(GsaConfig::default(), bounds.clone(), None).unwrap();
        let r = minimize(&mut gsa, &f, &stop, &mut rng_from_seed(seed)).unwrap();
        (r.cost, gsa.stats())
    };
    let run_fd = |seed: u64| {
        let mut gsa =
            GeneralizedAnnealing::new(GsaConfig::default(), bounds.clone(), None).unwrap();
        let r = minimize(&mut gsa, &fd, &stop, &mut rng_from_seed(seed)).unwrap();
        (r.cost, gsa.stats())
    };
    for (name, run) in [
        ("analytic", &run_analytic as &dyn Fn(u64) -> _),
        ("finite_difference", &run_fd),
    ] {
        let mut seconds = Vec::new();
        let runs: Vec<_> = (0..20)
            .map(|seed| {
                let start = std::time::Instant::now();
                let r = run(seed);
                seconds.push(start.elapsed().as_secs_f64());
                r
            })
            .collect();
        seconds.sort_by(f64::total_cmp);
        println!(
            "gsa_rastrigin_10d/{name}: median wall time of a run {:.3} ms",
            0.5 * (seconds[9] + seconds[10]) * 1e3
        );
        let hits = runs.iter().filter(|(c, _)| *c < 1e-8).count();
        let mut evals: Vec<u64> = runs
            .iter()
            .map(|(_, s)| s.finite_difference_evaluations())
            .collect();
        evals.sort_unstable();
        let mut calls: Vec<u64> = runs.iter().map(|(_, s)| s.evaluations()).collect();
        calls.sort_unstable();
        println!(
            "gsa_rastrigin_10d/{name}: {hits}/20 reach 1e-8; evaluations of f counting a gradient \
             as n + 1: median {} (max {}); objective calls: median {}; seed 0: {:?}",
            (evals[9] + evals[10]) / 2,
            evals[19],
            (calls[9] + calls[10]) / 2,
            runs[0]
        );
    }
    let mut group = c.benchmark_group("gsa_rastrigin_10d");
    group.sample_size(20);
    group.bench_function("analytic_gradient_20_seeds", |b| {
        b.iter(|| black_box((0..20).map(|s| run_analytic(s).0).sum::<f64>()))
    });
    group.bench_function("finite_difference_20_seeds", |b| {
        b.iter(|| black_box((0..20).map(|s| run_fd(s).0).sum::<f64>()))
    });
    group.finish();
}

// ---- end of optim-b benchmarks ----

criterion_group!(
    benches,
    // optim-a
    cem_1d,
    cem_sphere_100,
    sgd_linear_model,
    // optim-b: add group entries below
    cmaes_10d,
    anneal_rastrigin,
    gsa_rastrigin_10d,
);
criterion_main!(benches);
