//! Pendulum swing-up (Gymnasium's `Pendulum-v1`) by CEM-MPC with the true model: the
//! torque limit is too small to lift it, so the plan swings it up.

use mbrl::core::seed::rng_from_seed;
use mbrl::envs::Pendulum;
use mbrl::envs::pendulum::wrap_angle;
use mbrl::mpc::{Mpc, MpcConfig, ShootingCem, ShootingCemConfig, simulate};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

/// The pendulum section; `--seed` picks the first of the three runs.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new(
        "mpc_pendulum",
        "Model predictive control: pendulum swing-up (mbrl-mpc)",
    );
    let p = Pendulum::new();
    let h = 30;
    s.line("Pendulum-v1: dt = 0.05, |u| <= 2, cost wrap(theta)^2 + 0.1 omega^2 + 0.001 u^2, from hanging down (pi, 0)");
    s.line(format!(
        "CEM-MPC with the true model: horizon {h} (1.5 s), 200 samples, 20 elites, 5 iterations per step, 200 steps"
    ));
    let mut series = Vec::new();
    let mut all_up = true;
    let mut settle_steps = Vec::new();
    let mut costs = Vec::new();
    let names = ["seed + 0", "seed + 1", "seed + 2"];
    for (i, name) in names.iter().enumerate() {
        let seed = args.seed + i as u64;
        let config = MpcConfig {
            horizon: h,
            ..MpcConfig::default()
        };
        let cem = ShootingCem::new(
            h,
            ShootingCemConfig {
                population: 200,
                elites: 20,
                ..ShootingCemConfig::default()
            },
        )
        .expect("valid CEM");
        let mut mpc = Mpc::new(p.clone(), p.clone(), cem, config).expect("valid controller");
        let mut rng = rng_from_seed(seed);
        let t = simulate(&p, &p, &mut mpc, &Pendulum::hanging_down(), 200, &mut rng)
            .expect("finite plans");
        let upright = |k: usize| wrap_angle(t.state(k)[0]).abs() < 0.1;
        let settle = (0..=200).find(|&k| (k..=200).all(upright));
        all_up &= (150..=200).all(upright);
        s.line(format!(
            "seed {seed}: cost {:.2}, upright (|angle| < 0.1) from step {} on",
            t.stage_cost(),
            settle.map_or("never".to_string(), |k| k.to_string())
        ));
        settle_steps.push(settle.map_or(-1, |k| k as i64));
        costs.push(t.stage_cost());
        series.push(Series::line(
            name,
            (0..=200)
                .map(|k| (k as f64 * 0.05, wrap_angle(t.state(k)[0])))
                .collect(),
        ));
    }
    s.line(format!(
        "upright over the last 50 of 200 steps in every run: {all_up} (the tests check 10 seeds)"
    ));
    s.value("settle_steps", settle_steps);
    s.value("costs", costs);
    s.value("all_upright", all_up);
    let path = args.figure_path("mpc_pendulum.svg");
    match line_chart(
        &path,
        "Pendulum swing-up by CEM-MPC (angle from upright)",
        "time (s)",
        "wrapped angle (rad)",
        &series,
        None,
    ) {
        Ok(()) => s.figure(path),
        Err(e) => s.line(format!("figure not written: {e}")),
    }
    s
}
