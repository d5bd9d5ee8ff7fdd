//! MPC on the double integrator against LQR (the targets), with every optimizer.

use mbrl_core::control::{Bounds, Dynamics, QuadraticCost, SampledDynamics};
use mbrl_core::optim::AskTell;
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::DoubleIntegrator;
use mbrl_mpc::lqr::{Lqr, finite_horizon};
use mbrl_mpc::{
    Mpc, MpcConfig, Mppi, MppiConfig, ParticleConfig, RandomShooting, RandomShootingConfig,
    ShootingCem, ShootingCemConfig, Spread, Trajectory, simulate, simulate_sampled,
};
use mbrl_optim::{Cem, CemConfig};
use rand::{Rng, RngExt};

const EYE2: [f64; 4] = [1.0, 0.0, 0.0, 1.0];
const H: usize = 20;

/// dt = 0.1, exact zero-order hold, |u| <= 1, Q = I, R = 1.
fn plant() -> DoubleIntegrator {
    DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(-1.0, 1.0)
        .unwrap()
}

fn lqr() -> Lqr {
    let p = plant();
    Lqr::solve(&p.a_matrix(), &p.b_matrix(), &EYE2, &[1.0]).unwrap()
}

/// The planning cost: the stage cost, with the LQR value `P` as terminal cost or none.
fn planning_cost(terminal: bool) -> QuadraticCost {
    QuadraticCost::new(
        EYE2.to_vec(),
        vec![1.0],
        terminal.then(|| lqr().p().to_vec()),
    )
    .unwrap()
}

/// The CEM: 500 samples, 50 elites (5 iterations per plan: the MpcConfig default).
fn optim_cem() -> Cem {
    Cem::isotropic(CemConfig::plain(500, 50), &[0.0; H], 1.0).unwrap()
}

fn shooting_cem() -> ShootingCem {
    ShootingCem::new(H, ShootingCemConfig::default()).unwrap()
}

fn run<O: AskTell>(optimizer: O, terminal: bool, config: MpcConfig, seed: u64) -> Trajectory {
    let p = plant();
    let mut mpc = Mpc::new(p.clone(), planning_cost(terminal), optimizer, config).unwrap();
    let mut rng = rng_from_seed(seed);
    // 200 steps: the closed loop has settled to |x| < 1e-5 long before.
    simulate(&p, p.cost(), &mut mpc, &[1.0, 0.0], 200, &mut rng).unwrap()
}

fn ratio(t: &Trajectory) -> f64 {
    t.stage_cost() / lqr().cost(&[1.0, 0.0]).unwrap()
}

fn config() -> MpcConfig {
    MpcConfig {
        horizon: H,
        ..MpcConfig::default()
    }
}

#[test]
fn cem_mpc_is_within_two_percent_of_lqr_with_the_terminal_cost() {
    // Measured over seeds 0..10: mbrl-optim's CEM 1.0045-1.0061, ShootingCem
    // 1.0044-1.0060 (a numpy CEM-MPC with this spread: 1.005-1.007).
    for seed in 0..3 {
        for r in [
            ratio(&run(optim_cem(), true, config(), seed)),
            ratio(&run(shooting_cem(), true, config(), seed)),
        ] {
            // LQR is the unconstrained optimum: MPC cannot beat it.
            assert!(r > 1.0 - 1e-9 && r < 1.02, "seed {seed}: {r}");
        }
    }
}

#[test]
fn cem_mpc_is_within_three_percent_of_lqr_without_terminal_cost() {
    // The exact receding-horizon controller of H = 20 without terminal cost costs
    // 1.00972 x LQR (tests/lqr.rs); CEM measured 1.011-1.016 over seeds 0..10.
    for seed in 0..3 {
        for r in [
            ratio(&run(optim_cem(), false, config(), seed)),
            ratio(&run(shooting_cem(), false, config(), seed)),
        ] {
            assert!(r > 1.0 && r < 1.03, "seed {seed}: {r}");
        }
    }
}

#[test]
fn the_spread_each_replan_starts_from_matters() {
    // With the spread reset to 1 at every step (measured 1.027-1.035 over seeds 0..10;
    // the numpy peer 1.026-1.032) the five generations spend their samples re-finding the
    // plan; from 0.3 (the default) they refine it (1.0045-1.0061; numpy 1.005-1.007).
    let wide = MpcConfig {
        spread: Spread::Absolute(1.0),
        ..config()
    };
    for seed in 0..3 {
        let r_wide = ratio(&run(optim_cem(), true, wide.clone(), seed));
        let r_default = ratio(&run(optim_cem(), true, config(), seed));
        assert!(r_wide > 1.02 && r_wide < 1.045, "seed {seed}: {r_wide}");
        assert!(r_default < 1.01, "seed {seed}: {r_default}");
    }
}

#[test]
fn mppi_and_random_shooting_stabilise_it_within_twenty_percent() {
    // MPPI: lambda = 0.01, noise 0.1 (its own noise, `Spread::Optimizer`). Random
    // shooting: Gaussian around the shifted plan with spread 0.1. Measured over seeds
    // 0..10: MPPI 1.031-1.057 (terminal P) and 1.047-1.071 (none); random shooting
    // 1.033-1.066 and 1.051-1.176.
    let mppi = || {
        Mppi::new(
            H,
            1,
            MppiConfig {
                lambda: 0.01,
                noise_std: 0.1,
                ..MppiConfig::default()
            },
        )
        .unwrap()
    };
    let own_noise = MpcConfig {
        spread: Spread::Optimizer,
        initial_spread: Spread::Optimizer,
        ..config()
    };
    let rs = || {
        RandomShooting::new(
            H,
            RandomShootingConfig {
                population: 500,
                ..RandomShootingConfig::default()
            },
        )
        .unwrap()
    };
    let narrow = MpcConfig {
        spread: Spread::Absolute(0.1),
        ..config()
    };
    for terminal in [true, false] {
        for seed in 0..2 {
            for t in [
                run(mppi(), terminal, own_noise.clone(), seed),
                run(rs(), terminal, narrow.clone(), seed),
            ] {
                let r = ratio(&t);
                assert!(r > 1.0 && r < 1.2, "terminal {terminal}, seed {seed}: {r}");
                // Sampling noise keeps it jittering around the origin (measured: within
                // 0.07 over the second half of the run), never drifting away.
                let late = &t.states[2 * 100..];
                assert!(
                    late.iter().all(|x| x.abs() < 0.1),
                    "terminal {terminal}, seed {seed}"
                );
            }
        }
    }
}

/// The worked example: (x, v) = (5, 0), dt = 0.1, |u| <= 1, cost x^2 + v^2 + u^2.
fn worked_example(h: usize, seed: u64) -> Trajectory {
    let p = plant();
    let config = MpcConfig {
        horizon: h,
        ..MpcConfig::default()
    };
    let cem = ShootingCem::new(h, ShootingCemConfig::default()).unwrap();
    let mut mpc = Mpc::new(p.clone(), p.cost().clone(), cem, config).unwrap();
    let mut rng = rng_from_seed(seed);
    simulate(&p, p.cost(), &mut mpc, &[5.0, 0.0], 400, &mut rng).unwrap()
}

#[test]
fn the_worked_example_settles_within_400_steps_and_stays() {
    for h in [5, 20] {
        let t = worked_example(h, 0);
        let inside = |k: usize| t.state(k).iter().all(|x| x.abs() < 0.05);
        let first = (0..=400)
            .find(|&k| inside(k))
            .expect("settles within 400 steps");
        assert!(
            (first..=400).all(inside),
            "H = {h} left the box after step {first}"
        );
        // The unconstrained receding-horizon gains predict the pace: H = 5 is slow
        // (the linear K_0 = [0.0752, 0.3945] takes 239 steps), H = 20 fast (63).
        match h {
            5 => assert!((200..300).contains(&first), "H = 5: {first}"),
            _ => assert!((40..100).contains(&first), "H = 20: {first}"),
        }
        assert!(t.actions.iter().all(|u| u.abs() <= 1.0));
    }
}

#[test]
fn a_well_converged_plan_applies_the_receding_horizon_gain() {
    // Away from the bounds MPC with horizon H solves the H-step LQ problem, whose first
    // action is -K_0 x: with a large budget CEM finds it.
    let p = plant();
    for h in [5, 20] {
        let k0 = finite_horizon(&p.a_matrix(), &p.b_matrix(), &EYE2, &[1.0], None, h)
            .unwrap()
            .gain(0)
            .to_vec();
        let config = MpcConfig {
            horizon: h,
            iterations: 40,
            ..MpcConfig::default()
        };
        let cem = ShootingCem::new(
            h,
            ShootingCemConfig {
                population: 1000,
                elites: 100,
                ..ShootingCemConfig::default()
            },
        )
        .unwrap();
        let mut mpc = Mpc::new(p.clone(), p.cost().clone(), cem, config).unwrap();
        let x = [0.6, -0.3];
        let plan = mpc.plan(&x, &mut rng_from_seed(1)).unwrap();
        let expected = -(k0[0] * x[0] + k0[1] * x[1]);
        assert!(
            (plan[0] - expected).abs() < 2e-3,
            "H = {h}: {} vs {expected}",
            plan[0]
        );
    }
}

/// The double integrator, but a NaN next state whenever its position would fall below
/// the threshold (a model broken in part of the state space).
#[derive(Debug, Clone)]
struct NanBelow(DoubleIntegrator, f64);
impl Dynamics for NanBelow {
    fn state_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) {
        self.0.step(x, u, next);
        // Below the threshold, or no threshold at all (infinite): NaN.
        if next[0] < self.1 || self.1.is_infinite() {
            next.fill(f64::NAN);
        }
    }
    fn action_bounds(&self) -> Option<&Bounds> {
        self.0.action_bounds()
    }
}

fn nan_run<O: AskTell>(optimizer: O, config: MpcConfig, threshold: f64) -> (Vec<f64>, u64) {
    // Returns the positions of the closed loop and the non-finite count.
    let model = NanBelow(plant(), threshold);
    let mut mpc = Mpc::new(model, planning_cost(false), optimizer, config).unwrap();
    let mut rng = rng_from_seed(3);
    let p = plant();
    let (mut x, mut next, mut u) = ([5.0, 0.0], [0.0; 2], [0.0]);
    let mut positions = Vec::new();
    for _ in 0..60 {
        mpc.act_into(&x, &mut u, &mut rng).unwrap();
        p.step(&x, &u, &mut next);
        x = next;
        positions.push(x[0]);
    }
    (positions, mpc.non_finite_total())
}

#[test]
fn sequences_a_model_returns_nan_for_are_ranked_worst_and_counted() {
    // From (5, 0) the plans drive towards 0, but the model is NaN below x = 3: the
    // sequences that cross it are ranked worst (never followed) and counted, so the
    // closed loop comes to rest above 3.
    let rs = RandomShooting::new(H, RandomShootingConfig::default()).unwrap();
    let mppi = Mppi::new(H, 1, MppiConfig::default()).unwrap();
    let results = [
        nan_run(optim_cem(), config(), 3.0),
        nan_run(shooting_cem(), config(), 3.0),
        nan_run(rs, config(), 3.0),
        nan_run(mppi, config(), 3.0),
    ];
    for (k, (positions, nan)) in results.iter().enumerate() {
        let lowest = positions.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(lowest >= 3.0, "optimizer {k}: {lowest}");
        // It does get close to the wall.
        assert!(lowest < 3.5, "optimizer {k}: {lowest}");
        assert!(*nan > 1000, "optimizer {k}: {nan} non-finite costs");
    }
}

#[test]
fn a_model_that_is_nan_everywhere_is_an_error() {
    let model = NanBelow(plant(), f64::INFINITY);
    let mut mpc = Mpc::new(model, planning_cost(false), shooting_cem(), config()).unwrap();
    let e = mpc.plan(&[1.0, 0.0], &mut rng_from_seed(0)).unwrap_err();
    assert!(e.to_string().contains("NaN or infinite"), "{e}");
    assert_eq!(mpc.last_stats().non_finite, 500);
    // The failed plan is not kept: the next one starts cold.
    assert_eq!(mpc.plans(), 0);
}

#[test]
fn same_seed_same_trajectory_and_different_seeds_differ() {
    let a = run(shooting_cem(), true, config(), 7);
    let b = run(shooting_cem(), true, config(), 7);
    let c = run(shooting_cem(), true, config(), 8);
    assert_eq!(a, b);
    assert_ne!(a.actions, c.actions);
    let a = run(optim_cem(), false, config(), 7);
    let b = run(optim_cem(), false, config(), 7);
    assert_eq!(a, b);
}

#[cfg(feature = "parallel")]
#[test]
fn the_number_of_threads_does_not_change_the_results() {
    let in_pool = |threads: usize, particles: bool| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            if particles {
                noisy_run(5, 0.0).actions
            } else {
                run(shooting_cem(), true, config(), 5).actions
            }
        })
    };
    for particles in [false, true] {
        let one = in_pool(1, particles);
        assert_eq!(one, in_pool(2, particles));
        assert_eq!(one, in_pool(3, particles));
    }
}

/// The double integrator with N(0, sd^2) noise on the velocity (a stochastic plant).
#[derive(Debug, Clone)]
struct Noisy(DoubleIntegrator, f64);
impl Dynamics for Noisy {
    fn state_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) {
        self.0.step(x, u, next);
    }
    fn action_bounds(&self) -> Option<&Bounds> {
        self.0.action_bounds()
    }
}
impl SampledDynamics for Noisy {
    fn sample_step<R: Rng + ?Sized>(
        &self,
        _member: usize,
        x: &[f64],
        u: &[f64],
        next: &mut [f64],
        rng: &mut R,
    ) {
        self.0.step(x, u, next);
        let z: f64 = rng.sample(rand_distr::StandardNormal);
        next[1] += self.1 * z;
    }
}

/// Particle MPC (10 particles, risk `beta`) on the noisy plant, from (1, 0), 150 steps.
fn noisy_run(seed: u64, beta: f64) -> Trajectory {
    let model = Noisy(plant(), 0.02);
    let particles = ParticleConfig {
        particles: 10,
        risk: beta,
        ..ParticleConfig::default()
    };
    let mut mpc = Mpc::with_particles(
        model.clone(),
        planning_cost(true),
        shooting_cem(),
        config(),
        particles,
    )
    .unwrap();
    let mut rng = rng_from_seed(seed);
    simulate_sampled(&model, plant().cost(), &mut mpc, &[1.0, 0.0], 150, &mut rng).unwrap()
}

#[test]
fn particle_mpc_controls_a_noisy_plant() {
    // The noise keeps the state from settling; the particle planner still holds it near
    // the origin and pays little more than LQR's deterministic cost.
    for seed in 0..2 {
        let t = noisy_run(seed, 0.0);
        let late = &t.states[2 * 50..];
        assert!(late.iter().all(|x| x.abs() < 0.2), "seed {seed}");
        let r = ratio(&t);
        assert!(r > 1.0 && r < 1.3, "seed {seed}: {r}");
    }
    let e = Mpc::with_particles(
        Noisy(plant(), 0.02),
        planning_cost(true),
        shooting_cem(),
        config(),
        ParticleConfig {
            particles: 0,
            ..ParticleConfig::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("`particles` = 0"), "{e}");
}

#[test]
fn mpc_rejects_a_state_of_the_wrong_dimension() {
    let mut mpc = Mpc::new(plant(), planning_cost(true), shooting_cem(), config()).unwrap();
    let e = mpc.plan(&[1.0], &mut rng_from_seed(0)).unwrap_err();
    assert!(e.to_string().contains("`state`: expected 2, got 1"), "{e}");
    let e = Mpc::new(
        plant(),
        planning_cost(true),
        shooting_cem(),
        MpcConfig {
            horizon: 0,
            ..config()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("`horizon` = 0"), "{e}");
    let e = DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(1.0, -1.0)
        .unwrap_err();
    assert!(e.to_string().contains("`lower` = 1"), "{e}");
}

/// An optimizer that only asks whole populations (the default `ask_blocks`), so the
/// controller takes the `ask` then `evaluate` path.
struct Whole<O>(O);
impl<O: AskTell> AskTell for Whole<O> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn population_size(&self) -> usize {
        self.0.population_size()
    }
    fn ask<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        population: &mut [f64],
    ) -> mbrl_core::Result<()> {
        self.0.ask(rng, population)
    }
    fn tell(&mut self, population: &[f64], costs: &[f64]) -> mbrl_core::Result<()> {
        self.0.tell(population, costs)
    }
    fn mean(&self) -> &[f64] {
        self.0.mean()
    }
    fn best(&self) -> Option<(&[f64], f64)> {
        self.0.best()
    }
    fn warm_start(&mut self, mean: &[f64], spread: Option<&[f64]>) -> mbrl_core::Result<()> {
        self.0.warm_start(mean, spread)
    }
}

#[test]
fn writing_blocks_as_they_are_rolled_out_changes_nothing() {
    // ShootingCem, MPPI and random shooting write each block just before its rollout
    // (`ask_blocks` + `fill_and_evaluate`); wrapped in `Whole` they write the whole
    // population first. The trajectories must be bitwise the same.
    let mppi = || Mppi::new(H, 1, MppiConfig::default()).unwrap();
    let shooting = || RandomShooting::new(H, RandomShootingConfig::default()).unwrap();
    for seed in [3, 4] {
        assert_eq!(
            run(shooting_cem(), true, config(), seed),
            run(Whole(shooting_cem()), true, config(), seed)
        );
        assert_eq!(
            run(mppi(), true, config(), seed),
            run(Whole(mppi()), true, config(), seed)
        );
        assert_eq!(
            run(shooting(), false, config(), seed),
            run(Whole(shooting()), false, config(), seed)
        );
    }
    // And through particles: the evaluator's own draws come after the optimizer's on
    // both paths.
    fn particles<O: AskTell>(optimizer: O) -> Trajectory {
        let model = Noisy(plant(), 0.02);
        let particles = ParticleConfig {
            particles: 4,
            ..ParticleConfig::default()
        };
        let mut mpc = Mpc::with_particles(
            model.clone(),
            planning_cost(true),
            optimizer,
            config(),
            particles,
        )
        .unwrap();
        let mut rng = rng_from_seed(9);
        simulate_sampled(&model, plant().cost(), &mut mpc, &[1.0, 0.0], 30, &mut rng).unwrap()
    }
    assert_eq!(particles(shooting_cem()), particles(Whole(shooting_cem())));
}
