//! Pendulum swing-up (Gymnasium's `Pendulum-v1`) with the true model and CEM.
//!
//! The torque limit (2) is too small to lift the pendulum straight up, so the plan has to
//! swing it. Horizon 30 steps (1.5 s at dt = 0.05), CEM with 200 samples, 20 elites and
//! 5 iterations per step, the default spreads (the whole torque range for the first plan,
//! 0.3 of it for every warm replan): upright within about 60-75 steps for every seed
//! (measured), so 200 steps leave the last 50 well inside the upright band.

use mbrl_core::optim::AskTell;
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::Pendulum;
use mbrl_envs::pendulum::wrap_angle;
use mbrl_mpc::{Mpc, MpcConfig, ShootingCem, ShootingCemConfig, Trajectory, simulate};
use mbrl_optim::{Cem, CemConfig};

const H: usize = 30;

fn swing_up<O: AskTell>(optimizer: O, seed: u64) -> Trajectory {
    let p = Pendulum::new();
    let config = MpcConfig {
        horizon: H,
        ..MpcConfig::default()
    };
    let mut mpc = Mpc::new(p.clone(), p.clone(), optimizer, config).unwrap();
    let mut rng = rng_from_seed(seed);
    simulate(&p, &p, &mut mpc, &Pendulum::hanging_down(), 200, &mut rng).unwrap()
}

fn check(t: &Trajectory, label: &str) {
    let upright = |k: usize| wrap_angle(t.state(k)[0]).abs() < 0.1;
    assert!(
        (150..=200).all(upright),
        "{label}: not upright over the last 50 steps"
    );
    // It had to swing: the torque limit cannot lift it directly, so the speed changed
    // sign (the pendulum swung back) before it first rose above the horizontal, it
    // reached a speed only a swing gives (measured 7.3-7.7 rad/s), and it pushed at
    // (nearly) full torque (measured 1.986-2.0).
    let omega = |k: usize| t.state(k)[1];
    let above = (0..=200)
        .find(|&k| wrap_angle(t.state(k)[0]).abs() < std::f64::consts::FRAC_PI_2)
        .expect("rises above the horizontal");
    let reversals = (1..above)
        .filter(|&k| omega(k) * omega(k - 1) < 0.0)
        .count();
    assert!(reversals >= 1, "{label}: rose without swinging");
    let wmax = (0..=200).fold(0.0f64, |a, k| a.max(omega(k).abs()));
    assert!(wmax > 6.0, "{label}: top speed {wmax}");
    let umax = t.actions.iter().fold(0.0f64, |a, u| a.max(u.abs()));
    assert!(umax > 1.9 && umax <= 2.0, "{label}: largest torque {umax}");
    // Swinging up takes time: not upright in the first second.
    assert!((0..20).all(|k| !upright(k)), "{label}");
}

#[test]
fn shooting_cem_swings_the_pendulum_up_for_ten_seeds() {
    for seed in 0..10 {
        let cem = ShootingCem::new(
            H,
            ShootingCemConfig {
                population: 200,
                elites: 20,
                ..ShootingCemConfig::default()
            },
        )
        .unwrap();
        check(&swing_up(cem, seed), &format!("ShootingCem seed {seed}"));
    }
}

#[test]
fn mbrl_optim_cem_swings_the_pendulum_up() {
    for seed in 0..3 {
        let cem = Cem::isotropic(CemConfig::plain(200, 20), &[0.0; H], 1.0).unwrap();
        check(&swing_up(cem, seed), &format!("mbrl-optim Cem seed {seed}"));
    }
}
