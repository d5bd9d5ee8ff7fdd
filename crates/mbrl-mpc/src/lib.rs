//! # mbrl-mpc
//!
//! Model predictive control: plan a sequence of actions with a model, apply the first,
//! observe, plan again. The crate gives
//!
//! - [`mpc::Mpc`], a receding-horizon controller over any model ([`Dynamics`], or a
//!   stochastic or learned [`SampledDynamics`] with particles) and any [`Cost`], planning
//!   with any ask-and-tell optimizer of core ([`AskTell`]). It is a
//!   [`Policy`](mbrl_core::policy::Policy).
//! - Shooting optimizers that belong to control: [`cem::ShootingCem`] (the cross-entropy
//!   method with fast planning noise), [`mppi::Mppi`] (model predictive path integral
//!   control) and [`shooting::RandomShooting`].
//! - [`lqr`]: the linear-quadratic regulator (the Riccati equation solved with faer),
//!   finite-horizon LQR, linear dynamics and linear feedback: the exact references MPC is
//!   tested against.
//! - [`simulate::simulate`]: closed-loop runs of any policy on any model.
//! - [`learned::LearnedDynamics`]: any core
//!   [`ProbabilisticRegressor`](mbrl_core::model::ProbabilisticRegressor) (a GP, Bayesian
//!   linear regression, an ensemble of networks) as dynamics to plan through: it learns
//!   `s' - s`, normalises, and samples particles per ensemble member.
//! - [`agent::Agent`], the model-based loop (PETS): random episodes, then fit the model on
//!   all data, plan an episode through it, add the data, again; it saves and resumes.
//!
//! ## The method
//!
//! At each step, from the current state `x(t)`, MPC solves
//!
//! ```text
//!     min_U  J(U) = sum_{s<H} c(x_s, u_s) + c_T(x_H),    x_0 = x(t),  x_{s+1} = f(x_s, u_s),  u_s in [lower, upper]
//! ```
//!
//! over the `H x action_dim` sequence `U`, applies `u_0`, and repeats from `x(t+1)` with
//! the previous plan shifted by one step as the warm start. Shooting methods treat `J` as
//! a black box: they sample candidate sequences, roll each out through the model
//! ([`rollout`]: the whole population batched, allocation-free), and move their sampling
//! distribution towards the cheap ones:
//!
//! - CEM refits a Gaussian to the `K` cheapest of `N` samples;
//! - MPPI averages the perturbations with weights `w_k ∝ exp(-(S_k - min S) / lambda)`;
//! - random shooting keeps the cheapest sample.
//!
//! With a stochastic or learned model each candidate is rolled out by `P` particles and
//! scored by the mean (or `mean + beta * std`) of their costs; an ensemble's particles
//! keep one member for the whole horizon (TS-infinity) or draw one per step (TS1).
//!
//! For linear dynamics and quadratic costs without bounds, MPC with horizon `H` is the
//! linear feedback `u = -K_0 x` of the `H`-step Riccati recursion, and with the terminal
//! cost `x'Px` of the infinite-horizon solution it is the LQR itself: [`lqr`] computes
//! both, and the tests measure the controllers against them.
//!
//! ## Example
//!
//! Drive a double integrator (position, velocity; `dt = 0.1`, `|u| <= 1`) from
//! `(1, 0)` to rest with CEM-MPC, and compare with the LQR cost:
//!
//! ```
//! use mbrl_core::control::{Bounds, QuadraticCost};
//! use mbrl_mpc::cem::{ShootingCem, ShootingCemConfig};
//! use mbrl_mpc::lqr::{LinearDynamics, Lqr};
//! use mbrl_mpc::mpc::{Mpc, MpcConfig};
//! use mbrl_mpc::simulate::simulate;
//!
//! let (a, b) = (vec![1.0, 0.1, 0.0, 1.0], vec![0.005, 0.1]);
//! let (q, r) = (vec![1.0, 0.0, 0.0, 1.0], vec![1.0]);
//! let lqr = Lqr::solve(&a, &b, &q, &r).unwrap();
//! let plant = LinearDynamics::new(a, b).unwrap()
//!     .with_bounds(Bounds::uniform(1, -1.0, 1.0).unwrap()).unwrap();
//! // Plan with the LQR value as the terminal cost.
//! let planning_cost = QuadraticCost::new(q.clone(), r.clone(), Some(lqr.p().to_vec())).unwrap();
//! let config = MpcConfig { horizon: 10, ..MpcConfig::default() };
//! let cem = ShootingCem::new(10, ShootingCemConfig { population: 200, elites: 20,
//!                                                    ..ShootingCemConfig::default() }).unwrap();
//! let mut mpc = Mpc::new(plant.clone(), planning_cost, cem, config).unwrap();
//!
//! let stage_cost = QuadraticCost::new(q, r, None).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let run = simulate(&plant, &stage_cost, &mut mpc, &[1.0, 0.0], 100, &mut rng).unwrap();
//! let ratio = run.cost() / lqr.cost(&[1.0, 0.0]).unwrap();
//! assert!(ratio > 1.0 && ratio < 1.02, "{ratio}");
//! ```
//!
//! ## Features
//!
//! - `parallel`: rollouts and noise are computed block by block by the planning thread
//!   and helpers on rayon's threads that stay awake between a plan's loops ([`team`]).
//!   The blocks and their seeds do not depend on the number of threads, so a seed gives
//!   the same plans with any number of threads, and with or without the feature.
//! - `serde`: `Serialize` / `Deserialize` on configurations, LQR solutions and
//!   trajectories.

#![deny(unsafe_code)]
#![deny(missing_docs)]

pub mod agent;
pub mod cem;
pub mod learned;
pub mod lqr;
pub mod mpc;
pub mod mppi;
pub mod noise;
pub mod rollout;
pub mod shooting;
pub mod simulate;
pub mod team;

pub use agent::{
    Agent, AgentConfig, AgentState, ControlTask, Episode, EpisodeObserver, EpisodeRecord,
    ModelEvaluator, Planning,
};
pub use cem::{ShootingCem, ShootingCemConfig};
pub use learned::{LearnedConfig, LearnedDynamics, Sampling};
pub use lqr::{FiniteHorizonLqr, LinearDynamics, LinearPolicy, Lqr, LqrConfig, finite_horizon};
pub use mpc::{Mpc, MpcConfig, PlanStats, Spread, Tail};
pub use mppi::{Mppi, MppiConfig, mppi_weights};
pub use noise::NoiseRng;
pub use rollout::{Evaluator, ParticleConfig, ParticleRollout, Rollout, TrajectorySampling};
pub use shooting::{RandomShooting, RandomShootingConfig, ShootingSampler};
pub use simulate::{Trajectory, simulate, simulate_sampled};

/// The example of `README.md`, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

#[cfg(doc)]
use mbrl_core::{
    control::{Cost, Dynamics, SampledDynamics},
    optim::AskTell,
};
