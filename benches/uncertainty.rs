//! Gaussian-process regression against scikit-learn's `GaussianProcessRegressor`
//! (`../shared/peers/python/gp_bench.py`) on the same data (`benches/data/gp_n*_d*.txt`,
//! written by `benches/data/gp_data.py` with the script's own draws).
//!
//! Kernel `C(1.0) * RBF(0.5) + White(0.01)`, `fixed_noise = 1e-10` (scikit-learn's
//! `alpha`), no target normalisation: the script's settings. Timed, as in the script:
//!
//! - `gp_fit_fixed`: fitting with these hyperparameters (`optimize: false`);
//! - `gp_predict_mean_std`: mean and standard deviation at the 1000 test points from
//!   the fixed-hyperparameter model;
//! - `gp_fit_optimized`: fitting with hyperparameter optimisation from these values
//!   (L-BFGS, no restarts: scikit-learn's `n_restarts_optimizer=0`).
//!
//! Before the timings, each size prints (to stderr) the log marginal likelihood reached,
//! the evaluations used and the test RMSE, to set beside scikit-learn's JSON lines.
//!
//! ```text
//! cargo bench --bench uncertainty                       # sequential faer
//! cargo bench --bench uncertainty --features parallel   # faer and kernels on rayon
//! ```

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mbrl::core::data::Dataset;
use mbrl::core::model::{ProbabilisticRegressor, Regressor};
use mbrl::core::seed::rng_from_seed;
use mbrl::uncertainty::gp::{Constant, GaussianProcess, GpConfig, Kernel, Rbf, Sum, White};

type K = Sum<mbrl::uncertainty::gp::Product<Constant, Rbf>, White>;

struct GpData {
    n: usize,
    d: usize,
    train: Dataset,
    test_x: Vec<f64>,
    test_f: Vec<f64>,
}

fn load(n: usize, d: usize) -> GpData {
    let path = format!(
        "{}/benches/data/gp_n{n}_d{d}.txt",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let head: Vec<usize> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!((head[0], head[1]), (n, d));
    let mut rows = |count: usize| {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for _ in 0..count {
            let v: Vec<f64> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .map(|s| s.parse().unwrap())
                .collect();
            x.extend_from_slice(&v[..d]);
            y.push(v[d]);
        }
        (x, y)
    };
    let (x, y) = rows(n);
    let (test_x, test_f) = rows(head[2]);
    GpData {
        n,
        d,
        train: Dataset::new(x, y, d, 1).unwrap(),
        test_x,
        test_f,
    }
}

fn kernel() -> K {
    Constant::new(1.0) * Rbf::new(0.5) + White::new(0.01)
}

fn gp(optimize: bool) -> GaussianProcess<K> {
    GpConfig {
        optimize,
        fixed_noise: 1e-10,
        restarts: 0,
        ..GpConfig::new(kernel())
    }
    .build()
    .unwrap()
}

fn rmse(gp: &GaussianProcess<K>, data: &GpData) -> f64 {
    let m = data.test_f.len();
    let mut mean = vec![0.0; m];
    gp.predict_into(&data.test_x, &mut mean).unwrap();
    (mean
        .iter()
        .zip(&data.test_f)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / m as f64)
        .sqrt()
}

fn report(data: &GpData) {
    let mut rng = rng_from_seed(0);
    let mut fixed = gp(false);
    fixed.fit(&data.train, &mut rng).unwrap();
    let mut opt = gp(true);
    let t = std::time::Instant::now();
    opt.fit(&data.train, &mut rng).unwrap();
    let secs = t.elapsed().as_secs_f64();
    let r = opt.reports().unwrap()[0].clone();
    let h = opt.hyperparameters(0).unwrap();
    eprintln!(
        "{{\"bench\": \"mbrl_gp\", \"n\": {}, \"d\": {}, \"fixed_lml\": {:.10}, \"fixed_rmse\": {:.6}, \
         \"optimized_lml\": {:.10}, \"optimized_rmse\": {:.6}, \"signal_var\": {:.6}, \"length_scale\": {:.6}, \
         \"noise_var\": {:.6}, \"lml_evals\": {}, \"iterations\": {}, \"status\": \"{:?}\", \"one_fit_s\": {secs:.4}}}",
        data.n,
        data.d,
        fixed.log_marginal_likelihood().unwrap(),
        rmse(&fixed, data),
        opt.log_marginal_likelihood().unwrap(),
        rmse(&opt, data),
        h[0].value,
        h[1].value,
        h[2].value,
        r.evaluations,
        r.iterations,
        r.status.unwrap(),
    );
    assert_eq!(opt.kernel(0).unwrap().n_params(), 3);
}

fn bench_gp(c: &mut Criterion) {
    for (n, d) in [(200, 1), (1000, 1), (3000, 1), (1000, 4)] {
        let data = load(n, d);
        let id = format!("n{n}_d{d}");
        // The report runs once, and only when a benchmark of this size is selected.
        let reported = std::cell::Cell::new(false);
        let mut group = c.benchmark_group("gp");
        if n >= 3000 {
            group.sample_size(10);
        }
        group.bench_function(BenchmarkId::new("fit_fixed", &id), |b| {
            if !reported.replace(true) {
                report(&data);
            }
            let mut rng = rng_from_seed(0);
            b.iter(|| {
                let mut g = gp(false);
                g.fit(black_box(&data.train), &mut rng).unwrap();
                g
            })
        });
        let mut fixed = gp(false);
        fixed.fit(&data.train, &mut rng_from_seed(0)).unwrap();
        let m = data.test_f.len();
        let (mut mean, mut epi, mut ale, mut std) =
            (vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        group.bench_function(BenchmarkId::new("predict_mean_std", &id), |b| {
            if !reported.replace(true) {
                report(&data);
            }
            b.iter(|| {
                fixed
                    .predict_var_into(black_box(&data.test_x), &mut mean, &mut epi, &mut ale)
                    .unwrap();
                for ((s, e), a) in std.iter_mut().zip(&epi).zip(&ale) {
                    *s = (e + a).sqrt();
                }
                black_box(&std);
            })
        });
        group.sample_size(10);
        if n >= 3000 {
            group.measurement_time(Duration::from_secs(1));
            group.warm_up_time(Duration::from_millis(1));
        }
        group.bench_function(BenchmarkId::new("fit_optimized", &id), |b| {
            if !reported.replace(true) {
                report(&data);
            }
            let mut rng = rng_from_seed(0);
            b.iter(|| {
                let mut g = gp(true);
                g.fit(black_box(&data.train), &mut rng).unwrap();
                g
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench_gp);
criterion_main!(benches);
