//! Model predictive control of the double integrator against LQR: the worked example
//! (start (5, 0), dt = 0.1, |u| <= 1, cost x^2 + v^2 + u^2, horizons 5 and 20), and the
//! ratio of MPC's closed-loop cost to the LQR optimum from (1, 0) for every planner.

use mbrl::core::control::QuadraticCost;
use mbrl::core::optim::AskTell;
use mbrl::core::seed::rng_from_seed;
use mbrl::envs::DoubleIntegrator;
use mbrl::mpc::lqr::{Lqr, finite_horizon};
use mbrl::mpc::{
    Mpc, MpcConfig, Mppi, MppiConfig, RandomShooting, RandomShootingConfig, ShootingCem,
    ShootingCemConfig, Spread, Trajectory, simulate,
};
use mbrl::optim::{Cem, CemConfig};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

const EYE2: [f64; 4] = [1.0, 0.0, 0.0, 1.0];

/// dt = 0.1, exact zero-order hold, |u| <= 1, Q = I, R = 1.
fn plant() -> DoubleIntegrator {
    DoubleIntegrator::new(0.1)
        .expect("valid dt")
        .with_action_bounds(-1.0, 1.0)
        .expect("valid bounds")
}

/// MPC with `optimizer` from `x0` for `steps` steps; the planning cost has the LQR value
/// `P` as terminal cost when `terminal` is set.
fn mpc_run<O: AskTell>(
    optimizer: O,
    config: MpcConfig,
    terminal: Option<&[f64]>,
    x0: [f64; 2],
    steps: usize,
    seed: u64,
) -> Trajectory {
    let p = plant();
    let cost = QuadraticCost::new(EYE2.to_vec(), vec![1.0], terminal.map(<[f64]>::to_vec))
        .expect("valid cost");
    let mut mpc = Mpc::new(p.clone(), cost, optimizer, config).expect("valid controller");
    let mut rng = rng_from_seed(seed);
    simulate(&p, p.cost(), &mut mpc, &x0, steps, &mut rng).expect("finite plans")
}

fn cem(h: usize) -> ShootingCem {
    ShootingCem::new(h, ShootingCemConfig::default()).expect("valid CEM")
}

/// The first step from which the state stays within 0.05 of the origin.
fn settle(t: &Trajectory) -> Option<usize> {
    let inside = |k: usize| t.state(k).iter().all(|x| x.abs() < 0.05);
    (0..=t.len()).find(|&k| (k..=t.len()).all(inside))
}

/// The double-integrator section.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new(
        "mpc_double_integrator",
        "Model predictive control of the double integrator vs LQR (mbrl-mpc)",
    );
    let p = plant();
    let (a, b) = (p.a_matrix(), p.b_matrix());
    let lqr = Lqr::solve(&a, &b, &EYE2, &[1.0]).expect("stabilisable");
    s.line("x' = x + 0.1 v + 0.005 u, v' = v + 0.1 u (exact zero-order hold), |u| <= 1, cost x^2 + v^2 + u^2");
    s.line(format!(
        "LQR (Riccati by doubling, {} doublings): P = [[{:.6}, {:.6}], [{:.6}, {:.6}]], K = [{:.6}, {:.6}]",
        lqr.iterations(),
        lqr.p()[0],
        lqr.p()[1],
        lqr.p()[2],
        lqr.p()[3],
        lqr.gain()[0],
        lqr.gain()[1]
    ));
    s.value("lqr_p", lqr.p().to_vec());
    s.value("lqr_k", lqr.gain().to_vec());
    s.line("  (reference: P = [[17.834931, 10.012492], [10.012492, 17.856586]], K = [0.917075, 1.635596])");
    let j_lqr = lqr.cost(&[1.0, 0.0]).expect("2-D state");
    s.metric(
        "lqr_cost_1_0",
        "LQR optimal cost from (1, 0), x0' P x0",
        j_lqr,
        Some("17.834931"),
    );

    // The receding-horizon gains of the worked example.
    for (h, reference) in [(5, "[0.0752, 0.3945]"), (20, "[0.7471, 1.4324]")] {
        let f = finite_horizon(&a, &b, &EYE2, &[1.0], None, h).expect("valid problem");
        let k0 = f.gain(0);
        s.line(format!(
            "unconstrained receding-horizon gain, H = {h}: K_0 = [{:.4}, {:.4}] (reference: {reference})",
            k0[0], k0[1]
        ));
        s.value(&format!("receding_gain_h{h}"), k0.to_vec());
    }

    // The worked example: from (5, 0), H = 5 and H = 20, 400 steps.
    let mut figure = Vec::new();
    for h in [5, 20] {
        let config = MpcConfig {
            horizon: h,
            ..MpcConfig::default()
        };
        let t = mpc_run(cem(h), config, None, [5.0, 0.0], 400, args.seed);
        let k = settle(&t);
        s.line(format!(
            "from (5, 0), H = {h}, CEM 500 x 5: closed-loop cost {:.3}, inside |x|, |v| < 0.05 from step {} on",
            t.stage_cost(),
            k.map_or("never".to_string(), |k| k.to_string())
        ));
        s.value(&format!("cost_5_0_h{h}"), t.stage_cost());
        s.value(&format!("settle_step_h{h}"), k.map_or(-1, |k| k as i64));
        figure.push((h, t));
    }
    let mut clipped = lqr
        .policy()
        .with_bounds(mbrl::core::control::Bounds::uniform(1, -1.0, 1.0).expect("valid"))
        .expect("1-D action");
    let mut rng = rng_from_seed(args.seed);
    let lqr_run = simulate(&p, p.cost(), &mut clipped, &[5.0, 0.0], 400, &mut rng).expect("runs");
    s.metric(
        "clipped_lqr_cost_5_0",
        "clipped LQR from (5, 0), 400 steps",
        lqr_run.stage_cost(),
        None,
    );

    // MPC / LQR from (1, 0) (the bounds are not active), 200 steps, H = 20.
    s.line("closed-loop cost / LQR cost from (1, 0), H = 20, 200 steps:");
    let config = MpcConfig {
        horizon: 20,
        ..MpcConfig::default()
    };
    let ratio = |t: &Trajectory| t.stage_cost() / j_lqr;
    let optim_cem = || Cem::isotropic(CemConfig::plain(500, 50), &[0.0; 20], 1.0).expect("valid");
    let rows: Vec<(&str, &str, f64, &str)> = vec![
        (
            "mbrl-optim CEM 500/50 x 5, terminal P, spread 0.3",
            "cem_ratio_terminal",
            ratio(&mpc_run(
                optim_cem(),
                config.clone(),
                Some(lqr.p()),
                [1.0, 0.0],
                200,
                args.seed,
            )),
            "< 1.02; numpy 1.005-1.007",
        ),
        (
            "same, spread reset to 1 at every step",
            "cem_ratio_terminal_spread_1",
            ratio(&mpc_run(
                optim_cem(),
                MpcConfig {
                    spread: Spread::Absolute(1.0),
                    ..config.clone()
                },
                Some(lqr.p()),
                [1.0, 0.0],
                200,
                args.seed,
            )),
            "numpy 1.026-1.032",
        ),
        (
            "mbrl-optim CEM, no terminal cost",
            "cem_ratio_no_terminal",
            ratio(&mpc_run(
                optim_cem(),
                config.clone(),
                None,
                [1.0, 0.0],
                200,
                args.seed,
            )),
            "< 1.03; exact receding horizon 1.00972",
        ),
        (
            "ShootingCem 500/50 x 5, terminal P",
            "shooting_cem_ratio_terminal",
            ratio(&mpc_run(
                cem(20),
                config.clone(),
                Some(lqr.p()),
                [1.0, 0.0],
                200,
                args.seed,
            )),
            "< 1.02",
        ),
        (
            "MPPI 500 x 5, lambda 0.01, noise 0.1, terminal P",
            "mppi_ratio_terminal",
            ratio(&mpc_run(
                Mppi::new(
                    20,
                    1,
                    MppiConfig {
                        lambda: 0.01,
                        noise_std: 0.1,
                        ..MppiConfig::default()
                    },
                )
                .expect("valid"),
                MpcConfig {
                    spread: Spread::Optimizer,
                    initial_spread: Spread::Optimizer,
                    ..config.clone()
                },
                Some(lqr.p()),
                [1.0, 0.0],
                200,
                args.seed,
            )),
            "< 1.2",
        ),
        (
            "random shooting 500 x 5 around the shifted plan, spread 0.1, terminal P",
            "random_shooting_ratio_terminal",
            ratio(&mpc_run(
                RandomShooting::new(
                    20,
                    RandomShootingConfig {
                        population: 500,
                        ..RandomShootingConfig::default()
                    },
                )
                .expect("valid"),
                MpcConfig {
                    spread: Spread::Absolute(0.1),
                    ..config.clone()
                },
                Some(lqr.p()),
                [1.0, 0.0],
                200,
                args.seed,
            )),
            "< 1.2",
        ),
    ];
    for (label, key, r, reference) in rows {
        s.line(format!("  {label}: {r:.4} (target: {reference})"));
        s.value(key, r);
    }

    let path = args.figure_path("mpc_double_integrator.svg");
    let mut series = Vec::new();
    let names = [
        ["x, H = 5", "v, H = 5", "u, H = 5"],
        ["x, H = 20", "v, H = 20", "u, H = 20"],
    ];
    for (i, (_, t)) in figure.iter().enumerate() {
        let dt = 0.1;
        for (j, name) in names[i].iter().enumerate() {
            let points: Vec<(f64, f64)> = if j < 2 {
                (0..=t.len())
                    .map(|k| (k as f64 * dt, t.state(k)[j]))
                    .collect()
            } else {
                (0..t.len())
                    .map(|k| (k as f64 * dt, t.action(k)[0]))
                    .collect()
            };
            series.push(Series::line(name, points));
        }
    }
    let dt = 0.1;
    series.push(Series::line(
        "x, LQR (clipped)",
        (0..=lqr_run.len())
            .map(|k| (k as f64 * dt, lqr_run.state(k)[0]))
            .collect(),
    ));
    series.push(Series::line(
        "u, LQR (clipped)",
        (0..lqr_run.len())
            .map(|k| (k as f64 * dt, lqr_run.action(k)[0]))
            .collect(),
    ));
    match line_chart(
        &path,
        "CEM-MPC against LQR: the double integrator from (5, 0), |u| <= 1",
        "time (s)",
        "position x, velocity v, action u",
        &series,
        None,
    ) {
        Ok(()) => s.figure(path),
        Err(e) => s.line(format!("figure not written: {e}")),
    }
    s
}
