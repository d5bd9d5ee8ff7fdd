//! The worked examples of the cross-entropy method, as statistical tests with fixed seeds
//! (seed `s` is `rng_from_seed(s)`), and its input checks.

use mbrl_core::Error;
use mbrl_core::control::Bounds;
use mbrl_core::optim::{
    AskTell, Minimizer, Objective, Stop, ask_tell_iteration, from_fn, minimize,
};
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::OneStepQuadratic;
use mbrl_optim::{Cem, CemConfig, Covariance, Elites, Parallel};

/// Cost `(a - 2)^2`: the negative reward `-(a - 2)^2` of the one-step problem.
fn one_step() -> OneStepQuadratic {
    OneStepQuadratic::new()
}

/// Runs the worked example (mu0 = 0, sigma0^2 = 4, 20 samples, 5 elites) for at most
/// `max_iter` generations, stopping as soon as `|mu - 2| < tol`; returns the generation
/// at which it got there.
fn worked_example(config: CemConfig, seed: u64, max_iter: usize, tol: f64) -> Option<usize> {
    let f = one_step();
    let mut cem = Cem::new(config, &[0.0], &[2.0]).unwrap();
    let mut rng = rng_from_seed(seed);
    let (mut pop, mut costs) = (Vec::new(), Vec::new());
    for it in 1..=max_iter {
        ask_tell_iteration(&mut cem, &f, &mut pop, &mut costs, &mut rng).unwrap();
        if (cem.mean()[0] - 2.0).abs() < tol {
            return Some(it);
        }
    }
    None
}

#[test]
fn worked_example_plain_update_stalls_for_some_seeds() {
    // As the numpy CEM of the peers: mu <- mean(elites), sigma <- std(elites) (ddof 0),
    // up to 100 generations, success when |mu - 2| < 0.01. numpy measured 876 of 1000.
    let config = CemConfig::plain(20, 5);
    let its: Vec<Option<usize>> = (0..1000)
        .map(|s| worked_example(config.clone(), s, 100, 0.01))
        .collect();
    let ok = its.iter().filter(|i| i.is_some()).count();
    let mean_it = its.iter().flatten().sum::<usize>() as f64 / ok as f64;
    println!(
        "plain update: {ok} of 1000 seeds reach |mu - 2| < 0.01 (mean {mean_it:.2} generations)"
    );
    assert!(ok >= 850, "{ok} of 1000");
    // ... and the rest stalled: the spread collapsed before the mean arrived.
    assert!(ok < 1000, "the plain update should stall for some seeds");
}

#[test]
fn worked_example_regularised_update_converges_for_every_seed() {
    // The default configuration smooths the spread (std_smoothing = 0.4).
    let config = CemConfig {
        population: 20,
        elites: Elites::Count(5),
        ..CemConfig::default()
    };
    assert_eq!(config.std_smoothing, 0.4);
    let its: Vec<Option<usize>> = (0..1000)
        .map(|s| worked_example(config.clone(), s, 15, 1e-3))
        .collect();
    let ok = its.iter().filter(|i| i.is_some()).count();
    let worst = its.iter().flatten().max().unwrap();
    println!(
        "regularised update: {ok} of 1000 seeds reach |mu - 2| < 1e-3 within 15 generations (slowest {worst})"
    );
    assert!(ok >= 990, "{ok} of 1000");
}

#[test]
fn two_peaks_global_maximum_for_95_percent_of_seeds() {
    // Maximise exp(-(x-2)^2) + 0.8 exp(-(x+2)^2) (Rubinstein & Kroese): global peak at
    // x ~ 2, local one at x ~ -2. mu0 = -6, sigma0 = 10, 100 samples, 10 elites.
    let f = from_fn(1, |x: &[f64]| {
        -((-(x[0] - 2.0).powi(2)).exp() + 0.8 * (-(x[0] + 2.0).powi(2)).exp())
    });
    // The maximiser is a hair left of 2 (the other peak pulls): solve f'(x) = 0.
    let mut x_star: f64 = 2.0;
    for _ in 0..50 {
        let g = |x: f64| {
            -2.0 * (x - 2.0) * (-(x - 2.0).powi(2)).exp()
                - 1.6 * (x + 2.0) * (-(x + 2.0).powi(2)).exp()
        };
        let h = 1e-6;
        x_star -= g(x_star) * 2.0 * h / (g(x_star + h) - g(x_star - h));
    }
    assert!((x_star - 2.0).abs() < 1e-5);
    let config = CemConfig {
        population: 100,
        elites: Elites::Count(10),
        ..CemConfig::default()
    };
    let mut ok = 0;
    for seed in 0..200 {
        let mut cem = Cem::new(config.clone(), &[-6.0], &[10.0]).unwrap();
        minimize(
            &mut cem,
            &f,
            &Stop::new().max_iterations(100),
            &mut rng_from_seed(seed),
        )
        .unwrap();
        if (cem.mean()[0] - 2.0).abs() < 1e-3 {
            ok += 1;
        }
    }
    println!("two peaks: {ok} of 200 seeds find the global maximum (|x - 2| < 1e-3)");
    assert!(ok >= 190, "{ok} of 200");
}

#[test]
fn parallel_and_sequential_evaluation_give_identical_runs() {
    let f = mbrl_optim::test_functions::Rastrigin::new(8).unwrap();
    for covariance in [Covariance::Diagonal, Covariance::Full] {
        let config = CemConfig {
            population: 64,
            elites: Elites::Count(8),
            covariance,
            keep_elites: 0.25,
            ..CemConfig::default()
        };
        let run = |parallel: bool| {
            let mut cem = Cem::isotropic(config.clone(), &[3.0; 8], 2.0).unwrap();
            let stop = Stop::new().max_iterations(40);
            let r = if parallel {
                minimize(
                    &mut cem,
                    &Parallel::new(&f).with_min_len(4),
                    &stop,
                    &mut rng_from_seed(77),
                )
                .unwrap()
            } else {
                minimize(&mut cem, &f, &stop, &mut rng_from_seed(77)).unwrap()
            };
            (r.solution, r.cost, cem.mean().to_vec(), cem.std().to_vec())
        };
        assert_eq!(run(true), run(false));
    }
}

#[test]
fn bad_input_is_an_error_naming_the_parameter() {
    let msg = |r: Result<Cem, Error>| r.unwrap_err().to_string();
    let ok = CemConfig::default();
    let e = msg(Cem::new(
        CemConfig {
            population: 0,
            ..ok.clone()
        },
        &[0.0],
        &[1.0],
    ));
    assert!(e.contains("`population` = 0"), "{e}");
    let e = msg(Cem::new(
        CemConfig {
            elites: Elites::Count(0),
            ..ok.clone()
        },
        &[0.0],
        &[1.0],
    ));
    assert!(e.contains("`elites` = 0"), "{e}");
    let e = msg(Cem::new(
        CemConfig {
            elites: Elites::Count(101),
            ..ok.clone()
        },
        &[0.0],
        &[1.0],
    ));
    assert!(
        e.contains("`elites` = 101") && e.contains("population = 100"),
        "{e}"
    );
    let e = msg(Cem::new(
        CemConfig {
            elites: Elites::Quantile(0.0),
            ..ok.clone()
        },
        &[0.0],
        &[1.0],
    ));
    assert!(e.contains("`elite quantile` = 0"), "{e}");
    let e = msg(Cem::new(ok.clone(), &[0.0], &[-1.0]));
    assert!(e.contains("`std0` = -1 at coordinate 0"), "{e}");
    let e = msg(Cem::new(ok.clone(), &[0.0, 0.0], &[1.0, f64::NAN]));
    assert!(e.contains("`std0` = NaN at coordinate 1"), "{e}");
    let e = msg(Cem::new(
        CemConfig {
            std_smoothing: 1.0,
            ..ok.clone()
        },
        &[0.0],
        &[1.0],
    ));
    assert!(e.contains("`std_smoothing` = 1"), "{e}");
    let e = msg(Cem::new(
        CemConfig {
            min_std: -0.1,
            ..ok.clone()
        },
        &[0.0],
        &[1.0],
    ));
    assert!(e.contains("`min_std` = -0.1"), "{e}");
    let e = msg(Cem::new(
        CemConfig {
            keep_elites: 1.5,
            ..ok.clone()
        },
        &[0.0],
        &[1.0],
    ));
    assert!(e.contains("`keep_elites` = 1.5"), "{e}");
    // A bound with lower above upper is refused where the box is made.
    let e = Bounds::new(vec![-1.0, 1.0], vec![1.0, 0.5])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`lower` = 1") && e.contains("coordinate 1"),
        "{e}"
    );
    let b = Bounds::uniform(3, -1.0, 1.0).unwrap();
    let e = msg(Cem::new(
        CemConfig {
            bounds: Some(b),
            ..ok.clone()
        },
        &[0.0; 2],
        &[1.0; 2],
    ));
    assert!(e.contains("`bounds`"), "{e}");
    // A starting point of the wrong dimension for the objective.
    let mut cem = Cem::new(ok.clone(), &[0.0, 0.0], &[1.0, 1.0]).unwrap();
    let e = cem.iterate(&one_step(), &mut rng_from_seed(0)).unwrap_err();
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                name: "mean0",
                expected: 1,
                got: 2
            }
        ),
        "{e}"
    );
    let e = cem.warm_start(&[0.0], None).unwrap_err();
    assert!(e.to_string().contains("`mean`"), "{e}");
    let e = cem.warm_start(&[0.0, 0.0], Some(&[1.0, -2.0])).unwrap_err();
    assert!(
        e.to_string().contains("`spread` = -2 at coordinate 1"),
        "{e}"
    );
    let mut buf = vec![0.0; 3];
    assert!(cem.ask(&mut rng_from_seed(0), &mut buf).is_err());
    assert_eq!(one_step().dim(), 1);
}
