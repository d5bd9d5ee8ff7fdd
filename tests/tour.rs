//! The tour, checked: runs every part of `examples/tour` with `--json` settings (seed 0,
//! figures into a scratch folder), checks each worked example's result against its
//! reference value, and opens every figure to check that it is an SVG holding the expected
//! series.
//!
//! The parts are the tour's own code (`examples/tour/parts.rs`, included here), so this
//! checks exactly what `cargo run --release --example tour -- --json` prints.

#[path = "../examples/common/mod.rs"]
mod common;
#[path = "../examples/tour/parts.rs"]
mod parts;

use serde_json::Value;

fn number(v: &Value, section: &str, key: &str) -> f64 {
    v[section][key]
        .as_f64()
        .unwrap_or_else(|| panic!("{section}.{key} is not a number: {}", v[section][key]))
}

fn numbers(v: &Value, section: &str, key: &str) -> Vec<f64> {
    v[section][key]
        .as_array()
        .unwrap_or_else(|| panic!("{section}.{key} is not an array: {}", v[section][key]))
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// Series labels each figure must show (plotters writes legend labels as SVG text).
const EXPECTED_SERIES: &[(&str, &[&str])] = &[
    (
        "sgd_parameter_path.svg",
        &["w0 (intercept)", "w1 (state)", "w2 (action)"],
    ),
    ("sgd_linear_model.svg", &["Adam", "plain SGD"]),
    (
        "cem_1d.svg",
        &[
            "plain mean",
            "plain std",
            "regularised mean",
            "regularised std",
        ],
    ),
    ("mcts_root_visits.svg", &["1: N = ", "5: N = ", "9: N = "]),
    (
        "mpc_double_integrator.svg",
        &[
            "x, H = 20",
            "u, H = 20",
            "x, LQR (clipped)",
            "u, LQR (clipped)",
        ],
    ),
    ("gp_next_state.svg", &["GP mean", "true g(s)", "samples"]),
    ("pets_pendulum_tour.svg", &["true-model MPC"]),
    (
        "dyna_maze_steps_per_episode.svg",
        &["0 planning steps", "5 planning steps", "50 planning steps"],
    ),
    ("dyna_plus_blocking.svg", &["Dyna-Q+", "Dyna-Q"]),
    ("dyna_plus_shortcut.svg", &["Dyna-Q+", "Dyna-Q"]),
    (
        "anneal_tsp_tour.svg",
        &["random start", "annealed", "cities"],
    ),
    ("cmaes_rosenbrock.svg", &["log10 best cost", "log10 sigma"]),
    (
        "ensemble_uncertainty.svg",
        &["epistemic std", "aleatoric std"],
    ),
];

#[test]
fn the_tour_reproduces_every_reference_value_and_draws_its_figures() {
    let out_dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("tour-figures");
    let _ = std::fs::remove_dir_all(&out_dir);
    let args = common::Args {
        json: true,
        seed: 0,
        out_dir,
    };
    let sections = parts::run_all(&args, false);
    let mut all = serde_json::Map::new();
    for s in &sections {
        all.insert(s.key.to_string(), s.to_json());
    }
    let v = Value::Object(all);

    // SGD, two full-batch steps of the worked example: theta2 = (0.104, 0.788, 0.428).
    let theta2 = numbers(&v, "sgd", "theta2");
    for (got, want) in theta2.iter().zip([0.104, 0.788, 0.428]) {
        assert!((got - want).abs() < 5e-4, "sgd theta2 = {theta2:?}");
    }

    // CEM on the 1-D action: the mean ends within 1e-3 of the optimum a = 2.
    for key in ["plain_mean", "regularised_mean"] {
        let mean = numbers(&v, "cem", key);
        let last = *mean.last().expect("a trace");
        assert!((last - 2.0).abs() < 1e-3, "cem {key} ends at {last}");
    }

    // MCTS on tic-tac-toe never loses: the walked-through game, and 100 games as X.
    assert_ne!(
        v["mcts"]["game_result"].as_str().expect("text"),
        "O wins",
        "MCTS (X) lost the example game"
    );
    let as_x = numbers(&v, "mcts", "vs_random_as_x");
    assert_eq!(as_x[2], 0.0, "losses as X against random: {as_x:?}");
    let as_o = numbers(&v, "mcts", "vs_random_as_o");
    assert_eq!(as_o[2], 0.0, "losses as O against random: {as_o:?}");

    // MPC with CEM on the double integrator: within 3% of the LQR cost (with or without the
    // terminal cost P).
    for key in ["cem_ratio_terminal", "cem_ratio_no_terminal"] {
        let r = number(&v, "mpc_double_integrator", key);
        assert!((1.0 - 1e-9..1.03).contains(&r), "mpc {key} = {r}");
    }

    // The GP's central 95% interval covers 93% to 97% of fresh transitions.
    let coverage = number(&v, "gp", "coverage_95");
    assert!((0.93..=0.97).contains(&coverage), "gp coverage {coverage}");

    // Dyna-Q on the maze: the greedy path from the start takes 14 steps (15 cells).
    let path = v["dyna"]["maze_greedy_path"].as_array().expect("a path");
    assert_eq!(path.len(), 15, "dyna greedy path {path:?}");

    // The figures: every one the tour names exists, is an SVG with drawn series, and
    // shows the expected series labels.
    let mut names = Vec::new();
    for s in &sections {
        for f in v[s.key]["figures"].as_array().expect("figure list") {
            let path = std::path::PathBuf::from(f.as_str().expect("a path"));
            let svg = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(
                svg.trim_start().starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
                "{} is not an SVG document",
                path.display()
            );
            assert!(
                svg.contains("<polyline") || svg.contains("<circle") || svg.contains("<rect"),
                "{} draws nothing",
                path.display()
            );
            names.push((
                path.file_name()
                    .expect("a file")
                    .to_string_lossy()
                    .into_owned(),
                svg,
            ));
        }
    }
    for (file, labels) in EXPECTED_SERIES {
        let (_, svg) = names
            .iter()
            .find(|(n, _)| n == file)
            .unwrap_or_else(|| panic!("the tour did not write {file}"));
        for label in *labels {
            assert!(
                svg.contains(label),
                "{file} has no series labelled {label:?}"
            );
        }
    }
}
