//! Bayesian linear regression: equal to the GP with the matching linear kernel, and its
//! evidence maximisation finds the noise level and a maximum of the evidence.

use mbrl_core::data::Dataset;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::blr::BlrConfig;
use mbrl_uncertainty::features::{IdentityBias, Polynomial};
use mbrl_uncertainty::gp::{Constant, DotProduct, GpConfig, White};
use rand::RngExt;
use rand_distr::{Distribution, Normal};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn blr_equals_the_gp_with_the_matching_linear_kernel() {
    let mut rng = rng_from_seed(5);
    let (n, d) = (30, 3);
    let x: Vec<f64> = (0..n * d).map(|_| rng.random_range(-2.0..2.0)).collect();
    let y: Vec<f64> = (0..n)
        .map(|i| x[i * d] - 0.5 * x[i * d + 2] + rng.random_range(-0.3..0.3))
        .collect();
    let data = Dataset::new(x, y, d, 1).unwrap();
    let (alpha, beta) = (2.0, 25.0);
    let mut blr = BlrConfig {
        alpha,
        beta,
        optimize: false,
        ..BlrConfig::new(IdentityBias::new())
    }
    .build()
    .unwrap();
    blr.fit(&data, &mut rng).unwrap();
    // phi(x)'phi(x') / alpha = (1 + x.x') / alpha, noise 1 / beta.
    let kernel = Constant::new(1.0 / alpha).fixed() * DotProduct::new(1.0).fixed()
        + White::new(1.0 / beta).fixed();
    let mut gp = GpConfig {
        fixed_noise: 0.0,
        optimize: false,
        ..GpConfig::new(kernel)
    }
    .build()
    .unwrap();
    gp.fit(&data, &mut rng).unwrap();

    let xt: Vec<f64> = (0..20 * d).map(|_| rng.random_range(-4.0..4.0)).collect();
    let mut b = [vec![0.0; 20], vec![0.0; 20], vec![0.0; 20]];
    let mut g = [vec![0.0; 20], vec![0.0; 20], vec![0.0; 20]];
    let [bm, be, ba] = &mut b;
    blr.predict_var_into(&xt, bm, be, ba).unwrap();
    let [gm, ge, ga] = &mut g;
    gp.predict_var_into(&xt, gm, ge, ga).unwrap();
    for i in 0..20 {
        assert!(
            close(b[0][i], g[0][i], 1e-9),
            "mean {i}: {} vs {}",
            b[0][i],
            g[0][i]
        );
        assert!(
            close(b[1][i], g[1][i], 1e-9),
            "epistemic {i}: {} vs {}",
            b[1][i],
            g[1][i]
        );
        assert!(close(b[2][i], g[2][i], 1e-12), "aleatoric {i}");
    }
    let (ev, lml) = (
        blr.log_evidence(0).unwrap(),
        gp.log_marginal_likelihood().unwrap(),
    );
    assert!(
        close(ev, lml, 1e-10),
        "log evidence {ev} vs GP log marginal likelihood {lml}"
    );
}

#[test]
fn evidence_maximisation_finds_the_noise_and_a_maximum() {
    let mut rng = rng_from_seed(9);
    let n = 500;
    let noise = Normal::new(0.0, 0.2).unwrap();
    let x: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let y0: Vec<f64> = (0..n)
        .map(|i| 0.5 + 2.0 * x[2 * i] - x[2 * i + 1] + noise.sample(&mut rng))
        .collect();
    // A second output with 5 times the noise.
    let y: Vec<f64> = (0..n)
        .flat_map(|i| [y0[i], -x[2 * i] + 5.0 * noise.sample(&mut rng)])
        .collect();
    let data = Dataset::new(x, y, 2, 2).unwrap();
    let mut blr = BlrConfig::new(Polynomial::new(2)).build().unwrap();
    blr.fit(&data, &mut rng).unwrap();
    let (alpha, beta) = (blr.alpha(0).unwrap(), blr.beta(0).unwrap());
    let sd = beta.powf(-0.5);
    assert!((sd - 0.2).abs() < 0.02, "noise sd {sd}");
    let sd1 = blr.beta(1).unwrap().powf(-0.5);
    assert!((sd1 - 1.0).abs() < 0.1, "noise sd of output 1: {sd1}");
    assert!(blr.iterations(0).unwrap() < 500);
    let best = blr.log_evidence(0).unwrap();
    // Any move of alpha or beta lowers the evidence.
    for (fa, fb) in [(1.2, 1.0), (1.0 / 1.2, 1.0), (1.0, 1.2), (1.0, 1.0 / 1.2)] {
        let mut other = BlrConfig {
            alpha: alpha * fa,
            beta: beta * fb,
            optimize: false,
            ..BlrConfig::new(Polynomial::new(2))
        }
        .build()
        .unwrap();
        other.fit(&data, &mut rng).unwrap();
        let ev = other.log_evidence(0).unwrap();
        assert!(
            ev < best,
            "evidence {ev} at ({fa}, {fb}) above the maximum {best}"
        );
    }
    // The fitted weights are the true ones: 0.5 + 2 x1 - x2 (+ 0 for the squares).
    let w = blr.weights(0).unwrap();
    for (wi, ti) in w.iter().zip([0.5, 2.0, -1.0, 0.0, 0.0, 0.0]) {
        assert!((wi - ti).abs() < 0.06, "weights {w:?}");
    }
}

#[test]
fn duplicates_constant_targets_huge_inputs_and_bad_data() {
    use mbrl_core::Error;
    use mbrl_uncertainty::features::{RandomFourier, RbfFeatures};
    let mut rng = rng_from_seed(1);
    // Duplicates and constant targets: the prior keeps A positive definite.
    let dup = Dataset::new(vec![1.0, 1.0, 1.0, 2.0], vec![3.0; 4], 1, 1).unwrap();
    let mut blr = BlrConfig::new(Polynomial::new(3)).build().unwrap();
    blr.fit(&dup, &mut rng).unwrap();
    for x in [1.0, 2.0] {
        let p = blr.predict_distribution(&[x]).unwrap();
        assert!(
            (p.mean[0] - 3.0).abs() < 1e-3 && p.variance(0).is_finite(),
            "{p:?}"
        );
    }
    // Between the two distinct inputs a cubic is not determined: finite, uncertain.
    let p = blr.predict_distribution(&[1.5]).unwrap();
    assert!(p.mean[0].is_finite() && p.epistemic[0] > 1e-3, "{p:?}");
    // Inputs of size 1e6: finite predictions, or a clear numerical error.
    let big: Vec<f64> = (0..30).map(|i| i as f64 * 1e6).collect();
    let y: Vec<f64> = (0..30).map(|i| (i as f64 * 0.2).sin()).collect();
    let data = Dataset::new(big, y, 1, 1).unwrap();
    for degree in [1, 5] {
        let mut blr = BlrConfig::new(Polynomial::new(degree)).build().unwrap();
        match blr.fit(&data, &mut rng) {
            Ok(()) => {
                let p = blr.predict_distribution(&[1.5e7]).unwrap();
                assert!(p.mean[0].is_finite() && p.variance(0).is_finite(), "{p:?}");
            }
            Err(e) => assert!(
                matches!(e, Error::Numerical(_) | Error::NonFinite { .. }),
                "{e}"
            ),
        }
    }
    let mut rff = BlrConfig::new(RandomFourier::new(50, 2e6)).build().unwrap();
    rff.fit(&data, &mut rng).unwrap();
    assert!(rff.predict(&[1.5e7]).unwrap()[0].is_finite());
    // Empty data, unfitted use, wrong lengths, bad settings.
    let mut blr = BlrConfig::new(IdentityBias::new()).build().unwrap();
    assert!(matches!(blr.predict(&[0.0]), Err(Error::NotFitted)));
    let empty = Dataset::with_dims(1, 1).unwrap();
    assert!(matches!(
        blr.fit(&empty, &mut rng),
        Err(Error::Empty { .. })
    ));
    blr.fit(&dup, &mut rng).unwrap();
    assert!(blr.predict(&[0.0, 1.0]).is_err());
    assert!(blr.predict_into(&[0.0], &mut [0.0; 2]).is_err());
    assert!(blr.predict(&[f64::NAN]).is_err());
    assert!(
        BlrConfig {
            alpha: 0.0,
            ..BlrConfig::new(IdentityBias::new())
        }
        .build()
        .is_err()
    );
    let mut wrong = BlrConfig::new(RbfFeatures::new(vec![0.0, 1.0], 2, 1.0))
        .build()
        .unwrap();
    assert!(wrong.fit(&dup, &mut rng).is_err());
}
