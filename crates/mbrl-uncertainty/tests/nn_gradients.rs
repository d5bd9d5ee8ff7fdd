//! The analytic gradient of a probabilistic network's training loss against central
//! differences, for every activation, with the Gaussian head's soft log-variance bounds
//! active, weight decay on every layer and the bound penalty.
//!
//! Criterion: for every parameter `j`, with `g` the analytic gradient and `f` the
//! fourth-order central difference `(8 (L(+h) - L(-h)) - (L(+2h) - L(-2h))) / (12 h)`,
//! `|g_j - f_j| <= 1e-6 * max(|g_j|, |f_j|, 1e-3 ||g||_inf)`: relative error at most
//! `1e-6`, components a thousand times smaller than the largest being compared on the
//! scale of `1e-3 ||g||_inf`.

use mbrl_core::data::Dataset;
use mbrl_core::model::ProbabilisticRegressor;
use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::nn::{Activation, Layer, Pnn, PnnConfig};
use rand_distr::{Distribution, StandardNormal};

const D: usize = 3;
const K: usize = 2;
const ROWS: usize = 9;

fn data(seed: u64) -> Dataset {
    let mut rng = rng_from_seed(seed);
    let mut draw = || -> f64 { StandardNormal.sample(&mut rng) };
    let x: Vec<f64> = (0..ROWS * D).map(|_| 1.5 * draw()).collect();
    let y: Vec<f64> = (0..ROWS * K).map(|_| draw()).collect();
    Dataset::new(x, y, D, K).unwrap()
}

/// A small network with `activation` in both hidden layers, random weights, sizeable
/// biases and weight decay, and log-variance bounds placed inside the range of the raw
/// outputs so that both soft bounds bend the log-variance (the upper one at the 70%
/// quantile, the lower one at the 30% quantile or one unit below the upper).
fn network(activation: Activation, seed: u64) -> Pnn {
    let config = PnnConfig {
        output_weight_decay: 0.07,
        bound_penalty: 0.05,
        ..PnnConfig::with_hidden(vec![
            Layer::new(6, activation).with_weight_decay(0.1),
            Layer::new(5, activation).with_weight_decay(0.03),
        ])
    };
    let mut net = config.build().unwrap();
    let mut rng = rng_from_seed(seed);
    net.initialize(D, K, &mut rng).unwrap();
    let mut theta = net.parameters().unwrap().to_vec();
    let n = theta.len();
    // Nonzero biases (initialisation sets them to 0) and bounds far apart for now.
    let sizes = net.layer_sizes().to_vec();
    let mut at = 0;
    for w in sizes.windows(2) {
        at += w[0] * w[1];
        for b in &mut theta[at..at + w[1]] {
            let z: f64 = StandardNormal.sample(&mut rng);
            *b = 0.3 * z;
        }
        at += w[1];
    }
    let (max_at, min_at) = (n - 2 * K, n - K);
    theta[max_at..max_at + K].fill(20.0);
    theta[min_at..min_at + K].fill(-20.0);
    net.set_parameters(&theta).unwrap();
    // With bounds at +-20 the log-variance is the raw output: read it, and put the bounds
    // at its 70% and 30% quantiles.
    let d = data(seed + 1);
    for i in 0..K {
        let mut raw: Vec<f64> = (0..ROWS)
            .map(|r| {
                let p = net.predict_distribution(d.input(r)).unwrap();
                p.aleatoric[i].ln()
            })
            .collect();
        raw.sort_by(f64::total_cmp);
        theta[max_at + i] = raw[(ROWS * 7) / 10];
        // The soft bounds bend over about one unit of log-variance: keep them apart by
        // at least that much.
        theta[min_at + i] = raw[(ROWS * 3) / 10].min(raw[(ROWS * 7) / 10] - 1.0);
    }
    net.set_parameters(&theta).unwrap();
    net
}

fn check(activation: Activation, seed: u64) {
    let net = network(activation, seed);
    let d = data(seed + 1);
    let n = net.n_parameters();
    let mut grad = vec![0.0; n];
    let loss = net.loss_gradient(&d, &mut grad).unwrap();
    assert!(loss.is_finite());
    let scale = grad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    assert!(scale > 1e-3);

    let theta = net.parameters().unwrap().to_vec();
    let mut probe = net.clone();
    let mut scratch = vec![0.0; n];
    let mut at = |j: usize, delta: f64, probe: &mut Pnn| {
        let mut t = theta.clone();
        t[j] += delta;
        probe.set_parameters(&t).unwrap();
        probe.loss_gradient(&d, &mut scratch).unwrap()
    };
    let h = 1e-5;
    let mut worst: f64 = 0.0;
    for (j, &g) in grad.iter().enumerate() {
        let f = (8.0 * (at(j, h, &mut probe) - at(j, -h, &mut probe))
            - (at(j, 2.0 * h, &mut probe) - at(j, -2.0 * h, &mut probe)))
            / (12.0 * h);
        let denom = g.abs().max(f.abs()).max(1e-3 * scale);
        let rel = (g - f).abs() / denom;
        assert!(
            rel <= 1e-6,
            "{activation:?}: parameter {j} of {n}: analytic {g:e}, numeric {f:e}, relative error {rel:e}"
        );
        worst = worst.max(rel);
    }
    eprintln!(
        "{activation:?}: {n} parameters, loss {loss:.6}, largest |g| {scale:.3e}, worst relative error {worst:.2e}"
    );
}

#[test]
fn relu_network_gradient() {
    check(Activation::Relu, 11);
}

#[test]
fn tanh_network_gradient() {
    check(Activation::Tanh, 12);
}

#[test]
fn silu_network_gradient() {
    check(Activation::Silu, 13);
}

/// The loss itself, by hand: a network without hidden layers is `mu = w_1 x + b_1`,
/// `r = w_2 x + b_2`, and its loss is PETS's mean of `(mu - y)^2 e^{-s} + s` plus the
/// decay and the bound penalty.
#[test]
fn loss_is_the_pets_objective() {
    let config = PnnConfig {
        hidden: vec![],
        output_weight_decay: 0.2,
        bound_penalty: 0.01,
        ..PnnConfig::default()
    };
    let mut net = config.build().unwrap();
    net.initialize(1, 1, &mut rng_from_seed(0)).unwrap();
    // [W (2 x 1), b (2), max, min] = [w_mu, w_r, b_mu, b_r, max, min]
    let (w_mu, w_r, b_mu, b_r, max, min) = (0.7, -0.4, 0.1, -1.0, 0.5, -3.0);
    net.set_parameters(&[w_mu, w_r, b_mu, b_r, max, min])
        .unwrap();
    let x = [-1.0, 0.5, 2.0, 3.5];
    let y = [0.2, -0.3, 1.1, 4.0];
    let softplus = |v: f64| (1.0 + v.exp()).ln();
    let mut sum = 0.0;
    for (&x, &y) in x.iter().zip(&y) {
        let mu = w_mu * x + b_mu;
        let r = w_r * x + b_r;
        let s = min + softplus(max - softplus(max - r) - min);
        sum += (mu - y) * (mu - y) * (-s).exp() + s;
    }
    let expected = sum / 4.0 + 0.5 * 0.2 * (w_mu * w_mu + w_r * w_r) + 0.01 * (max - min);
    let data = Dataset::new(x.to_vec(), y.to_vec(), 1, 1).unwrap();
    let mut grad = vec![0.0; 6];
    let loss = net.loss_gradient(&data, &mut grad).unwrap();
    assert!((loss - expected).abs() < 1e-12, "{loss} vs {expected}");
    // Prediction uses the same head: variance e^s.
    let p = net.predict_distribution(&[2.0]).unwrap();
    let s = min + softplus(max - softplus(max - (w_r * 2.0 + b_r)) - min);
    assert!((p.mean[0] - (w_mu * 2.0 + b_mu)).abs() < 1e-14);
    assert!((p.aleatoric[0] - s.exp()).abs() < 1e-14);
}
