//! Under the `parallel` feature, results do not depend on the number of threads.
#![cfg(feature = "parallel")]

use mbrl_core::data::Dataset;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::blr::BlrConfig;
use mbrl_uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl_uncertainty::features::RandomFourier;
use mbrl_uncertainty::gp::{Constant, GpConfig, Rbf, White};
use rand::RngExt;

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn data(n: usize) -> Dataset {
    let mut rng = rng_from_seed(3);
    let x: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-3.0..3.0)).collect();
    let y = (0..n)
        .map(|i| (3.0 * x[2 * i]).sin() + x[2 * i + 1] + 0.1 * rng.random_range(-1.0..1.0))
        .collect();
    Dataset::new(x, y, 2, 1).unwrap()
}

#[test]
fn gp_fit_and_prediction_are_the_same_with_one_or_two_threads() {
    // Large enough for faer to split its blocked kernels between threads.
    let d = data(700);
    let xt: Vec<f64> = (0..2 * 600)
        .map(|i| (i as f64 * 0.37).sin() * 3.0)
        .collect();
    let run = || {
        let mut gp =
            GpConfig::new(Constant::new(1.0) * Rbf::ard(vec![1.0, 1.0]) + White::new(0.01))
                .build()
                .unwrap();
        gp.fit(&d, &mut rng_from_seed(1)).unwrap();
        let (mut m, mut e, mut a) = (vec![0.0; 600], vec![0.0; 600], vec![0.0; 600]);
        gp.predict_var_into(&xt, &mut m, &mut e, &mut a).unwrap();
        (
            gp.hyperparameters(0).unwrap(),
            gp.log_marginal_likelihood().unwrap(),
            m,
            e,
        )
    };
    let one = in_pool(1, run);
    assert_eq!(one, in_pool(2, run));
    assert_eq!(one, in_pool(3, run));
}

#[test]
fn ensembles_are_the_same_with_one_or_two_threads() {
    let d = data(200);
    let run = || {
        let member = BlrConfig::new(RandomFourier::new(60, 1.0)).build().unwrap();
        let mut ens = Ensemble::new(EnsembleConfig::default(), member).unwrap();
        ens.fit(&d, &mut rng_from_seed(2)).unwrap();
        ens.predict_distribution(&[0.5, -0.5]).unwrap()
    };
    assert_eq!(in_pool(1, run), in_pool(2, run));
}
