//! Probabilistic networks as models: the same seed gives the same weights, a serde round
//! trip gives identical predictions, early stopping keeps the best epoch, warm starts
//! continue, an ensemble of networks (PETS's probabilistic ensemble) knows where it has
//! no data, and bad input is an error that names the parameter.

use mbrl_core::Error;
use mbrl_core::data::Dataset;
use mbrl_core::descent::LearningRate;
use mbrl_core::model::{ProbabilisticRegressor, Regressor};
use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::ensemble::{Ensemble, EnsembleConfig};
use mbrl_uncertainty::nn::{Activation, Layer, Pnn, PnnConfig};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

/// `n` rows of a 2-input, 2-output map with noise 0.05.
fn data(n: usize, seed: u64) -> Dataset {
    let mut rng = rng_from_seed(seed);
    let mut x = Vec::with_capacity(2 * n);
    let mut y = Vec::with_capacity(2 * n);
    for _ in 0..n {
        let (a, b): (f64, f64) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let e1: f64 = StandardNormal.sample(&mut rng);
        let e2: f64 = StandardNormal.sample(&mut rng);
        x.extend_from_slice(&[a, b]);
        y.extend_from_slice(&[a.sin() * b + 0.05 * e1, 3.0 + 0.5 * a - b * b + 0.05 * e2]);
    }
    Dataset::new(x, y, 2, 2).unwrap()
}

fn small() -> PnnConfig {
    PnnConfig {
        batch_size: 32,
        max_epochs: 40,
        patience: 5,
        learning_rate: LearningRate::Constant(3e-3),
        ..PnnConfig::with_hidden(vec![Layer::silu(24), Layer::tanh(16)])
    }
}

fn grid() -> Vec<f64> {
    (0..50)
        .flat_map(|i| {
            let t = i as f64 / 49.0;
            [-2.0 + 4.0 * t, 1.5 - 3.0 * t]
        })
        .collect()
}

fn predictions(net: &Pnn, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = x.len(); // two inputs and two outputs per row: as many numbers out as in
    let (mut m, mut e, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    net.predict_var_into(x, &mut m, &mut e, &mut a).unwrap();
    (m, a)
}

#[test]
fn same_seed_same_weights_and_predictions() {
    let d = data(300, 1);
    let fit = |seed| {
        let mut net = small().build().unwrap();
        net.fit(&d, &mut rng_from_seed(seed)).unwrap();
        net
    };
    let (a, b, c) = (fit(5), fit(5), fit(6));
    assert_eq!(a.parameters(), b.parameters());
    assert_eq!(a, b);
    assert_eq!(predictions(&a, &grid()), predictions(&b, &grid()));
    assert_ne!(a.parameters(), c.parameters());
    // Cloning keeps the weights; the clone predicts the same.
    let a2 = a.clone();
    assert_eq!(predictions(&a, &grid()), predictions(&a2, &grid()));
}

#[test]
fn threads_predicting_at_once_get_the_same_numbers() {
    let d = data(300, 3);
    let mut net = small().build().unwrap();
    net.fit(&d, &mut rng_from_seed(4)).unwrap();
    let x: Vec<f64> = grid().repeat(20); // 1000 rows, four prediction blocks
    let alone = predictions(&net, &x);
    let together: Vec<(Vec<f64>, Vec<f64>)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4).map(|_| s.spawn(|| predictions(&net, &x))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for p in together {
        assert_eq!(p, alone);
    }
}

#[cfg(feature = "serde")]
#[test]
fn serde_round_trip_predicts_identically() {
    let d = data(300, 2);
    let mut net = small().build().unwrap();
    net.fit(&d, &mut rng_from_seed(3)).unwrap();
    let before = predictions(&net, &grid());
    let json = serde_json::to_string(&net).unwrap();
    let back: Pnn = serde_json::from_str(&json).unwrap();
    assert_eq!(back, net);
    assert_eq!(predictions(&back, &grid()), before);
    assert_eq!(back.report(), net.report());
    // The configuration alone round-trips too.
    let cfg_json = serde_json::to_string(net.config()).unwrap();
    let cfg: PnnConfig = serde_json::from_str(&cfg_json).unwrap();
    assert_eq!(&cfg, net.config());
}

#[test]
fn early_stopping_keeps_the_best_epoch() {
    // A wide network on little data overfits: validation NLL turns up and patience ends it.
    let d = data(120, 4);
    let config = PnnConfig {
        batch_size: 16,
        max_epochs: 2000,
        patience: 15,
        validation_fraction: 0.3,
        learning_rate: LearningRate::Constant(1e-2),
        ..PnnConfig::with_hidden(vec![Layer::relu(128), Layer::relu(128)])
    };
    let mut net = config.build().unwrap();
    net.fit(&d, &mut rng_from_seed(1)).unwrap();
    let r = net.report().unwrap();
    assert_eq!((r.n_train, r.n_validation), (84, 36));
    assert!(r.stopped_early, "ran {} epochs", r.epochs);
    assert_eq!(r.epochs, r.best_epoch + 1 + 15);
    assert_eq!(r.validation_nll.len(), r.epochs);
    let best = r
        .validation_nll
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert_eq!(r.best_validation_nll(), Some(best));
    assert_eq!(r.updates, (r.epochs * 84usize.div_ceil(16)) as u64);

    // Without held-out rows the full budget runs and the last weights stay.
    let mut net = PnnConfig {
        validation_fraction: 0.0,
        max_epochs: 7,
        ..small()
    }
    .build()
    .unwrap();
    net.fit(&d, &mut rng_from_seed(1)).unwrap();
    let r = net.report().unwrap();
    assert_eq!((r.epochs, r.best_epoch, r.n_validation), (7, 6, 0));
    assert!(!r.stopped_early && r.validation_nll.is_empty());
}

#[test]
fn warm_start_continues_from_the_fitted_weights() {
    let d = data(400, 5);
    // Fit, then fit again on the same data: report the first fit's best validation NLL
    // and the second fit's after its first epoch.
    let train = |warm: bool| {
        let mut net = PnnConfig {
            warm_start: warm,
            ..small()
        }
        .build()
        .unwrap();
        let mut rng = rng_from_seed(9);
        net.fit(&d, &mut rng).unwrap();
        let first = net.report().unwrap().best_validation_nll().unwrap();
        net.fit(&d, &mut rng).unwrap();
        (first, net.report().unwrap().clone())
    };
    let (first_warm, warm) = train(true);
    let (_, cold) = train(false);
    // Warm: the refit starts where the first fit ended, so its first epoch is already
    // about as good; cold: the refit starts from new random weights.
    assert!(
        (warm.validation_nll[0] - first_warm).abs() < 0.3,
        "{} vs {first_warm}",
        warm.validation_nll[0]
    );
    assert!(cold.validation_nll[0] > warm.validation_nll[0] + 0.5);
}

#[test]
fn an_ensemble_of_networks_knows_where_it_has_no_data() {
    // PETS's probabilistic ensemble: 5 bootstrapped networks.
    let mut rng = rng_from_seed(21);
    let n = 400;
    let x: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|v| {
            let e: f64 = StandardNormal.sample(&mut rng);
            v.sin() + 0.1 * e
        })
        .collect();
    let d = Dataset::new(x, y, 1, 1).unwrap();
    let member = PnnConfig {
        batch_size: 32,
        max_epochs: 60,
        learning_rate: LearningRate::Constant(3e-3),
        ..PnnConfig::with_hidden(vec![Layer::silu(32); 2])
    }
    .build()
    .unwrap();
    let mut ens = Ensemble::new(EnsembleConfig::default(), member).unwrap();
    ens.fit(&d, &mut rng).unwrap();
    assert_eq!(ens.n_members(), 5);
    let inside = ens.predict_distribution(&[0.3]).unwrap();
    let outside = ens.predict_distribution(&[5.0]).unwrap();
    eprintln!("inside {inside:?}\noutside {outside:?}");
    assert!((inside.mean[0] - 0.3f64.sin()).abs() < 0.05);
    assert!(outside.epistemic[0].sqrt() > 5.0 * inside.epistemic[0].sqrt());
    // Inside the data the noise is the noise: std 0.1 within 25%.
    assert!((inside.aleatoric[0].sqrt() / 0.1 - 1.0).abs() < 0.25);
    // Each member is a network of its own: their means differ away from the data.
    let (mut m0, mut v0, mut m1, mut v1) = ([0.0], [0.0], [0.0], [0.0]);
    ens.predict_member_into(0, &[5.0], &mut m0, &mut v0)
        .unwrap();
    ens.predict_member_into(1, &[5.0], &mut m1, &mut v1)
        .unwrap();
    assert_ne!(m0, m1);
}

fn message(e: Error) -> String {
    e.to_string()
}

#[test]
fn bad_configurations_are_errors_naming_the_parameter() {
    let bad = |c: PnnConfig| message(c.build().unwrap_err());
    let e = bad(PnnConfig::with_hidden(vec![
        Layer::silu(200),
        Layer::silu(0),
    ]));
    assert!(
        e.contains("`hidden.units` = 0") && e.contains("layer 1"),
        "{e}"
    );
    let e = bad(PnnConfig::with_hidden(vec![
        Layer::relu(8).with_weight_decay(-1e-4),
    ]));
    assert!(e.contains("`hidden.weight_decay` = -0.0001"), "{e}");
    let e = bad(PnnConfig {
        output_weight_decay: f64::NAN,
        ..PnnConfig::default()
    });
    assert!(e.contains("`output_weight_decay` = NaN"), "{e}");
    let e = bad(PnnConfig {
        batch_size: 0,
        ..PnnConfig::default()
    });
    assert!(e.contains("`batch_size` = 0"), "{e}");
    let e = bad(PnnConfig {
        learning_rate: LearningRate::Constant(-1e-3),
        ..PnnConfig::default()
    });
    assert!(e.contains("`learning_rate` = -0.001"), "{e}");
    let e = bad(PnnConfig {
        validation_fraction: 1.0,
        ..PnnConfig::default()
    });
    assert!(e.contains("`validation_fraction` = 1"), "{e}");
    let e = bad(PnnConfig {
        min_logvar: 1.0,
        ..PnnConfig::default()
    });
    assert!(e.contains("`min_logvar` = 1"), "{e}");
    for (patience, epochs) in [(0, 10), (5, 0)] {
        let e = bad(PnnConfig {
            patience,
            max_epochs: epochs,
            ..PnnConfig::default()
        });
        assert!(
            e.contains("`patience` = 0") || e.contains("`max_epochs` = 0"),
            "{e}"
        );
    }
    let e = bad(PnnConfig {
        bound_penalty: -0.01,
        ..PnnConfig::default()
    });
    assert!(e.contains("`bound_penalty`"), "{e}");
    // Every activation builds.
    for a in [Activation::Relu, Activation::Tanh, Activation::Silu] {
        assert!(
            PnnConfig::with_hidden(vec![Layer::new(4, a)])
                .build()
                .is_ok()
        );
    }
}

#[test]
fn bad_data_and_inputs_are_errors() {
    let mut net = small().build().unwrap();
    let mut rng = rng_from_seed(0);
    // Not fitted.
    assert_eq!(net.predict(&[0.0, 0.0]).unwrap_err(), Error::NotFitted);
    // Empty data.
    let empty = Dataset::with_dims(2, 2).unwrap();
    assert_eq!(
        net.fit(&empty, &mut rng).unwrap_err(),
        Error::Empty { name: "data" }
    );
    // NaN in training data cannot even become a dataset...
    assert!(matches!(
        Dataset::new(vec![0.0, f64::NAN], vec![0.0, 0.0], 2, 2),
        Err(Error::NonFinite { name: "inputs", .. })
    ));
    net.fit(&data(100, 7), &mut rng).unwrap();
    // ...and NaN in prediction inputs is an error, not a NaN prediction.
    let mut out = [0.0; 2];
    let e = net.predict_into(&[0.1, f64::NAN], &mut out).unwrap_err();
    assert!(
        matches!(
            e,
            Error::NonFinite {
                name: "inputs",
                index: 1,
                ..
            }
        ),
        "{e}"
    );
    // Mismatched dimensions.
    let e = net.predict_into(&[0.1, 0.2, 0.3], &mut out).unwrap_err();
    assert!(message(e).contains("`inputs`"));
    let e = net.predict_into(&[0.1, 0.2], &mut [0.0; 3]).unwrap_err();
    assert_eq!(e, Error::dimension("mean", 2, 3));
    let (mut m, mut ep, mut al) = ([0.0; 2], [0.0; 1], [0.0; 2]);
    let e = net
        .predict_var_into(&[0.1, 0.2], &mut m, &mut ep, &mut al)
        .unwrap_err();
    assert_eq!(e, Error::dimension("epistemic", 2, 1));
    let e = net
        .predict_member_into(1, &[0.1, 0.2], &mut m, &mut al)
        .unwrap_err();
    assert!(message(e).contains("`member` = 1"));
    let other = Dataset::new(vec![0.0; 3], vec![0.0; 2], 3, 2).unwrap();
    let mut grad = vec![0.0; net.n_parameters()];
    let e = net.loss_gradient(&other, &mut grad).unwrap_err();
    assert_eq!(e, Error::dimension("input_dim", 2, 3));
    let e = net.set_parameters(&[0.0; 3]).unwrap_err();
    assert!(message(e).contains("`parameters`"));
    let mut theta = net.parameters().unwrap().to_vec();
    theta[0] = f64::INFINITY;
    assert!(net.set_parameters(&theta).is_err());
    assert!(net.initialize(0, 1, &mut rng).is_err());
    // A fitted network refits on data of other dimensions (a new shape).
    let one_d = Dataset::new(vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 4.0], 1, 1).unwrap();
    net.fit(&one_d, &mut rng).unwrap();
    assert_eq!((net.input_dim(), net.output_dim()), (1, 1));
    assert_eq!(net.layer_sizes(), &[1, 24, 16, 2]);
}

#[test]
fn a_diverging_learning_rate_is_a_numerical_error() {
    let mut net = PnnConfig {
        learning_rate: LearningRate::Constant(1e12),
        normalize_targets: false,
        ..small()
    }
    .build()
    .unwrap();
    let d = data(200, 8);
    match net.fit(&d, &mut rng_from_seed(0)) {
        Err(Error::Numerical(msg)) => assert!(msg.contains("learning_rate"), "{msg}"),
        other => panic!("expected a numerical error, got {other:?}"),
    }
}
