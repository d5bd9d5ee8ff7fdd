//! The learned-dynamics adapter: what it predicts, how it samples, how it batches, and
//! the errors it gives.

use mbrl_core::Error;
use mbrl_core::control::{Dynamics, SampledDynamics};
use mbrl_core::data::Dataset;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::replay::{DynamicsTarget, Transition, dynamics_dataset};
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::Pendulum;
use mbrl_mpc::{LearnedConfig, LearnedDynamics, Sampling};
use mbrl_uncertainty::blr::{BayesianLinearRegression, BlrConfig};
use mbrl_uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl_uncertainty::features::{IdentityBias, Polynomial};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// `s' = A s + B u + noise` with `A = [[1, 0.1], [-0.2, 0.9]]`, `B = [0.05, 0.3]`, from
/// random states and actions.
fn linear_transitions(n: usize, noise: f64, seed: u64) -> Vec<Transition<Vec<f64>, Vec<f64>>> {
    let mut rng = rng_from_seed(seed);
    (0..n)
        .map(|_| {
            let s = vec![rng.random_range(-3.0..3.0), rng.random_range(-2.0..2.0)];
            let a = vec![rng.random_range(-1.0..1.0)];
            let mut next = linear(&s, &a);
            for x in &mut next {
                let z: f64 = rng.sample(StandardNormal);
                *x += noise * z;
            }
            Transition {
                state: s,
                action: a,
                reward: 0.0,
                next_state: next,
                terminal: false,
            }
        })
        .collect()
}

fn linear(s: &[f64], a: &[f64]) -> Vec<f64> {
    vec![
        s[0] + 0.1 * s[1] + 0.05 * a[0],
        -0.2 * s[0] + 0.9 * s[1] + 0.3 * a[0],
    ]
}

fn blr() -> BayesianLinearRegression<IdentityBias> {
    BlrConfig::new(IdentityBias::new()).build().unwrap()
}

fn fitted_linear(
    config: LearnedConfig,
    noise: f64,
) -> LearnedDynamics<BayesianLinearRegression<IdentityBias>> {
    let data = dynamics_dataset(&linear_transitions(200, noise, 1), DynamicsTarget::Delta).unwrap();
    let mut model = LearnedDynamics::new(blr(), 2, 1, config).unwrap();
    model.fit(&data, &mut rng_from_seed(2)).unwrap();
    model
}

/// Rows of states and actions to predict at.
fn queries(rows: usize) -> (Vec<f64>, Vec<f64>) {
    let mut rng = rng_from_seed(9);
    let s = (0..2 * rows).map(|_| rng.random_range(-3.0..3.0)).collect();
    let a = (0..rows).map(|_| rng.random_range(-1.0..1.0)).collect();
    (s, a)
}

#[test]
fn a_linear_model_of_linear_data_is_exact_whatever_the_normalisation_and_target() {
    let (states, actions) = queries(300);
    let mut configs = Vec::new();
    for (normalize, target) in [
        (true, DynamicsTarget::Delta),
        (false, DynamicsTarget::Delta),
        (true, DynamicsTarget::NextState),
        (false, DynamicsTarget::NextState),
    ] {
        configs.push(LearnedConfig {
            normalize_inputs: normalize,
            normalize_targets: normalize,
            target,
            ..LearnedConfig::default()
        });
    }
    for config in configs {
        let model = fitted_linear(config.clone(), 0.0);
        assert!(model.is_fitted());
        let mut batch = vec![0.0; 600];
        model.step_batch(&states, &actions, &mut batch);
        for i in 0..300 {
            let (s, a) = (&states[2 * i..2 * i + 2], &actions[i..i + 1]);
            let truth = linear(s, a);
            let mut one = [0.0; 2];
            model.step(s, a, &mut one);
            for k in 0..2 {
                // One row or the whole batch: the same prediction.
                assert_eq!(one[k].to_bits(), batch[2 * i + k].to_bits(), "{config:?}");
                assert!(
                    (one[k] - truth[k]).abs() < 1e-9,
                    "{config:?}: {one:?} vs {truth:?}"
                );
            }
        }
    }
}

#[test]
fn sampled_steps_follow_the_predictive_distribution_of_a_single_model() {
    // Noise 0.1 on the targets: the model's predictive std is about 0.1 per coordinate.
    let model = fitted_linear(LearnedConfig::default(), 0.1);
    let (s, a) = ([0.5, -1.0], [0.25]);
    let p = model.predict(&s, &a).unwrap();
    let truth = linear(&s, &a);
    for (k, t) in truth.iter().enumerate() {
        assert!((p.mean[k] - t).abs() < 0.05);
        assert!((p.std(k) - 0.1).abs() < 0.02, "{}", p.std(k));
        assert!(p.epistemic[k] < 0.1 * p.aleatoric[k]);
    }
    assert_eq!(model.n_members(), 1);
    let rows = 20_000;
    let states: Vec<f64> = s.repeat(rows);
    let actions: Vec<f64> = a.repeat(rows);
    let mut next = vec![0.0; 2 * rows];
    model.sample_step_batch(
        &vec![0; rows],
        &states,
        &actions,
        &mut next,
        &mut rng_from_seed(4),
    );
    for k in 0..2 {
        let xs: Vec<f64> = next.iter().skip(k).step_by(2).copied().collect();
        let mean = xs.iter().sum::<f64>() / rows as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / rows as f64).sqrt();
        // Standard error of the mean 0.1 / sqrt(20000) = 7e-4; of the std about 5e-4.
        assert!((mean - p.mean[k]).abs() < 3e-3, "{mean} vs {}", p.mean[k]);
        assert!((sd / p.std(k) - 1.0).abs() < 0.03, "{sd} vs {}", p.std(k));
    }
    // Sampling::Mean returns the mean itself.
    let mean_model = fitted_linear(
        LearnedConfig {
            sampling: Sampling::Mean,
            ..LearnedConfig::default()
        },
        0.1,
    );
    let mut x = [0.0; 2];
    mean_model.sample_step(0, &s, &a, &mut x, &mut rng_from_seed(5));
    let mut m = [0.0; 2];
    mean_model.step(&s, &a, &mut m);
    assert_eq!(x, m);
}

#[test]
fn each_row_of_a_batch_is_predicted_by_its_own_member() {
    // Five bootstrapped quadratic models of few points: members that disagree.
    let data = dynamics_dataset(&linear_transitions(12, 0.3, 3), DynamicsTarget::Delta).unwrap();
    let ens = Ensemble::new(
        EnsembleConfig::default(),
        BlrConfig::new(Polynomial::new(2)).build().unwrap(),
    )
    .unwrap();
    for sampling in [Sampling::Mean, Sampling::Predictive] {
        let mut model = LearnedDynamics::new(
            ens.clone(),
            2,
            1,
            LearnedConfig {
                sampling,
                ..LearnedConfig::default()
            },
        )
        .unwrap();
        model.fit(&data, &mut rng_from_seed(6)).unwrap();
        assert_eq!(model.n_members(), 5);
        let rows = 23;
        let (states, actions) = queries(rows);
        let members: Vec<usize> = (0..rows).map(|i| (i * 7 + i / 3) % 5).collect();
        let mut batch = vec![0.0; 2 * rows];
        model.sample_step_batch(
            &members,
            &states,
            &actions,
            &mut batch,
            &mut rng_from_seed(8),
        );
        // Row by row with the same generator: the same numbers (the batch draws its noise
        // row by row, in order).
        let mut rng = rng_from_seed(8);
        for i in 0..rows {
            let mut one = [0.0; 2];
            model.sample_step(
                members[i],
                &states[2 * i..2 * i + 2],
                &actions[i..i + 1],
                &mut one,
                &mut rng,
            );
            assert!(
                (one[0] - batch[2 * i]).abs() < 1e-12,
                "{sampling:?} row {i}"
            );
            assert!(
                (one[1] - batch[2 * i + 1]).abs() < 1e-12,
                "{sampling:?} row {i}"
            );
        }
        // The members do disagree, so a row sent to the wrong member would show.
        let s = &states[..2];
        let a = &actions[..1];
        let mut outs = Vec::new();
        for b in 0..5 {
            let mut x = [0.0; 2];
            model.sample_step(b, s, a, &mut x, &mut rng_from_seed(1));
            outs.push(x[1]);
        }
        let spread = outs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - outs.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(spread > 1e-3, "{outs:?}");
        // A member out of range is not predicted: NaN.
        let mut x = [0.0; 2];
        model.sample_step(5, s, a, &mut x, &mut rng_from_seed(1));
        assert!(x.iter().all(|v| v.is_nan()));
    }
}

#[test]
fn angles_are_wrapped_in_the_model_input() {
    // Pendulum transitions over every angle; the change of state does not depend on how
    // many turns the angle has made.
    let p = Pendulum::new();
    let mut rng = rng_from_seed(11);
    let mut transitions = Vec::new();
    for _ in 0..300 {
        let s = vec![rng.random_range(-3.1..3.1), rng.random_range(-4.0..4.0)];
        let a = vec![rng.random_range(-2.0..2.0)];
        let mut next = vec![0.0; 2];
        p.step(&s, &a, &mut next);
        transitions.push(Transition {
            state: s,
            action: a,
            reward: 0.0,
            next_state: next,
            terminal: false,
        });
    }
    let data = dynamics_dataset(&transitions, DynamicsTarget::Delta).unwrap();
    let config = LearnedConfig {
        angles: vec![0],
        ..LearnedConfig::default()
    };
    let mut model = LearnedDynamics::new(
        BlrConfig::new(Polynomial::new(3)).build().unwrap(),
        2,
        1,
        config,
    )
    .unwrap();
    model.fit(&data, &mut rng).unwrap();
    let tau = std::f64::consts::TAU;
    let (mut base, mut turned) = ([0.0; 2], [0.0; 2]);
    model.step(&[0.7, 1.0], &[0.5], &mut base);
    for turns in [-2.0, 1.0, 3.0] {
        let theta = 0.7 + turns * tau;
        model.step(&[theta, 1.0], &[0.5], &mut turned);
        assert!((turned[0] - theta - (base[0] - 0.7)).abs() < 1e-9);
        assert!((turned[1] - base[1]).abs() < 1e-9);
    }
    let e = LearnedDynamics::new(
        blr(),
        2,
        1,
        LearnedConfig {
            angles: vec![2],
            ..LearnedConfig::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("`angles` = 2"), "{e}");
}

#[test]
fn rows_that_are_not_finite_get_nan_without_spoiling_the_batch() {
    let model = fitted_linear(LearnedConfig::default(), 0.0);
    let states = [0.5, 0.5, f64::NAN, 1.0, -0.5, 0.25];
    let actions = [0.1, 0.2, f64::INFINITY];
    let mut next = [0.0; 6];
    model.step_batch(&states, &actions, &mut next);
    assert!((next[0] - linear(&[0.5, 0.5], &[0.1])[0]).abs() < 1e-9);
    assert!(next[2].is_nan() && next[3].is_nan());
    assert!(next[4].is_nan() && next[5].is_nan());
    model.sample_step_batch(
        &[0, 0, 0],
        &states,
        &actions,
        &mut next,
        &mut rng_from_seed(0),
    );
    assert!(next[0].is_finite() && next[2].is_nan() && next[5].is_nan());
    // An unfitted model predicts NaN (the planner ranks such candidates last).
    let unfitted = LearnedDynamics::new(blr(), 2, 1, LearnedConfig::default()).unwrap();
    assert!(!unfitted.is_fitted());
    unfitted.step(&[0.0, 0.0], &[0.0], &mut next[..2]);
    assert!(next[..2].iter().all(|v| v.is_nan()));
    assert!(matches!(
        unfitted.predict(&[0.0, 0.0], &[0.0]),
        Err(Error::NotFitted)
    ));
}

#[test]
fn the_one_step_error_is_the_rms_error_of_the_mean_next_state() {
    // Test data with noise 0.05 on the next state: a model that knows the exact map has
    // an RMSE of 0.05.
    let model = fitted_linear(LearnedConfig::default(), 0.0);
    let test =
        dynamics_dataset(&linear_transitions(4000, 0.05, 21), DynamicsTarget::Delta).unwrap();
    let rmse = model.one_step_rmse(&test).unwrap();
    assert!((rmse - 0.05).abs() < 0.002, "{rmse}");
    let clean = dynamics_dataset(&linear_transitions(100, 0.0, 22), DynamicsTarget::Delta).unwrap();
    assert!(model.one_step_rmse(&clean).unwrap() < 1e-9);
}

/// A regressor that claims to be an ensemble of no members.
#[derive(Debug, Clone)]
struct Empty;

impl Regressor for Empty {
    fn fit<R: Rng + ?Sized>(&mut self, _: &Dataset, _: &mut R) -> mbrl_core::Result<()> {
        Ok(())
    }
    fn input_dim(&self) -> usize {
        3
    }
    fn output_dim(&self) -> usize {
        2
    }
    fn predict_into(&self, _: &[f64], mean: &mut [f64]) -> mbrl_core::Result<()> {
        mean.fill(0.0);
        Ok(())
    }
}

impl ProbabilisticRegressor for Empty {
    fn predict_var_into(
        &self,
        _: &[f64],
        mean: &mut [f64],
        e: &mut [f64],
        a: &mut [f64],
    ) -> mbrl_core::Result<()> {
        mean.fill(0.0);
        e.fill(0.0);
        a.fill(0.0);
        Ok(())
    }
    fn n_members(&self) -> usize {
        0
    }
}

#[test]
fn bad_input_is_an_error_that_names_it() {
    let mut model = LearnedDynamics::new(blr(), 2, 1, LearnedConfig::default()).unwrap();
    let mut rng = rng_from_seed(0);
    // A dataset of 3-dimensional states for a 2-dimensional model.
    let wrong = Dataset::new(vec![0.0; 8], vec![0.0; 6], 4, 3).unwrap();
    let e = model.fit(&wrong, &mut rng).unwrap_err();
    assert!(e.to_string().contains("dataset state dimension"), "{e}");
    assert!(e.to_string().contains("expected 2, got 3"), "{e}");
    // Right states, wrong actions.
    let wrong = Dataset::new(vec![0.0; 8], vec![0.0; 4], 4, 2).unwrap();
    let e = model.fit(&wrong, &mut rng).unwrap_err();
    assert!(e.to_string().contains("dataset input dimension"), "{e}");
    let e = model
        .fit(&Dataset::with_dims(3, 2).unwrap(), &mut rng)
        .unwrap_err();
    assert!(e.to_string().contains("`dataset` is empty"), "{e}");
    assert!(!model.is_fitted());
    // NaN never reaches a dataset: the transitions are refused.
    let mut t = linear_transitions(3, 0.0, 0);
    t[1].next_state[0] = f64::NAN;
    let e = dynamics_dataset(&t, DynamicsTarget::Delta).unwrap_err();
    assert!(
        e.to_string().contains("non-finite value in `targets`"),
        "{e}"
    );
    // Ensembles of no members.
    let e = LearnedDynamics::new(Empty, 2, 1, LearnedConfig::default()).unwrap_err();
    assert!(e.to_string().contains("`n_members` = 0"), "{e}");
    let e = Ensemble::new(
        EnsembleConfig {
            members: 0,
            ..EnsembleConfig::default()
        },
        blr(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("`members` = 0"), "{e}");
    // Dimensions of 0, bounds of the wrong dimension, bad queries.
    assert!(LearnedDynamics::new(blr(), 0, 1, LearnedConfig::default()).is_err());
    let e = LearnedDynamics::new(blr(), 2, 1, LearnedConfig::default())
        .unwrap()
        .with_bounds(mbrl_core::control::Bounds::uniform(2, -1.0, 1.0).unwrap())
        .unwrap_err();
    assert!(e.to_string().contains("`bounds`"), "{e}");
    let fitted = fitted_linear(LearnedConfig::default(), 0.0);
    let e = fitted.predict(&[0.0], &[0.0]).unwrap_err();
    assert!(e.to_string().contains("`state`"), "{e}");
    let e = fitted.predict(&[0.0, f64::NAN], &[0.0]).unwrap_err();
    assert!(e.to_string().contains("`state`"), "{e}");
}
