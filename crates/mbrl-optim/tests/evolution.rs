//! The genetic algorithm and CMA-ES: success rates on Rastrigin, Rosenbrock and the
//! sphere, the default strategy parameters, IPOP restarts, crossover invariants, warm
//! start, repaired candidates, errors, determinism.

use mbrl_core::Error;
use mbrl_core::control::Bounds;
use mbrl_core::optim::{AskTell, Objective, Stop, ask_tell_iteration, from_fn, minimize};
use mbrl_core::seed::rng_from_seed;
use mbrl_optim::Parallel;
use mbrl_optim::evolution::{Cmaes, CmaesConfig, Crossover, GaConfig, GeneticAlgorithm, Ipop};
use mbrl_optim::test_functions::{Rastrigin, Rosenbrock, Sphere};
use rand::RngExt;

/// The sphere with its minimum moved to (1, ..., 1), as the `cmaes` crate's peer
/// benchmark uses (a sphere centred at x0 = 0 would start at the optimum).
fn shifted_sphere(n: usize) -> impl Objective {
    from_fn(n, |x: &[f64]| x.iter().map(|v| (v - 1.0) * (v - 1.0)).sum())
}

fn cmaes_runs(f: &dyn Objective, max_evaluations: u64, seeds: u64) -> (usize, Vec<u64>) {
    let stop = Stop::new()
        .max_evaluations(max_evaluations)
        .target_cost(1e-8);
    let mut evaluations = Vec::new();
    for seed in 0..seeds {
        let config = CmaesConfig {
            sigma: 0.5,
            ..CmaesConfig::default()
        };
        let mut es = Cmaes::new(config, vec![0.0; 10]).unwrap();
        let r = minimize(&mut es, &f, &stop, &mut rng_from_seed(seed)).unwrap();
        if r.cost < 1e-8 {
            evaluations.push(r.evaluations);
        }
    }
    evaluations.sort_unstable();
    (evaluations.len(), evaluations)
}

#[test]
fn cmaes_default_strategy_parameters() {
    assert_eq!(CmaesConfig::default_population(10), 10);
    assert_eq!(CmaesConfig::default_population(1), 4);
    assert_eq!(CmaesConfig::default_population(100), 17);
    let es = Cmaes::new(CmaesConfig::default(), vec![0.0; 10]).unwrap();
    assert_eq!((es.population(), es.parents()), (10, 5));
    // w'_i = ln(5.5) - ln(i), normalised over the five parents.
    let raw: Vec<f64> = (1..=5).map(|i| 5.5f64.ln() - (i as f64).ln()).collect();
    let sum: f64 = raw.iter().sum();
    for (w, r) in es.weights()[..5].iter().zip(&raw) {
        assert!((w - r / sum).abs() < 1e-15);
    }
    let mueff = sum * sum / raw.iter().map(|r| r * r).sum::<f64>();
    assert!((es.mu_eff() - mueff).abs() < 1e-12);
    assert!((es.mu_eff() - 3.1672).abs() < 1e-4);
    // Active CMA: the other five weights are negative; without it they are zero.
    assert!(es.weights()[5..].iter().all(|&w| w < 0.0));
    let plain = Cmaes::new(
        CmaesConfig {
            active: false,
            ..CmaesConfig::default()
        },
        vec![0.0; 10],
    )
    .unwrap();
    assert!(plain.weights()[5..].iter().all(|&w| w == 0.0));
}

#[test]
fn cmaes_solves_10d_rosenbrock_for_at_least_90_percent_of_20_seeds() {
    let f = Rosenbrock::new(10).unwrap();
    let (hits, evals) = cmaes_runs(&f, 100_000, 20);
    println!(
        "CMA-ES, 10-D Rosenbrock from 0, sigma 0.5: {hits}/20 reach 1e-8 within 100,000 \
         evaluations, median {} evaluations (cmaes crate: 5,075)",
        evals[evals.len() / 2]
    );
    assert!(hits >= 18, "{hits}/20");
}

#[test]
fn cmaes_solves_10d_sphere_for_all_20_seeds_within_10000_evaluations() {
    let (hits, evals) = cmaes_runs(&shifted_sphere(10), 10_000, 20);
    println!(
        "CMA-ES, 10-D sphere: {hits}/20 within 10,000, median {} evaluations (cmaes crate: 1,385)",
        evals[evals.len() / 2]
    );
    assert_eq!(hits, 20);
}

#[test]
fn ipop_restarts_solve_5d_rastrigin_where_a_single_run_fails() {
    let f = Rastrigin::new(5).unwrap();
    let stop = Stop::new().max_evaluations(200_000).target_cost(1e-8);
    let mut hits = [0, 0];
    for (k, ipop) in [None, Some(Ipop::default())].into_iter().enumerate() {
        for seed in 0..10 {
            let mut rng = rng_from_seed(seed);
            let x0: Vec<f64> = (0..5).map(|_| rng.random_range(-5.12..5.12)).collect();
            let config = CmaesConfig {
                sigma: 2.0,
                ipop,
                ..CmaesConfig::default()
            };
            let mut es = Cmaes::new(config, x0).unwrap();
            let r = minimize(&mut es, &f, &stop, &mut rng).unwrap();
            if r.cost < 1e-8 {
                hits[k] += 1;
                assert!(es.restarts() >= 1 || ipop.is_none());
                // The population doubled at each restart.
                assert_eq!(es.population(), 8 << es.restarts());
            }
        }
    }
    println!(
        "5-D Rastrigin, 10 seeds: single run {}/10, IPOP {}/10",
        hits[0], hits[1]
    );
    assert!(hits[0] <= 2 && hits[1] >= 9, "{hits:?}");
}

#[test]
fn cmaes_learns_the_scaling_of_an_ill_conditioned_ellipsoid() {
    // f = sum 10^(6 i/(n-1)) x_i^2: the learned covariance's axes scale as 10^(-3 i/(n-1)).
    let n = 5;
    let f = from_fn(n, move |x: &[f64]| {
        x.iter()
            .enumerate()
            .map(|(i, v)| 10f64.powf(6.0 * i as f64 / (n - 1) as f64) * v * v)
            .sum()
    });
    let mut es = Cmaes::new(CmaesConfig::default(), vec![1.0; n]).unwrap();
    let r = minimize(
        &mut es,
        &f,
        &Stop::new().max_evaluations(20_000).target_cost(1e-12),
        &mut rng_from_seed(2),
    )
    .unwrap();
    assert!(r.cost <= 1e-12, "{}", r.cost);
    let c = es.covariance();
    let ratio = (c[0] / c[(n - 1) * n + n - 1]).sqrt();
    println!("sqrt(C_11 / C_nn) = {ratio:.1} (ideal 1000)");
    assert!(ratio > 300.0 && ratio < 3000.0, "{ratio}");
}

#[test]
fn cmaes_handles_candidates_clipped_by_the_caller() {
    // Minimise |x - (0, 1.5, 1.5, 1.5)|^2 over [1, 2]^4 by clipping the asked candidates
    // before evaluating and telling them: the optimum (1, 1.5, 1.5, 1.5) lies on a face of
    // the box, and most told candidates differ from the asked ones.
    let n = 4;
    let bounds = Bounds::uniform(n, 1.0, 2.0).unwrap();
    let centre = [0.0, 1.5, 1.5, 1.5];
    let f = from_fn(n, move |x: &[f64]| {
        x.iter().zip(&centre).map(|(a, b)| (a - b).powi(2)).sum()
    });
    for seed in 0..5 {
        let config = CmaesConfig {
            sigma: 0.3,
            ..CmaesConfig::default()
        };
        let mut es = Cmaes::new(config, vec![1.5; n]).unwrap();
        let mut rng = rng_from_seed(seed);
        let mut pop = vec![0.0; es.population_size() * n];
        let mut costs = vec![0.0; es.population_size()];
        for _ in 0..400 {
            es.ask(&mut rng, &mut pop).unwrap();
            bounds.clip(&mut pop);
            f.cost_batch(&pop, &mut costs);
            es.tell(&pop, &costs).unwrap();
        }
        let (x, c) = es.best().unwrap();
        assert!((c - 1.0).abs() < 1e-10, "seed {seed}: {c}");
        assert!(
            x.iter()
                .zip([1.0, 1.5, 1.5, 1.5])
                .all(|(v, t)| (v - t).abs() < 1e-5),
            "{x:?}"
        );
    }
}

#[test]
fn cmaes_warm_start_samples_around_the_given_mean_and_spread() {
    let config = CmaesConfig {
        population: Some(4000),
        ..CmaesConfig::default()
    };
    let mut es = Cmaes::new(config, vec![0.0; 2]).unwrap();
    es.warm_start(&[3.0, -1.0], Some(&[0.5, 2.0])).unwrap();
    assert_eq!(es.mean(), &[3.0, -1.0]);
    assert!(es.best().is_none());
    let mut pop = vec![0.0; 4000 * 2];
    es.ask(&mut rng_from_seed(9), &mut pop).unwrap();
    for (i, (m, s)) in [(3.0, 0.5), (-1.0, 2.0)].into_iter().enumerate() {
        let col: Vec<f64> = pop.iter().skip(i).step_by(2).copied().collect();
        let mean = col.iter().sum::<f64>() / 4000.0;
        let sd = (col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 3999.0).sqrt();
        assert!((mean - m).abs() < 4.0 * s / 4000f64.sqrt(), "{mean} vs {m}");
        assert!((sd / s - 1.0).abs() < 0.05, "{sd} vs {s}");
    }
    assert!(es.warm_start(&[0.0; 3], None).is_err());
    let e = es.warm_start(&[0.0; 2], Some(&[1.0, -1.0])).unwrap_err();
    assert!(e.to_string().contains("`spread` = -1"), "{e}");
}

#[test]
fn cmaes_ask_tell_errors_and_non_finite_costs() {
    let mut es = Cmaes::new(CmaesConfig::default(), vec![0.0; 3]).unwrap();
    let lambda = es.population_size();
    let mut rng = rng_from_seed(0);
    assert!(matches!(
        es.ask(&mut rng, &mut [0.0; 5]),
        Err(Error::DimensionMismatch { .. })
    ));
    let mut pop = vec![0.0; lambda * 3];
    es.ask(&mut rng, &mut pop).unwrap();
    assert!(es.tell(&pop, &vec![0.0; lambda - 1]).is_err());
    assert!(matches!(
        es.tell(&pop, &vec![f64::NAN; lambda]),
        Err(Error::Numerical(_))
    ));
    // NaN where x_0 > 0.5: counted, ranked last, and the run still converges elsewhere.
    let f = from_fn(3, |x: &[f64]| {
        if x[0] > 0.5 {
            f64::NAN
        } else {
            x.iter().map(|v| (v + 1.0).powi(2)).sum()
        }
    });
    let mut es = Cmaes::new(CmaesConfig::default(), vec![0.0; 3]).unwrap();
    let r = minimize(
        &mut es,
        &f,
        &Stop::new().max_evaluations(5_000).target_cost(1e-10),
        &mut rng,
    )
    .unwrap();
    assert!(r.cost < 1e-10 && r.non_finite > 0, "{r:?}");
}

#[test]
fn genetic_algorithm_solves_2d_rastrigin_for_at_least_95_of_100_seeds() {
    let f = Rastrigin::new(2).unwrap();
    let config = GaConfig {
        population: 100,
        elites: 10,
        tournament: 2,
        crossover: Crossover::Blend { alpha: 0.5 },
        crossover_rate: 0.9,
        mutation_rate: Some(0.5),
        mutation_sigma: 0.3,
        mutation_decay: 0.98,
    };
    let stop = Stop::new().max_evaluations(10_000).target_cost(1e-3);
    let mut successes = 0;
    let mut evaluations = Vec::new();
    for seed in 0..100 {
        let bounds = Bounds::uniform(2, -5.12, 5.12).unwrap();
        let mut ga = GeneticAlgorithm::uniform(config, bounds).unwrap();
        let r = minimize(&mut ga, &f, &stop, &mut rng_from_seed(seed)).unwrap();
        assert!(r.evaluations <= 10_000);
        if r.cost < 1e-3 {
            successes += 1;
            evaluations.push(r.evaluations);
        }
    }
    evaluations.sort_unstable();
    println!(
        "GA on 2-D Rastrigin: {successes}/100 seeds reach f < 1e-3 within 10,000 evaluations \
         (median {})",
        evaluations[evaluations.len() / 2]
    );
    assert!(successes >= 95, "{successes}/100");
}

#[test]
fn genetic_algorithm_keeps_its_elites_and_evaluates_only_children() {
    let f = Rastrigin::new(3).unwrap();
    let config = GaConfig {
        population: 20,
        elites: 3,
        ..GaConfig::default()
    };
    let mut ga = GeneticAlgorithm::uniform(config, Bounds::uniform(3, -5.0, 5.0).unwrap()).unwrap();
    let mut rng = rng_from_seed(11);
    let (mut pop, mut costs) = (Vec::new(), Vec::new());
    assert_eq!(ga.population_size(), 20);
    ask_tell_iteration(&mut ga, &f, &mut pop, &mut costs, &mut rng).unwrap();
    assert_eq!(ga.population_size(), 17);
    let mut best_before = ga.best().unwrap().1;
    for _ in 0..50 {
        ask_tell_iteration(&mut ga, &f, &mut pop, &mut costs, &mut rng).unwrap();
        let (p, c) = ga.population();
        assert_eq!((p.len(), c.len()), (60, 20));
        // The best of the population never gets worse (it is an elite).
        let best_now = c.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(best_now <= best_before);
        assert_eq!(best_now, ga.best().unwrap().1);
        best_before = best_now;
    }
    assert_eq!(Minimizer::<Rastrigin>::evaluations(&ga), 20 + 50 * 17);
}

use mbrl_core::optim::Minimizer;

/// Tells the algorithm a population made of copies of `a` and `b`, then asks for children.
fn children_of(crossover: Crossover, a: [f64; 2], b: [f64; 2]) -> Vec<f64> {
    let config = GaConfig {
        population: 40,
        elites: 0,
        crossover,
        crossover_rate: 1.0,
        mutation_rate: Some(0.0),
        ..GaConfig::default()
    };
    let mut ga = GeneticAlgorithm::new(config, vec![0.0; 2], vec![1.0; 2], None).unwrap();
    let mut rng = rng_from_seed(21);
    let mut pop = vec![0.0; 80];
    ga.ask(&mut rng, &mut pop).unwrap();
    for (k, row) in pop.chunks_exact_mut(2).enumerate() {
        row.copy_from_slice(if k % 2 == 0 { &a } else { &b });
    }
    ga.tell(&pop, &[1.0; 40]).unwrap();
    ga.ask(&mut rng, &mut pop).unwrap();
    pop
}

#[test]
fn crossover_operators_keep_their_invariants() {
    let (a, b) = ([0.0, 1.0], [2.0, 5.0]);
    // SBX: each pair of children has the parents' sum, coordinate by coordinate.
    let kids = children_of(Crossover::SimulatedBinary { eta: 2.0 }, a, b);
    for pair in kids.chunks_exact(4) {
        for i in 0..2 {
            let s = pair[i] + pair[2 + i];
            let ok = [2.0 * a[i], a[i] + b[i], 2.0 * b[i]]
                .iter()
                .any(|t| (s - t).abs() < 1e-9);
            assert!(ok, "{pair:?}");
        }
    }
    // Uniform: every coordinate comes from a parent.
    let kids = children_of(Crossover::Uniform, a, b);
    for row in kids.chunks_exact(2) {
        for i in 0..2 {
            assert!(row[i] == a[i] || row[i] == b[i], "{row:?}");
        }
    }
    // BLX-0.5: within the parents' interval widened by half its length on each side,
    // and some children outside the interval itself.
    let kids = children_of(Crossover::Blend { alpha: 0.5 }, a, b);
    let mut outside = 0;
    for row in kids.chunks_exact(2) {
        for i in 0..2 {
            let d = b[i] - a[i];
            assert!(
                row[i] >= a[i] - 0.5 * d && row[i] <= b[i] + 0.5 * d,
                "{row:?}"
            );
            outside += usize::from(row[i] < a[i] || row[i] > b[i]);
        }
    }
    assert!(outside > 0);
}

#[test]
fn genetic_algorithm_warm_start_redraws_the_population() {
    let config = GaConfig {
        population: 2000,
        ..GaConfig::default()
    };
    let mut ga =
        GeneticAlgorithm::uniform(config, Bounds::uniform(1, -10.0, 10.0).unwrap()).unwrap();
    ga.warm_start(&[4.0], Some(&[0.5])).unwrap();
    assert!(ga.best().is_none());
    let mut pop = vec![0.0; 2000];
    ga.ask(&mut rng_from_seed(3), &mut pop).unwrap();
    let mean = pop.iter().sum::<f64>() / 2000.0;
    let sd = (pop.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 1999.0).sqrt();
    assert!(
        (mean - 4.0).abs() < 0.05 && (sd - 0.5).abs() < 0.03,
        "{mean} {sd}"
    );
}

#[test]
fn bad_input_is_an_error_naming_the_parameter() {
    let s = |e: Error| e.to_string();
    let bounds = || Bounds::uniform(2, -1.0, 1.0).unwrap();
    let ga = |c: GaConfig| {
        GeneticAlgorithm::uniform(c, bounds())
            .map(|_| ())
            .unwrap_err()
    };
    let d = GaConfig::default();
    assert!(s(ga(GaConfig { population: 0, ..d })).contains("`population` = 0"));
    assert!(s(ga(GaConfig { elites: 50, ..d })).contains("`elites` = 50"));
    assert!(s(ga(GaConfig { tournament: 0, ..d })).contains("`tournament` = 0"));
    assert!(
        s(ga(GaConfig {
            mutation_sigma: f64::NAN,
            ..d
        }))
        .contains("`mutation_sigma` = NaN")
    );
    assert!(
        s(ga(GaConfig {
            mutation_sigma: -0.1,
            ..d
        }))
        .contains("`mutation_sigma` = -0.1")
    );
    assert!(
        s(ga(GaConfig {
            crossover_rate: 1.5,
            ..d
        }))
        .contains("`crossover_rate` = 1.5")
    );
    assert!(
        s(ga(GaConfig {
            crossover: Crossover::Blend { alpha: -1.0 },
            ..d
        }))
        .contains("`alpha` = -1")
    );
    let e = GeneticAlgorithm::new(d, vec![0.0; 3], vec![1.0; 3], Some(bounds())).unwrap_err();
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                name: "mean",
                expected: 2,
                got: 3
            }
        ),
        "{e}"
    );
    let e = GeneticAlgorithm::new(d, vec![0.0; 2], vec![1.0, 0.0], None).unwrap_err();
    assert!(s(e).contains("`spread` = 0"));
    let inf = Bounds::new(vec![0.0], vec![f64::INFINITY]).unwrap();
    assert!(GeneticAlgorithm::uniform(d, inf).is_err());
    assert!(s(Bounds::new(vec![2.0, 0.0], vec![1.0, 1.0]).unwrap_err()).contains("`lower` = 2"));

    let cm = |c: CmaesConfig| Cmaes::new(c, vec![0.0; 2]).map(|_| ()).unwrap_err();
    let d = CmaesConfig::default();
    for sigma in [0.0, -1.0, f64::NAN] {
        assert!(s(cm(CmaesConfig { sigma, ..d })).contains("`sigma`"));
    }
    assert!(
        s(cm(CmaesConfig {
            population: Some(0),
            ..d
        }))
        .contains("`population` = 0")
    );
    assert!(
        s(cm(CmaesConfig {
            ipop: Some(Ipop {
                increase: 1.0,
                max_restarts: 3
            }),
            ..d
        }))
        .contains("`increase` = 1")
    );
    assert!(matches!(
        Cmaes::new(d, vec![]),
        Err(Error::Empty { name: "x0" })
    ));
    assert!(Cmaes::new(d, vec![f64::NAN]).is_err());
    // An objective of the wrong dimension.
    let mut es = Cmaes::new(d, vec![0.0; 2]).unwrap();
    let e = minimize(
        &mut es,
        &Sphere::new(3).unwrap(),
        &Stop::new().max_iterations(3),
        &mut rng_from_seed(0),
    )
    .unwrap_err();
    assert!(matches!(e, Error::DimensionMismatch { .. }), "{e}");
}

#[test]
fn the_same_seed_gives_the_same_run_with_or_without_parallel_evaluation() {
    let f = Rosenbrock::new(6).unwrap();
    let stop = Stop::new().max_iterations(200);
    let cmaes = |seed, parallel: bool| {
        let mut es = Cmaes::new(CmaesConfig::default(), vec![0.0; 6]).unwrap();
        let mut rng = rng_from_seed(seed);
        let r = if parallel {
            minimize(&mut es, &Parallel::new(f), &stop, &mut rng).unwrap()
        } else {
            minimize(&mut es, &f, &stop, &mut rng).unwrap()
        };
        (r.solution, r.cost, es.sigma())
    };
    assert_eq!(cmaes(1, false), cmaes(1, false));
    assert_eq!(cmaes(1, false), cmaes(1, true));
    assert_ne!(cmaes(1, false).0, cmaes(2, false).0);
    let ga = |seed, parallel: bool| {
        let mut ga =
            GeneticAlgorithm::uniform(GaConfig::default(), Bounds::uniform(6, -5.0, 10.0).unwrap())
                .unwrap();
        let mut rng = rng_from_seed(seed);
        let r = if parallel {
            minimize(&mut ga, &Parallel::new(f), &stop, &mut rng).unwrap()
        } else {
            minimize(&mut ga, &f, &stop, &mut rng).unwrap()
        };
        (r.solution, r.cost)
    };
    assert_eq!(ga(5, false), ga(5, true));
    assert_ne!(ga(5, false).0, ga(6, false).0);
}
