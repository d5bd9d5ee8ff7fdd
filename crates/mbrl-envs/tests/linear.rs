//! `LinearSystem1D`: the noise is N(0, 0.1^2) within sampling error.

use mbrl_core::mdp::Mdp;
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::LinearSystem1D;

/// On n = 10,000 draws of e = s' - s - 0.5 a, the sample mean has standard error
/// sigma / sqrt(n) = 0.001 and the sample std has standard error about
/// sigma / sqrt(2 n) = 0.000707. Both are checked within 4 standard errors (a
/// false alarm has probability below 1e-4 for an unbiased sampler; the seed is fixed,
/// so the test cannot flake, and a wrong sigma of 0.105 or a mean offset of 0.005 fails).
#[test]
fn noise_has_mean_zero_and_std_sigma_within_sampling_error() {
    let env = LinearSystem1D::new();
    let sigma = 0.1;
    let n = 10_000;
    let mut rng = rng_from_seed(2024);
    let transitions = env.collect_random_transitions(n, 0.0, &mut rng);
    let noise: Vec<f64> = transitions
        .iter()
        .map(|t| t.next_state - t.state - 0.5 * t.action)
        .collect();
    let mean = noise.iter().sum::<f64>() / n as f64;
    let var = noise.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let std = var.sqrt();
    let se_mean = sigma / (n as f64).sqrt();
    let se_std = sigma / (2.0 * n as f64).sqrt();
    assert!(mean.abs() < 4.0 * se_mean, "mean {mean}, se {se_mean}");
    assert!((std - sigma).abs() < 4.0 * se_std, "std {std}, se {se_std}");
}

#[test]
fn random_actions_are_balanced_and_noise_is_independent_of_the_action() {
    let env = LinearSystem1D::new();
    let n = 10_000;
    let mut rng = rng_from_seed(7);
    let ts = env.collect_random_transitions(n, 0.0, &mut rng);
    let ups = ts.iter().filter(|t| t.action == 1.0).count() as f64;
    // Binomial(n, 1/2): std sqrt(n)/2 = 50; within 4 std.
    assert!((ups - n as f64 / 2.0).abs() < 200.0, "{ups}");
    // Mean noise after each action, both within 4 standard errors of 0.
    for a in [-1.0, 1.0] {
        let e: Vec<f64> = ts
            .iter()
            .filter(|t| t.action == a)
            .map(|t| t.next_state - t.state - 0.5 * a)
            .collect();
        let m = e.iter().sum::<f64>() / e.len() as f64;
        assert!(
            m.abs() < 4.0 * 0.1 / (e.len() as f64).sqrt(),
            "a = {a}: {m}"
        );
    }
}

#[test]
fn least_squares_on_random_transitions_recovers_the_coefficients() {
    // Normal equations for s' = t_s s + t_a a on 5,000 transitions; the estimate is
    // within 0.01 of (1, 0.5) (its standard error is about 0.1 / sqrt(5000) / spread).
    let env = LinearSystem1D::new();
    let mut rng = rng_from_seed(11);
    let data = env.random_dataset(5_000, 0.0, &mut rng).unwrap();
    let (mut sss, mut ssa, mut saa, mut sys, mut sya) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..data.len() {
        let (s, a, y) = (data.input(i)[0], data.input(i)[1], data.target(i)[0]);
        sss += s * s;
        ssa += s * a;
        saa += a * a;
        sys += y * s;
        sya += y * a;
    }
    let det = sss * saa - ssa * ssa;
    let ts = (saa * sys - ssa * sya) / det;
    let ta = (sss * sya - ssa * sys) / det;
    assert!((ts - LinearSystem1D::STATE_COEF).abs() < 0.01, "{ts}");
    assert!((ta - LinearSystem1D::ACTION_COEF).abs() < 0.01, "{ta}");
    // The initial state of an episode is 0.
    assert_eq!(env.initial_state(&mut rng), 0.0);
}
