//! Uncertainty sampling and confidence bounds.

use mbrl_core::data::Dataset;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::explore::{
    Uncertainty, confidence_bound_into, most_uncertain, optimistic, pessimistic,
};
use mbrl_uncertainty::gp::{GpConfig, Outputs, Rbf, White};

#[test]
fn the_query_is_where_the_chosen_variance_is_largest() {
    // Two outputs, independent GPs: output 1 is ten times noisier.
    let x: Vec<f64> = (0..21).map(|i| -1.0 + 0.1 * i as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .flat_map(|(i, v)| {
            let e = if i % 2 == 0 { 1.0 } else { -1.0 };
            [v.sin() + 0.01 * e, v.cos() + 0.1 * e]
        })
        .collect();
    let data = Dataset::new(x, y, 1, 2).unwrap();
    let config = GpConfig {
        optimize: false,
        outputs: Outputs::Independent,
        ..GpConfig::new(Rbf::new(0.5) + White::new(1e-3))
    };
    let mut gp = config.build().unwrap();
    gp.fit(&data, &mut rng_from_seed(0)).unwrap();
    let candidates = [0.0, 0.95, 2.5, -1.2];
    let (i, v) = most_uncertain(&gp, &candidates, Uncertainty::Epistemic).unwrap();
    assert_eq!(i, 2);
    let p = gp.predict_distribution(&[2.5]).unwrap();
    assert!((v - (p.epistemic[0] + p.epistemic[1])).abs() < 1e-15);
    // Aleatoric variance is the same white noise everywhere: ties go to the first.
    assert_eq!(
        most_uncertain(&gp, &candidates, Uncertainty::Aleatoric)
            .unwrap()
            .0,
        0
    );
    assert_eq!(
        most_uncertain(&gp, &candidates, Uncertainty::Total)
            .unwrap()
            .0,
        2
    );
    assert!(most_uncertain(&gp, &[], Uncertainty::Total).is_err());

    let (hi, lo) = (
        optimistic(&gp, &[2.5], 1.5).unwrap(),
        pessimistic(&gp, &[2.5], 1.5).unwrap(),
    );
    for k in 0..2 {
        assert!((hi[k] - (p.mean[k] + 1.5 * p.std(k))).abs() < 1e-12);
        assert!((lo[k] - (p.mean[k] - 1.5 * p.std(k))).abs() < 1e-12);
    }
    let mut out = [0.0; 4];
    confidence_bound_into(&gp, &[2.5, 0.0], -1.5, &mut out).unwrap();
    assert_eq!(out[..2], lo[..]);
    assert!(optimistic(&gp, &[2.5], -1.0).is_err());
    assert!(confidence_bound_into(&gp, &[2.5], f64::NAN, &mut out[..2]).is_err());
    assert!(gp.predict(&[2.5]).unwrap()[0].is_finite());
}
