//! Probabilistic neural networks (`mbrl_uncertainty::nn`): training throughput and the
//! ensemble prediction throughput that planning with PETS needs. There is no peer (torch
//! is not installed on this machine); the figures are set beside the floating-point rate
//! they correspond to.
//!
//! The data has the shape of a dynamics model of a 4-dimensional state with one action:
//! 5 inputs, 4 outputs (the change of state), a smooth `y = f(x)`. Networks are PETS's
//! default here: 2 x 200 SiLU, Gaussian head.
//!
//! - `pnn_train/2x200_batch256`: `fit` with 4 epochs over 2560 rows (40 Adam steps of
//!   256 rows, no held-out rows), throughput in training samples per second;
//! - `pnn_forward/batch{256,8000}`: mean and variance of one network on a batch;
//! - `pnn_ensemble_step/ts_8000`: one planning step of PETS with trajectory sampling:
//!   population 400 x 20 particles = 8000 states, each particle propagated through its
//!   own member of a 5-member ensemble (1600 rows per member, `predict_member_into`),
//!   throughput in predictions per second (horizon steps multiply the count, not the
//!   rate);
//! - `pnn_ensemble_step/moments_8000`: the ensemble's moment-matched mean and variance
//!   (every member on all 8000 rows).
//!
//! - `pnn_reference/faer_matmul_forward_shapes_256`: faer's matrix products alone on the
//!   forward pass's three shapes for 256 samples, the ceiling to read the rates against.
//!
//! Before the timings the bench prints the FLOPs per sample of each pass, so that a
//! throughput converts to a FLOP rate.
//!
//! ```text
//! cargo bench --bench pnn
//! ```

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use mbrl::core::data::Dataset;
use mbrl::core::model::{ProbabilisticRegressor, Regressor};
use mbrl::core::seed::rng_from_seed;
use mbrl::uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl::uncertainty::nn::{Pnn, PnnConfig};
use rand::RngExt;

const D: usize = 5;
const K: usize = 4;

fn dataset(n: usize, seed: u64) -> Dataset {
    let mut rng = rng_from_seed(seed);
    let x: Vec<f64> = (0..n * D).map(|_| rng.random_range(-1.0..1.0)).collect();
    let y: Vec<f64> = x
        .chunks_exact(D)
        .flat_map(|r| {
            [
                r[0] * r[4] + 0.1 * r[1],
                (r[1] + r[2]).sin(),
                r[3] * r[3] - r[0],
                0.5 * r[2] * r[4],
            ]
        })
        .collect();
    Dataset::new(x, y, D, K).unwrap()
}

/// `(forward, training step)` floating-point operations per sample of a network with
/// widths `sizes` (multiply-adds counted as 2): the forward products `W_l H_{l-1}`, and
/// for training also `dW_l = dZ_l H_{l-1}'` for every layer and `W_l' dZ_l` for all but
/// the first.
fn flops(sizes: &[usize]) -> (f64, f64) {
    let macs: Vec<f64> = sizes.windows(2).map(|w| (w[0] * w[1]) as f64).collect();
    let forward = 2.0 * macs.iter().sum::<f64>();
    let backward = 2.0 * macs.iter().sum::<f64>() + 2.0 * macs[1..].iter().sum::<f64>();
    (forward, forward + backward)
}

fn config(epochs: usize) -> PnnConfig {
    PnnConfig {
        max_epochs: epochs,
        validation_fraction: 0.0,
        ..PnnConfig::default()
    }
}

fn trained(seed: u64) -> Pnn {
    let mut net = config(2).build().unwrap();
    net.fit(&dataset(2560, 1), &mut rng_from_seed(seed))
        .unwrap();
    net
}

fn bench_train(c: &mut Criterion) {
    let data = dataset(2560, 1);
    let net = trained(0);
    let (fwd, step) = flops(net.layer_sizes());
    eprintln!(
        "pnn: widths {:?}, {} parameters; {:.0} FLOP/sample forward, {:.0} FLOP/sample per \
         training step (forward + backward)",
        net.layer_sizes(),
        net.n_parameters(),
        fwd,
        step
    );
    let mut group = c.benchmark_group("pnn_train");
    group.throughput(Throughput::Elements((4 * data.len()) as u64));
    group.sample_size(10);
    group.bench_function("2x200_batch256", |b| {
        let cfg = config(4);
        let mut rng = rng_from_seed(3);
        b.iter(|| {
            let mut net = cfg.clone().build().unwrap();
            net.fit(black_box(&data), &mut rng).unwrap();
            black_box(net.n_parameters())
        })
    });
    group.finish();
}

fn bench_forward(c: &mut Criterion) {
    let net = trained(0);
    let mut group = c.benchmark_group("pnn_forward");
    for rows in [256usize, 8000] {
        let x = dataset(rows, 5).inputs().to_vec();
        let (mut m, mut v) = (vec![0.0; rows * K], vec![0.0; rows * K]);
        let mut ws = net.workspace().unwrap();
        group.throughput(Throughput::Elements(rows as u64));
        group.bench_with_input(BenchmarkId::new("batch", rows), &rows, |b, _| {
            b.iter(|| {
                net.predict_with(&mut ws, black_box(&x), &mut m, &mut v)
                    .unwrap();
                black_box(m[0])
            })
        });
    }
    group.finish();
}

fn bench_ensemble(c: &mut Criterion) {
    let data = dataset(2560, 1);
    let mut ens = Ensemble::new(EnsembleConfig::default(), config(2).build().unwrap()).unwrap();
    ens.fit(&data, &mut rng_from_seed(7)).unwrap();
    let members = ens.n_members();
    // 400 candidate action sequences x 20 particles; particle p rides member p mod 5, so
    // the states are grouped by member into 5 batches of 1600.
    let rows = 400 * 20;
    let per = rows / members;
    let x = dataset(rows, 9).inputs().to_vec();
    let (mut m, mut v) = (vec![0.0; rows * K], vec![0.0; rows * K]);
    let mut group = c.benchmark_group("pnn_ensemble_step");
    group.throughput(Throughput::Elements(rows as u64));
    group.bench_function("ts_8000", |b| {
        b.iter(|| {
            for e in 0..members {
                let r = e * per..(e + 1) * per;
                ens.predict_member_into(
                    e,
                    black_box(&x[r.start * D..r.end * D]),
                    &mut m[r.start * K..r.end * K],
                    &mut v[r.start * K..r.end * K],
                )
                .unwrap();
            }
            black_box(m[0])
        })
    });
    let mut epi = vec![0.0; rows * K];
    group.bench_function("moments_8000", |b| {
        b.iter(|| {
            ens.predict_var_into(black_box(&x), &mut m, &mut epi, &mut v)
                .unwrap();
            black_box(m[0])
        })
    });
    group.finish();
}

/// The ceiling: faer's matrix product alone on the forward pass's shapes (the three
/// products of a 2 x 200 network on 256 samples), to read the networks' FLOP rates
/// against.
fn bench_matmul(c: &mut Criterion) {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, Par};
    let cols = 256;
    let shapes = [(200usize, D), (200, 200), (2 * K, 200)];
    let ws: Vec<Mat<f64>> = shapes
        .iter()
        .map(|&(r, c)| Mat::from_fn(r, c, |i, j| ((i * 31 + j * 17) % 11) as f64 * 0.01))
        .collect();
    let xs: Vec<Mat<f64>> = shapes
        .iter()
        .map(|&(_, c)| Mat::from_fn(c, cols, |i, j| ((i * 7 + j * 3) % 13) as f64 * 0.01))
        .collect();
    let mut outs: Vec<Mat<f64>> = shapes.iter().map(|&(r, _)| Mat::zeros(r, cols)).collect();
    let flop: usize = shapes.iter().map(|&(r, c)| 2 * r * c * cols).sum();
    let mut group = c.benchmark_group("pnn_reference");
    group.throughput(Throughput::Elements(cols as u64));
    group.bench_function(
        format!("faer_matmul_forward_shapes_256 ({flop} FLOP)"),
        |b| {
            b.iter(|| {
                for ((w, x), o) in ws.iter().zip(&xs).zip(outs.iter_mut()) {
                    matmul(
                        o.as_mut(),
                        Accum::Replace,
                        w.as_ref(),
                        x.as_ref(),
                        1.0,
                        Par::Seq,
                    );
                }
                black_box(outs[0][(0, 0)])
            })
        },
    );
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    targets = bench_train, bench_forward, bench_ensemble, bench_matmul
}
criterion_main!(benches);
