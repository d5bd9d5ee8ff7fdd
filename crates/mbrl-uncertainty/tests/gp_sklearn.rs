//! A GP against scikit-learn's `GaussianProcessRegressor` on its documentation example:
//! X = [1, 3, 5, 6, 7, 8], y = x sin x.

use mbrl_core::data::Dataset;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::gp::{Constant, GpConfig, Kernel, Rbf, log_marginal_likelihood};

fn data() -> Dataset {
    let x = vec![1.0, 3.0, 5.0, 6.0, 7.0, 8.0];
    let y = x.iter().map(|v: &f64| v * v.sin()).collect();
    Dataset::new(x, y, 1, 1).unwrap()
}

#[test]
fn fixed_kernel_matches_scikit_learn() {
    // GaussianProcessRegressor(kernel=1.0 * RBF(1.0), alpha=1e-10, optimizer=None)
    let config = GpConfig {
        optimize: false,
        fixed_noise: 1e-10,
        ..GpConfig::new(Constant::new(1.0) * Rbf::new(1.0))
    };
    let mut gp = config.build().unwrap();
    gp.fit(&data(), &mut rng_from_seed(0)).unwrap();
    let xs = [0.0, 2.0, 4.0, 5.5, 10.0];
    let mean_ref = [
        0.4396443948,
        0.985493274,
        -2.4424611467,
        -3.9337403929,
        1.0225909468,
    ];
    let std_ref = [
        0.7917270147,
        0.5878583842,
        0.5128371777,
        0.1187656908,
        0.984623771,
    ];
    let mut mean = [0.0; 5];
    let mut epi = [0.0; 5];
    let mut ale = [0.0; 5];
    gp.predict_var_into(&xs, &mut mean, &mut epi, &mut ale)
        .unwrap();
    for i in 0..5 {
        assert!(
            (mean[i] - mean_ref[i]).abs() < 1e-8,
            "mean {i}: {}",
            mean[i]
        );
        // scikit-learn's std is that of the latent function (its `alpha` is not added).
        let std = epi[i].sqrt();
        assert!((std - std_ref[i]).abs() < 1e-8, "std {i}: {std}");
        assert_eq!(ale[i], 1e-10);
    }
    let lml = gp.log_marginal_likelihood().unwrap();
    assert!((lml - -48.88020995744).abs() < 1e-6, "{lml}");
    let d = data();
    let mut g = [0.0; 2];
    let lml2 = log_marginal_likelihood(
        &(Constant::new(1.0) * Rbf::new(1.0)),
        d.inputs(),
        1,
        d.targets(),
        1e-10,
        Some(&mut g),
    )
    .unwrap();
    assert!((lml2 - -48.88020995744).abs() < 1e-6, "{lml2}");
    // With respect to (log signal variance, log length scale).
    assert!((g[0] - 41.25054593).abs() < 1e-6, "{g:?}");
    assert!((g[1] - -2.13682049).abs() < 1e-6, "{g:?}");
}

#[test]
fn fitted_hyperparameters_match_scikit_learn() {
    // GaussianProcessRegressor(kernel=1.0 * RBF(1.0), alpha=1e-10, n_restarts_optimizer=9):
    // default bounds (1e-5, 1e5), no target normalisation.
    let config = GpConfig {
        restarts: 9,
        ..GpConfig::new(Constant::new(1.0) * Rbf::new(1.0))
    };
    let mut gp = config.build().unwrap();
    gp.fit(&data(), &mut rng_from_seed(0)).unwrap();
    let h = gp.hyperparameters(0).unwrap();
    let lml = gp.log_marginal_likelihood().unwrap();
    println!("{h:?} {lml} {:?}", gp.reports().unwrap());
    assert!((h[0].value - 22.1926).abs() < 1e-3, "{h:?}");
    assert!((h[1].value - 1.67588).abs() < 1e-3, "{h:?}");
    assert!((lml - -14.5232721).abs() < 1e-3, "{lml}");
    let k = gp.kernel(0).unwrap();
    assert_eq!(k.n_params(), 2);
}
