//! CMA-ES on 10-D Rosenbrock from x0 = 0 with sigma0 = 0.5 (the `cmaes` crate's peer
//! task): the best cost, step size and condition of the covariance per generation, and
//! the evaluations to 1e-8 over ten seeds beside the peer's.

use mbrl::core::optim::{AskTell, Objective, Stop, ask_tell_iteration, from_fn, minimize};
use mbrl::core::seed::rng_from_seed;
use mbrl::optim::test_functions::Rosenbrock;
use mbrl::optim::{Cmaes, CmaesConfig};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

fn median(mut v: Vec<u64>) -> f64 {
    v.sort_unstable();
    let n = v.len();
    if n.is_multiple_of(2) {
        0.5 * (v[n / 2 - 1] + v[n / 2]) as f64
    } else {
        v[n / 2] as f64
    }
}

/// The CMA-ES section; `--seed` picks the traced run and offsets the ten seeds.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new(
        "cmaes_rosenbrock",
        "CMA-ES: 10-D Rosenbrock from 0, sigma0 = 0.5 (mbrl-optim)",
    );
    let f = Rosenbrock::new(10).expect("dimension 10");
    let config = CmaesConfig {
        sigma: 0.5,
        ..CmaesConfig::default()
    };
    let mut es = Cmaes::new(config, vec![0.0; 10]).expect("valid config");
    s.line(format!(
        "lambda = {} (4 + floor(3 ln 10)), mu = {}, mu_eff = {:.4}, active (negative) weights",
        es.population(),
        es.parents(),
        es.mu_eff()
    ));
    let mut rng = rng_from_seed(args.seed);
    let (mut pop, mut costs) = (Vec::new(), Vec::new());
    let mut evaluations = 0u64;
    let mut rows = Vec::new();
    s.line(format!("seed {}:", args.seed));
    s.line("  generation  evaluations   best cost     sigma     cond(C)");
    let mut generation = 0u64;
    loop {
        ask_tell_iteration(&mut es, &f, &mut pop, &mut costs, &mut rng).expect("finite costs");
        generation += 1;
        evaluations += es.population_size() as u64;
        let best = es.best().expect("a finite cost").1;
        let d = es.axis_lengths();
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let cond = (hi / lo).powi(2);
        rows.push((evaluations as f64, best, es.sigma(), cond));
        let done = best <= 1e-8 || evaluations >= 100_000;
        if generation == 1 || generation.is_multiple_of(50) || done {
            s.line(format!(
                "  {generation:10}  {evaluations:11}  {best:10.3e}  {:9.3e}  {cond:9.3e}",
                es.sigma()
            ));
        }
        if done {
            break;
        }
    }
    s.metric(
        "evaluations_to_1e-8",
        "evaluations to f <= 1e-8 (this seed)",
        evaluations as f64,
        None,
    );
    s.value("best_cost", rows.iter().map(|r| r.1).collect::<Vec<_>>());
    s.value("sigma", rows.iter().map(|r| r.2).collect::<Vec<_>>());

    let stop = Stop::new().max_evaluations(100_000).target_cost(1e-8);
    let sphere = from_fn(10, |x: &[f64]| {
        x.iter().map(|v| (v - 1.0) * (v - 1.0)).sum()
    });
    let base = args.seed * 10;
    for (key, name, problem, reference) in [
        (
            "rosenbrock_median_evaluations",
            "Rosenbrock",
            &f as &dyn Objective,
            "cmaes crate 0.2.2: 5,075",
        ),
        (
            "sphere_median_evaluations",
            "sphere (x_i - 1)^2",
            &sphere,
            "cmaes crate 0.2.2: 1,385",
        ),
    ] {
        let mut hits = 0;
        let evals: Vec<u64> = (base..base + 10)
            .map(|seed| {
                let mut es = Cmaes::new(config, vec![0.0; 10]).expect("valid config");
                let r = minimize(&mut es, &problem, &stop, &mut rng_from_seed(seed))
                    .expect("finite costs");
                hits += usize::from(r.cost <= 1e-8);
                r.evaluations
            })
            .collect();
        s.metric(
            key,
            &format!("{name}: median evaluations to 1e-8 over 10 seeds ({hits}/10 reached)"),
            median(evals),
            Some(reference),
        );
    }

    let path = args.figure_path("cmaes_rosenbrock.svg");
    line_chart(
        &path,
        "CMA-ES on 10-D Rosenbrock: log10 best cost and log10 sigma",
        "evaluations",
        "log10",
        &[
            Series::line(
                "log10 best cost",
                rows.iter()
                    .map(|r| (r.0, r.1.max(1e-300).log10()))
                    .collect(),
            ),
            Series::line(
                "log10 sigma",
                rows.iter().map(|r| (r.0, r.2.log10())).collect(),
            ),
            Series::line(
                "log10 cond(C) / 4",
                rows.iter().map(|r| (r.0, r.3.log10() / 4.0)).collect(),
            ),
        ],
        None,
    )
    .expect("the figure is written");
    s.figure(path);
    s
}
