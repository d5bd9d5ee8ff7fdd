//! SGD fits the transition model `s' = w0 + w1 s + w2 a` of `LinearSystem1D` (true
//! coefficients `(0, 1, 0.5)`, noise 0.1) from 100 seeded transitions, and lands on the
//! least-squares solution, computed here independently with faer's QR.

use faer::Mat;
use faer::linalg::solvers::SolveLstsq;
use mbrl_core::data::Dataset;
use mbrl_core::optim::{Stop, StopReason, minimize};
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::LinearSystem1D;
use mbrl_optim::{LearningRate, LinearModel, Method, Sampling, Sgd, SgdConfig};

const TRUTH: [f64; 3] = [0.0, LinearSystem1D::STATE_COEF, LinearSystem1D::ACTION_COEF];

/// The least-squares solution of `s' = w0 + w1 s + w2 a` by faer's QR.
fn least_squares(data: &Dataset) -> [f64; 3] {
    let n = data.len();
    let a = Mat::from_fn(n, 3, |i, j| match j {
        0 => 1.0,
        _ => data.input(i)[j - 1],
    });
    let b = Mat::from_fn(n, 1, |i, _| data.target(i)[0]);
    let x = a.qr().solve_lstsq(&b);
    [x[(0, 0)], x[(1, 0)], x[(2, 0)]]
}

fn transitions(seed: u64) -> Dataset {
    let env = LinearSystem1D::new();
    let transitions = env.collect_random_transitions(100, 0.0, &mut rng_from_seed(seed));
    LinearSystem1D::dataset(&transitions).unwrap()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Adam on mini-batches of 10, mean gradient, `eta_t = 0.1 * 0.9985^t`, 500 epochs
/// (5000 updates) from `theta = 0`. (The features are not standardised and the state
/// wanders to `|s| ~ 10`, so the loss is ill-conditioned: plain SGD needs a learning rate
/// below about `1 / E[s^2]` to stay stable and then crawls along the intercept. Adam's
/// per-coordinate scaling does not care.)
fn fit(data: &Dataset, sampling: Sampling, seed: u64) -> Vec<f64> {
    let config = SgdConfig {
        learning_rate: LearningRate::Exponential {
            initial: 0.1,
            gamma: 0.9985,
        },
        method: Method::adam(),
        batch_size: Some(10),
        sampling,
        ..SgdConfig::default()
    };
    let mut sgd = Sgd::new(config, &[0.0; 3]).unwrap();
    let loss = LinearModel::squared_loss(data);
    let report = minimize(
        &mut sgd,
        &loss,
        &Stop::new().max_iterations(500),
        &mut rng_from_seed(seed),
    )
    .unwrap();
    assert_eq!(report.reason, StopReason::MaxIterations);
    assert_eq!(report.iterations, 500);
    report.solution
}

#[test]
fn sgd_on_100_transitions_recovers_the_dynamics_and_the_least_squares_fit() {
    // Twenty datasets, each of one 100-step trajectory under random actions.
    let mut worst_ls = 0.0f64;
    let mut worst_truth = 0.0f64;
    for seed in 0..20 {
        let data = transitions(seed);
        let ls = least_squares(&data);
        let theta = fit(&data, Sampling::WithoutReplacement, 1000 + seed);
        let to_ls = max_abs_diff(&theta, &ls);
        let to_truth = max_abs_diff(&theta, &TRUTH);
        assert!(
            to_ls < 1e-3,
            "seed {seed}: SGD {theta:?} vs least squares {ls:?}: {to_ls}"
        );
        assert!(
            to_truth < 0.05,
            "seed {seed}: SGD {theta:?} vs truth: {to_truth}"
        );
        worst_ls = worst_ls.max(to_ls);
        worst_truth = worst_truth.max(to_truth);
        // The fitted model predicts with the least-squares fit's residual error: the
        // mean squared error of the noise, sigma^2 = 0.01, within sampling error.
        let mse = LinearModel::squared_loss(&data).value(&theta).unwrap() / data.len() as f64;
        assert!((0.005..0.02).contains(&mse), "seed {seed}: mse {mse}");
    }
    println!("worst |SGD - LS| = {worst_ls:e}, worst |SGD - truth| = {worst_truth:e}");
}

#[test]
fn batches_drawn_with_replacement_land_near_the_least_squares_fit() {
    // Drawing with replacement weights some samples twice and others not at all in an
    // epoch: more gradient noise, so the same schedule ends a little farther from the
    // least-squares fit (measured: up to 2e-3 on these seeds).
    for seed in 0..5 {
        let data = transitions(seed);
        let ls = least_squares(&data);
        let theta = fit(&data, Sampling::WithReplacement, 5);
        let d = max_abs_diff(&theta, &ls);
        assert!(d < 5e-3, "seed {seed}: {theta:?} vs {ls:?}: {d}");
    }
}

#[test]
fn same_seed_same_fit() {
    let data = transitions(3);
    assert_eq!(
        fit(&data, Sampling::WithoutReplacement, 9),
        fit(&data, Sampling::WithoutReplacement, 9)
    );
    assert_ne!(
        fit(&data, Sampling::WithoutReplacement, 9),
        fit(&data, Sampling::WithoutReplacement, 10)
    );
}
