//! A Gaussian process learns a one-dimensional dynamics `s' = g(s) + e` from 40 noisy
//! transitions: the fitted hyperparameters, a table of the prediction against the truth,
//! the calibration of its central 95% interval, and the growth of its epistemic uncertainty away
//! from the data.

use mbrl::core::data::Dataset;
use mbrl::core::model::{ProbabilisticRegressor, Regressor};
use mbrl::core::seed::rng_from_seed;
use mbrl::uncertainty::gp::{Constant, GpConfig, Rbf, White};
use rand::RngExt;
use rand_distr::{Distribution, Normal};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

/// The true dynamics.
fn g(s: f64) -> f64 {
    0.9 * s + 0.6 * (2.0 * s).sin()
}

const NOISE_SD: f64 = 0.05;
const N_TRAIN: usize = 40;
/// The 97.5% quantile of the standard normal: mean +- Z95 std is the central 95% interval.
const Z95: f64 = 1.959_963_984_540_054;
/// The states visited: the data covers [-3, 1.5]; beyond it the model must say it
/// does not know.
const LOW: f64 = -3.0;
const HIGH: f64 = 1.5;

/// The GP section.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new(
        "gp",
        "Gaussian process: learning s' = g(s) + e from samples (mbrl-uncertainty)",
    );
    let mut rng = rng_from_seed(args.seed);
    let eps = Normal::new(0.0, NOISE_SD).expect("valid std");
    let mut data = Dataset::with_dims(1, 1).expect("valid dims");
    for _ in 0..N_TRAIN {
        let x: f64 = rng.random_range(LOW..HIGH);
        data.push(&[x], &[g(x) + eps.sample(&mut rng)])
            .expect("finite sample");
    }
    s.line(format!(
        "g(s) = 0.9 s + 0.6 sin(2 s), e ~ N(0, {NOISE_SD}^2); {N_TRAIN} samples with s ~ U[{LOW}, {HIGH}]"
    ));
    s.line("kernel C * RBF(l) + White(s^2), hyperparameters by maximum marginal likelihood (L-BFGS, 4 restarts)");
    let config = GpConfig {
        restarts: 4,
        ..GpConfig::new(Constant::new(1.0) * Rbf::new(1.0) + White::new(1e-2))
    };
    let mut gp = config.build().expect("valid config");
    gp.fit(&data, &mut rng).expect("the GP fits");
    let h = gp.hyperparameters(0).expect("fitted");
    let noise_sd = h[2].value.sqrt();
    s.metric("signal_sd", "signal std sqrt(C)", h[0].value.sqrt(), None);
    s.metric("length_scale", "length scale l", h[1].value, None);
    s.metric(
        "noise_sd",
        "noise std s",
        noise_sd,
        Some(&format!("{NOISE_SD} (the true noise)")),
    );
    s.metric(
        "log_marginal_likelihood",
        "log marginal likelihood",
        gp.log_marginal_likelihood().expect("fitted"),
        None,
    );

    s.line("     s |   g(s)    mean     std  epist. std | |mean - g| / std");
    let mut table = Vec::new();
    for &x in &[-3.5, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0] {
        let p = gp.predict_distribution(&[x]).expect("fitted");
        let z = (p.mean[0] - g(x)).abs() / p.std(0);
        s.line(format!(
            "  {x:4.1} | {:6.3}  {:6.3}  {:6.3}  {:10.3} | {z:5.2}",
            g(x),
            p.mean[0],
            p.std(0),
            p.epistemic[0].sqrt()
        ));
        table.push(
            serde_json::json!({"s": x, "g": g(x), "mean": p.mean[0], "std": p.std(0),
            "epistemic_std": p.epistemic[0].sqrt()}),
        );
    }
    s.value("table", table);
    s.line(
        "beyond s = 1.5 the mean returns to the prior mean 0 and the std grows toward the prior",
    );
    s.line("std sqrt(C): a stationary prior cannot extrapolate the trend 0.9 s, but it says so");

    // Accuracy and calibration inside the training range, on 2000 fresh transitions.
    let n = 2000;
    let xs: Vec<f64> = (0..n).map(|_| rng.random_range(LOW..HIGH)).collect();
    let (mut mean, mut epi, mut ale) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    gp.predict_var_into(&xs, &mut mean, &mut epi, &mut ale)
        .expect("fitted");
    let rmse = (xs
        .iter()
        .zip(&mean)
        .map(|(x, m)| (m - g(*x)).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let covered = (0..n)
        .filter(|&i| {
            let y = g(xs[i]) + eps.sample(&mut rng);
            (y - mean[i]).abs() <= Z95 * (epi[i] + ale[i]).sqrt()
        })
        .count() as f64
        / n as f64;
    s.metric(
        "rmse_inside",
        "RMSE of the mean vs g on [-3, 1.5]",
        rmse,
        Some(&format!("below the noise std {NOISE_SD}")),
    );
    s.metric(
        "coverage_95",
        "fresh transitions inside the central 95% interval, mean +- 1.96 std",
        covered,
        Some("0.95 for a calibrated model"),
    );
    let inside = (epi.iter().map(|v| v.sqrt()).sum::<f64>()) / n as f64;
    let far = gp.predict_distribution(&[4.0]).expect("fitted").epistemic[0].sqrt();
    s.metric(
        "epistemic_ratio",
        "epistemic std at s = 4 / its mean on the data range",
        far / inside,
        Some("large: the model knows it has not seen s = 4"),
    );

    let grid: Vec<f64> = (0..=160).map(|i| -4.0 + 0.05 * i as f64).collect();
    let m = grid.len();
    let (mut gm, mut ge, mut ga) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
    gp.predict_var_into(&grid, &mut gm, &mut ge, &mut ga)
        .expect("fitted");
    let band: Vec<(f64, f64, f64)> = (0..m)
        .map(|i| {
            let sd = (ge[i] + ga[i]).sqrt();
            (grid[i], gm[i] - 2.0 * sd, gm[i] + 2.0 * sd)
        })
        .collect();
    let path = args.figure_path("gp_next_state.svg");
    line_chart(
        &path,
        "GP of s' = g(s) + e: mean and 2-std band",
        "s",
        "s'",
        &[
            Series::line(
                "GP mean",
                grid.iter().copied().zip(gm.iter().copied()).collect(),
            ),
            Series::line("true g(s)", grid.iter().map(|&x| (x, g(x))).collect()),
            Series::points(
                "samples",
                (0..data.len())
                    .map(|i| (data.input(i)[0], data.target(i)[0]))
                    .collect(),
            ),
        ],
        Some(&band),
    )
    .expect("figure written");
    s.figure(path);
    s
}
