//! The receding-horizon controller: plan `H` actions, apply the first, shift, replan.
//!
//! At every control step `t` model predictive control solves the open-loop problem
//!
//! ```text
//!     min_{u_0..u_{H-1}}  sum_{s<H} c(x_s, u_s) + c_T(x_H)
//!     subject to  x_0 = x(t),  x_{s+1} = f(x_s, u_s),  lower <= u_s <= upper,
//! ```
//!
//! applies the first action `u_0` (or the first `k`), observes the next state, and solves
//! again (Mayne, Rawlings, Rao & Scokaert, *Constrained model predictive control:
//! stability and optimality*, Automatica 2000). Here the problem is solved by *shooting*:
//! the `H x action_dim` sequence is the decision variable of a derivative-free population
//! optimizer (any [`AskTell`]: the cross-entropy method of `mbrl-optim` or of
//! [`crate::cem`], [`crate::mppi::Mppi`], [`crate::shooting::RandomShooting`]), and each
//! candidate is scored by rolling the model out ([`crate::rollout`]).
//!
//! One plan, in order:
//!
//! 1. **Warm start.** The previous plan, shifted by the `k` actions applied since, with
//!    the tail filled by [`Tail`] (zeros by default), is the optimizer's new mean
//!    ([`AskTell::warm_start`]); the spread it starts from is [`MpcConfig::spread`]. After
//!    [`Mpc::reset`] the plan starts from the tail action everywhere and the wider
//!    [`MpcConfig::initial_spread`].
//! 2. **Optimise** for [`MpcConfig::iterations`] generations: `ask` a population, clip it
//!    into the action bounds, roll every candidate out, `tell` the costs. Candidates whose
//!    cost is NaN or infinite are ranked last and counted ([`PlanStats::non_finite`]); a
//!    generation in which every cost is non-finite is an error.
//! 3. **Act.** The optimizer's mean (clipped) is the plan; its first action is applied.
//!
//! **The spread each replan starts from.** A warm-started plan is already close to the
//! optimum, so restarting the search as wide as the first plan wastes most of the
//! population on sequences far from it. The default restarts every warm replan from 0.3
//! times the half-width of the action box, and the first plan (nothing to warm start
//! from) from the whole half-width. On the double integrator of the tests (`dt = 0.1`,
//! `Q = I`, `R = 1`, `|u| <= 1`, `H = 20`, CEM with 500 samples, 50 elites, 5 iterations,
//! terminal cost `P`, from `(1, 0)`), the closed loop costs 1.026-1.035 times the LQR
//! optimum with the spread reset to 1 at every step and 1.004-1.006 with 0.3 (seeds
//! 0..10, both CEMs; a numpy CEM-MPC measured 1.026-1.032 and 1.005-1.007): from a spread
//! of 1 the five generations spend their samples re-finding the plan, from 0.3 they refine
//! it. Narrower still is better on this problem (0.1: about 1.002) but leaves little room
//! to react to a disturbance or a model error; 0.3 is the compromise, and the pendulum
//! swing-up, which needs exploration, works from the same defaults because its first plan
//! is wide (`tests/pendulum.rs`).
//!
//! ```
//! use mbrl_core::control::{Dynamics, QuadraticCost};
//! use mbrl_core::policy::Policy;
//! use mbrl_mpc::cem::{ShootingCem, ShootingCemConfig};
//! use mbrl_mpc::mpc::{Mpc, MpcConfig};
//!
//! /// x' = x + 0.1 u.
//! struct Integrator;
//! impl Dynamics for Integrator {
//!     fn state_dim(&self) -> usize { 1 }
//!     fn action_dim(&self) -> usize { 1 }
//!     fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) { next[0] = x[0] + 0.1 * u[0]; }
//! }
//!
//! let config = MpcConfig {
//!     horizon: 10,
//!     bounds: Some(mbrl_core::control::Bounds::uniform(1, -1.0, 1.0).unwrap()),
//!     ..MpcConfig::default()
//! };
//! let cem = ShootingCem::new(10, ShootingCemConfig::default()).unwrap();
//! let cost = QuadraticCost::diagonal(&[1.0], &[0.01]).unwrap();
//! let mut mpc = Mpc::new(Integrator, cost, cem, config).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let u = mpc.act(&[2.0][..], &mut rng).unwrap();
//! assert!(u[0] < -0.9); // far from 0: push at (almost) full force
//! ```

use mbrl_core::control::{Bounds, Cost, Dynamics, SampledDynamics};
use mbrl_core::error::{
    Error, Result, check_all_finite, check_at_least, check_dim, check_positive,
};
use mbrl_core::optim::AskTell;
use mbrl_core::policy::Policy;
use rand::Rng;

use crate::rollout::{Evaluator, ParticleConfig, ParticleRollout, Rollout};
use crate::team::LineBuf;

/// What fills the end of the plan when it is shifted (and the whole plan after a reset).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Tail {
    /// The zero action (clipped into the bounds). Default.
    #[default]
    Zero,
    /// A given action (`action_dim` long, clipped into the bounds).
    Constant(Vec<f64>),
    /// The last action of the previous plan, repeated (zero after a reset).
    RepeatLast,
}

/// The spread (standard deviation per action coordinate) a plan starts from.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Spread {
    /// The optimizer's own configured spread (`warm_start(mean, None)`); for MPPI, its
    /// noise covariance.
    Optimizer,
    /// This fraction of the half-width `(upper - lower) / 2` of the action bounds (which
    /// must then be finite).
    Relative(f64),
    /// This standard deviation for every coordinate.
    Absolute(f64),
}

/// The configuration of [`Mpc`]; see the [module docs](self) for what each part does.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MpcConfig {
    /// The planning horizon `H`, in steps. Default: 20.
    pub horizon: usize,
    /// Optimizer generations per plan. Default: 5.
    pub iterations: usize,
    /// Actions applied from each plan before replanning (`k`, `1 <= k <= H`).
    /// Default: 1.
    pub actions_per_plan: usize,
    /// What fills the shifted plan's tail. Default: [`Tail::Zero`].
    pub tail: Tail,
    /// The spread every warm-started replan starts from. Default:
    /// `Spread::Relative(0.3)` (see the [module docs](self) for why).
    pub spread: Spread,
    /// The spread of the first plan after a reset. Default: `Spread::Relative(1.0)`.
    pub initial_spread: Spread,
    /// The action box; `None` takes the model's ([`Dynamics::action_bounds`]), and no
    /// box at all leaves the actions unbounded. Default: `None`.
    pub bounds: Option<Bounds>,
}

impl Default for MpcConfig {
    fn default() -> Self {
        MpcConfig {
            horizon: 20,
            iterations: 5,
            actions_per_plan: 1,
            tail: Tail::Zero,
            spread: Spread::Relative(0.3),
            initial_spread: Spread::Relative(1.0),
            bounds: None,
        }
    }
}

/// What the last plan did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlanStats {
    /// Candidate sequences rolled out.
    pub evaluations: u64,
    /// Of those, how many had a NaN or infinite cost (ranked last).
    pub non_finite: u64,
    /// The lowest cost among the candidates (infinite if none was finite).
    pub best_cost: f64,
}

/// A receding-horizon controller over an [`Evaluator`] (a model and a cost) and an
/// [`AskTell`] optimizer; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct Mpc<E, O> {
    evaluator: E,
    optimizer: O,
    config: MpcConfig,
    bounds: Option<Bounds>,
    tail: Option<Vec<f64>>,
    warm_spread: Option<Vec<f64>>,
    cold_spread: Option<Vec<f64>>,
    plan: Vec<f64>,
    population: LineBuf<f64>,
    costs: LineBuf<f64>,
    has_plan: bool,
    cursor: usize,
    last: PlanStats,
    plans: u64,
    non_finite_total: u64,
}

impl<D, C, O> Mpc<Rollout<D, C>, O>
where
    D: Dynamics + Sync,
    C: Cost + Sync,
    O: AskTell,
{
    /// A controller for a deterministic model: candidates are scored by
    /// [`Rollout`]s of `dynamics` under `cost`.
    ///
    /// # Errors
    /// See [`Mpc::from_evaluator`].
    pub fn new(dynamics: D, cost: C, optimizer: O, config: MpcConfig) -> Result<Self> {
        Mpc::from_evaluator(Rollout::new(dynamics, cost), optimizer, config)
    }
}

impl<D, C, O> Mpc<ParticleRollout<D, C>, O>
where
    D: SampledDynamics + Sync,
    C: Cost + Sync,
    O: AskTell,
{
    /// A controller for a stochastic or learned model: each candidate is scored by the
    /// particles of a [`ParticleRollout`].
    ///
    /// # Errors
    /// An invalid `particles` configuration, or see [`Mpc::from_evaluator`].
    pub fn with_particles(
        dynamics: D,
        cost: C,
        optimizer: O,
        config: MpcConfig,
        particles: ParticleConfig,
    ) -> Result<Self> {
        Mpc::from_evaluator(
            ParticleRollout::new(dynamics, cost, particles)?,
            optimizer,
            config,
        )
    }
}

/// The least finite cost (infinite if none) and the number of non-finite costs, in 8
/// independent lanes (a single running minimum is a chain of dependent instructions).
fn finite_min(costs: &[f64]) -> (f64, u64) {
    let mut lanes = [f64::INFINITY; 8];
    let mut bad = [0u64; 8];
    for (k, &c) in costs.iter().enumerate() {
        let (l, b) = (&mut lanes[k % 8], &mut bad[k % 8]);
        let finite = c.is_finite();
        *b += u64::from(!finite);
        *l = if finite && c < *l { c } else { *l };
    }
    (
        lanes.iter().fold(f64::INFINITY, |a, &l| a.min(l)),
        bad.iter().sum(),
    )
}

/// The per-coordinate spread of a whole plan, or `None` for the optimizer's own.
fn spread_vector(
    name: &'static str,
    spread: Spread,
    bounds: Option<&Bounds>,
    horizon: usize,
    m: usize,
) -> Result<Option<Vec<f64>>> {
    match spread {
        Spread::Optimizer => Ok(None),
        Spread::Absolute(s) => {
            check_positive(name, s)?;
            Ok(Some(vec![s; horizon * m]))
        }
        Spread::Relative(f) => {
            check_positive(name, f)?;
            let b = bounds.ok_or_else(|| {
                Error::invalid(
                    name,
                    format!("Relative({f})"),
                    "a relative spread needs action bounds; give `bounds` or use Spread::Absolute",
                )
            })?;
            let mut one = Vec::with_capacity(m);
            for (lo, hi) in b.lower().iter().zip(b.upper()) {
                let half = 0.5 * (hi - lo);
                if !half.is_finite() {
                    return Err(Error::invalid(
                        name,
                        format!("Relative({f})"),
                        format!(
                            "a relative spread needs finite action bounds, got [{lo}, {hi}]; use Spread::Absolute"
                        ),
                    ));
                }
                // A zero-width coordinate (lower == upper) gets no spread at all.
                one.push(f * half);
            }
            Ok(Some(one.repeat(horizon)))
        }
    }
}

impl<E: Evaluator, O: AskTell> Mpc<E, O> {
    /// A controller over any evaluator. The optimizer's dimension must be
    /// `horizon * action_dim`.
    ///
    /// # Errors
    /// A horizon, iteration count or `actions_per_plan` of 0 (or `actions_per_plan`
    /// above the horizon), bounds or a tail action of the wrong dimension, a spread that
    /// is not positive (or relative without finite bounds), an optimizer of the wrong
    /// dimension or with an empty population.
    pub fn from_evaluator(mut evaluator: E, optimizer: O, config: MpcConfig) -> Result<Self> {
        let h = config.horizon;
        check_at_least("horizon", h, 1)?;
        check_at_least("iterations", config.iterations, 1)?;
        check_at_least("actions_per_plan", config.actions_per_plan, 1)?;
        if config.actions_per_plan > h {
            return Err(Error::invalid(
                "actions_per_plan",
                config.actions_per_plan,
                format!("must not exceed the horizon {h}"),
            ));
        }
        let m = evaluator.action_dim();
        check_at_least("action_dim", m, 1)?;
        check_at_least("state_dim", evaluator.state_dim(), 1)?;
        let bounds = config
            .bounds
            .clone()
            .or_else(|| evaluator.action_bounds().cloned());
        if let Some(b) = &bounds {
            check_dim("bounds", m, b.dim())?;
        }
        let tail = match &config.tail {
            Tail::Zero => Some(vec![0.0; m]),
            Tail::Constant(c) => {
                check_dim("tail", m, c.len())?;
                check_all_finite("tail", c)?;
                Some(c.clone())
            }
            Tail::RepeatLast => None,
        };
        let tail = tail.map(|mut t| {
            if let Some(b) = &bounds {
                b.clip(&mut t);
            }
            t
        });
        let warm_spread = spread_vector("spread", config.spread, bounds.as_ref(), h, m)?;
        let cold_spread = spread_vector(
            "initial_spread",
            config.initial_spread,
            bounds.as_ref(),
            h,
            m,
        )?;
        check_dim("optimizer dimension", h * m, optimizer.dim())?;
        let n = optimizer.population_size();
        check_at_least("population", n, 1)?;
        evaluator.prepare(n, h)?;
        let mut mpc = Mpc {
            evaluator,
            optimizer,
            config,
            bounds,
            tail,
            warm_spread,
            cold_spread,
            plan: vec![0.0; h * m],
            population: LineBuf::new(n * h * m, 0.0),
            costs: LineBuf::new(n, 0.0),
            has_plan: false,
            cursor: 0,
            last: PlanStats::default(),
            plans: 0,
            non_finite_total: 0,
        };
        mpc.fill_cold_plan();
        Ok(mpc)
    }

    /// The configuration.
    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    /// The action box in force, if any.
    pub fn bounds(&self) -> Option<&Bounds> {
        self.bounds.as_ref()
    }

    /// The evaluator (model and cost).
    pub fn evaluator(&self) -> &E {
        &self.evaluator
    }

    /// The optimizer.
    pub fn optimizer(&self) -> &O {
        &self.optimizer
    }

    /// The current plan, `horizon x action_dim` (row-major): after [`Mpc::plan`], the
    /// optimised sequence.
    pub fn current_plan(&self) -> &[f64] {
        &self.plan
    }

    /// What the last plan did.
    pub fn last_stats(&self) -> PlanStats {
        self.last
    }

    /// Plans made since the controller was built.
    pub fn plans(&self) -> u64 {
        self.plans
    }

    /// Non-finite candidate costs since the controller was built.
    pub fn non_finite_total(&self) -> u64 {
        self.non_finite_total
    }

    fn fill_cold_plan(&mut self) {
        let m = self.evaluator.action_dim();
        let zero = vec![0.0; m];
        let fill = self.tail.as_deref().unwrap_or(&zero);
        for a in self.plan.chunks_exact_mut(m) {
            a.copy_from_slice(fill);
        }
        if let Some(b) = &self.bounds {
            b.clip(&mut self.plan);
        }
    }

    /// Shifts the plan by `j` actions and fills the tail.
    fn shift(&mut self, j: usize) {
        if j == 0 {
            return;
        }
        let m = self.evaluator.action_dim();
        let h = self.config.horizon;
        let j = j.min(h);
        let len = h * m;
        self.plan.copy_within(j * m.., 0);
        match &self.tail {
            Some(t) => {
                for a in self.plan[(h - j) * m..].chunks_exact_mut(m) {
                    a.copy_from_slice(t);
                }
            }
            None => {
                // RepeatLast: the last action of the plan before the shift, which now
                // sits at (h - 1 - j) unless the whole plan was consumed.
                if j < h {
                    let last = (h - 1 - j) * m;
                    for i in (h - j) * m..len {
                        self.plan[i] = self.plan[last + (i % m)];
                    }
                } else {
                    self.plan.fill(0.0);
                    if let Some(b) = &self.bounds {
                        b.clip(&mut self.plan);
                    }
                }
            }
        }
    }

    /// Plans from `state` now (warm-started from the previous plan shifted by the
    /// actions applied since) and returns the whole plan.
    ///
    /// # Errors
    /// A state of the wrong dimension or with a non-finite entry, an optimizer error, or
    /// a generation in which every candidate's cost was NaN or infinite.
    pub fn plan<R: Rng + ?Sized>(&mut self, state: &[f64], rng: &mut R) -> Result<&[f64]> {
        check_dim("state", self.evaluator.state_dim(), state.len())?;
        check_all_finite("state", state)?;
        let warm = self.has_plan;
        if warm {
            self.shift(self.cursor);
        } else {
            self.fill_cold_plan();
        }
        self.cursor = 0;
        // The plan is marked stale until this one succeeds: a failed plan restarts cold.
        self.has_plan = false;
        let spread = if warm {
            self.warm_spread.as_deref()
        } else {
            self.cold_spread.as_deref()
        };
        self.optimizer.warm_start(&self.plan, spread)?;
        let mut stats = PlanStats {
            evaluations: 0,
            non_finite: 0,
            best_cost: f64::INFINITY,
        };
        for _ in 0..self.config.iterations {
            // Written block by block as the blocks are rolled out, when the optimizer
            // can; the same population and costs either way.
            if let Some(fill) = self.optimizer.ask_blocks(rng)? {
                self.evaluator.fill_and_evaluate(
                    state,
                    &mut self.population,
                    fill,
                    self.bounds.as_ref(),
                    &mut self.costs,
                    rng,
                );
            } else {
                self.optimizer.ask(rng, &mut self.population)?;
                self.evaluator.evaluate(
                    state,
                    &mut self.population,
                    self.bounds.as_ref(),
                    &mut self.costs,
                    rng,
                );
            }
            let (best, bad) = finite_min(&self.costs);
            stats.best_cost = stats.best_cost.min(best);
            stats.evaluations += self.costs.len() as u64;
            stats.non_finite += bad;
            self.non_finite_total += bad;
            if bad == self.costs.len() as u64 {
                self.last = stats;
                return Err(Error::numerical(format!(
                    "every one of the {} candidate sequences had a NaN or infinite cost \
                     (the model diverged or returned NaN from this state)",
                    self.costs.len()
                )));
            }
            self.optimizer.tell(&self.population, &self.costs)?;
        }
        self.plan.copy_from_slice(self.optimizer.mean());
        if let Some(b) = &self.bounds {
            b.clip(&mut self.plan);
        }
        self.has_plan = true;
        self.plans += 1;
        self.last = stats;
        Ok(&self.plan)
    }

    /// Writes the action for `state` into `action` (`action_dim` long): replans when
    /// the current plan's first `actions_per_plan` actions are used up, otherwise applies
    /// the next action of the current plan. Allocation-free after the first call.
    ///
    /// # Errors
    /// An `action` of the wrong length, or see [`Mpc::plan`].
    pub fn act_into<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        action: &mut [f64],
        rng: &mut R,
    ) -> Result<()> {
        let m = self.evaluator.action_dim();
        check_dim("action", m, action.len())?;
        if !self.has_plan || self.cursor >= self.config.actions_per_plan {
            self.plan(state, rng)?;
        } else {
            check_dim("state", self.evaluator.state_dim(), state.len())?;
        }
        let c = self.cursor;
        action.copy_from_slice(&self.plan[c * m..(c + 1) * m]);
        self.cursor += 1;
        Ok(())
    }

    /// Forgets the plan: the next plan starts cold (the tail action everywhere, the
    /// initial spread).
    pub fn reset_plan(&mut self) {
        self.has_plan = false;
        self.cursor = 0;
        self.fill_cold_plan();
    }
}

impl<E: Evaluator, O: AskTell> Policy<[f64]> for Mpc<E, O> {
    type Action = Vec<f64>;

    fn act<R: Rng + ?Sized>(&mut self, state: &[f64], rng: &mut R) -> Result<Vec<f64>> {
        let mut a = vec![0.0; self.evaluator.action_dim()];
        self.act_into(state, &mut a, rng)?;
        Ok(a)
    }

    fn reset(&mut self) {
        self.reset_plan();
    }
}

impl<E: Evaluator, O: AskTell> Policy<Vec<f64>> for Mpc<E, O> {
    type Action = Vec<f64>;

    fn act<R: Rng + ?Sized>(&mut self, state: &Vec<f64>, rng: &mut R) -> Result<Vec<f64>> {
        Policy::<[f64]>::act(self, state.as_slice(), rng)
    }

    fn reset(&mut self) {
        self.reset_plan();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbrl_core::control::QuadraticCost;
    use mbrl_core::seed::rng_from_seed;

    /// x' = x + u (one dimension).
    #[derive(Debug, Clone)]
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

    /// An optimizer that records its warm starts and always proposes `plan`.
    #[derive(Debug, Clone)]
    struct Spy {
        plan: Vec<f64>,
        starts: Vec<(Vec<f64>, Option<Vec<f64>>)>,
        population: usize,
    }
    impl AskTell for Spy {
        fn dim(&self) -> usize {
            self.plan.len()
        }
        fn population_size(&self) -> usize {
            self.population
        }
        fn ask<R: Rng + ?Sized>(&mut self, _: &mut R, population: &mut [f64]) -> Result<()> {
            for row in population.chunks_exact_mut(self.plan.len()) {
                row.copy_from_slice(&self.plan);
            }
            Ok(())
        }
        fn tell(&mut self, _: &[f64], _: &[f64]) -> Result<()> {
            Ok(())
        }
        fn mean(&self) -> &[f64] {
            &self.plan
        }
        fn best(&self) -> Option<(&[f64], f64)> {
            None
        }
        fn warm_start(&mut self, mean: &[f64], spread: Option<&[f64]>) -> Result<()> {
            self.starts
                .push((mean.to_vec(), spread.map(<[f64]>::to_vec)));
            Ok(())
        }
    }

    fn spy(h: usize) -> Spy {
        Spy {
            plan: (1..=h).map(|v| v as f64 / 10.0).collect(),
            starts: Vec::new(),
            population: 3,
        }
    }

    fn mpc_with(config: MpcConfig) -> Mpc<Rollout<Integrator, QuadraticCost>, Spy> {
        let cost = QuadraticCost::diagonal(&[1.0], &[1.0]).unwrap();
        Mpc::new(Integrator, cost, spy(config.horizon), config).unwrap()
    }

    #[test]
    fn the_plan_is_shifted_and_the_tail_filled() {
        let bounds = Bounds::uniform(1, -2.0, 2.0).unwrap();
        for (tail, fill) in [
            (Tail::Zero, 0.0),
            (Tail::Constant(vec![-0.7]), -0.7),
            (Tail::RepeatLast, 0.4),
        ] {
            let config = MpcConfig {
                horizon: 4,
                iterations: 1,
                tail,
                bounds: Some(bounds.clone()),
                ..MpcConfig::default()
            };
            let mut mpc = mpc_with(config);
            let mut rng = rng_from_seed(0);
            let mut u = [0.0];
            mpc.act_into(&[1.0], &mut u, &mut rng).unwrap();
            assert_eq!(u, [0.1]);
            mpc.act_into(&[1.0], &mut u, &mut rng).unwrap();
            let starts = &mpc.optimizer().starts;
            // The first plan is cold: the tail action everywhere (RepeatLast: zero), the
            // initial spread (the whole half-width, 2).
            let cold = if fill == 0.4 { 0.0 } else { fill };
            assert_eq!(starts[0].0, vec![cold; 4]);
            assert_eq!(starts[0].1, Some(vec![2.0; 4]));
            // The second is the plan (0.1, 0.2, 0.3, 0.4) shifted by one, with 0.3 of
            // the half-width as spread.
            assert_eq!(starts[1].0, vec![0.2, 0.3, 0.4, fill]);
            let spread = starts[1].1.as_ref().unwrap();
            assert!(spread.iter().all(|s| (s - 0.6).abs() < 1e-15), "{spread:?}");
        }
    }

    #[test]
    fn the_first_k_actions_are_applied_before_replanning() {
        let config = MpcConfig {
            horizon: 5,
            iterations: 1,
            actions_per_plan: 3,
            spread: Spread::Absolute(0.5),
            initial_spread: Spread::Optimizer,
            ..MpcConfig::default()
        };
        let mut mpc = mpc_with(config);
        let mut rng = rng_from_seed(0);
        let mut applied = Vec::new();
        let mut u = [0.0];
        for _ in 0..7 {
            mpc.act_into(&[0.0], &mut u, &mut rng).unwrap();
            applied.push(u[0]);
        }
        // Plans at steps 0, 3, 6; each applies 0.1, 0.2, 0.3 of the spy's plan.
        assert_eq!(mpc.plans(), 3);
        assert_eq!(applied, [0.1, 0.2, 0.3, 0.1, 0.2, 0.3, 0.1]);
        let starts = &mpc.optimizer().starts;
        assert_eq!(starts[0].1, None);
        assert_eq!(starts[1].0, vec![0.4, 0.5, 0.0, 0.0, 0.0]);
        assert_eq!(starts[1].1, Some(vec![0.5; 5]));
        // A reset makes the next plan cold again.
        mpc.reset_plan();
        mpc.act_into(&[0.0], &mut u, &mut rng).unwrap();
        assert_eq!(mpc.optimizer().starts[3].0, vec![0.0; 5]);
    }

    #[test]
    fn bad_configuration_names_the_parameter() {
        let cost = QuadraticCost::diagonal(&[1.0], &[1.0]).unwrap();
        let build = |config: MpcConfig, h: usize| {
            Mpc::new(Integrator, cost.clone(), spy(h), config).map(|_| ())
        };
        let cases: Vec<(MpcConfig, usize, &str)> = vec![
            (
                MpcConfig {
                    horizon: 0,
                    ..MpcConfig::default()
                },
                0,
                "`horizon` = 0",
            ),
            (
                MpcConfig {
                    iterations: 0,
                    ..MpcConfig::default()
                },
                20,
                "`iterations` = 0",
            ),
            (
                MpcConfig {
                    actions_per_plan: 21,
                    ..MpcConfig::default()
                },
                20,
                "`actions_per_plan` = 21",
            ),
            (MpcConfig::default(), 20, "`spread`"),
            (
                MpcConfig {
                    spread: Spread::Absolute(-1.0),
                    initial_spread: Spread::Optimizer,
                    ..MpcConfig::default()
                },
                20,
                "`spread` = -1",
            ),
            (
                MpcConfig {
                    bounds: Some(Bounds::uniform(2, -1.0, 1.0).unwrap()),
                    ..MpcConfig::default()
                },
                20,
                "`bounds`",
            ),
            (
                MpcConfig {
                    tail: Tail::Constant(vec![0.0, 1.0]),
                    spread: Spread::Optimizer,
                    initial_spread: Spread::Optimizer,
                    ..MpcConfig::default()
                },
                20,
                "`tail`",
            ),
            (
                MpcConfig {
                    spread: Spread::Optimizer,
                    initial_spread: Spread::Optimizer,
                    ..MpcConfig::default()
                },
                19,
                "`optimizer dimension`",
            ),
        ];
        for (config, h, name) in cases {
            let e = build(config, h).unwrap_err();
            assert!(e.to_string().contains(name), "{name}: {e}");
        }
        let e = Bounds::new(vec![1.0], vec![-1.0]).unwrap_err();
        assert!(e.to_string().contains("`lower` = 1"), "{e}");
    }

    #[test]
    fn a_state_of_the_wrong_dimension_or_not_finite_is_an_error() {
        let config = MpcConfig {
            horizon: 3,
            spread: Spread::Optimizer,
            initial_spread: Spread::Optimizer,
            ..MpcConfig::default()
        };
        let mut mpc = mpc_with(config);
        let mut rng = rng_from_seed(0);
        let e = mpc.plan(&[1.0, 2.0], &mut rng).unwrap_err();
        assert!(e.to_string().contains("`state`: expected 1, got 2"), "{e}");
        let e = mpc.plan(&[f64::NAN], &mut rng).unwrap_err();
        assert!(e.to_string().contains("`state`"), "{e}");
        let mut u = [0.0; 2];
        let e = mpc.act_into(&[1.0], &mut u, &mut rng).unwrap_err();
        assert!(e.to_string().contains("`action`"), "{e}");
    }
}
