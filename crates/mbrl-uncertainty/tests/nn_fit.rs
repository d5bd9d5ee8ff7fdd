//! Probabilistic networks fit noisy data: the mean to within 10% of the noise level and
//! the predicted standard deviation to within 20% of the true one, with constant noise
//! and with noise that grows with |x|.
//!
//! Criteria (fixed seeds, fresh test points drawn independently of the training data):
//! - mean: the RMSE of the predictive mean against fresh *noisy* targets is within 10%
//!   of the noise level, `|RMSE / sigma - 1| <= 0.1` (a perfect mean gives `RMSE ~ sigma`;
//!   the RMS error of the mean against the true function is printed beside it);
//! - std: on a grid across the training range, the predicted std is within 20% of the
//!   true noise std at every grid point, `|std_pred(x) / sigma(x) - 1| <= 0.2`.

use mbrl_core::data::Dataset;
use mbrl_core::descent::LearningRate;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::nn::{Layer, Pnn, PnnConfig};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

const RANGE: f64 = 3.0;

fn truth(x: f64) -> f64 {
    (3.0 * x).sin()
}

fn sample(n: usize, noise: impl Fn(f64) -> f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = rng_from_seed(seed);
    let x: Vec<f64> = (0..n).map(|_| rng.random_range(-RANGE..RANGE)).collect();
    let y = x
        .iter()
        .map(|&v| {
            let e: f64 = StandardNormal.sample(&mut rng);
            truth(v) + noise(v) * e
        })
        .collect();
    (x, y)
}

fn network() -> Pnn {
    PnnConfig {
        batch_size: 64,
        learning_rate: LearningRate::Constant(2e-3),
        max_epochs: 300,
        patience: 30,
        ..PnnConfig::with_hidden(vec![Layer::silu(64); 2])
    }
    .build()
    .unwrap()
}

struct Fit {
    rmse_noisy: f64,
    rmse_truth: f64,
    worst_std_ratio: f64,
}

fn fit_and_score(noise: &dyn Fn(f64) -> f64, seed: u64) -> Fit {
    let (x, y) = sample(3000, noise, seed);
    let data = Dataset::new(x, y, 1, 1).unwrap();
    let mut net = network();
    net.fit(&data, &mut rng_from_seed(seed + 100)).unwrap();
    let report = net.report().unwrap();
    eprintln!(
        "epochs {} (best {}), updates {}, stopped early {}, best validation NLL {:?}",
        report.epochs,
        report.best_epoch,
        report.updates,
        report.stopped_early,
        report.best_validation_nll()
    );

    let (xt, yt) = sample(4000, noise, seed + 1);
    let n = xt.len();
    let (mut mean, mut epi, mut ale) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    net.predict_var_into(&xt, &mut mean, &mut epi, &mut ale)
        .unwrap();
    assert!(epi.iter().all(|&e| e == 0.0));
    let rmse_noisy = (mean
        .iter()
        .zip(&yt)
        .map(|(m, y)| (m - y).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let rmse_truth = (mean
        .iter()
        .zip(&xt)
        .map(|(m, &x)| (m - truth(x)).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();

    let grid: Vec<f64> = (0..=56).map(|i| -2.8 + 0.1 * i as f64).collect();
    let g = grid.len();
    let (mut gm, mut ge, mut ga) = (vec![0.0; g], vec![0.0; g], vec![0.0; g]);
    net.predict_var_into(&grid, &mut gm, &mut ge, &mut ga)
        .unwrap();
    let mut worst: f64 = 0.0;
    for (i, &x) in grid.iter().enumerate() {
        let ratio = ga[i].sqrt() / noise(x);
        if i % 7 == 0 {
            eprintln!(
                "x = {x:+.1}: std {:.4} true {:.4} ratio {ratio:.3}",
                ga[i].sqrt(),
                noise(x)
            );
        }
        worst = worst.max((ratio - 1.0).abs());
    }
    Fit {
        rmse_noisy,
        rmse_truth,
        worst_std_ratio: worst,
    }
}

#[test]
fn fits_sin_3x_with_constant_noise() {
    let sigma = 0.1;
    let fit = fit_and_score(&|_| sigma, 1);
    eprintln!(
        "constant noise 0.1: RMSE vs noisy targets {:.4} (ratio {:.3}), vs truth {:.4}, \
         worst |std ratio - 1| {:.3}",
        fit.rmse_noisy,
        fit.rmse_noisy / sigma,
        fit.rmse_truth,
        fit.worst_std_ratio
    );
    assert!((fit.rmse_noisy / sigma - 1.0).abs() <= 0.1);
    assert!(fit.worst_std_ratio <= 0.2);
}

#[test]
fn tracks_noise_that_grows_with_x() {
    let noise = |x: f64| 0.1 * (1.0 + x * x).sqrt();
    let fit = fit_and_score(&noise, 7);
    // The noise level of the test points: the RMS of sigma(x) over the range.
    let (xt, _) = sample(4000, noise, 8);
    let level = (xt.iter().map(|&x| noise(x).powi(2)).sum::<f64>() / xt.len() as f64).sqrt();
    eprintln!(
        "noise 0.1 sqrt(1 + x^2) (RMS {level:.4}): RMSE vs noisy targets {:.4} (ratio {:.3}), \
         vs truth {:.4}, worst |std ratio - 1| {:.3}",
        fit.rmse_noisy,
        fit.rmse_noisy / level,
        fit.rmse_truth,
        fit.worst_std_ratio
    );
    assert!((fit.rmse_noisy / level - 1.0).abs() <= 0.1);
    assert!(fit.worst_std_ratio <= 0.2);
}
