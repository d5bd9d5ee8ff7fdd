//! Stochastic gradient descent fits a transition model `s' = w0 + w1 s + w2 a`: the two
//! worked iterations by hand-checkable numbers, then the fit on 100 transitions of
//! `LinearSystem1D` next to the least-squares solution.

use faer::Mat;
use faer::linalg::solvers::SolveLstsq;
use mbrl::core::data::Dataset;
use mbrl::core::optim::Minimizer;
use mbrl::core::seed::rng_from_seed;
use mbrl::envs::LinearSystem1D;
use mbrl::optim::{LearningRate, LinearModel, Method, Reduction, Sgd, SgdConfig};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

fn fmt3(v: &[f64]) -> String {
    format!("({:.6}, {:.6}, {:.6})", v[0], v[1], v[2])
}

/// The least-squares solution of `s' = w0 + w1 s + w2 a` (faer's QR).
fn least_squares(data: &Dataset) -> Vec<f64> {
    let n = data.len();
    let a = Mat::from_fn(n, 3, |i, j| if j == 0 { 1.0 } else { data.input(i)[j - 1] });
    let b = Mat::from_fn(n, 1, |i, _| data.target(i)[0]);
    let x = a.qr().solve_lstsq(&b);
    (0..3).map(|i| x[(i, 0)]).collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The SGD section: the worked example, and the fit on 100 transitions drawn with
/// `--seed`.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new(
        "sgd",
        "SGD: the transition model s' = w0 + w1 s + w2 a (mbrl-optim)",
    );

    // The worked example: two transitions, full batch, summed gradient, eta = 0.1.
    let data = Dataset::new(vec![0.0, 1.0, 1.0, -1.0], vec![0.55, 0.40], 2, 1).expect("valid data");
    let loss = LinearModel::squared_loss(&data);
    let config = SgdConfig {
        learning_rate: LearningRate::Constant(0.1),
        batch_size: None,
        reduction: Reduction::Sum,
        ..SgdConfig::default()
    };
    let mut sgd = Sgd::new(config, &[0.20, 0.90, 0.30]).expect("valid config");
    s.line("worked example: transitions (s, a, s') = (0, +1, 0.55), (1, -1, 0.40);");
    s.line("  theta0 = (0.20, 0.90, 0.30), full batch, summed gradient of sum r^2, eta = 0.1");
    let mut rng = rng_from_seed(args.seed);
    for (it, reference) in [(1, "(0.13, 0.82, 0.39)"), (2, "(0.104, 0.788, 0.428)")] {
        sgd.iterate(&loss, &mut rng).expect("a step");
        s.line(format!(
            "  theta{it} = {} (reference: {reference})",
            fmt3(sgd.params())
        ));
        s.value(&format!("theta{it}"), sgd.params().to_vec());
    }

    // The fit on 100 transitions of the noisy system s' = s + 0.5 a + N(0, 0.1^2).
    let env = LinearSystem1D::new();
    let transitions = env.collect_random_transitions(100, 0.0, &mut rng_from_seed(args.seed));
    let data = LinearSystem1D::dataset(&transitions).expect("finite data");
    let loss = LinearModel::squared_loss(&data);
    let ls = least_squares(&data);
    let ls_loss = loss.value(&ls).expect("three parameters");
    let adam = SgdConfig {
        learning_rate: LearningRate::Exponential {
            initial: 0.1,
            gamma: 0.9985,
        },
        method: Method::adam(),
        batch_size: Some(10),
        ..SgdConfig::default()
    };
    let plain = SgdConfig {
        learning_rate: LearningRate::InverseTime {
            initial: 0.005,
            decay: 0.001,
        },
        batch_size: Some(10),
        ..SgdConfig::default()
    };
    let mut curves = Vec::new();
    let mut fitted = Vec::new();
    // The parameter path of the first (Adam) run: (epoch, w_j) for j = 0, 1, 2.
    let mut param_path: [Vec<(f64, f64)>; 3] = Default::default();
    for (name, config) in [("Adam", adam), ("plain SGD", plain)] {
        let mut sgd = Sgd::new(config, &[0.0; 3]).expect("valid config");
        let mut rng = rng_from_seed(args.seed.wrapping_add(1000));
        let mut curve = Vec::with_capacity(500);
        for epoch in 1..=500 {
            match sgd.epoch(&loss, &mut rng) {
                Ok(l) => {
                    curve.push((epoch as f64, (l - ls_loss).max(1e-16).log10()));
                    if name == "Adam" {
                        for (j, w) in sgd.params().iter().enumerate() {
                            param_path[j].push((epoch as f64, *w));
                        }
                    }
                }
                Err(e) => {
                    eprintln!("{name} stopped at epoch {epoch}: {e}");
                    break;
                }
            }
        }
        curves.push((name, curve));
        fitted.push(sgd.params().to_vec());
    }
    let theta = &fitted[0];
    let truth = [0.0, LinearSystem1D::STATE_COEF, LinearSystem1D::ACTION_COEF];
    s.line(format!(
        "fit on 100 transitions of LinearSystem1D (seed {}), Adam, batches of 10, eta_t = 0.1 * 0.9985^t, 500 epochs:",
        args.seed
    ));
    s.line(format!("  theta          = {}", fmt3(theta)));
    s.line(format!("  least squares  = {} (faer QR)", fmt3(&ls)));
    s.line(format!("  truth          = {}", fmt3(&truth)));
    s.metric(
        "fit_vs_least_squares",
        "  max |theta - least squares|",
        max_abs_diff(theta, &ls),
        Some("< 1e-3"),
    );
    s.metric(
        "fit_vs_truth",
        "  max |theta - truth|",
        max_abs_diff(theta, &truth),
        Some("< 0.05"),
    );
    let mse = ls_loss / data.len() as f64;
    s.metric(
        "mse",
        "  mean squared residual",
        loss.value(theta).expect("3 parameters") / data.len() as f64,
        Some(&format!("least squares {mse:.6}; noise variance 0.01")),
    );
    s.line(format!(
        "  plain SGD (eta_t = 0.005 / (1 + 0.001 t)) after 500 epochs: max |theta - least squares| = {:.2e} (the features are not standardised: slow along the intercept)",
        max_abs_diff(&fitted[1], &ls)
    ));
    s.value("theta_fit", theta.clone());
    s.value("least_squares", ls.clone());
    let path = args.figure_path("sgd_linear_model.svg");
    let series: Vec<Series<'_>> = curves
        .iter()
        .map(|(n, c)| Series::line(n, c.clone()))
        .collect();
    line_chart(
        &path,
        "SGD on 100 transitions: loss above least squares",
        "epoch",
        "log10(L(theta) - L(least squares))",
        &series,
        None,
    )
    .expect("the figure is written");
    s.figure(path);

    let path = args.figure_path("sgd_parameter_path.svg");
    let epochs = param_path[0].len() as f64;
    let flat = |v: f64| vec![(1.0, v), (epochs, v)];
    let series = vec![
        Series::line("w0 (intercept)", param_path[0].clone()),
        Series::line("w1 (state)", param_path[1].clone()),
        Series::line("w2 (action)", param_path[2].clone()),
        Series::line("least squares w0", flat(ls[0])),
        Series::line("least squares w1", flat(ls[1])),
        Series::line("least squares w2", flat(ls[2])),
    ];
    line_chart(
        &path,
        "SGD (Adam) parameter path toward least squares",
        "epoch",
        "parameter value",
        &series,
        None,
    )
    .expect("the figure is written");
    s.figure(path);
    s
}
