//! Rollouts: the cost of every action sequence of a population under a model.
//!
//! A shooting planner scores a population of `N` candidate sequences
//! `U_k = (u_{k,0}, ..., u_{k,H-1})` from the current state `x_0` by rolling the model
//! forward,
//!
//! ```text
//!     x_{k,t+1} = f(x_{k,t}, u_{k,t}),      J(U_k) = sum_{t<H} c(x_{k,t}, u_{k,t}) + c_T(x_{k,H}),
//! ```
//!
//! with the stage cost `c` and terminal cost `c_T` of a [`Cost`]. An [`Evaluator`] does
//! this for a whole population; the controller ([`crate::mpc::Mpc`]) is generic over it.
//! Two are provided:
//!
//! - [`Rollout`]: a deterministic [`Dynamics`] (the true model of a simulator, or the mean
//!   of a learned one).
//! - [`ParticleRollout`]: a stochastic or learned [`SampledDynamics`]. Each candidate is
//!   rolled out by `P` particles that sample their next states; the candidate's cost is
//!   the mean of the particles' costs, or the risk-sensitive `mean + beta * std`
//!   (`beta > 0` is cautious, `beta < 0` optimistic). For an ensemble of `B` members,
//!   trajectory sampling (Chua et al., *Deep reinforcement learning in a handful of
//!   trials using probabilistic dynamics models*, NeurIPS 2018) either keeps one member
//!   per particle for the whole horizon ([`TrajectorySampling::Infinity`], TS-infinity)
//!   or draws a member per particle at every step ([`TrajectorySampling::PerStep`], TS1).
//!
//! **Batched, allocation-free.** The population is cut into blocks of [`BLOCK`]
//! candidates. Within a block the rollout is time-major: at each step the actions of all
//! the block's rows are gathered and the model is stepped once on the whole block
//! ([`Dynamics::step_batch`] / [`SampledDynamics::sample_step_batch`]), which is what a
//! learned model wants (one batched prediction per step). Every buffer is sized once
//! ([`Evaluator::prepare`]); evaluating allocates nothing. With the `parallel` feature the
//! blocks run on the planning thread's [team]. The blocks, and the seed of each block's
//! noise (drawn from the caller's generator before the work is split), do not depend on
//! the number of threads, so the costs are bitwise the same with any number of threads,
//! and with or without the feature. A population prepared by
//! [`AskTell::ask_blocks`](mbrl_core::optim::AskTell::ask_blocks) is written block by
//! block just before each block's rollout ([`Evaluator::fill_and_evaluate`]).
//!
//! ```
//! use mbrl_core::control::{Dynamics, QuadraticCost};
//! use mbrl_mpc::rollout::{Evaluator, Rollout};
//!
//! /// x' = x + u.
//! struct Integrator;
//! impl Dynamics for Integrator {
//!     fn state_dim(&self) -> usize { 1 }
//!     fn action_dim(&self) -> usize { 1 }
//!     fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) { next[0] = x[0] + u[0]; }
//! }
//!
//! let cost = QuadraticCost::diagonal(&[1.0], &[0.0]).unwrap();
//! let mut rollout = Rollout::new(Integrator, cost);
//! rollout.prepare(2, 2).unwrap();
//! // Two sequences of two actions from x0 = 1: (-1, 0) costs 1 + 0, (1, 1) costs 1 + 4.
//! let mut costs = [0.0; 2];
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! rollout.evaluate(&[1.0], &mut [-1.0, 0.0, 1.0, 1.0], None, &mut costs, &mut rng);
//! assert_eq!(costs, [1.0, 5.0]);
//! ```

use mbrl_core::control::{Bounds, Cost, Dynamics, SampledDynamics};
use mbrl_core::error::{Error, Result, check_at_least, check_finite};
use mbrl_core::optim::BlockAsk;
use rand::Rng;

use crate::noise::{NoiseRng, fill_all};
use crate::team::{self, ChunksMut, Items, LineBuf};

/// The number of candidate sequences per block of work (the unit of batching and of
/// parallelism; fixed, so results do not depend on the number of threads).
pub const BLOCK: usize = 64;

/// Scores a population of action sequences from a state: see the [module docs](self).
///
/// A population is `n` rows of `horizon * action_dim` actions (row-major, time-major
/// within a row: `u_{k,t}` is at `k * horizon * action_dim + t * action_dim`).
pub trait Evaluator {
    /// The dimension of a state.
    fn state_dim(&self) -> usize;

    /// The dimension of an action.
    fn action_dim(&self) -> usize;

    /// The box the model's actions must stay in, if it has one.
    fn action_bounds(&self) -> Option<&Bounds>;

    /// Sizes the buffers for populations of up to `population` sequences of `horizon`
    /// steps. May allocate; [`Evaluator::evaluate`] must not.
    ///
    /// # Errors
    /// A population or horizon of 0.
    fn prepare(&mut self, population: usize, horizon: usize) -> Result<()>;

    /// The horizon the buffers were prepared for.
    fn horizon(&self) -> usize;

    /// Clips every action of `population` into `bounds` (if given; in place, so that
    /// the optimizer is told the sequences that were evaluated) and writes the cost of
    /// each row into `costs` (one per row), starting every rollout at `state`. Costs may
    /// be NaN or infinite when the model is; the planner ranks those last.
    ///
    /// The caller guarantees `state.len() == state_dim()`, bounds of dimension
    /// `action_dim()`, at most the prepared number of rows, and
    /// `population.len() == costs.len() * horizon() * action_dim()`.
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        population: &mut [f64],
        bounds: Option<&Bounds>,
        costs: &mut [f64],
        rng: &mut R,
    );

    /// Writes the population with `fill` (a population prepared by
    /// [`AskTell::ask_blocks`](mbrl_core::optim::AskTell::ask_blocks)) and evaluates it
    /// as [`Evaluator::evaluate`] does, with the same costs. The evaluators of this crate
    /// write each block of [`BLOCK`] rows just before they roll it out, on the same
    /// thread, where it is still in cache; this default writes the whole population
    /// first.
    fn fill_and_evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        population: &mut [f64],
        fill: &dyn BlockAsk,
        bounds: Option<&Bounds>,
        costs: &mut [f64],
        rng: &mut R,
    ) {
        fill_all(population, self.horizon() * self.action_dim(), fill);
        self.evaluate(state, population, bounds, costs, rng);
    }
}

/// `fill` when its blocks are the evaluators' ([`BLOCK`] rows), to be written block by
/// block; otherwise the whole population is written now and `None` returned.
fn own_blocks<'f>(
    population: &mut [f64],
    row_len: usize,
    fill: &'f dyn BlockAsk,
) -> Option<&'f dyn BlockAsk> {
    if fill.block_rows() == BLOCK {
        Some(fill)
    } else {
        fill_all(population, row_len, fill);
        None
    }
}

/// The buffers of one block of a deterministic rollout.
#[derive(Debug, Clone, Default)]
struct Scratch {
    states: LineBuf<f64>,
    next: LineBuf<f64>,
    actions: LineBuf<f64>,
    stage: LineBuf<f64>,
}

/// Rollouts of a deterministic [`Dynamics`] under a [`Cost`]; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct Rollout<D, C> {
    dynamics: D,
    cost: C,
    horizon: usize,
    scratch: Vec<Scratch>,
}

impl<D: Dynamics, C: Cost> Rollout<D, C> {
    /// Rollouts of `dynamics` scored by `cost` (buffers are sized by
    /// [`Evaluator::prepare`], which the controller calls).
    pub fn new(dynamics: D, cost: C) -> Self {
        Rollout {
            dynamics,
            cost,
            horizon: 0,
            scratch: Vec::new(),
        }
    }

    /// The model.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// The cost.
    pub fn cost(&self) -> &C {
        &self.cost
    }
}

fn check_sizes(population: usize, horizon: usize) -> Result<()> {
    check_at_least("population", population, 1)?;
    check_at_least("horizon", horizon, 1)
}

/// Clips `v` into `[lo, hi]` (written as compares so that it compiles to `max`/`min`).
#[inline(always)]
fn clip(v: f64, lo: f64, hi: f64) -> f64 {
    let v = if v < lo { lo } else { v };
    if v > hi { hi } else { v }
}

/// Copies `u_t` of every row into `actions` (`rows x m`), clipping it into the box and
/// writing the clipped value back into the population. With `repeat > 1` each row's
/// action is written `repeat` times (the particles of a candidate).
#[inline]
fn gather(
    population: &mut [f64],
    row_len: usize,
    t: usize,
    m: usize,
    bounds: Option<&Bounds>,
    repeat: usize,
    actions: &mut [f64],
) {
    let off = t * m;
    match (m, bounds) {
        (1, b) => {
            let (lo, hi) = b.map_or((f64::NEG_INFINITY, f64::INFINITY), |b| {
                (b.lower()[0], b.upper()[0])
            });
            if repeat == 1 {
                for (a, row) in actions.iter_mut().zip(population.chunks_exact_mut(row_len)) {
                    let v = clip(row[off], lo, hi);
                    row[off] = v;
                    *a = v;
                }
            } else {
                for (block, row) in actions
                    .chunks_exact_mut(repeat)
                    .zip(population.chunks_exact_mut(row_len))
                {
                    let v = clip(row[off], lo, hi);
                    row[off] = v;
                    block.fill(v);
                }
            }
        }
        (_, b) => {
            for (block, row) in actions
                .chunks_exact_mut(repeat * m)
                .zip(population.chunks_exact_mut(row_len))
            {
                let u = &mut row[off..off + m];
                if let Some(b) = b {
                    for ((v, &lo), &hi) in u.iter_mut().zip(b.lower()).zip(b.upper()) {
                        *v = clip(*v, lo, hi);
                    }
                }
                for a in block.chunks_exact_mut(m) {
                    a.copy_from_slice(u);
                }
            }
        }
    }
}

impl<D: Dynamics + Sync, C: Cost + Sync> Evaluator for Rollout<D, C> {
    fn state_dim(&self) -> usize {
        self.dynamics.state_dim()
    }

    fn action_dim(&self) -> usize {
        self.dynamics.action_dim()
    }

    fn action_bounds(&self) -> Option<&Bounds> {
        self.dynamics.action_bounds()
    }

    fn prepare(&mut self, population: usize, horizon: usize) -> Result<()> {
        check_sizes(population, horizon)?;
        let (n, m) = (self.dynamics.state_dim(), self.dynamics.action_dim());
        let rows = population.min(BLOCK);
        self.horizon = horizon;
        self.scratch
            .resize_with(population.div_ceil(BLOCK), Scratch::default);
        for s in &mut self.scratch {
            s.states.resize(rows * n, 0.0);
            s.next.resize(rows * n, 0.0);
            s.actions.resize(rows * m, 0.0);
            s.stage.resize(rows, 0.0);
        }
        Ok(())
    }

    fn horizon(&self) -> usize {
        self.horizon
    }

    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        population: &mut [f64],
        bounds: Option<&Bounds>,
        costs: &mut [f64],
        _rng: &mut R,
    ) {
        self.run(state, population, None, bounds, costs);
    }

    fn fill_and_evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        population: &mut [f64],
        fill: &dyn BlockAsk,
        bounds: Option<&Bounds>,
        costs: &mut [f64],
        _rng: &mut R,
    ) {
        let fill = own_blocks(population, self.horizon * self.dynamics.action_dim(), fill);
        self.run(state, population, fill, bounds, costs);
    }
}

impl<D: Dynamics + Sync, C: Cost + Sync> Rollout<D, C> {
    /// The rollouts of every block, each first written by `fill` if given.
    fn run(
        &mut self,
        state: &[f64],
        population: &mut [f64],
        fill: Option<&dyn BlockAsk>,
        bounds: Option<&Bounds>,
        costs: &mut [f64],
    ) {
        let Rollout {
            dynamics,
            cost,
            horizon,
            scratch,
        } = self;
        let (horizon, m) = (*horizon, dynamics.action_dim());
        let row_len = horizon * m;
        let blocks = costs.len().div_ceil(BLOCK);
        let parts = (
            ChunksMut::new(population, BLOCK * row_len),
            ChunksMut::new(costs, BLOCK),
            ChunksMut::new(&mut scratch[..], 1),
        );
        team::for_each(blocks, parts, |b, (pop, c, s)| {
            if let Some(fill) = fill {
                fill.fill_block(b, pop);
            }
            rollout_block(dynamics, cost, state, horizon, bounds, pop, c, &mut s[0]);
        });
    }
}

/// One block of deterministic rollouts, time-major: per step, gather (and clip) the
/// block's actions, pay the batched stage cost, step the batch.
#[allow(clippy::too_many_arguments)]
fn rollout_block<D: Dynamics, C: Cost>(
    dynamics: &D,
    cost: &C,
    state: &[f64],
    horizon: usize,
    bounds: Option<&Bounds>,
    population: &mut [f64],
    costs: &mut [f64],
    s: &mut Scratch,
) {
    let (n, m) = (dynamics.state_dim(), dynamics.action_dim());
    let rows = costs.len();
    let row_len = horizon * m;
    let (mut states, mut next) = (&mut s.states[..rows * n], &mut s.next[..rows * n]);
    let actions = &mut s.actions[..rows * m];
    let stage = &mut s.stage[..rows];
    for x in states.chunks_exact_mut(n) {
        x.copy_from_slice(state);
    }
    costs.fill(0.0);
    for t in 0..horizon {
        gather(population, row_len, t, m, bounds, 1, actions);
        cost.stage_cost_batch(states, actions, stage);
        for (c, &g) in costs.iter_mut().zip(stage.iter()) {
            *c += g;
        }
        dynamics.step_batch(states, actions, next);
        std::mem::swap(&mut states, &mut next);
    }
    for (c, x) in costs.iter_mut().zip(states.chunks_exact(n)) {
        *c += cost.terminal_cost(x);
    }
}

/// How the particles of an ensemble choose their member; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TrajectorySampling {
    /// TS-infinity: each particle keeps one member for the whole horizon. Particle `p`
    /// of every candidate uses member `(p + s) mod B`, with one random shift `s` per
    /// evaluation: the members share the particles evenly, and every candidate is scored
    /// by the same member assignment (common random numbers, which sharpens the
    /// comparison between candidates).
    #[default]
    Infinity,
    /// TS1: each particle draws a member uniformly at random at every step.
    PerStep,
}

/// The configuration of [`ParticleRollout`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ParticleConfig {
    /// Particles `P` per candidate sequence. Default: 20 (PETS).
    pub particles: usize,
    /// How particles choose ensemble members. Default: TS-infinity.
    pub sampling: TrajectorySampling,
    /// `beta` of the risk-sensitive cost `mean + beta * std` over the particles (the
    /// population standard deviation). Default: 0, the mean.
    pub risk: f64,
}

impl Default for ParticleConfig {
    fn default() -> Self {
        ParticleConfig {
            particles: 20,
            sampling: TrajectorySampling::Infinity,
            risk: 0.0,
        }
    }
}

impl ParticleConfig {
    /// Checks the configuration.
    ///
    /// # Errors
    /// `particles` of 0 or a non-finite `risk`.
    pub fn validate(&self) -> Result<()> {
        check_at_least("particles", self.particles, 1)?;
        check_finite("risk", self.risk)
    }
}

/// The buffers of one block of a particle rollout.
#[derive(Debug, Clone, Default)]
struct ParticleScratch {
    states: LineBuf<f64>,
    next: LineBuf<f64>,
    actions: LineBuf<f64>,
    members: LineBuf<usize>,
    particle_costs: LineBuf<f64>,
    stage: LineBuf<f64>,
}

/// Rollouts of a [`SampledDynamics`] with `P` particles per candidate; see the
/// [module docs](self).
#[derive(Debug, Clone)]
pub struct ParticleRollout<D, C> {
    dynamics: D,
    cost: C,
    config: ParticleConfig,
    horizon: usize,
    scratch: Vec<ParticleScratch>,
    seeds: Vec<u64>,
}

impl<D: SampledDynamics, C: Cost> ParticleRollout<D, C> {
    /// Particle rollouts of `dynamics` scored by `cost`.
    ///
    /// # Errors
    /// An invalid `config` (see [`ParticleConfig::validate`]), or a model that reports 0
    /// members.
    pub fn new(dynamics: D, cost: C, config: ParticleConfig) -> Result<Self> {
        config.validate()?;
        if dynamics.n_members() == 0 {
            return Err(Error::invalid(
                "n_members",
                0,
                "the model must have at least one member",
            ));
        }
        Ok(ParticleRollout {
            dynamics,
            cost,
            config,
            horizon: 0,
            scratch: Vec::new(),
            seeds: Vec::new(),
        })
    }

    /// The model.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// The cost.
    pub fn cost(&self) -> &C {
        &self.cost
    }

    /// The configuration.
    pub fn config(&self) -> &ParticleConfig {
        &self.config
    }
}

impl<D: SampledDynamics + Sync, C: Cost + Sync> Evaluator for ParticleRollout<D, C> {
    fn state_dim(&self) -> usize {
        self.dynamics.state_dim()
    }

    fn action_dim(&self) -> usize {
        self.dynamics.action_dim()
    }

    fn action_bounds(&self) -> Option<&Bounds> {
        self.dynamics.action_bounds()
    }

    fn prepare(&mut self, population: usize, horizon: usize) -> Result<()> {
        check_sizes(population, horizon)?;
        let (n, m) = (self.dynamics.state_dim(), self.dynamics.action_dim());
        let rows = population.min(BLOCK) * self.config.particles;
        self.horizon = horizon;
        let blocks = population.div_ceil(BLOCK);
        self.scratch.resize_with(blocks, ParticleScratch::default);
        for s in &mut self.scratch {
            s.states.resize(rows * n, 0.0);
            s.next.resize(rows * n, 0.0);
            s.actions.resize(rows * m, 0.0);
            s.members.resize(rows, 0);
            s.particle_costs.resize(rows, 0.0);
            s.stage.resize(rows, 0.0);
        }
        self.seeds.resize(blocks, 0);
        Ok(())
    }

    fn horizon(&self) -> usize {
        self.horizon
    }

    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        population: &mut [f64],
        bounds: Option<&Bounds>,
        costs: &mut [f64],
        rng: &mut R,
    ) {
        self.run(state, population, None, bounds, costs, rng);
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
        let fill = own_blocks(population, self.horizon * self.dynamics.action_dim(), fill);
        self.run(state, population, fill, bounds, costs, rng);
    }
}

impl<D: SampledDynamics + Sync, C: Cost + Sync> ParticleRollout<D, C> {
    /// The particle rollouts of every block, each first written by `fill` if given.
    fn run<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        population: &mut [f64],
        fill: Option<&dyn BlockAsk>,
        bounds: Option<&Bounds>,
        costs: &mut [f64],
        rng: &mut R,
    ) {
        let ParticleRollout {
            dynamics,
            cost,
            config,
            horizon,
            scratch,
            seeds,
        } = self;
        let (horizon, m) = (*horizon, dynamics.action_dim());
        let row_len = horizon * m;
        let blocks = costs.len().div_ceil(BLOCK);
        // Everything random is decided here, on the caller's generator, before the
        // blocks are split between threads.
        let shift = NoiseRng::from_rng(rng).index(dynamics.n_members());
        for s in &mut seeds[..blocks] {
            *s = rng.next_u64();
        }
        let config = &*config;
        let parts = (
            ChunksMut::new(population, BLOCK * row_len),
            ChunksMut::new(costs, BLOCK),
            ChunksMut::new(&mut scratch[..], 1),
            Items(&seeds[..blocks]),
        );
        team::for_each(blocks, parts, |b, (pop, c, s, &seed)| {
            if let Some(fill) = fill {
                fill.fill_block(b, pop);
            }
            let mut noise = NoiseRng::seed_from_u64(seed);
            let block = Block {
                state,
                horizon,
                shift,
                bounds,
            };
            particle_block(
                dynamics, cost, config, &block, pop, c, &mut s[0], &mut noise,
            );
        });
    }
}

/// What every block of a particle rollout shares.
struct Block<'a> {
    state: &'a [f64],
    horizon: usize,
    shift: usize,
    bounds: Option<&'a Bounds>,
}

/// One block of particle rollouts: row `k * P + p` is particle `p` of candidate `k`.
#[allow(clippy::too_many_arguments)]
fn particle_block<D: SampledDynamics, C: Cost>(
    dynamics: &D,
    cost: &C,
    config: &ParticleConfig,
    block: &Block<'_>,
    population: &mut [f64],
    costs: &mut [f64],
    s: &mut ParticleScratch,
    noise: &mut NoiseRng,
) {
    let (n, m) = (dynamics.state_dim(), dynamics.action_dim());
    let p = config.particles;
    let members_total = dynamics.n_members();
    let rows = costs.len() * p;
    let row_len = block.horizon * m;
    let (mut states, mut next) = (&mut s.states[..rows * n], &mut s.next[..rows * n]);
    let actions = &mut s.actions[..rows * m];
    let members = &mut s.members[..rows];
    let pc = &mut s.particle_costs[..rows];
    let stage = &mut s.stage[..rows];
    for x in states.chunks_exact_mut(n) {
        x.copy_from_slice(block.state);
    }
    pc.fill(0.0);
    if config.sampling == TrajectorySampling::Infinity {
        for (i, k) in members.iter_mut().enumerate() {
            *k = (i % p + block.shift) % members_total;
        }
    }
    for t in 0..block.horizon {
        gather(population, row_len, t, m, block.bounds, p, actions);
        if config.sampling == TrajectorySampling::PerStep {
            for k in members.iter_mut() {
                *k = noise.index(members_total);
            }
        }
        cost.stage_cost_batch(states, actions, stage);
        for (c, &g) in pc.iter_mut().zip(stage.iter()) {
            *c += g;
        }
        dynamics.sample_step_batch(members, states, actions, next, noise);
        std::mem::swap(&mut states, &mut next);
    }
    for (c, x) in pc.iter_mut().zip(states.chunks_exact(n)) {
        *c += cost.terminal_cost(x);
    }
    let pf = p as f64;
    for (c, group) in costs.iter_mut().zip(pc.chunks_exact(p)) {
        let mean = group.iter().sum::<f64>() / pf;
        *c = if config.risk == 0.0 {
            mean
        } else {
            let var = group.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / pf;
            mean + config.risk * var.sqrt()
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbrl_core::control::QuadraticCost;
    use mbrl_core::seed::rng_from_seed;
    use rand::RngExt;

    /// x' = x + u, in one dimension.
    #[derive(Debug)]
    struct Integrator;
    impl Dynamics for Integrator {
        fn state_dim(&self) -> usize {
            1
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) {
            next[0] = x[0] + u[0];
        }
    }

    /// x' = x + u + member offset + N(0, sd) noise: members are told apart by their
    /// offsets (member k adds k).
    #[derive(Debug)]
    struct Ensemble {
        members: usize,
        sd: f64,
    }
    impl Dynamics for Ensemble {
        fn state_dim(&self) -> usize {
            1
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) {
            next[0] = x[0] + u[0];
        }
    }
    impl SampledDynamics for Ensemble {
        fn n_members(&self) -> usize {
            self.members
        }
        fn sample_step<R: Rng + ?Sized>(
            &self,
            member: usize,
            x: &[f64],
            u: &[f64],
            next: &mut [f64],
            rng: &mut R,
        ) {
            let z: f64 = rng.sample(rand_distr::StandardNormal);
            next[0] = x[0] + u[0] + member as f64 + self.sd * z;
        }
    }

    fn sequential_costs(x0: f64, pop: &[f64], h: usize, c: &QuadraticCost) -> Vec<f64> {
        pop.chunks(h)
            .map(|row| {
                let mut x = [x0];
                let mut j = 0.0;
                for &u in row {
                    j += c.stage_cost(&x, &[u]);
                    x[0] += u;
                }
                j + c.terminal_cost(&x)
            })
            .collect()
    }

    #[test]
    fn batched_rollouts_equal_one_by_one_rollouts_across_blocks() {
        // 150 rows: three blocks, the last one partial.
        let (n, h) = (150, 7);
        let mut rng = rng_from_seed(4);
        let mut pop: Vec<f64> = (0..n * h).map(|_| rng.random_range(-1.0..1.0)).collect();
        let cost = QuadraticCost::new(vec![2.0], vec![0.5], Some(vec![3.0])).unwrap();
        let mut r = Rollout::new(Integrator, cost.clone());
        r.prepare(n, h).unwrap();
        let mut costs = vec![0.0; n];
        r.evaluate(&[0.7], &mut pop, None, &mut costs, &mut rng);
        let expected = sequential_costs(0.7, &pop, h, &cost);
        for (a, b) in costs.iter().zip(&expected) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
        // A smaller population through the same buffers.
        let mut few = vec![0.0; 3];
        r.evaluate(&[0.7], &mut pop[..3 * h], None, &mut few, &mut rng);
        assert_eq!(&few[..], &costs[..3]);
    }

    #[test]
    fn prepare_rejects_empty_sizes() {
        let cost = QuadraticCost::diagonal(&[1.0], &[1.0]).unwrap();
        let mut r = Rollout::new(Integrator, cost);
        let e = r.prepare(10, 0).unwrap_err();
        assert!(e.to_string().contains("`horizon` = 0"), "{e}");
        let e = r.prepare(0, 5).unwrap_err();
        assert!(e.to_string().contains("`population` = 0"), "{e}");
    }

    #[test]
    fn ts_infinity_keeps_members_and_ts1_mixes_them() {
        // Five members adding 0..4 per step, no noise, zero actions, horizon 3, x0 = 0,
        // cost x^2 summed over t = 0..H-1 plus terminal x_H^2. A particle that keeps
        // member k has x_t = k t: cost k^2 (0 + 1 + 4 + 9) = 14 k^2, so with 5 particles
        // (one per member) the mean cost is 14 * (0+1+4+9+16)/5 = 84.
        let cost = QuadraticCost::new(vec![1.0], vec![0.0], Some(vec![1.0])).unwrap();
        let model = Ensemble {
            members: 5,
            sd: 0.0,
        };
        let config = ParticleConfig {
            particles: 5,
            ..ParticleConfig::default()
        };
        let mut r = ParticleRollout::new(model, cost.clone(), config).unwrap();
        r.prepare(4, 3).unwrap();
        let mut costs = [0.0; 4];
        let mut rng = rng_from_seed(1);
        r.evaluate(&[0.0], &mut [0.0; 12], None, &mut costs, &mut rng);
        for c in costs {
            assert!((c - 84.0).abs() < 1e-12, "{c}");
        }
        // TS1: members are redrawn every step, so x_t is a sum of independent draws
        // with mean 2 per step: E[cost] = sum_t E[x_t^2] = sum_t (4 t^2 + 2 t) over
        // t = 1..3 = 4*14 + 2*6 = 68 (smaller than 84: mixing members averages out).
        let config = ParticleConfig {
            particles: 200,
            sampling: TrajectorySampling::PerStep,
            risk: 0.0,
        };
        let model = Ensemble {
            members: 5,
            sd: 0.0,
        };
        let mut r = ParticleRollout::new(model, cost, config).unwrap();
        r.prepare(4, 3).unwrap();
        r.evaluate(&[0.0], &mut [0.0; 12], None, &mut costs, &mut rng);
        let mean = costs.iter().sum::<f64>() / 4.0;
        // 800 particles; the standard deviation of one particle's cost is about 40, so
        // the mean is 68 +- 1.4.
        assert!((mean - 68.0).abs() < 6.0, "{mean}");
    }

    #[test]
    fn risk_adds_beta_times_the_particle_spread() {
        // One member, x' = x + u + N(0, 1): cost of the terminal state x_1^2 only.
        let cost = QuadraticCost::new(vec![0.0], vec![0.0], Some(vec![1.0])).unwrap();
        let make = |risk| {
            let config = ParticleConfig {
                particles: 4000,
                sampling: TrajectorySampling::Infinity,
                risk,
            };
            let mut r = ParticleRollout::new(
                Ensemble {
                    members: 1,
                    sd: 1.0,
                },
                cost.clone(),
                config,
            )
            .unwrap();
            r.prepare(1, 1).unwrap();
            r
        };
        let (mut neutral, mut averse) = (make(0.0), make(2.0));
        let (mut a, mut b) = ([0.0], [0.0]);
        // Same seed, same particles: the costs differ by 2 * (the particles' std).
        neutral.evaluate(&[0.0], &mut [0.0], None, &mut a, &mut rng_from_seed(9));
        averse.evaluate(&[0.0], &mut [0.0], None, &mut b, &mut rng_from_seed(9));
        // x_1 ~ N(0, 1): E[x^2] = 1, std(x^2) = sqrt(2).
        assert!((a[0] - 1.0).abs() < 0.1, "{}", a[0]);
        assert!(
            (b[0] - a[0] - 2.0 * 2f64.sqrt()).abs() < 0.3,
            "{}",
            b[0] - a[0]
        );
    }

    #[test]
    fn particle_config_errors_name_the_parameter() {
        let cost = QuadraticCost::diagonal(&[1.0], &[1.0]).unwrap();
        let config = ParticleConfig {
            particles: 0,
            ..ParticleConfig::default()
        };
        let e = ParticleRollout::new(
            Ensemble {
                members: 2,
                sd: 0.0,
            },
            cost.clone(),
            config,
        )
        .unwrap_err();
        assert!(e.to_string().contains("`particles` = 0"), "{e}");
        let config = ParticleConfig {
            risk: f64::NAN,
            ..ParticleConfig::default()
        };
        let e = ParticleRollout::new(
            Ensemble {
                members: 2,
                sd: 0.0,
            },
            cost.clone(),
            config,
        )
        .unwrap_err();
        assert!(e.to_string().contains("`risk`"), "{e}");
        let e = ParticleRollout::new(
            Ensemble {
                members: 0,
                sd: 0.0,
            },
            cost,
            ParticleConfig::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("`n_members` = 0"), "{e}");
    }
}
