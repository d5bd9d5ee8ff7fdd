//! Bad input is an `Err` whose message names the parameter and its value.

use mbrl_core::policy::Policy;
use mbrl_dyna::{
    DeterministicModel, DynaQ, DynaQConfig, DynaQPlus, DynaQPlusConfig, PrioritizedSweeping,
    PrioritizedSweepingConfig, QTable, SampleModel,
};

fn message<T: std::fmt::Debug>(r: mbrl_core::Result<T>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn learning_parameters_out_of_range_are_named() {
    // alpha outside (0, 1], gamma outside [0, 1], epsilon outside [0, 1]; NaN too.
    let cases: [(f64, f64, f64, &str); 9] = [
        (0.0, 0.9, 0.1, "`alpha` = 0: must lie in (0, 1]"),
        (-0.1, 0.9, 0.1, "`alpha` = -0.1"),
        (1.5, 0.9, 0.1, "`alpha` = 1.5"),
        (f64::NAN, 0.9, 0.1, "`alpha` = NaN"),
        (0.1, -0.01, 0.1, "`gamma` = -0.01: must lie in [0, 1]"),
        (0.1, 1.01, 0.1, "`gamma` = 1.01"),
        (0.1, 0.9, -0.5, "`epsilon` = -0.5: must lie in [0, 1]"),
        (0.1, 0.9, 2.0, "`epsilon` = 2"),
        (0.1, 0.9, f64::NAN, "`epsilon` = NaN"),
    ];
    for (alpha, gamma, epsilon, needle) in cases {
        let dq = DynaQConfig {
            alpha,
            gamma,
            epsilon,
            planning_steps: 5,
        };
        let e = message(DynaQ::new(dq, 4, 2));
        assert!(e.contains(needle), "Dyna-Q: {e}");
        let plus = DynaQPlusConfig {
            alpha,
            gamma,
            epsilon,
            ..Default::default()
        };
        let e = message(DynaQPlus::new(plus, 4, 2));
        assert!(e.contains(needle), "Dyna-Q+: {e}");
        let ps = PrioritizedSweepingConfig {
            alpha,
            gamma,
            epsilon,
            ..Default::default()
        };
        let e = message(PrioritizedSweeping::new(ps, 4, 2));
        assert!(e.contains(needle), "prioritized sweeping: {e}");
    }
    // The edges are valid: alpha = 1, gamma and epsilon 0 and 1.
    for (alpha, gamma, epsilon) in [(1.0, 0.0, 0.0), (1.0, 1.0, 1.0), (1e-9, 0.5, 0.5)] {
        let dq = DynaQConfig {
            alpha,
            gamma,
            epsilon,
            planning_steps: 0,
        };
        assert!(DynaQ::new(dq, 4, 2).is_ok());
    }
}

#[test]
fn kappa_and_theta_must_be_non_negative() {
    for kappa in [-1e-4, f64::NAN, f64::INFINITY] {
        let c = DynaQPlusConfig {
            kappa,
            ..Default::default()
        };
        let e = message(DynaQPlus::new(c, 4, 2));
        assert!(e.contains(&format!("`kappa` = {kappa}")), "{e}");
    }
    assert!(
        DynaQPlus::new(
            DynaQPlusConfig {
                kappa: 0.0,
                ..Default::default()
            },
            4,
            2
        )
        .is_ok()
    );
    for theta in [-1e-4, f64::NAN] {
        let c = PrioritizedSweepingConfig {
            theta,
            ..Default::default()
        };
        let e = message(PrioritizedSweeping::new(c, 4, 2));
        assert!(e.contains(&format!("`theta` = {theta}")), "{e}");
    }
    let c = PrioritizedSweepingConfig {
        theta: 0.0,
        ..Default::default()
    };
    assert!(PrioritizedSweeping::new(c, 4, 2).is_ok());
}

#[test]
fn sizes_and_states_out_of_range() {
    let e = message(DynaQ::new(DynaQConfig::default(), 0, 4));
    assert!(e.contains("`n_states` = 0"), "{e}");
    let e = message(SampleModel::new(3, 0));
    assert!(e.contains("`n_actions` = 0"), "{e}");
    assert!(DeterministicModel::new(1 << 20, 1 << 13).is_err());
    let e = message(QTable::new(0, 1));
    assert!(e.contains("`n_states` = 0"), "{e}");
    let mut agent = DynaQ::new(DynaQConfig::default(), 3, 2).unwrap();
    let mut rng = mbrl_core::seed::rng_from_seed(0);
    let e = message(agent.act(&3, &mut rng));
    assert!(e.contains("`state` = 3"), "{e}");
    assert!(agent.act(&2, &mut rng).unwrap() < 2);
}
