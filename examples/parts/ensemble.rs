//! Epistemic against aleatoric uncertainty with a bootstrapped ensemble: five Bayesian
//! linear regressions on degree-5 polynomial features, each fitted on its own bootstrap
//! resample of 100 noisy points of sin(x) on [-3, 3]. Inside the data they agree and the
//! uncertainty left is the noise; outside they disagree.

use mbrl::core::data::Dataset;
use mbrl::core::model::{ProbabilisticRegressor, Regressor};
use mbrl::core::seed::rng_from_seed;
use mbrl::uncertainty::blr::BlrConfig;
use mbrl::uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl::uncertainty::features::Polynomial;
use rand::RngExt;
use rand_distr::{Distribution, Normal};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

const NOISE_SD: f64 = 0.1;

/// The ensemble section.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new(
        "ensemble",
        "Ensemble: epistemic against aleatoric uncertainty (mbrl-uncertainty)",
    );
    let mut rng = rng_from_seed(args.seed);
    let eps = Normal::new(0.0, NOISE_SD).expect("valid std");
    let x: Vec<f64> = (0..100).map(|_| rng.random_range(-3.0..3.0)).collect();
    let y: Vec<f64> = x.iter().map(|v| v.sin() + eps.sample(&mut rng)).collect();
    let data = Dataset::new(x, y, 1, 1).expect("finite data");
    s.line("y = sin(x) + N(0, 0.1^2), 100 points on [-3, 3]; 5 members, each a Bayesian linear");
    s.line("regression on 1, x, ..., x^5 (alpha, beta by evidence maximisation) fitted on a bootstrap resample");
    let member = BlrConfig::new(Polynomial::new(5))
        .build()
        .expect("valid config");
    let mut ens = Ensemble::new(EnsembleConfig::default(), member).expect("5 members");
    ens.fit(&data, &mut rng).expect("the members fit");

    s.line("     x |   mean  sin(x) | disagreement  member epist.  aleatoric  (std)");
    let mut table = Vec::new();
    for &x in &[-6.0, -4.5, -3.0, -1.5, 0.0, 1.5, 3.0, 4.5, 6.0] {
        let p = ens.predict_parts(&[x]).expect("fitted");
        s.line(format!(
            "  {x:4.1} | {:6.3}  {:6.3} | {:12.4}  {:13.4}  {:9.4}",
            p.mean[0],
            x.sin(),
            p.disagreement[0].sqrt(),
            p.member_epistemic[0].sqrt(),
            p.aleatoric[0].sqrt()
        ));
        table.push(serde_json::json!({"x": x, "mean": p.mean[0],
            "disagreement_std": p.disagreement[0].sqrt(),
            "member_epistemic_std": p.member_epistemic[0].sqrt(),
            "aleatoric_std": p.aleatoric[0].sqrt()}));
    }
    s.value("table", table);

    let grid: Vec<f64> = (0..=240).map(|i| -6.0 + 0.05 * i as f64).collect();
    let m = grid.len();
    let (mut mean, mut epi, mut ale) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
    ens.predict_var_into(&grid, &mut mean, &mut epi, &mut ale)
        .expect("fitted");
    let inside: Vec<usize> = (0..m).filter(|&i| grid[i].abs() <= 3.0).collect();
    let mean_inside = inside.iter().map(|&i| epi[i].sqrt()).sum::<f64>() / inside.len() as f64;
    let at6 = 0.5 * (epi[0].sqrt() + epi[m - 1].sqrt());
    s.metric(
        "epistemic_ratio",
        "epistemic std at x = +-6 / its mean on [-3, 3]",
        at6 / mean_inside,
        Some("at least 5"),
    );
    let ale_mean = ale.iter().map(|v| v.sqrt()).sum::<f64>() / m as f64;
    s.metric(
        "aleatoric_std",
        "aleatoric std, mean over [-6, 6]",
        ale_mean,
        Some(&format!("{NOISE_SD} (the noise)")),
    );

    let path = args.figure_path("ensemble_uncertainty.svg");
    line_chart(
        &path,
        "Bootstrapped ensemble: the two kinds of uncertainty",
        "x",
        "standard deviation",
        &[
            Series::line(
                "epistemic std",
                grid.iter()
                    .copied()
                    .zip(epi.iter().map(|v| v.sqrt().min(1.0)))
                    .collect(),
            ),
            Series::line(
                "aleatoric std",
                grid.iter()
                    .copied()
                    .zip(ale.iter().map(|v| v.sqrt()))
                    .collect(),
            ),
        ],
        None,
    )
    .expect("figure written");
    s.figure(path);
    let path = args.figure_path("ensemble_members.svg");
    let members: Vec<Vec<(f64, f64)>> = (0..ens.n_members())
        .map(|k| {
            let (mut mu, mut var) = (vec![0.0; m], vec![0.0; m]);
            ens.predict_member_into(k, &grid, &mut mu, &mut var)
                .expect("fitted");
            grid.iter()
                .copied()
                .zip(mu.into_iter().map(|v| v.clamp(-3.0, 3.0)))
                .collect()
        })
        .collect();
    let names = ["member 1", "member 2", "member 3", "member 4", "member 5"];
    let mut series: Vec<Series<'_>> = members
        .into_iter()
        .zip(names)
        .map(|(p, n)| Series::line(n, p))
        .collect();
    series.push(Series::points(
        "data",
        (0..data.len())
            .map(|i| (data.input(i)[0], data.target(i)[0]))
            .collect(),
    ));
    line_chart(
        &path,
        "The members' means (clipped to [-3, 3])",
        "x",
        "y",
        &series,
        None,
    )
    .expect("figure written");
    s.figure(path);
    s
}
