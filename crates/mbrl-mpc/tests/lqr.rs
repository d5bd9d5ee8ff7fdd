//! LQR against closed forms and a reference implementation.

use mbrl_core::control::{Cost, QuadraticCost};
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::DoubleIntegrator;
use mbrl_mpc::lqr::{LinearDynamics, LinearPolicy, Lqr, LqrConfig, finite_horizon};
use mbrl_mpc::simulate::simulate;

const EYE2: [f64; 4] = [1.0, 0.0, 0.0, 1.0];

fn double_integrator() -> DoubleIntegrator {
    DoubleIntegrator::new(0.1).unwrap()
}

fn di_lqr() -> Lqr {
    let di = double_integrator();
    Lqr::solve(&di.a_matrix(), &di.b_matrix(), &EYE2, &[1.0]).unwrap()
}

#[test]
fn double_integrator_riccati_solution_and_gain() {
    // dt = 0.1, exact zero-order hold B = [dt^2/2, dt], Q = I, R = 1.
    let lqr = di_lqr();
    let p = [17.834931, 10.012492, 10.012492, 17.856586];
    for (a, b) in lqr.p().iter().zip(p) {
        assert!((a - b).abs() < 1e-6, "P: {a} vs {b}");
    }
    for (a, b) in lqr.gain().iter().zip([0.917075, 1.635596]) {
        assert!((a - b).abs() < 1e-6, "K: {a} vs {b}");
    }
    assert!(lqr.residual() < 1e-12, "residual {}", lqr.residual());
    // Quadratic convergence: a handful of doublings (horizons of 2^k steps).
    assert!(lqr.iterations() <= 15, "{} doublings", lqr.iterations());
    assert!((lqr.cost(&[1.0, 0.0]).unwrap() - 17.834931).abs() < 1e-6);
}

#[test]
fn the_lqr_closed_loop_pays_x0_p_x0() {
    let di = double_integrator();
    let lqr = di_lqr();
    let mut rng = rng_from_seed(0);
    // 300 steps: the closed loop's slowest mode (|lambda| = 0.92) has decayed to 1e-11.
    let run = simulate(
        &di,
        di.cost(),
        &mut lqr.policy(),
        &[1.0, 0.0],
        300,
        &mut rng,
    )
    .unwrap();
    assert!((run.cost() - 17.834931).abs() < 1e-4, "{}", run.cost());
    assert!(run.final_state().iter().all(|x| x.abs() < 1e-8));
}

#[test]
fn a_three_state_two_input_system_matches_scipy() {
    // Reference: scipy.linalg.solve_discrete_are(A, B, Q, R) and
    // K = solve(R + B'PB, B'PA), scipy 1.x.
    let a = [1.0, 0.2, 0.0, 0.0, 0.9, 0.3, 0.1, 0.0, 1.05];
    let b = [0.0, 0.1, 0.5, 0.0, 0.0, 0.4];
    let q = [1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.5];
    let r = [1.0, 0.2, 0.2, 0.5];
    let lqr = Lqr::solve(&a, &b, &q, &r).unwrap();
    let p = [
        7.818858961234,
        2.450028588844,
        -0.656127565968,
        2.450028588844,
        4.392489178816,
        0.6629785191,
        -0.656127565968,
        0.6629785191,
        2.612537013196,
    ];
    let k = [
        0.511236771375,
        1.038024684104,
        0.23271857056,
        0.407662318489,
        0.096067968758,
        1.139679949967,
    ];
    for (x, y) in lqr.p().iter().zip(p) {
        assert!((x - y).abs() < 1e-9, "P: {x} vs {y}");
    }
    for (x, y) in lqr.gain().iter().zip(k) {
        assert!((x - y).abs() < 1e-9, "K: {x} vs {y}");
    }
}

#[test]
fn receding_horizon_gains_of_the_worked_example() {
    // Q = I, R = 1, no terminal cost: the first gain of the H-step problem.
    let di = double_integrator();
    let (a, b) = (di.a_matrix(), di.b_matrix());
    for (h, k) in [(5, [0.0752, 0.3945]), (20, [0.7471, 1.4324])] {
        let f = finite_horizon(&a, &b, &EYE2, &[1.0], None, h).unwrap();
        for (x, y) in f.gain(0).iter().zip(k) {
            assert!((x - y).abs() < 1e-4, "H = {h}: {x} vs {y}");
        }
        // The last gain of a problem without terminal cost is 0: nothing to gain from
        // the last action.
        assert_eq!(f.gain(h - 1), &[0.0, 0.0]);
    }
    // With the LQR value as terminal cost, every gain is the LQR gain.
    let lqr = di_lqr();
    let f = finite_horizon(&a, &b, &EYE2, &[1.0], Some(lqr.p()), 20).unwrap();
    for t in 0..20 {
        for (x, y) in f.gain(t).iter().zip(lqr.gain()) {
            assert!((x - y).abs() < 1e-9);
        }
    }
    // A long horizon converges to the infinite-horizon solution.
    let f = finite_horizon(&a, &b, &EYE2, &[1.0], None, 400).unwrap();
    for (x, y) in f.value(0).iter().zip(lqr.p()) {
        assert!((x - y).abs() < 1e-9);
    }
}

#[test]
fn the_exact_receding_horizon_ratio_without_terminal_cost_is_1_00972() {
    // MPC with H = 20 and no terminal cost, unconstrained (the bounds |u| <= 1 are not
    // active from x0 = (1, 0)): the closed loop of K_0 costs 1.00972 x LQR.
    let di = double_integrator();
    let (a, b) = (di.a_matrix(), di.b_matrix());
    let f = finite_horizon(&a, &b, &EYE2, &[1.0], None, 20).unwrap();
    let mut rng = rng_from_seed(0);
    let run = simulate(
        &di,
        di.cost(),
        &mut f.receding_policy(),
        &[1.0, 0.0],
        400,
        &mut rng,
    )
    .unwrap();
    let ratio = run.cost() / di_lqr().cost(&[1.0, 0.0]).unwrap();
    assert!((ratio - 1.00972).abs() < 1e-5, "{ratio}");
}

#[test]
fn a_system_that_cannot_be_stabilised_is_an_error() {
    // x' = 2x, u has no effect.
    let e = Lqr::solve(&[2.0], &[0.0], &[1.0], &[1.0]).unwrap_err();
    assert!(e.to_string().contains("diverged"), "{e}");
    // x' = 2x with Q = 0: P = 0 solves the equation but does not stabilise.
    let e = Lqr::solve(&[2.0], &[0.0], &[0.0], &[1.0]).unwrap_err();
    assert!(e.to_string().contains("stabilise"), "{e}");
    // One doubling is not enough to reach a relative change of 1e-15.
    let di = double_integrator();
    let config = LqrConfig {
        tolerance: 1e-15,
        max_iterations: 1,
    };
    let e = Lqr::solve_with(&di.a_matrix(), &di.b_matrix(), &EYE2, &[1.0], &config).unwrap_err();
    assert!(e.to_string().contains("did not converge"), "{e}");
}

#[test]
fn bad_matrices_are_errors_naming_them() {
    type Case<'a> = (&'a [f64], &'a [f64], &'a [f64], &'a [f64], &'a str);
    let cases: [Case<'_>; 6] = [
        (&[1.0, 0.0, 0.0], &[1.0], &[1.0], &[1.0], "`a`"),
        (&EYE2, &[1.0, 0.0, 1.0], &EYE2, &[1.0], "`b`"),
        (&EYE2, &[0.0, 1.0], &[1.0], &[1.0], "`q`"),
        (&EYE2, &[0.0, 1.0], &EYE2, &[0.0], "`r`"),
        (&EYE2, &[0.0, 1.0], &[1.0, 0.5, 0.0, 1.0], &[1.0], "`q`"),
        (&EYE2, &[0.0, f64::NAN], &EYE2, &[1.0], "`b`"),
    ];
    for (a, b, q, r, name) in cases {
        let e = Lqr::solve(a, b, q, r).unwrap_err();
        assert!(e.to_string().contains(name), "{name}: {e}");
    }
    let e = finite_horizon(&EYE2, &[0.0, 1.0], &EYE2, &[1.0], None, 0).unwrap_err();
    assert!(e.to_string().contains("`horizon` = 0"), "{e}");
    let e = di_lqr().cost(&[1.0]).unwrap_err();
    assert!(e.to_string().contains("x0"), "{e}");
    assert!(LinearPolicy::new(vec![1.0, 2.0, 3.0], 2).is_err());
}

#[test]
fn linear_dynamics_and_clipped_feedback() {
    let di = double_integrator();
    let lin = LinearDynamics::new(di.a_matrix().to_vec(), di.b_matrix().to_vec()).unwrap();
    let cost = QuadraticCost::diagonal(&[1.0, 1.0], &[1.0]).unwrap();
    let lqr = di_lqr();
    let mut rng = rng_from_seed(0);
    let a = simulate(
        &di,
        di.cost(),
        &mut lqr.policy(),
        &[1.0, -0.5],
        50,
        &mut rng,
    )
    .unwrap();
    let b = simulate(&lin, &cost, &mut lqr.policy(), &[1.0, -0.5], 50, &mut rng).unwrap();
    for (x, y) in a.states.iter().zip(&b.states) {
        assert!((x - y).abs() < 1e-14);
    }
    // From (5, 0) the LQR action -4.59 saturates at -1 when clipped.
    let mut clipped = lqr
        .policy()
        .with_bounds(mbrl_core::control::Bounds::uniform(1, -1.0, 1.0).unwrap())
        .unwrap();
    let run = simulate(&lin, &cost, &mut clipped, &[5.0, 0.0], 1, &mut rng).unwrap();
    assert_eq!(run.action(0), &[-1.0]);
    assert_eq!(run.stage_costs[0], cost.stage_cost(&[5.0, 0.0], &[-1.0]));
}
