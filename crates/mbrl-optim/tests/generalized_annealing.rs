//! Generalized simulated annealing (scipy's `dual_annealing` method): 10-D Rastrigin to
//! 1e-8 with fewer evaluations than scipy, honest evaluation counts, the visiting
//! distribution and the temperature, errors, determinism.

use std::cell::Cell;

use mbrl_core::Error;
use mbrl_core::control::Bounds;
use mbrl_core::optim::{Gradient, Objective, Stop, minimize};
use mbrl_core::seed::rng_from_seed;
use mbrl_optim::generalized_annealing::{FiniteDifference, GeneralizedAnnealing, GsaConfig};
use mbrl_optim::test_functions::Rastrigin;

/// scipy 1.17 `dual_annealing` on 10-D Rastrigin, defaults, seed 0: 21,277 evaluations
/// (its full 1000 iterations; peers/python anneal_bench.py).
const SCIPY_EVALUATIONS: u64 = 21_277;

/// scipy 1.17 `dual_annealing` stopped by its callback as soon as f < 1e-8, seeds 0..19:
/// median 4,778 evaluations (`benches/peers/dual_annealing_to_target.py`).
const SCIPY_TO_TARGET_MEDIAN: u64 = 4_778;

/// Counts every call of `f` (cost or gradient) on the way through.
struct Counted<O> {
    inner: O,
    costs: Cell<u64>,
    gradients: Cell<u64>,
}

impl<O: Objective> Objective for Counted<O> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        self.costs.set(self.costs.get() + 1);
        self.inner.cost(x)
    }
}

impl<O: Gradient> Gradient for Counted<O> {
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        self.gradients.set(self.gradients.get() + 1);
        self.inner.gradient(x, g)
    }
}

fn counted<O>(inner: O) -> Counted<O> {
    Counted {
        inner,
        costs: Cell::new(0),
        gradients: Cell::new(0),
    }
}

fn bounds10() -> Bounds {
    Bounds::uniform(10, -5.12, 5.12).unwrap()
}

#[test]
fn gsa_solves_10d_rastrigin_for_90_percent_of_20_seeds_with_fewer_evaluations_than_scipy() {
    let stop = Stop::new().max_iterations(1000).target_cost(1e-8);
    let mut hits = 0;
    let mut analytic = Vec::new();
    let mut fd_equivalent = Vec::new();
    for seed in 0..20 {
        let f = counted(Rastrigin::new(10).unwrap());
        let mut gsa = GeneralizedAnnealing::new(GsaConfig::default(), bounds10(), None).unwrap();
        let r = minimize(&mut gsa, &f, &stop, &mut rng_from_seed(seed)).unwrap();
        let s = gsa.stats();
        // The counts are the calls the objective saw.
        assert_eq!(s.cost_evaluations, f.costs.get());
        assert_eq!(s.gradient_evaluations, f.gradients.get());
        assert_eq!(r.evaluations, f.costs.get() + f.gradients.get());
        if r.cost < 1e-8 {
            hits += 1;
            analytic.push(s.evaluations());
            fd_equivalent.push(s.finite_difference_evaluations());
            // Had the gradients been finite differences, still fewer evaluations than scipy.
            assert!(
                s.finite_difference_evaluations() <= SCIPY_EVALUATIONS,
                "{s:?}"
            );
        }
    }
    analytic.sort_unstable();
    fd_equivalent.sort_unstable();
    println!(
        "GSA, 10-D Rastrigin: {hits}/20 seeds reach 1e-8; median evaluations {} with analytic \
         gradients, {} counting each gradient as n + 1 evaluations (scipy: {SCIPY_EVALUATIONS}, \
         {SCIPY_TO_TARGET_MEDIAN} when stopped at 1e-8)",
        analytic[analytic.len() / 2],
        fd_equivalent[fd_equivalent.len() / 2]
    );
    assert!(hits >= 18, "{hits}/20");
    // Also fewer than scipy stopped at the same target, on scipy's footing.
    assert!(fd_equivalent[fd_equivalent.len() / 2] <= SCIPY_TO_TARGET_MEDIAN);
}

#[test]
fn with_finite_differences_the_count_is_every_call_of_f() {
    // The same runs with forward-difference gradients: the finite-difference count of the
    // stats is exactly the number of times f was called.
    let stop = Stop::new().max_iterations(1000).target_cost(1e-8);
    let mut hits = 0;
    for seed in 0..5 {
        let f = counted(Rastrigin::new(10).unwrap());
        let fd = FiniteDifference::new(&f).with_bounds(bounds10());
        let mut gsa = GeneralizedAnnealing::new(GsaConfig::default(), bounds10(), None).unwrap();
        let r = minimize(&mut gsa, &fd, &stop, &mut rng_from_seed(seed)).unwrap();
        let s = gsa.stats();
        assert_eq!(f.gradients.get(), 0);
        assert_eq!(s.finite_difference_evaluations(), f.costs.get());
        assert!(f.costs.get() <= SCIPY_EVALUATIONS);
        hits += usize::from(r.cost < 1e-8);
    }
    assert!(hits >= 4, "{hits}/5");
}

#[test]
fn without_local_search_an_iteration_is_2n_evaluations() {
    let f = counted(Rastrigin::new(4).unwrap());
    let config = GsaConfig {
        local_search: false,
        ..GsaConfig::default()
    };
    let mut gsa = GeneralizedAnnealing::new(
        config,
        Bounds::uniform(4, -5.12, 5.12).unwrap(),
        Some(vec![1.0; 4]),
    )
    .unwrap();
    let r = minimize(
        &mut gsa,
        &f,
        &Stop::new().max_iterations(50),
        &mut rng_from_seed(0),
    )
    .unwrap();
    assert_eq!(r.evaluations, 1 + 50 * 8);
    assert_eq!(f.gradients.get(), 0);
    assert_eq!(gsa.stats().local_searches, 0);
    assert!(r.cost < f.inner.cost(&[1.0; 4]));
}

#[test]
fn the_temperature_follows_the_tsallis_schedule_and_restarts() {
    let config = GsaConfig::default();
    let gsa = GeneralizedAnnealing::new(config.clone(), bounds10(), None).unwrap();
    let qv: f64 = 2.62;
    for t in [1u64, 2, 10, 500] {
        let expected =
            5230.0 * (2f64.powf(qv - 1.0) - 1.0) / ((1.0 + t as f64).powf(qv - 1.0) - 1.0);
        assert!((gsa.temperature(t) / expected - 1.0).abs() < 1e-12);
    }
    // The restart level T0 * 2e-5 is crossed when (1 + t)^1.62 - 1 > (2^1.62 - 1) / 2e-5,
    // at t = 1247: scipy's default 1000 iterations never restart.
    let first_below = (1..100_000u64)
        .find(|&t| gsa.temperature(t) < 5230.0 * 2e-5)
        .unwrap();
    assert_eq!(first_below, 1247);
    // A run of 1300 iterations restarts once.
    let f = Rastrigin::new(2).unwrap();
    let mut gsa =
        GeneralizedAnnealing::new(config, Bounds::uniform(2, -5.12, 5.12).unwrap(), None).unwrap();
    minimize(
        &mut gsa,
        &f,
        &Stop::new().max_iterations(1300),
        &mut rng_from_seed(1),
    )
    .unwrap();
    assert_eq!(gsa.stats().restarts, 1);
}

#[test]
fn the_visiting_distribution_is_cauchy_for_qv_2_and_heavier_tailed_for_2_62() {
    let b = Bounds::uniform(1, 0.0, 1.0).unwrap();
    let cauchy = GeneralizedAnnealing::new(
        GsaConfig {
            visiting: 2.0,
            ..GsaConfig::default()
        },
        b.clone(),
        None,
    )
    .unwrap();
    let mut rng = rng_from_seed(8);
    let t = 0.7;
    let mut draws: Vec<f64> = (0..100_000)
        .map(|_| cauchy.sample_visit(t, &mut rng).abs())
        .collect();
    draws.sort_by(f64::total_cmp);
    // |X| of a Cauchy(0, gamma) has median gamma and 90% quantile gamma tan(0.45 pi).
    let median = draws[50_000];
    let q90 = draws[90_000];
    assert!((median / t - 1.0).abs() < 0.02, "{median}");
    assert!(
        (q90 / (t * (0.45 * std::f64::consts::PI).tan()) - 1.0).abs() < 0.03,
        "{q90}"
    );
    // q_v = 2.62: the 99.9% quantile over the median is far above the Cauchy's (~636).
    let gsa = GeneralizedAnnealing::new(GsaConfig::default(), b, None).unwrap();
    let mut draws: Vec<f64> = (0..100_000)
        .map(|_| gsa.sample_visit(1.0, &mut rng).abs())
        .collect();
    draws.sort_by(f64::total_cmp);
    let tail = draws[99_900] / draws[50_000];
    assert!(tail > 5_000.0, "{tail}");
}

#[test]
fn bad_input_is_an_error_naming_the_parameter() {
    let s = |e: Error| e.to_string();
    let new = |c: GsaConfig| {
        GeneralizedAnnealing::new(c, bounds10(), None)
            .map(|_| ())
            .unwrap_err()
    };
    let d = GsaConfig::default();
    for t in [0.0, -5.0, f64::NAN] {
        assert!(
            s(new(GsaConfig {
                initial_temperature: t,
                ..d.clone()
            }))
            .contains("`initial_temperature`")
        );
    }
    assert!(
        s(new(GsaConfig {
            visiting: 3.0,
            ..d.clone()
        }))
        .contains("`visiting` = 3")
    );
    assert!(
        s(new(GsaConfig {
            acceptance: 1.0,
            ..d.clone()
        }))
        .contains("`acceptance` = 1")
    );
    assert!(
        s(new(GsaConfig {
            restart_temperature_ratio: 0.0,
            ..d.clone()
        }))
        .contains("`restart_temperature_ratio` = 0")
    );
    let e = GeneralizedAnnealing::new(d.clone(), bounds10(), Some(vec![0.0; 3])).unwrap_err();
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                name: "x0",
                expected: 10,
                got: 3
            }
        ),
        "{e}"
    );
    let e = GeneralizedAnnealing::new(d.clone(), bounds10(), Some(vec![9.0; 10])).unwrap_err();
    assert!(s(e).contains("`x0`"));
    let inf = Bounds::new(vec![0.0], vec![f64::INFINITY]).unwrap();
    assert!(GeneralizedAnnealing::new(d.clone(), inf, None).is_err());
    let flat = Bounds::new(vec![1.0], vec![1.0]).unwrap();
    assert!(s(GeneralizedAnnealing::new(d.clone(), flat, None).unwrap_err()).contains("`bounds`"));
    assert!(s(Bounds::new(vec![1.0], vec![0.0]).unwrap_err()).contains("`lower` = 1"));
    let mut gsa = GeneralizedAnnealing::new(d, bounds10(), None).unwrap();
    let e = minimize(
        &mut gsa,
        &Rastrigin::new(3).unwrap(),
        &Stop::new().max_iterations(2),
        &mut rng_from_seed(0),
    )
    .unwrap_err();
    assert!(matches!(e, Error::DimensionMismatch { .. }));
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let f = Rastrigin::new(5).unwrap();
    let run = |seed| {
        let mut gsa = GeneralizedAnnealing::new(
            GsaConfig::default(),
            Bounds::uniform(5, -5.12, 5.12).unwrap(),
            None,
        )
        .unwrap();
        let r = minimize(
            &mut gsa,
            &f,
            &Stop::new().max_iterations(100),
            &mut rng_from_seed(seed),
        )
        .unwrap();
        (r.solution, r.cost, gsa.stats())
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3).2, run(4).2);
}
