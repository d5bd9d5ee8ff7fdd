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
// ---- end of optim-b benchmarks ----

criterion_group!(
    benches,
    // optim-a
    cem_1d,
    cem_sphere_100,
    sgd_linear_model,
    // optim-b: add group entries below
);
criterion_main!(benches);
