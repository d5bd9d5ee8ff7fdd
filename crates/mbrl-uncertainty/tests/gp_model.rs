//! The GP as a model: several outputs, full covariance and posterior samples, incremental
//! updates, and the inputs that break naive implementations.

use mbrl_core::Error;
use mbrl_core::data::Dataset;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::gp::{
    Constant, GaussianProcess, GpConfig, Kernel, Outputs, Rbf, White, log_marginal_likelihood,
};
use rand::RngExt;

type K = mbrl_uncertainty::gp::Sum<mbrl_uncertainty::gp::Product<Constant, Rbf>, White>;

fn kernel() -> K {
    Constant::new(1.0) * Rbf::new(0.7) + White::new(1e-2)
}

fn two_outputs(n: usize, seed: u64) -> Dataset {
    let mut rng = rng_from_seed(seed);
    let x: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-2.0..2.0)).collect();
    let y = (0..n)
        .flat_map(|i| {
            let (a, b) = (x[2 * i], x[2 * i + 1]);
            [
                (2.0 * a).sin() + 0.05 * rng.random_range(-1.0..1.0),
                100.0 + 10.0 * (0.3 * b).cos() + 0.1 * rng.random_range(-1.0..1.0),
            ]
        })
        .collect();
    Dataset::new(x, y, 2, 2).unwrap()
}

fn fixed(outputs: Outputs) -> GaussianProcess<K> {
    GpConfig {
        optimize: false,
        outputs,
        ..GpConfig::new(kernel())
    }
    .build()
    .unwrap()
}

#[test]
fn shared_outputs_sum_the_log_likelihoods_of_one_factor() {
    let data = two_outputs(40, 1);
    let mut gp = fixed(Outputs::Shared);
    gp.fit(&data, &mut rng_from_seed(0)).unwrap();
    let mut sum = 0.0;
    for o in 0..2 {
        let y: Vec<f64> = (0..40).map(|i| data.target(i)[o]).collect();
        sum += log_marginal_likelihood(&kernel(), data.inputs(), 2, &y, 1e-10, None).unwrap();
    }
    let lml = gp.log_marginal_likelihood().unwrap();
    assert!((lml - sum).abs() < 1e-8 * sum.abs(), "{lml} vs {sum}");
    // One output alone predicts what the joint model predicts for it.
    let y0: Vec<f64> = (0..40).map(|i| data.target(i)[0]).collect();
    let d0 = Dataset::new(data.inputs().to_vec(), y0, 2, 1).unwrap();
    let mut gp0 = fixed(Outputs::Shared);
    gp0.fit(&d0, &mut rng_from_seed(0)).unwrap();
    let (a, b) = (
        gp.predict_distribution(&[0.3, -0.4]).unwrap(),
        gp0.predict_distribution(&[0.3, -0.4]).unwrap(),
    );
    assert!((a.mean[0] - b.mean[0]).abs() < 1e-12);
    assert!((a.epistemic[0] - b.epistemic[0]).abs() < 1e-12);
}

#[test]
fn independent_outputs_fit_their_own_hyperparameters() {
    let data = two_outputs(60, 2);
    let mut gp = GpConfig {
        outputs: Outputs::Independent,
        normalize_targets: true,
        ..GpConfig::new(Constant::new(1.0) * Rbf::ard(vec![1.0, 1.0]) + White::new(1e-2))
    }
    .build()
    .unwrap();
    gp.fit(&data, &mut rng_from_seed(0)).unwrap();
    let h0 = gp.hyperparameters(0).unwrap();
    let h1 = gp.hyperparameters(1).unwrap();
    // Output 0 varies along x1 only, output 1 slowly along x2 only: ARD finds it.
    assert!(
        h0[1].value < 2.0 && h0[2].value > 10.0 * h0[1].value,
        "{h0:?}"
    );
    assert!(h1[2].value < h1[1].value, "{h1:?}");
    let p = gp.predict_distribution(&[0.5, 0.5]).unwrap();
    assert!((p.mean[0] - 1f64.sin()).abs() < 0.05, "{:?}", p.mean);
    assert!(
        (p.mean[1] - (100.0 + 10.0 * 0.15f64.cos())).abs() < 0.2,
        "{:?}",
        p.mean
    );
    assert_eq!(gp.reports().unwrap().len(), 2);
    assert!(gp.kernel(2).is_err());
}

#[test]
fn covariance_and_samples_agree_with_the_marginals() {
    let data = two_outputs(30, 3);
    let mut gp = fixed(Outputs::Shared);
    gp.fit(&data, &mut rng_from_seed(0)).unwrap();
    let xs = [0.0, 0.0, 0.1, 0.0, 2.5, 2.5];
    let cov = gp.predict_covariance(&xs, 1).unwrap();
    let (mut mean, mut epi, mut ale) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    gp.predict_var_into(&xs, &mut mean, &mut epi, &mut ale)
        .unwrap();
    for i in 0..3 {
        assert!((cov[i * 3 + i] - epi[i * 2 + 1]).abs() < 1e-12);
    }
    // Nearby points are strongly correlated, far ones hardly.
    let corr = |i: usize, j: usize| cov[i * 3 + j] / (cov[i * 3 + i] * cov[j * 3 + j]).sqrt();
    assert!(corr(0, 1) > 0.9 && corr(0, 2).abs() < 0.2);
    let n = 20_000;
    let s = gp
        .sample_posterior(&xs, 1, n, &mut rng_from_seed(4))
        .unwrap();
    for i in 0..3 {
        let m = (0..n).map(|k| s[k * 3 + i]).sum::<f64>() / n as f64;
        let v = (0..n).map(|k| (s[k * 3 + i] - m).powi(2)).sum::<f64>() / n as f64;
        // Four standard errors of the mean and of the variance.
        let se = (cov[i * 3 + i] / n as f64).sqrt();
        assert!((m - mean[i * 2 + 1]).abs() < 4.0 * se, "sample mean {m}");
        assert!(
            (v / cov[i * 3 + i] - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt(),
            "sample var {v}"
        );
    }
    let c01 = (0..n)
        .map(|k| (s[k * 3] - mean[1]) * (s[k * 3 + 1] - mean[3]))
        .sum::<f64>()
        / n as f64;
    assert!(
        (c01 - cov[1]).abs() < 0.05 * cov[1].abs().max(cov[0]),
        "{c01} vs {}",
        cov[1]
    );
}

#[test]
fn adding_points_equals_refitting_with_the_same_hyperparameters() {
    let data = two_outputs(50, 5);
    let first = data.select(&(0..35).collect::<Vec<_>>()).unwrap();
    let rest = data.select(&(35..50).collect::<Vec<_>>()).unwrap();
    let mut inc = fixed(Outputs::Shared);
    inc.fit(&first, &mut rng_from_seed(0)).unwrap();
    inc.add_points(&rest).unwrap();
    assert_eq!(inc.n_train(), 50);
    let mut full = fixed(Outputs::Shared);
    full.fit(&data, &mut rng_from_seed(0)).unwrap();
    let xs = [0.2, -1.0, 1.5, 1.5, -3.0, 0.0];
    let (a, b) = (
        inc.predict_distribution(&xs[..2]).unwrap(),
        full.predict_distribution(&xs[..2]).unwrap(),
    );
    for o in 0..2 {
        assert!((a.mean[o] - b.mean[o]).abs() < 1e-9 * b.mean[o].abs().max(1.0));
        assert!((a.epistemic[o] - b.epistemic[o]).abs() < 1e-10);
    }
    let (la, lb) = (
        inc.log_marginal_likelihood().unwrap(),
        full.log_marginal_likelihood().unwrap(),
    );
    assert!((la - lb).abs() < 1e-8 * lb.abs(), "{la} vs {lb}");
    let bad = Dataset::new(vec![0.0], vec![0.0, 0.0], 1, 2).unwrap();
    assert!(inc.add_points(&bad).is_err());
}

#[test]
fn duplicates_constant_targets_and_huge_inputs_give_finite_outputs_or_an_error() {
    // Duplicate inputs without noise: the jitter rescues the factorisation.
    let x = vec![1.0, 1.0, 2.0, 2.0, 3.0];
    let y = vec![0.5, 0.5, 1.0, 1.0, 0.0];
    let dup = Dataset::new(x.clone(), y, 1, 1).unwrap();
    let mut gp = GpConfig {
        fixed_noise: 0.0,
        ..GpConfig::new(Constant::new(1.0) * Rbf::new(1.0))
    }
    .build()
    .unwrap();
    gp.fit(&dup, &mut rng_from_seed(0)).unwrap();
    let p = gp.predict_distribution(&[1.5]).unwrap();
    assert!(p.mean[0].is_finite() && p.variance(0).is_finite());
    assert!(gp.reports().unwrap()[0].jitter > 0.0);
    // ... and without any jitter allowed it is a clear error.
    let mut strict = GpConfig {
        fixed_noise: 0.0,
        max_jitter: 0.0,
        optimize: false,
        ..GpConfig::new(Constant::new(1.0) * Rbf::new(1.0))
    }
    .build()
    .unwrap();
    let err = strict.fit(&dup, &mut rng_from_seed(0)).unwrap_err();
    assert!(
        matches!(err, Error::Numerical(_)) && err.to_string().contains("jitter"),
        "{err}"
    );

    // Constant targets, with and without normalisation.
    let flat = Dataset::new(vec![0.0, 1.0, 2.0, 3.0], vec![3.0; 4], 1, 1).unwrap();
    for normalize_targets in [false, true] {
        let mut gp = GpConfig {
            normalize_targets,
            ..GpConfig::new(kernel())
        }
        .build()
        .unwrap();
        gp.fit(&flat, &mut rng_from_seed(0)).unwrap();
        let p = gp.predict_distribution(&[1.5]).unwrap();
        assert!((p.mean[0] - 3.0).abs() < 1e-3, "{p:?}");
        assert!(p.variance(0).is_finite());
    }

    // Inputs scaled by 1e6, with the default bounds and with input normalisation.
    let big: Vec<f64> = (0..20).map(|i| i as f64 * 0.3e6).collect();
    let yb: Vec<f64> = big.iter().map(|v| (v / 1e6).sin()).collect();
    let data = Dataset::new(big, yb, 1, 1).unwrap();
    for normalize_inputs in [false, true] {
        let mut gp = GpConfig {
            normalize_inputs,
            ..GpConfig::new(kernel())
        }
        .build()
        .unwrap();
        match gp.fit(&data, &mut rng_from_seed(0)) {
            Ok(()) => {
                let p = gp.predict_distribution(&[1.5e6]).unwrap();
                assert!(p.mean[0].is_finite() && p.variance(0).is_finite(), "{p:?}");
                if normalize_inputs {
                    assert!((p.mean[0] - 1.5f64.sin()).abs() < 0.05, "{p:?}");
                }
            }
            Err(e) => assert!(matches!(e, Error::Numerical(_)), "{e}"),
        }
    }
}

#[test]
fn bad_data_and_unfitted_use_are_errors() {
    let mut gp = fixed(Outputs::Shared);
    assert!(matches!(gp.predict(&[0.0, 0.0]), Err(Error::NotFitted)));
    let empty = Dataset::with_dims(2, 1).unwrap();
    assert!(matches!(
        gp.fit(&empty, &mut rng_from_seed(0)),
        Err(Error::Empty { .. })
    ));
    // NaN and infinite data cannot enter a Dataset, nor the slice API.
    assert!(Dataset::new(vec![f64::NAN, 0.0], vec![1.0], 2, 1).is_err());
    assert!(Dataset::new(vec![0.0, 0.0], vec![f64::INFINITY], 2, 1).is_err());
    let k = kernel();
    assert!(log_marginal_likelihood(&k, &[0.0, f64::NAN], 1, &[1.0, 2.0], 0.1, None).is_err());
    assert!(log_marginal_likelihood(&k, &[0.0, 1.0], 1, &[1.0, f64::INFINITY], 0.1, None).is_err());
    // Mismatched lengths.
    assert!(matches!(
        log_marginal_likelihood(&k, &[0.0, 1.0, 2.0], 1, &[1.0, 2.0], 0.1, None),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(log_marginal_likelihood(&k, &[], 1, &[], 0.1, None).is_err());
    let mut g = [0.0; 2];
    assert!(log_marginal_likelihood(&k, &[0.0], 1, &[1.0], 0.1, Some(&mut g)).is_err());
    let data = two_outputs(10, 9);
    gp.fit(&data, &mut rng_from_seed(0)).unwrap();
    let mut mean = [0.0; 3];
    assert!(gp.predict_into(&[0.0, 0.0], &mut mean).is_err());
    assert!(gp.predict_into(&[0.0, 0.0, 0.0], &mut [0.0; 2]).is_err());
    assert!(gp.predict(&[f64::NAN, 0.0]).is_err());
    // A 3-D ARD kernel on 2-D data.
    let mut ard = GpConfig::new(Rbf::ard(vec![1.0; 3])).build().unwrap();
    assert!(ard.fit(&data, &mut rng_from_seed(0)).is_err());
    // Bad settings are refused when the model is built.
    let c = GpConfig {
        fixed_noise: -1.0,
        ..GpConfig::new(kernel())
    };
    assert!(c.build().unwrap_err().to_string().contains("fixed_noise"));
    assert!(GpConfig::new(Rbf::new(0.0)).build().is_err());
    assert_eq!(kernel().n_params(), 3);
}
