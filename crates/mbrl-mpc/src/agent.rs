//! The model-based loop: learn the dynamics from the agent's own data, plan through them,
//! act, refit.
//!
//! An [`Agent`] repeats, episode after episode (PETS: Chua, Calandra, McAllister &
//! Levine, *Deep reinforcement learning in a handful of trials using probabilistic
//! dynamics models*, NeurIPS 2018, Algorithm 1):
//!
//! ```text
//!     D <- transitions of `random_episodes` episodes with uniformly random actions
//!     for each later episode:
//!         fit the model  s' - s ~ N(m(s, a), v(s, a))  on all of D      (LearnedDynamics)
//!         for t = 0..T-1:
//!             a_t = argmin_U  E[ sum_{k<H} c(s_k, u_k) ]  through the model, first action
//!                   (MPC: CEM or MPPI, particles with TS-infinity / TS1, mean or
//!                    mean + beta * std of the particles' costs)
//!             s_{t+1} = the environment's step
//!         D <- D + the episode's transitions
//! ```
//!
//! The cost `c` is known (as in PETS); only the dynamics are learned. The data is every
//! transition so far (`(s, a) -> s' - s`, [`mbrl_core::replay::dynamics_dataset`]); each
//! episode records its return, the one-step error of the model it planned with on the
//! transitions it met, the size of the data and the wall time of fitting and acting
//! ([`EpisodeRecord`]), and an [`EpisodeObserver`] sees each episode as it ends (and may
//! stop the run).
//!
//! **Planning** ([`Planning`]): deterministic rollouts through the model's mean, or
//! particles sampled from its predictive distribution ([`ParticleConfig`]: `P` particles
//! per candidate, TS-infinity or TS1 for ensembles, risk `beta`). The optimizer is any
//! [`AskTell`] ([`crate::cem::ShootingCem`], [`crate::mppi::Mppi`], `mbrl-optim`'s CEM);
//! the agent builds a fresh [`Mpc`] around each newly fitted model.
//!
//! **Randomness and resuming.** The agent draws one seed from the caller's generator when
//! it is made; episode `k` then runs on a generator derived from that seed and `k` (the
//! fit, the random actions, the planning noise and the environment's noise all draw from
//! it). An agent's whole state is an [`AgentState`] (configuration, model, data, history,
//! seed), which serialises with the `serde` feature; [`Agent::from_state`] resumes from it
//! with the same cost and optimizer, and the episodes that follow are those the agent
//! would have run without stopping.
//!
//! **The environment** is any [`Mdp`] over `Vec<f64>` states and actions; [`ControlTask`]
//! makes one of a [`Dynamics`] and a [`Cost`] (reward `-c(s, a)`, a fixed start, optional
//! Gaussian process noise).
//!
//! ```
//! use mbrl_core::control::{Bounds, QuadraticCost};
//! use mbrl_mpc::agent::{Agent, AgentConfig, ControlTask, Planning};
//! use mbrl_mpc::cem::{ShootingCem, ShootingCemConfig};
//! use mbrl_mpc::lqr::LinearDynamics;
//! use mbrl_mpc::mpc::MpcConfig;
//! use mbrl_uncertainty::blr::BlrConfig;
//! use mbrl_uncertainty::features::IdentityBias;
//!
//! // A double integrator (dt = 0.1), |u| <= 1, from x = (1, 0): one random episode, then
//! // MPC through a linear model learned from it.
//! let bounds = Bounds::uniform(1, -1.0, 1.0).unwrap();
//! let plant = LinearDynamics::new(vec![1.0, 0.1, 0.0, 1.0], vec![0.005, 0.1]).unwrap()
//!     .with_bounds(bounds.clone()).unwrap();
//! let cost = QuadraticCost::diagonal(&[1.0, 1.0], &[0.1]).unwrap();
//! let task = ControlTask::new(plant, cost.clone(), vec![1.0, 0.0]).unwrap();
//! let config = AgentConfig {
//!     episode_steps: 40,
//!     mpc: MpcConfig { horizon: 15, ..MpcConfig::default() },
//!     planning: Planning::Mean,
//!     ..AgentConfig::default()
//! };
//! let cem = ShootingCem::new(15, ShootingCemConfig { population: 100, elites: 10,
//!                                                    ..ShootingCemConfig::default() }).unwrap();
//! let model = BlrConfig::new(IdentityBias::new()).build().unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let mut agent = Agent::new(config, 2, bounds, model, cost, cem, &mut rng).unwrap();
//! let random = agent.run_episode(&task).unwrap();
//! let planned = agent.run_episode(&task).unwrap();
//! assert!(random.record.random && !planned.record.random);
//! assert!(planned.record.total_return > random.record.total_return);
//! assert!(planned.record.one_step_rmse.unwrap() < 1e-6); // a linear model of linear data
//! ```

use std::time::Instant;

use mbrl_core::control::{Bounds, Cost, Dynamics};
use mbrl_core::data::Dataset;
use mbrl_core::error::{
    Error, Result, check_all_finite, check_at_least, check_dim, check_non_negative,
};
use mbrl_core::mdp::{Mdp, Step};
use mbrl_core::model::ProbabilisticRegressor;
use mbrl_core::optim::{AskTell, BlockAsk, Control, NoObserver};
use mbrl_core::policy::{Policy, rollout};
use mbrl_core::replay::Transition;
use mbrl_core::seed::rng_from_seed;
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use crate::learned::{LearnedConfig, LearnedDynamics};
use crate::mpc::{Mpc, MpcConfig};
use crate::rollout::{Evaluator, ParticleConfig, ParticleRollout, Rollout};

/// A transition of continuous states and actions.
pub type ControlTransition = Transition<Vec<f64>, Vec<f64>>;

/// How the agent's controller scores a candidate action sequence through the model.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Planning {
    /// One deterministic rollout through the model's mean ([`Dynamics::step_batch`]).
    Mean,
    /// Particles sampled from the model ([`sample_step_batch`]): the mean (or
    /// `mean + beta * std`) of their costs.
    ///
    /// [`sample_step_batch`]: mbrl_core::control::SampledDynamics::sample_step_batch
    Particles(ParticleConfig),
}

impl Default for Planning {
    /// `Particles(ParticleConfig::default())`: 20 particles, TS-infinity, risk 0 (PETS).
    fn default() -> Self {
        Planning::Particles(ParticleConfig::default())
    }
}

/// The configuration of an [`Agent`]; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AgentConfig {
    /// Episodes with uniformly random actions before the first fit. Default: 1.
    pub random_episodes: usize,
    /// Steps per episode `T` (fewer if the environment ends it). Default: 200.
    pub episode_steps: usize,
    /// The controller (horizon, iterations per plan, warm start, spreads; the action
    /// bounds default to the agent's). Default: [`MpcConfig::default`] (`H = 20`, 5
    /// iterations).
    pub mpc: MpcConfig,
    /// Mean or particle rollouts. Default: 20 particles, TS-infinity, risk 0.
    pub planning: Planning,
    /// The learned model's normalisation, target, angles and sampling. Default:
    /// [`LearnedConfig::default`].
    pub learned: LearnedConfig,
}

impl Default for AgentConfig {
    fn default() -> Self {
        AgentConfig {
            random_episodes: 1,
            episode_steps: 200,
            mpc: MpcConfig::default(),
            planning: Planning::default(),
            learned: LearnedConfig::default(),
        }
    }
}

/// Scores candidates through a learned model: by its mean or by particles. The
/// evaluator of the agent's controller.
#[derive(Debug, Clone)]
pub enum ModelEvaluator<M, C> {
    /// Deterministic rollouts of the mean.
    Mean(Rollout<LearnedDynamics<M>, C>),
    /// Particle rollouts.
    Particles(ParticleRollout<LearnedDynamics<M>, C>),
}

impl<M, C> ModelEvaluator<M, C>
where
    M: ProbabilisticRegressor,
    C: Cost,
{
    /// The evaluator of `planning` for `model` under `cost`.
    ///
    /// # Errors
    /// An invalid particle configuration (0 particles, a non-finite risk).
    pub fn new(model: LearnedDynamics<M>, cost: C, planning: &Planning) -> Result<Self> {
        Ok(match planning {
            Planning::Mean => ModelEvaluator::Mean(Rollout::new(model, cost)),
            Planning::Particles(p) => {
                ModelEvaluator::Particles(ParticleRollout::new(model, cost, p.clone())?)
            }
        })
    }

    /// The model planned with.
    pub fn model(&self) -> &LearnedDynamics<M> {
        match self {
            ModelEvaluator::Mean(r) => r.dynamics(),
            ModelEvaluator::Particles(r) => r.dynamics(),
        }
    }
}

impl<M, C> Evaluator for ModelEvaluator<M, C>
where
    M: ProbabilisticRegressor + Sync,
    C: Cost + Sync,
{
    fn state_dim(&self) -> usize {
        match self {
            ModelEvaluator::Mean(r) => r.state_dim(),
            ModelEvaluator::Particles(r) => r.state_dim(),
        }
    }

    fn action_dim(&self) -> usize {
        match self {
            ModelEvaluator::Mean(r) => r.action_dim(),
            ModelEvaluator::Particles(r) => r.action_dim(),
        }
    }

    fn action_bounds(&self) -> Option<&Bounds> {
        match self {
            ModelEvaluator::Mean(r) => r.action_bounds(),
            ModelEvaluator::Particles(r) => r.action_bounds(),
        }
    }

    fn prepare(&mut self, population: usize, horizon: usize) -> Result<()> {
        match self {
            ModelEvaluator::Mean(r) => r.prepare(population, horizon),
            ModelEvaluator::Particles(r) => r.prepare(population, horizon),
        }
    }

    fn horizon(&self) -> usize {
        match self {
            ModelEvaluator::Mean(r) => r.horizon(),
            ModelEvaluator::Particles(r) => r.horizon(),
        }
    }

    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        population: &mut [f64],
        bounds: Option<&Bounds>,
        costs: &mut [f64],
        rng: &mut R,
    ) {
        match self {
            ModelEvaluator::Mean(r) => r.evaluate(state, population, bounds, costs, rng),
            ModelEvaluator::Particles(r) => r.evaluate(state, population, bounds, costs, rng),
        }
    }

    fn fill_and_evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        population: &mut [f64],
        fill: &dyn BlockAsk,
        bounds: Option<&Bounds>,
        costs: &mut [f64],
        rng: &mut R,
    ) {
        match self {
            ModelEvaluator::Mean(r) => {
                r.fill_and_evaluate(state, population, fill, bounds, costs, rng)
            }
            ModelEvaluator::Particles(r) => {
                r.fill_and_evaluate(state, population, fill, bounds, costs, rng)
            }
        }
    }
}

/// A control problem as an [`Mdp`]: `dynamics` and `cost` from a fixed start, reward
/// `-c(s, u)`, actions clipped into the dynamics' bounds (the plant saturates), and
/// optional Gaussian process noise `N(0, sigma^2)` added to every coordinate of the next
/// state. Never terminal.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ControlTask<D, C> {
    dynamics: D,
    cost: C,
    start: Vec<f64>,
    noise_std: f64,
}

impl<D: Dynamics, C: Cost> ControlTask<D, C> {
    /// The task of `dynamics` and `cost`, every episode starting at `start`.
    ///
    /// # Errors
    /// A start of the wrong dimension or not finite.
    pub fn new(dynamics: D, cost: C, start: Vec<f64>) -> Result<Self> {
        check_dim("start", dynamics.state_dim(), start.len())?;
        check_all_finite("start", &start)?;
        Ok(ControlTask {
            dynamics,
            cost,
            start,
            noise_std: 0.0,
        })
    }

    /// The same task with process noise of standard deviation `sigma` on every state
    /// coordinate.
    ///
    /// # Errors
    /// A negative or non-finite `sigma`.
    pub fn with_noise(mut self, sigma: f64) -> Result<Self> {
        check_non_negative("noise_std", sigma)?;
        self.noise_std = sigma;
        Ok(self)
    }

    /// The dynamics.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// The cost.
    pub fn cost(&self) -> &C {
        &self.cost
    }

    /// The start of every episode.
    pub fn start(&self) -> &[f64] {
        &self.start
    }
}

impl<D: Dynamics, C: Cost> Mdp for ControlTask<D, C> {
    type State = Vec<f64>;
    type Action = Vec<f64>;

    fn initial_state<R: Rng + ?Sized>(&self, _rng: &mut R) -> Vec<f64> {
        self.start.clone()
    }

    /// One step: clip, pay, step, add noise (`state_dim` normal draws, none without
    /// noise).
    fn step<R: Rng + ?Sized>(
        &self,
        state: &Vec<f64>,
        action: &Vec<f64>,
        rng: &mut R,
    ) -> Step<Vec<f64>> {
        let mut u = action.clone();
        if let Some(b) = self.dynamics.action_bounds() {
            b.clip(&mut u);
        }
        let reward = -self.cost.stage_cost(state, &u);
        let mut next = vec![0.0; self.dynamics.state_dim()];
        self.dynamics.step(state, &u, &mut next);
        if self.noise_std > 0.0 {
            for x in &mut next {
                let z: f64 = rng.sample(StandardNormal);
                *x += self.noise_std * z;
            }
        }
        Step {
            next,
            reward,
            terminal: false,
        }
    }
}

/// What one episode of the loop did.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EpisodeRecord {
    /// The episode's index, from 0.
    pub episode: usize,
    /// `true` if the actions were random (no model yet).
    pub random: bool,
    /// Steps taken.
    pub steps: usize,
    /// The sum of the rewards (`-` the sum of the stage costs for a [`ControlTask`]).
    pub total_return: f64,
    /// The root mean square one-step error of the model planned with, on this episode's
    /// transitions, in state units ([`LearnedDynamics::one_step_rmse`]); `None` for a
    /// random episode.
    pub one_step_rmse: Option<f64>,
    /// Transitions in the data after this episode.
    pub data_size: usize,
    /// Wall time of the fit before the episode, in seconds (0 for a random episode).
    pub fit_seconds: f64,
    /// Wall time of acting (planning and stepping), in seconds.
    pub act_seconds: f64,
}

/// An episode: its record and its transitions.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Episode {
    /// What the episode did.
    pub record: EpisodeRecord,
    /// The transitions, in order.
    pub transitions: Vec<ControlTransition>,
}

impl Episode {
    /// The states visited after each step (`s_1..s_T`), in order.
    pub fn next_states(&self) -> impl Iterator<Item = &[f64]> + '_ {
        self.transitions.iter().map(|t| t.next_state.as_slice())
    }
}

/// Sees each episode of [`Agent::run`] as it ends: for progress reports, learning curves,
/// or stopping once a goal is reached. Closures `FnMut(&Episode) -> Control` are
/// observers, and so is [`NoObserver`].
pub trait EpisodeObserver {
    /// Called after each episode.
    fn observe(&mut self, episode: &Episode) -> Control;
}

impl<F: FnMut(&Episode) -> Control> EpisodeObserver for F {
    fn observe(&mut self, episode: &Episode) -> Control {
        self(episode)
    }
}

impl EpisodeObserver for NoObserver {
    fn observe(&mut self, _: &Episode) -> Control {
        Control::Continue
    }
}

/// Everything an [`Agent`] has learned and needs to go on: configuration, model, data,
/// history and seed. Serialises with the `serde` feature; [`Agent::from_state`] resumes.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AgentState<M> {
    config: AgentConfig,
    state_dim: usize,
    bounds: Bounds,
    model: LearnedDynamics<M>,
    data: Dataset,
    history: Vec<EpisodeRecord>,
    seed: u64,
}

impl<M> AgentState<M> {
    /// The configuration.
    pub fn config(&self) -> &AgentConfig {
        &self.config
    }

    /// The learned model.
    pub fn model(&self) -> &LearnedDynamics<M> {
        &self.model
    }

    /// Every transition so far, as `(s, a) -> s' - s`.
    pub fn data(&self) -> &Dataset {
        &self.data
    }

    /// The records of the episodes so far.
    pub fn history(&self) -> &[EpisodeRecord] {
        &self.history
    }

    /// The seed episodes derive their generators from.
    pub fn seed(&self) -> u64 {
        self.seed
    }
}

/// The model-based agent; see the [module docs](self).
///
/// `M` is the regressor of the dynamics, `C` the (known) cost planned with, `O` the
/// optimizer of the action sequences. It is a [`Policy`]: random actions until a model
/// is fitted, then MPC through it.
#[derive(Debug, Clone)]
pub struct Agent<M, C, O> {
    state: AgentState<M>,
    cost: C,
    optimizer: O,
    controller: Option<Mpc<ModelEvaluator<M, C>, O>>,
    acting_randomly: bool,
}

/// SplitMix64: the seed of episode `k`.
fn episode_seed(seed: u64, k: usize) -> u64 {
    let mut z = seed
        ^ (k as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl<M, C, O> Agent<M, C, O>
where
    M: ProbabilisticRegressor + Clone + Sync,
    C: Cost + Clone + Sync,
    O: AskTell + Clone,
{
    /// An agent for states of `state_dim` coordinates and actions in `bounds`, learning
    /// with `model`, planning under `cost` with `optimizer` (of dimension
    /// `horizon * action_dim`). Draws the agent's seed from `rng`.
    ///
    /// # Errors
    /// `episode_steps` of 0; a state dimension of 0; bounds that are not finite while
    /// `random_episodes > 0` (random actions are drawn uniformly in them); an invalid
    /// learned-model or particle configuration (0 particles), a regressor with 0 members;
    /// or a controller configuration that [`Mpc::from_evaluator`] refuses (a horizon of 0,
    /// an optimizer of the wrong dimension).
    #[allow(clippy::too_many_arguments)]
    pub fn new<R: Rng + ?Sized>(
        config: AgentConfig,
        state_dim: usize,
        bounds: Bounds,
        model: M,
        cost: C,
        optimizer: O,
        rng: &mut R,
    ) -> Result<Self> {
        let model = LearnedDynamics::new(model, state_dim, bounds.dim(), config.learned.clone())?
            .with_bounds(bounds.clone())?;
        let data = Dataset::with_dims(state_dim + bounds.dim(), state_dim)?;
        let state = AgentState {
            config,
            state_dim,
            bounds,
            model,
            data,
            history: Vec::new(),
            seed: rng.random::<u64>(),
        };
        Agent::from_state(state, cost, optimizer)
    }

    /// An agent for the state dimension and action bounds of `env`.
    ///
    /// # Errors
    /// An `env` without action bounds, or see [`Agent::new`].
    pub fn for_dynamics<D: Dynamics + ?Sized, R: Rng + ?Sized>(
        config: AgentConfig,
        env: &D,
        model: M,
        cost: C,
        optimizer: O,
        rng: &mut R,
    ) -> Result<Self> {
        let bounds = env.action_bounds().cloned().ok_or_else(|| {
            Error::invalid(
                "bounds",
                "none",
                "the environment has no action bounds; give them to Agent::new",
            )
        })?;
        Agent::new(config, env.state_dim(), bounds, model, cost, optimizer, rng)
    }

    /// Resumes from a saved state with the cost and optimizer the agent had.
    ///
    /// # Errors
    /// As [`Agent::new`], and data of other dimensions than the state's.
    pub fn from_state(state: AgentState<M>, cost: C, optimizer: O) -> Result<Self> {
        let c = &state.config;
        check_at_least("episode_steps", c.episode_steps, 1)?;
        check_at_least("state_dim", state.state_dim, 1)?;
        c.learned.validate(state.state_dim)?;
        if let Planning::Particles(p) = &c.planning {
            p.validate()?;
        }
        if c.random_episodes > 0 {
            for (lo, hi) in state.bounds.lower().iter().zip(state.bounds.upper()) {
                if !(lo.is_finite() && hi.is_finite()) {
                    return Err(Error::invalid(
                        "bounds",
                        format!("[{lo}, {hi}]"),
                        "random episodes draw actions uniformly in the bounds, which must be finite",
                    ));
                }
            }
        }
        let (n, m) = (state.state_dim, state.bounds.dim());
        check_dim("dataset state dimension", n, state.data.output_dim())?;
        check_dim(
            "dataset input dimension (state + action)",
            n + m,
            state.data.input_dim(),
        )?;
        let mut agent = Agent {
            state,
            cost,
            optimizer,
            controller: None,
            acting_randomly: false,
        };
        // Validate the controller's configuration now (with the model as it is).
        let controller = agent.build_controller()?;
        if agent.state.model.is_fitted() {
            agent.controller = Some(controller);
        }
        Ok(agent)
    }

    fn build_controller(&self) -> Result<Mpc<ModelEvaluator<M, C>, O>> {
        let c = &self.state.config;
        let mut mpc = c.mpc.clone();
        if mpc.bounds.is_none() {
            mpc.bounds = Some(self.state.bounds.clone());
        }
        let evaluator =
            ModelEvaluator::new(self.state.model.clone(), self.cost.clone(), &c.planning)?;
        Mpc::from_evaluator(evaluator, self.optimizer.clone(), mpc)
    }

    /// The agent's state (to save it).
    pub fn state(&self) -> &AgentState<M> {
        &self.state
    }

    /// The agent's state, consuming the agent.
    pub fn into_state(self) -> AgentState<M> {
        self.state
    }

    /// The learned model.
    pub fn model(&self) -> &LearnedDynamics<M> {
        &self.state.model
    }

    /// Every transition so far, as `(s, a) -> s' - s`.
    pub fn data(&self) -> &Dataset {
        &self.state.data
    }

    /// The records of the episodes so far.
    pub fn history(&self) -> &[EpisodeRecord] {
        &self.state.history
    }

    /// The controller planning through the current model, once one is fitted.
    pub fn controller(&self) -> Option<&Mpc<ModelEvaluator<M, C>, O>> {
        self.controller.as_ref()
    }

    /// The state dimension.
    pub fn state_dim(&self) -> usize {
        self.state.state_dim
    }

    /// The action dimension.
    pub fn action_dim(&self) -> usize {
        self.state.bounds.dim()
    }

    /// Appends transitions to the data (from another agent, a demonstration, a log).
    ///
    /// # Errors
    /// A state, action or next state of the wrong dimension, or a value that is not
    /// finite (the message names which and where); nothing is appended then.
    pub fn add_transitions(&mut self, transitions: &[ControlTransition]) -> Result<()> {
        let (n, m) = (self.state_dim(), self.action_dim());
        for t in transitions {
            check_dim("transition state dimension", n, t.state.len())?;
            check_dim("transition action dimension", m, t.action.len())?;
            check_dim("transition next_state dimension", n, t.next_state.len())?;
            check_all_finite("transition state", &t.state)?;
            check_all_finite("transition action", &t.action)?;
            check_all_finite("transition next_state", &t.next_state)?;
        }
        let mut row = vec![0.0; n + m];
        let mut delta = vec![0.0; n];
        for t in transitions {
            row[..n].copy_from_slice(&t.state);
            row[n..].copy_from_slice(&t.action);
            for ((d, a), b) in delta.iter_mut().zip(&t.next_state).zip(&t.state) {
                *d = a - b;
            }
            self.state.data.push(&row, &delta)?;
        }
        Ok(())
    }

    /// Appends a dataset of `(s, a) -> s' - s` rows to the data.
    ///
    /// # Errors
    /// A dataset whose state dimension (its targets) or input dimension (state plus
    /// action) does not match the agent's.
    pub fn add_dataset(&mut self, data: &Dataset) -> Result<()> {
        let (n, m) = (self.state_dim(), self.action_dim());
        check_dim("dataset state dimension", n, data.output_dim())?;
        check_dim(
            "dataset input dimension (state + action)",
            n + m,
            data.input_dim(),
        )?;
        self.state.data.extend(data)
    }

    /// Fits the model on all the data and builds a controller around it; returns the
    /// wall time of the fit in seconds.
    ///
    /// # Errors
    /// No data yet, or an error of the regressor.
    pub fn fit<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<f64> {
        if self.state.data.is_empty() {
            return Err(Error::Empty {
                name: "data (run a random episode or add transitions first)",
            });
        }
        self.controller = None;
        let t0 = Instant::now();
        self.state.model.fit(&self.state.data, rng)?;
        let seconds = t0.elapsed().as_secs_f64();
        self.controller = Some(self.build_controller()?);
        Ok(seconds)
    }

    /// Runs the next episode on `task` (random if fewer than `random_episodes` have run,
    /// otherwise fit, then plan through the model), appends its transitions to the data
    /// and records it.
    ///
    /// # Errors
    /// A task state or action of another dimension than the agent's, a transition that
    /// is not finite (the environment diverged), or an error of the fit or of planning.
    pub fn run_episode<T>(&mut self, task: &T) -> Result<Episode>
    where
        T: Mdp<State = Vec<f64>, Action = Vec<f64>> + ?Sized,
    {
        let k = self.state.history.len();
        let mut rng = rng_from_seed(episode_seed(self.state.seed, k));
        let random = k < self.state.config.random_episodes;
        let fit_seconds = if random { 0.0 } else { self.fit(&mut rng)? };
        self.acting_randomly = random;
        let t0 = Instant::now();
        let steps = self.state.config.episode_steps;
        let transitions = rollout(task, self, steps, &mut rng);
        self.acting_randomly = false;
        let transitions = transitions?;
        let act_seconds = t0.elapsed().as_secs_f64();
        self.add_transitions(&transitions)?;
        let one_step_rmse = if random || transitions.is_empty() {
            None
        } else {
            let data = mbrl_core::replay::dynamics_dataset(
                &transitions,
                mbrl_core::replay::DynamicsTarget::Delta,
            )?;
            Some(self.state.model.one_step_rmse(&data)?)
        };
        let record = EpisodeRecord {
            episode: k,
            random,
            steps: transitions.len(),
            total_return: transitions.iter().map(|t| t.reward).sum(),
            one_step_rmse,
            data_size: self.state.data.len(),
            fit_seconds,
            act_seconds,
        };
        self.state.history.push(record.clone());
        Ok(Episode {
            record,
            transitions,
        })
    }

    /// Runs episodes until `episodes` have run in all (counting those before), or until
    /// `observer` stops; returns the records of the episodes run by this call.
    ///
    /// # Errors
    /// As [`Agent::run_episode`].
    pub fn run<T, Ob>(
        &mut self,
        task: &T,
        episodes: usize,
        observer: &mut Ob,
    ) -> Result<Vec<EpisodeRecord>>
    where
        T: Mdp<State = Vec<f64>, Action = Vec<f64>> + ?Sized,
        Ob: EpisodeObserver + ?Sized,
    {
        let mut out = Vec::new();
        while self.state.history.len() < episodes {
            let episode = self.run_episode(task)?;
            out.push(episode.record.clone());
            if observer.observe(&episode) == Control::Stop {
                break;
            }
        }
        Ok(out)
    }

    fn act_into<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        action: &mut [f64],
        rng: &mut R,
    ) -> Result<()> {
        check_dim("state", self.state_dim(), state.len())?;
        check_all_finite("state", state)?;
        if self.acting_randomly || !self.state.model.is_fitted() {
            let b = &self.state.bounds;
            for ((a, lo), hi) in action.iter_mut().zip(b.lower()).zip(b.upper()) {
                *a = if lo < hi {
                    rng.random_range(*lo..*hi)
                } else {
                    *lo
                };
            }
            if !b.contains(action) {
                return Err(Error::invalid(
                    "bounds",
                    "infinite",
                    "random actions need finite bounds",
                ));
            }
            return Ok(());
        }
        if self.controller.is_none() {
            self.controller = Some(self.build_controller()?);
        }
        let mpc = self.controller.as_mut().expect("just built");
        mpc.act_into(state, action, rng)
    }
}

impl<M, C, O> Policy<[f64]> for Agent<M, C, O>
where
    M: ProbabilisticRegressor + Clone + Sync,
    C: Cost + Clone + Sync,
    O: AskTell + Clone,
{
    type Action = Vec<f64>;

    /// A random action in the bounds while no model is fitted (or during a random
    /// episode), otherwise the first action of the plan through the model.
    fn act<R: Rng + ?Sized>(&mut self, state: &[f64], rng: &mut R) -> Result<Vec<f64>> {
        let mut a = vec![0.0; self.action_dim()];
        self.act_into(state, &mut a, rng)?;
        Ok(a)
    }

    fn reset(&mut self) {
        if let Some(c) = &mut self.controller {
            c.reset_plan();
        }
    }
}

impl<M, C, O> Policy<Vec<f64>> for Agent<M, C, O>
where
    M: ProbabilisticRegressor + Clone + Sync,
    C: Cost + Clone + Sync,
    O: AskTell + Clone,
{
    type Action = Vec<f64>;

    fn act<R: Rng + ?Sized>(&mut self, state: &Vec<f64>, rng: &mut R) -> Result<Vec<f64>> {
        Policy::<[f64]>::act(self, state.as_slice(), rng)
    }

    fn reset(&mut self) {
        Policy::<[f64]>::reset(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episode_seeds_differ_and_repeat() {
        let a: Vec<u64> = (0..64).map(|k| episode_seed(7, k)).collect();
        let mut s = a.clone();
        s.sort_unstable();
        s.dedup();
        assert_eq!(s.len(), 64);
        assert_eq!(a[3], episode_seed(7, 3));
        assert_ne!(episode_seed(7, 0), episode_seed(8, 0));
    }
}
