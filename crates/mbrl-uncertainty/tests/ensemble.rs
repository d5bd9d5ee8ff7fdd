//! Bootstrapped ensembles: epistemic uncertainty grows away from the data while the
//! aleatoric part stays at the noise level; training is reproducible and parallel
//! training gives the sequential result.

use mbrl_core::data::Dataset;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::{rng_from_seed, task_seeds};
use mbrl_uncertainty::blr::{BayesianLinearRegression, BlrConfig};
use mbrl_uncertainty::ensemble::{Ensemble, EnsembleConfig, Resample};
use mbrl_uncertainty::features::Polynomial;
use rand::RngExt;
use rand_distr::{Distribution, Normal};

const NOISE_SD: f64 = 0.1;

fn data(seed: u64) -> Dataset {
    let mut rng = rng_from_seed(seed);
    let eps = Normal::new(0.0, NOISE_SD).unwrap();
    let x: Vec<f64> = (0..100).map(|_| rng.random_range(-3.0..3.0)).collect();
    let y = x.iter().map(|v| v.sin() + eps.sample(&mut rng)).collect();
    Dataset::new(x, y, 1, 1).unwrap()
}

fn member() -> BayesianLinearRegression<Polynomial> {
    BlrConfig::new(Polynomial::new(5)).build().unwrap()
}

#[test]
fn epistemic_grows_away_from_the_data_and_aleatoric_stays_at_the_noise() {
    let mut ens = Ensemble::new(EnsembleConfig::default(), member()).unwrap();
    ens.fit(&data(1), &mut rng_from_seed(2)).unwrap();
    let grid: Vec<f64> = (0..=120).map(|i| -6.0 + 0.1 * i as f64).collect();
    let n = grid.len();
    let (mut mean, mut epi, mut ale) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    ens.predict_var_into(&grid, &mut mean, &mut epi, &mut ale)
        .unwrap();
    let inside: Vec<usize> = (0..n).filter(|&i| grid[i].abs() <= 3.0).collect();
    let mean_inside = inside.iter().map(|&i| epi[i].sqrt()).sum::<f64>() / inside.len() as f64;
    for x in [-6.0, 6.0] {
        let i = grid.iter().position(|&g| (g - x).abs() < 1e-9).unwrap();
        let ratio = epi[i].sqrt() / mean_inside;
        assert!(
            ratio >= 5.0,
            "epistemic std at {x} is {ratio} times its mean inside"
        );
    }
    for i in 0..n {
        let sd = ale[i].sqrt();
        assert!(
            (sd - NOISE_SD).abs() < 0.25 * NOISE_SD,
            "aleatoric sd {sd} at {}",
            grid[i]
        );
    }
    // The members' disagreement alone shows it too.
    let parts = ens.predict_parts(&[0.0, 6.0, -6.0]).unwrap();
    let inside_parts = ens.predict_parts(&grid[30..=90]).unwrap();
    let mean_dis = inside_parts
        .disagreement
        .iter()
        .map(|v| v.sqrt())
        .sum::<f64>()
        / 61.0;
    assert!(parts.disagreement[1].sqrt() >= 5.0 * mean_dis);
    assert!(parts.disagreement[2].sqrt() >= 5.0 * mean_dis);
    // epistemic = disagreement + the members' own epistemic variance.
    assert!((epi[60] - (parts.disagreement[0] + parts.member_epistemic[0])).abs() < 1e-15);
}

#[test]
fn the_combined_variance_is_the_moment_matched_mixture() {
    let mut ens = Ensemble::new(EnsembleConfig::default(), member()).unwrap();
    ens.fit(&data(4), &mut rng_from_seed(5)).unwrap();
    let x = [4.5];
    let p = ens.predict_distribution(&x).unwrap();
    let (mut s1, mut s2) = (0.0, 0.0);
    for m in 0..ens.n_members() {
        let (mut mu, mut var) = ([0.0], [0.0]);
        ens.predict_member_into(m, &x, &mut mu, &mut var).unwrap();
        let own = ens.members()[m].predict_distribution(&x).unwrap();
        assert_eq!(mu[0], own.mean[0]);
        assert!((var[0] - own.variance(0)).abs() < 1e-12 * var[0]);
        s1 += mu[0];
        s2 += var[0] + mu[0] * mu[0];
    }
    let k = ens.n_members() as f64;
    let (mu, var) = (s1 / k, s2 / k - (s1 / k).powi(2));
    assert!((p.mean[0] - mu).abs() < 1e-12);
    assert!((p.variance(0) - var).abs() < 1e-9 * var);
    let (mut a, mut b) = ([0.0], [0.0]);
    assert!(ens.predict_member_into(5, &x, &mut a, &mut b).is_err());
}

#[test]
fn training_is_reproducible_and_equals_the_sequential_recipe() {
    // Whatever the `parallel` feature: member m is fitted on data.bootstrap(rng_m) with
    // rng_m = rng_from_seed(seed_m), the seeds drawn first from the caller's generator.
    let d = data(7);
    let mut ens = Ensemble::new(EnsembleConfig::default(), member()).unwrap();
    ens.fit(&d, &mut rng_from_seed(8)).unwrap();
    let seeds = task_seeds(&mut rng_from_seed(8), 5);
    for (m, &seed) in seeds.iter().enumerate() {
        let mut rng = rng_from_seed(seed);
        let sample = d.bootstrap(&mut rng).unwrap();
        let mut own = member();
        own.fit(&sample, &mut rng).unwrap();
        assert_eq!(&own, &ens.members()[m], "member {m}");
    }
    let mut again = Ensemble::new(EnsembleConfig::default(), member()).unwrap();
    again.fit(&d, &mut rng_from_seed(8)).unwrap();
    assert_eq!(again, ens);
    // Members trained on all the data are all the same deterministic BLR.
    let config = EnsembleConfig {
        members: 3,
        resample: Resample::Full,
    };
    let mut full = Ensemble::new(config, member()).unwrap();
    full.fit(&d, &mut rng_from_seed(8)).unwrap();
    assert_eq!(full.members()[0], full.members()[2]);
    let p = full.predict_distribution(&[1.0]).unwrap();
    let own = full.members()[0].predict_distribution(&[1.0]).unwrap();
    assert!((p.epistemic[0] - own.epistemic[0]).abs() < 1e-15);
}

#[test]
fn bad_configurations_and_unfitted_use_are_errors() {
    let config = EnsembleConfig {
        members: 0,
        ..EnsembleConfig::default()
    };
    assert!(Ensemble::new(config, member()).is_err());
    let ens = Ensemble::new(EnsembleConfig::default(), member()).unwrap();
    assert!(ens.predict(&[0.0]).is_err());
    let empty = Dataset::with_dims(1, 1).unwrap();
    let mut ens = ens;
    assert!(ens.fit(&empty, &mut rng_from_seed(0)).is_err());
    assert!(
        Ensemble::<BayesianLinearRegression<Polynomial>>::from_members(vec![], Resample::Full)
            .is_err()
    );
}
