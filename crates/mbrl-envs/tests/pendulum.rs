//! The pendulum: the `Pendulum-v1` step and cost, clipping, the small-oscillation
//! period, the need to swing up, and the process noise.

use std::f64::consts::PI;

use mbrl_core::control::{Cost, Dynamics, SampledDynamics};
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::{Pendulum, PendulumConfig};

#[test]
fn step_is_the_pendulum_v1_update() {
    // g = 10, m = l = 1, dt = 0.05: omega' = omega + (15 sin theta + 3 u) 0.05,
    // theta' = theta + omega' 0.05.
    let p = Pendulum::new();
    for (theta, omega, u) in [(0.3, -0.2, 1.0), (2.5, 1.5, -1.7), (-1.0, 0.0, 0.0)] {
        let mut next = [0.0; 2];
        p.step(&[theta, omega], &[u], &mut next);
        let w: f64 = omega + (15.0 * f64::sin(theta) + 3.0 * u) * 0.05;
        approx::assert_abs_diff_eq!(next[1], w, epsilon = 1e-14);
        approx::assert_abs_diff_eq!(next[0], theta + w * 0.05, epsilon = 1e-14);
    }
}

#[test]
fn torque_and_speed_are_clipped() {
    let p = Pendulum::new();
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    p.step(&[1.0, 0.0], &[5.0], &mut a);
    p.step(&[1.0, 0.0], &[2.0], &mut b);
    assert_eq!(a, b);
    p.step(&[1.0, 7.9], &[2.0], &mut a);
    assert_eq!(a[1], 8.0);
    assert_eq!(a[0], 1.0 + 8.0 * 0.05);
    let bounds = p.action_bounds().unwrap();
    assert_eq!((bounds.lower()[0], bounds.upper()[0]), (-2.0, 2.0));
}

#[test]
fn cost_is_wrapped_angle_squared_plus_speed_and_torque_terms() {
    let p = Pendulum::new();
    // Gymnasium's bound on the cost: pi^2 + 0.1 * 8^2 + 0.001 * 2^2 = 16.2736044.
    approx::assert_abs_diff_eq!(p.stage_cost(&[PI, 8.0], &[2.0]), 16.2736044, epsilon = 1e-7);
    // The torque is clipped before it is charged; the angle is wrapped.
    assert_eq!(p.stage_cost(&[0.0, 0.0], &[10.0]), 0.001 * 4.0);
    approx::assert_abs_diff_eq!(
        p.stage_cost(&[2.0 * PI + 0.5, 1.0], &[0.0]),
        0.25 + 0.1,
        epsilon = 1e-12
    );
    assert_eq!(Pendulum::hanging_down(), [PI, 0.0]);
    assert_eq!(p.stage_cost(&Pendulum::upright(), &[0.0]), 0.0);
}

#[test]
fn small_oscillations_have_the_period_of_a_rod_pendulum() {
    // Around the hanging position theta'' = -(3 g / (2 l)) (theta - pi): angular
    // frequency sqrt(15), period 2 pi / sqrt(15) = 1.6223 s = 32.45 steps of 0.05 s.
    let p = Pendulum::new();
    let mut x = [PI - 0.05, 0.0];
    let mut next = [0.0; 2];
    let mut crossings = Vec::new(); // upward crossings of theta = pi, in steps
    for t in 0..400 {
        p.step(&x, &[0.0], &mut next);
        if x[0] < PI && next[0] >= PI {
            crossings.push(t as f64 + (PI - x[0]) / (next[0] - x[0]));
        }
        x = next;
    }
    assert!(crossings.len() >= 10);
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let expected = 2.0 * PI / 15f64.sqrt() / 0.05;
    assert!(
        (period / expected - 1.0).abs() < 0.01,
        "{period} vs {expected}"
    );
}

#[test]
fn full_torque_cannot_lift_the_pendulum_straight_up() {
    // 3 u_max = 6 < 15 = 3 g / (2 l): pushing one way only, it never passes horizontal.
    let p = Pendulum::new();
    for u in [2.0, -2.0] {
        let mut x = Pendulum::hanging_down();
        let mut next = [0.0; 2];
        for _ in 0..400 {
            p.step(&x, &[u], &mut next);
            x = next;
            assert!(
                mbrl_envs::pendulum::wrap_angle(x[0]).abs() > PI / 2.0,
                "{x:?}"
            );
        }
    }
}

#[test]
fn process_noise_has_the_configured_std_and_none_by_default() {
    let quiet = Pendulum::new();
    let mut rng = rng_from_seed(1);
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    quiet.sample_step(0, &[1.0, 0.5], &[0.3], &mut a, &mut rng);
    quiet.step(&[1.0, 0.5], &[0.3], &mut b);
    assert_eq!(a, b);
    // 10,000 draws per coordinate with sigma = 0.2: sample means within 4 standard
    // errors (0.002) of 0, sample std within 4 standard errors (0.0014) of 0.2.
    let sigma = 0.2;
    let noisy = PendulumConfig {
        noise_std: sigma,
        ..Default::default()
    }
    .build()
    .unwrap();
    let n = 10_000;
    let mut noise = [Vec::new(), Vec::new()];
    for _ in 0..n {
        noisy.sample_step(0, &[1.0, 0.5], &[0.3], &mut a, &mut rng);
        noise[0].push(a[0] - b[0]);
        noise[1].push(a[1] - b[1]);
    }
    for e in &noise {
        let mean = e.iter().sum::<f64>() / n as f64;
        let std = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        assert!(mean.abs() < 4.0 * sigma / (n as f64).sqrt(), "{mean}");
        assert!(
            (std - sigma).abs() < 4.0 * sigma / (2.0 * n as f64).sqrt(),
            "{std}"
        );
    }
}

#[test]
fn random_initial_states_cover_the_pendulum_v1_box() {
    let p = Pendulum::new();
    let mut rng = rng_from_seed(5);
    let states: Vec<[f64; 2]> = (0..1000).map(|_| p.random_state(&mut rng)).collect();
    assert!(
        states
            .iter()
            .all(|s| (-PI..PI).contains(&s[0]) && (-1.0..1.0).contains(&s[1]))
    );
    assert!(states.iter().any(|s| s[0] > 3.0) && states.iter().any(|s| s[0] < -3.0));
}
