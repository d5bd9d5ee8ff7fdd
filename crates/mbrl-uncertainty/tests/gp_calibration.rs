//! Calibration: the fitted GP's central 95% predictive intervals cover 95% of fresh
//! data, and the fitted noise level is the true one.

use mbrl_core::data::Dataset;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::{SeedRng, rng_from_seed};
use mbrl_uncertainty::gp::{GpConfig, Rbf, White};
use rand::RngExt;
use rand_distr::{Distribution, Normal};

const NOISE_SD: f64 = 0.1;

fn sample(n: usize, rng: &mut SeedRng) -> (Vec<f64>, Vec<f64>) {
    let eps = Normal::new(0.0, NOISE_SD).unwrap();
    let x: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|&v| (3.0 * v).sin() + eps.sample(rng))
        .collect();
    (x, y)
}

/// Fits on 200 points of sin(3x) + N(0, 0.1^2) in [-3, 3] and returns the fitted noise
/// std and the coverage of the central 95% intervals on 10,000 fresh noisy points.
fn run(seed: u64) -> (f64, f64) {
    let mut rng = rng_from_seed(seed);
    let (x, y) = sample(200, &mut rng);
    let data = Dataset::new(x, y, 1, 1).unwrap();
    let mut gp = GpConfig::new(1.0 * Rbf::new(1.0) + White::new(0.01))
        .build()
        .unwrap();
    gp.fit(&data, &mut rng).unwrap();
    let fitted_sd = gp.noise_variance(&[0.0], 0).unwrap().sqrt();
    let (xt, yt) = sample(10_000, &mut rng);
    let n = xt.len();
    let (mut mean, mut epi, mut ale) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    gp.predict_var_into(&xt, &mut mean, &mut epi, &mut ale)
        .unwrap();
    let z95 = 1.959_963_984_540_054;
    let covered = (0..n)
        .filter(|&i| (yt[i] - mean[i]).abs() <= z95 * (epi[i] + ale[i]).sqrt())
        .count();
    (fitted_sd, covered as f64 / n as f64)
}

#[test]
fn central_95_percent_intervals_cover_95_percent_of_fresh_points() {
    let (sd, coverage) = run(0);
    assert!(
        (sd - NOISE_SD).abs() <= 0.2 * NOISE_SD,
        "fitted noise sd {sd}"
    );
    assert!((0.93..=0.97).contains(&coverage), "coverage {coverage}");
}

#[test]
fn calibration_holds_on_average_over_datasets() {
    // One dataset's coverage moves with its fitted noise level (the maximum-likelihood
    // noise from 200 points varies by about 5% in std): over seeds 0..40 it ranged
    // 90.9%..97.4% with mean 95.07%. The average over ten datasets is the sharper check
    // that the intervals are neither too narrow nor too wide.
    let runs: Vec<(f64, f64)> = (0..10).map(run).collect();
    for &(sd, _) in &runs {
        assert!(
            (sd - NOISE_SD).abs() <= 0.2 * NOISE_SD,
            "fitted noise sd {sd}"
        );
    }
    let mean = runs.iter().map(|r| r.1).sum::<f64>() / runs.len() as f64;
    assert!((0.94..=0.96).contains(&mean), "mean coverage {mean}");
}
