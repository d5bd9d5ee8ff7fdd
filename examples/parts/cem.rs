//! The cross-entropy method on the one-step problem `max_a -(a - 2)^2`: the table of
//! mean and spread per generation, plain and regularised, their success rates over many
//! seeds, and the two-peak function of Rubinstein & Kroese.

use mbrl::core::optim::{AskTell, Stop, ask_tell_iteration, from_fn, minimize};
use mbrl::core::seed::rng_from_seed;
use mbrl::envs::OneStepQuadratic;
use mbrl::optim::{Cem, CemConfig, Elites};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

/// `(mean, std)` after each of `generations` generations (index 0: the start).
fn trace(config: &CemConfig, seed: u64, generations: usize) -> Vec<(f64, f64)> {
    let f = OneStepQuadratic::new();
    let mut cem = Cem::new(config.clone(), &[0.0], &[2.0]).expect("valid config");
    let mut rng = rng_from_seed(seed);
    let (mut pop, mut costs) = (Vec::new(), Vec::new());
    let mut out = vec![(0.0, 2.0)];
    for _ in 0..generations {
        ask_tell_iteration(&mut cem, &f, &mut pop, &mut costs, &mut rng).expect("finite costs");
        out.push((cem.mean()[0], cem.std()[0]));
    }
    out
}

/// Seeds of `seeds` for which `|mu - 2| < tol` within `max_iter` generations.
fn success(config: &CemConfig, seeds: std::ops::Range<u64>, max_iter: usize, tol: f64) -> usize {
    let f = OneStepQuadratic::new();
    let (mut pop, mut costs) = (Vec::new(), Vec::new());
    seeds
        .filter(|&seed| {
            let mut cem = Cem::new(config.clone(), &[0.0], &[2.0]).expect("valid config");
            let mut rng = rng_from_seed(seed);
            (0..max_iter).any(|_| {
                ask_tell_iteration(&mut cem, &f, &mut pop, &mut costs, &mut rng)
                    .expect("finite costs");
                (cem.mean()[0] - 2.0).abs() < tol
            })
        })
        .count()
}

/// The CEM section; `--seed` picks the run of the table and offsets the seed ranges.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new("cem", "Cross-entropy method: max_a -(a - 2)^2 (mbrl-optim)");
    let plain = CemConfig::plain(20, 5);
    let regularised = CemConfig {
        population: 20,
        elites: Elites::Count(5),
        ..CemConfig::default()
    };
    s.line("mu0 = 0, sigma0^2 = 4, 20 samples, 5 elites; plain: mu, sigma <- elite mean, elite std (ddof 0);");
    s.line(format!(
        "regularised (the default): sigma <- {} sigma + {} sigma_elite",
        regularised.std_smoothing,
        1.0 - regularised.std_smoothing
    ));
    let n = 15;
    let a = trace(&plain, args.seed, n);
    let b = trace(&regularised, args.seed, n);
    s.line(format!("seed {}:", args.seed));
    s.line("  iter |  plain mean   plain std  | regularised mean  regularised std");
    for i in 0..=n {
        s.line(format!(
            "  {i:4} | {:10.6}  {:10.3e}  | {:16.6}  {:15.3e}",
            a[i].0, a[i].1, b[i].0, b[i].1
        ));
    }
    s.value("plain_mean", a.iter().map(|p| p.0).collect::<Vec<_>>());
    s.value("plain_std", a.iter().map(|p| p.1).collect::<Vec<_>>());
    s.value(
        "regularised_mean",
        b.iter().map(|p| p.0).collect::<Vec<_>>(),
    );
    s.value("regularised_std", b.iter().map(|p| p.1).collect::<Vec<_>>());

    let base = args.seed * 1000;
    let ok = success(&plain, base..base + 1000, 100, 0.01);
    s.line(format!(
        "plain: {ok} of 1000 seeds reach |mu - 2| < 0.01 within 100 generations (reference: numpy CEM 876 of 1000; target >= 850)"
    ));
    s.value("plain_success_of_1000", ok);
    let ok = success(&regularised, base..base + 1000, 15, 1e-3);
    s.line(format!(
        "regularised: {ok} of 1000 seeds reach |mu - 2| < 1e-3 within 15 generations (target >= 990)"
    ));
    s.value("regularised_success_of_1000", ok);

    // Two peaks: exp(-(x-2)^2) + 0.8 exp(-(x+2)^2), global maximum near 2.
    let f = from_fn(1, |x: &[f64]| {
        -((-(x[0] - 2.0).powi(2)).exp() + 0.8 * (-(x[0] + 2.0).powi(2)).exp())
    });
    let config = CemConfig::default(); // 100 samples, 10 elites
    let found = (base..base + 200)
        .filter(|&seed| {
            let mut cem = Cem::new(config.clone(), &[-6.0], &[10.0]).expect("valid config");
            minimize(
                &mut cem,
                &f,
                &Stop::new().max_iterations(100),
                &mut rng_from_seed(seed),
            )
            .expect("finite costs");
            (cem.mean()[0] - 2.0).abs() < 1e-3
        })
        .count();
    s.line(format!(
        "two peaks exp(-(x-2)^2) + 0.8 exp(-(x+2)^2) from mu0 = -6, sigma0 = 10, 100 samples, 10 elites: {found} of 200 seeds find the global maximum, |x - 2| < 1e-3 (target >= 190)"
    ));
    s.value("two_peaks_success_of_200", found);

    let series = [
        Series::line(
            "plain mean",
            a.iter().enumerate().map(|(i, p)| (i as f64, p.0)).collect(),
        ),
        Series::line(
            "plain std",
            a.iter().enumerate().map(|(i, p)| (i as f64, p.1)).collect(),
        ),
        Series::line(
            "regularised mean",
            b.iter().enumerate().map(|(i, p)| (i as f64, p.0)).collect(),
        ),
        Series::line(
            "regularised std",
            b.iter().enumerate().map(|(i, p)| (i as f64, p.1)).collect(),
        ),
    ];
    let path = args.figure_path("cem_1d.svg");
    line_chart(
        &path,
        "CEM on -(a - 2)^2: mean and std per generation",
        "generation",
        "value",
        &series,
        None,
    )
    .expect("the figure is written");
    s.figure(path);
    s
}
