//! Simulated annealing: success rate on 2-D Rastrigin (vs argmin's tuned 91 of 100), the
//! 30-city travelling salesman on a circle, the Metropolis stationary law, cooling
//! schedules, reannealing, errors, determinism.

use std::cell::Cell;

use mbrl_core::Error;
use mbrl_core::control::Bounds;
use mbrl_core::optim::{Objective, Stop, from_fn, minimize};
use mbrl_core::seed::rng_from_seed;
use mbrl_optim::anneal::{
    AnnealConfig, Cooling, GaussianAnnealing, GaussianConfig, Restart, SimulatedAnnealing,
};
use mbrl_optim::test_functions::Rastrigin;
use rand::{Rng, RngExt};

/// The configuration of the 2-D Rastrigin test: T0 = 2, geometric cooling by 0.999 per
/// step, one coordinate moved per step by N(0, (2 sqrt(T / T0))^2), reflected into the box.
fn rastrigin_annealer(x0: Vec<f64>) -> GaussianAnnealing {
    let config = AnnealConfig {
        initial_temperature: 2.0,
        cooling: Cooling::Exponential { rate: 0.999 },
        restart: None,
    };
    let gaussian = GaussianConfig {
        sigma: 2.0,
        one_coordinate: true,
        ..GaussianConfig::default()
    };
    let bounds = Bounds::uniform(2, -5.12, 5.12).unwrap();
    GaussianAnnealing::new(config, gaussian, x0, Some(bounds)).unwrap()
}

#[test]
fn annealing_solves_2d_rastrigin_for_at_least_95_of_100_seeds() {
    // argmin 0.11's SimulatedAnnealing, tuned (T0 = 1, geometric to 1e-4 over the budget,
    // Gaussian neighbour sd sqrt(T / T0)): 91 of 100 seeds (peers/rust anneal_rastrigin).
    let f = Rastrigin::new(2).unwrap();
    let stop = Stop::new().max_evaluations(10_000).target_cost(1e-3);
    let mut successes = 0;
    let mut evaluations = Vec::new();
    for seed in 0..100 {
        let mut rng = rng_from_seed(seed);
        let x0: Vec<f64> = (0..2).map(|_| rng.random_range(-5.12..5.12)).collect();
        let mut sa = rastrigin_annealer(x0);
        let r = minimize(&mut sa, &f, &stop, &mut rng).unwrap();
        assert!(r.evaluations <= 10_000);
        if r.cost < 1e-3 {
            successes += 1;
            evaluations.push(r.evaluations);
        }
    }
    evaluations.sort_unstable();
    println!(
        "SA on 2-D Rastrigin: {successes}/100 seeds reach f < 1e-3 within 10,000 evaluations \
         (median {} evaluations); argmin tuned: 91/100",
        evaluations[evaluations.len() / 2]
    );
    assert!(successes >= 95, "{successes}/100");
}

/// 30 cities at random angles on the unit circle: the optimal tour visits them in angular
/// order (the perimeter of their convex polygon).
fn circle_cities(seed: u64) -> (Vec<(f64, f64)>, f64) {
    let mut rng = rng_from_seed(seed);
    let mut angles: Vec<f64> = (0..30)
        .map(|_| rng.random_range(0.0..std::f64::consts::TAU))
        .collect();
    let cities = angles.iter().map(|t| (t.cos(), t.sin())).collect();
    angles.sort_by(f64::total_cmp);
    let optimum = (0..30)
        .map(|i| {
            let d = angles[(i + 1) % 30] - angles[i];
            let d = if i == 29 {
                d + std::f64::consts::TAU
            } else {
                d
            };
            2.0 * (d / 2.0).sin()
        })
        .sum();
    (cities, optimum)
}

fn tour_length(cities: &[(f64, f64)], tour: &[usize]) -> f64 {
    (0..tour.len())
        .map(|i| {
            let (a, b) = (cities[tour[i]], cities[tour[(i + 1) % tour.len()]]);
            (a.0 - b.0).hypot(a.1 - b.1)
        })
        .sum()
}

#[test]
fn annealing_finds_the_perimeter_tour_of_30_cities_on_a_circle() {
    let (cities, optimum) = circle_cities(2024);
    // The chord formula and the direct length of the sorted tour agree.
    let mut sorted: Vec<usize> = (0..30).collect();
    sorted.sort_by(|&a, &b| {
        let ta = cities[a].1.atan2(cities[a].0);
        let tb = cities[b].1.atan2(cities[b].0);
        ta.total_cmp(&tb)
    });
    assert!((tour_length(&cities, &sorted) - optimum).abs() < 1e-12);
    let energy = |t: &Vec<usize>| tour_length(&cities, t);
    // 2-opt: reverse the segment between two random positions.
    let two_opt = |t: &Vec<usize>, _temperature: f64, rng: &mut dyn Rng| {
        let mut next = t.clone();
        let (i, j) = (rng.random_range(0..30), rng.random_range(0..30));
        next[i.min(j)..=i.max(j)].reverse();
        next
    };
    let config = AnnealConfig {
        initial_temperature: 1.0,
        cooling: Cooling::Exponential { rate: 0.9995 },
        restart: None,
    };
    let mut worst: f64 = 0.0;
    for seed in 0..20 {
        let mut rng = rng_from_seed(seed);
        let mut start: Vec<usize> = (0..30).collect();
        for i in (1..30).rev() {
            start.swap(i, rng.random_range(0..=i));
        }
        let initial = energy(&start);
        let mut sa = SimulatedAnnealing::with_fn(config, start, two_opt).unwrap();
        let r = minimize(
            &mut sa,
            &energy,
            &Stop::new().max_iterations(20_000),
            &mut rng,
        )
        .unwrap();
        // The tour is still a permutation.
        let mut seen = r.solution.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..30).collect::<Vec<_>>());
        assert!(r.cost < initial);
        worst = worst.max(r.cost / optimum - 1.0);
    }
    println!(
        "TSP, 30 cities on a circle: optimum {optimum:.6}, worst excess over 20 seeds {worst:.2e}"
    );
    // Margin: every seed finds the optimal tour (to round-off) in 20,000 steps.
    assert!(worst < 1e-9, "worst relative excess {worst}");
}

#[test]
fn metropolis_acceptance_gives_the_boltzmann_law_at_constant_temperature() {
    // Two states with energies 0 and 1 and a neighbour that flips: at constant T = 1 the
    // chain spends exp(-1) / (1 + exp(-1)) of its time in the upper state.
    let config = AnnealConfig {
        initial_temperature: 1.0,
        cooling: Cooling::Linear {
            final_temperature: 1.0,
            steps: 1,
        },
        restart: None,
    };
    let flip = |s: &u8, _t: f64, _rng: &mut dyn Rng| 1 - *s;
    let mut sa = SimulatedAnnealing::with_fn(config, 0u8, flip).unwrap();
    let energy = |s: &u8| f64::from(*s);
    let mut rng = rng_from_seed(5);
    let steps = 400_000;
    let mut upper = 0u64;
    for _ in 0..steps {
        sa.step(&energy, &mut rng);
        upper += u64::from(*sa.current().0);
        assert_eq!(sa.temperature(), 1.0);
    }
    let p = (-1.0f64).exp();
    let expected = p / (1.0 + p);
    let frac = upper as f64 / steps as f64;
    println!("time in the upper state: {frac:.4} (Boltzmann: {expected:.4})");
    assert!((frac - expected).abs() < 0.005, "{frac} vs {expected}");
    // Every move down is accepted, a move up with probability exp(-1).
    let s = sa.stats();
    assert_eq!(s.evaluations, steps + 1);
    let acc = s.accepted as f64 / s.steps as f64;
    let expected_acc = expected + (1.0 - expected) * p;
    assert!(
        (acc - expected_acc).abs() < 0.005,
        "{acc} vs {expected_acc}"
    );
}

#[test]
fn cooling_schedules_follow_their_closed_forms() {
    let t0 = 3.0;
    let exp = Cooling::Exponential { rate: 0.9 };
    assert!((exp.temperature(t0, 10) - 3.0 * 0.9f64.powi(10)).abs() < 1e-14);
    let lin = Cooling::Linear {
        final_temperature: 1.0,
        steps: 8,
    };
    assert_eq!(lin.temperature(t0, 0), 3.0);
    assert_eq!(lin.temperature(t0, 4), 2.0);
    assert_eq!(lin.temperature(t0, 100), 1.0);
    let log = Cooling::Logarithmic { time_scale: 1.0 };
    assert_eq!(log.temperature(t0, 0), 3.0);
    assert!((log.temperature(t0, 6) - 3.0 * 2f64.ln() / 8f64.ln()).abs() < 1e-14);
    let fast = Cooling::Fast { time_scale: 10.0 };
    assert_eq!(fast.temperature(t0, 0), 3.0);
    assert!((fast.temperature(t0, 20) - 1.0).abs() < 1e-14);
    // The annealer follows its schedule step by step.
    let config = AnnealConfig {
        initial_temperature: t0,
        cooling: Cooling::Fast { time_scale: 1.0 },
        restart: None,
    };
    let stay = |s: &i32, _t: f64, _rng: &mut dyn Rng| *s;
    let mut sa = SimulatedAnnealing::with_fn(config, 0, stay).unwrap();
    let mut rng = rng_from_seed(0);
    for k in 1..=5u64 {
        sa.step(&|_: &i32| 0.0, &mut rng);
        assert!((sa.temperature() - t0 / (1.0 + k as f64)).abs() < 1e-15);
    }
}

#[test]
fn reannealing_returns_to_the_best_state_and_reheats() {
    // Energy |x - 2| on the integers, the neighbour always x + 1, hot enough to accept
    // everything: 0 -> 1 -> 2 (the best) -> 3 ... -> 7, five steps without a new best,
    // then back to 2 at half the starting temperature.
    let config = AnnealConfig {
        initial_temperature: 1e9,
        cooling: Cooling::Exponential { rate: 0.5 },
        restart: Some(Restart {
            stall_steps: 5,
            temperature_factor: 0.5,
        }),
    };
    let up = |x: &i64, _t: f64, _rng: &mut dyn Rng| x + 1;
    let mut sa = SimulatedAnnealing::with_fn(config, 0i64, up).unwrap();
    let energy = |x: &i64| (x - 2).abs() as f64;
    let mut rng = rng_from_seed(1);
    for _ in 0..6 {
        sa.step(&energy, &mut rng);
    }
    assert_eq!(*sa.current().0, 6);
    assert_eq!(sa.stats().restarts, 0);
    assert_eq!(sa.temperature(), 1e9 * 0.5f64.powi(6));
    sa.step(&energy, &mut rng);
    assert_eq!(sa.stats().restarts, 1);
    assert_eq!(sa.current(), (&2, 0.0));
    assert_eq!(sa.best(), (&2, 0.0));
    assert_eq!(sa.temperature(), 0.5e9);
    for _ in 0..5 {
        sa.step(&energy, &mut rng);
    }
    assert_eq!(sa.stats().restarts, 2);
    assert_eq!(sa.temperature(), 0.25e9);
}

#[test]
fn gaussian_moves_stay_in_the_box_and_non_finite_costs_are_rejected() {
    let outside = Cell::new(0u32);
    let nan_calls = Cell::new(0u32);
    let f = from_fn(3, |x: &[f64]| {
        if x.iter().any(|v| !(-1.0..=2.0).contains(v)) {
            outside.set(outside.get() + 1);
        }
        if x[0] > 1.5 {
            nan_calls.set(nan_calls.get() + 1);
            return f64::NAN;
        }
        x.iter().map(|v| v * v).sum()
    });
    let bounds = Bounds::uniform(3, -1.0, 2.0).unwrap();
    let gaussian = GaussianConfig {
        sigma: 10.0,
        ..GaussianConfig::default()
    };
    let mut sa = GaussianAnnealing::new(
        AnnealConfig::default(),
        gaussian,
        vec![0.5; 3],
        Some(bounds),
    )
    .unwrap();
    let r = minimize(
        &mut sa,
        &f,
        &Stop::new().max_iterations(2_000),
        &mut rng_from_seed(3),
    )
    .unwrap();
    assert_eq!(outside.get(), 0);
    assert!(nan_calls.get() > 0);
    assert_eq!(r.non_finite, u64::from(nan_calls.get()));
    assert!(r.cost.is_finite() && r.solution[0] <= 1.5);
}

#[test]
fn bad_input_is_an_error_naming_the_parameter() {
    let msg = |e: Error| e.to_string();
    for t in [0.0, -1.0, f64::NAN] {
        let c = AnnealConfig {
            initial_temperature: t,
            ..AnnealConfig::default()
        };
        let e = msg(c.validate().unwrap_err());
        assert!(e.contains("`initial_temperature`"), "{e}");
        let stay = |s: &i32, _t: f64, _rng: &mut dyn Rng| *s;
        assert!(SimulatedAnnealing::with_fn(c, 0, stay).is_err());
    }
    let c = AnnealConfig {
        cooling: Cooling::Exponential { rate: 1.0 },
        ..AnnealConfig::default()
    };
    assert!(msg(c.validate().unwrap_err()).contains("`rate` = 1"));
    let c = AnnealConfig {
        cooling: Cooling::Linear {
            final_temperature: 0.0,
            steps: 10,
        },
        ..AnnealConfig::default()
    };
    assert!(msg(c.validate().unwrap_err()).contains("`final_temperature` = 0"));
    let c = AnnealConfig {
        restart: Some(Restart {
            stall_steps: 0,
            temperature_factor: 1.0,
        }),
        ..AnnealConfig::default()
    };
    assert!(msg(c.validate().unwrap_err()).contains("`stall_steps` = 0"));
    let bounds = || Some(Bounds::uniform(2, -1.0, 1.0).unwrap());
    for s in [0.0, -1.0, f64::NAN] {
        let g = GaussianConfig {
            sigma: s,
            ..GaussianConfig::default()
        };
        let e = msg(
            GaussianAnnealing::new(AnnealConfig::default(), g, vec![0.0; 2], bounds()).unwrap_err(),
        );
        assert!(e.contains("`sigma`"), "{e}");
    }
    // A starting point of the wrong dimension, or outside the box.
    let e = GaussianAnnealing::new(
        AnnealConfig::default(),
        GaussianConfig::default(),
        vec![0.0; 3],
        bounds(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                name: "x0",
                expected: 2,
                got: 3
            }
        ),
        "{e}"
    );
    let e = GaussianAnnealing::new(
        AnnealConfig::default(),
        GaussianConfig::default(),
        vec![0.0, 5.0],
        bounds(),
    )
    .unwrap_err();
    assert!(msg(e).contains("`x0`"));
    // Lower above upper.
    let e = msg(Bounds::new(vec![1.0], vec![-1.0]).unwrap_err());
    assert!(e.contains("`lower` = 1"), "{e}");
    // An objective of another dimension than the start.
    let mut sa = GaussianAnnealing::new(
        AnnealConfig::default(),
        GaussianConfig::default(),
        vec![0.0; 2],
        None,
    )
    .unwrap();
    let f3 = from_fn(3, |x: &[f64]| x[0]);
    let e = minimize(
        &mut sa,
        &f3,
        &Stop::new().max_iterations(5),
        &mut rng_from_seed(0),
    )
    .unwrap_err();
    assert!(matches!(e, Error::DimensionMismatch { .. }), "{e}");
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let f = Rastrigin::new(2).unwrap();
    let run = |seed| {
        let mut sa = rastrigin_annealer(vec![3.0, -2.0]);
        let r = minimize(
            &mut sa,
            &f,
            &Stop::new().max_iterations(3_000),
            &mut rng_from_seed(seed),
        )
        .unwrap();
        (r.solution, r.cost, sa.stats())
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7).0, run(8).0);
    assert_eq!(f.dim(), 2);
}
