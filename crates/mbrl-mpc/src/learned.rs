//! Learned dynamics: any probabilistic regressor as a model to plan with.
//!
//! Model-based reinforcement learning fits a model of the environment to the agent's own
//! transitions `(s_t, a_t, s_{t+1})` and plans through it. [`LearnedDynamics`] turns any
//! [`ProbabilisticRegressor`] (a Gaussian process, Bayesian linear regression, an
//! ensemble, a probabilistic network) into the [`Dynamics`] and [`SampledDynamics`] that
//! [`crate::mpc::Mpc`] plans with. Following PETS (Chua, Calandra, McAllister & Levine,
//! *Deep reinforcement learning in a handful of trials using probabilistic dynamics
//! models*, NeurIPS 2018) and PILCO (Deisenroth & Rasmussen, ICML 2011) the model learns
//! the **change** of state, which is small and smooth where the state itself is not:
//!
//! ```text
//!     x = ((enc(s) - mu_x) / sd_x,  (a - mu_a) / sd_a),       y = (s' - s - mu_y) / sd_y,
//!     y | x ~ N( m(x), v(x) )                                    (the regressor),
//!     mean step:     f(s, a) = s + mu_y + sd_y m(x),
//!     sampled step:  s' = s + mu_y + sd_y (m_b(x) + sqrt(v_b(x)) z),   z ~ N(0, I),
//! ```
//!
//! with the means `mu` and standard deviations `sd` of each column of the training data
//! (the **normalisation**, on by default: every model then sees inputs and targets of
//! unit scale, which is what fixed kernel length scales, random Fourier features and
//! network initialisations assume; models that standardise again, as
//! `mbrl-uncertainty`'s networks do, find the columns already standardised). `enc`
//! wraps the state coordinates listed as angles into `[-pi, pi)` (an angle that has
//! turned once is the same state; without this a pendulum that swings over the top
//! lands where the model has no data); the change `s' - s` is always taken on the raw
//! states. With [`DynamicsTarget::NextState`] the model learns `s'` itself instead.
//!
//! **Particles.** [`SampledDynamics::sample_step_batch`] draws each row's next state from
//! the Gaussian of the member it is given: `n_members()` is the regressor's
//! ([`ProbabilisticRegressor::n_members`]), member `b`'s mean and variance come from
//! [`ProbabilisticRegressor::predict_member_into`], so an ensemble's particles follow one
//! member each (TS-infinity) or a new one each step (TS1) as the rollout decides. A
//! single model samples from its whole predictive variance (epistemic plus aleatoric).
//! [`Sampling::Mean`] propagates the member's mean without noise.
//!
//! **Batched, allocation-free.** A batch of `k` rows is one prediction call (one per
//! member present in the batch for sampled steps: the rows are grouped by member, each
//! group predicted at once, and scattered back). The buffers come from a small pool
//! inside the model, so after the first batch of a given size a step allocates nothing
//! of its own (the regressor may: `mbrl-uncertainty`'s networks do not, its Bayesian
//! linear regression allocates a block buffer per call). Rows whose state is not finite
//! (a diverged rollout) get a NaN next state, without being shown to the model, and the
//! planner ranks their candidates last; so does every row when the model is not fitted
//! or its prediction fails.
//!
//! ```
//! use mbrl_core::control::Dynamics;
//! use mbrl_core::replay::{DynamicsTarget, Transition, dynamics_dataset};
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_mpc::learned::{LearnedConfig, LearnedDynamics};
//! use mbrl_uncertainty::blr::BlrConfig;
//! use mbrl_uncertainty::features::IdentityBias;
//! use rand::RngExt;
//!
//! // Transitions of x' = x + 0.1 v, v' = v + 0.1 u from random states and actions.
//! let mut rng = rng_from_seed(0);
//! let mut transitions = Vec::new();
//! for _ in 0..50 {
//!     let (s, a) = ([rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)],
//!                   [rng.random_range(-1.0..1.0)]);
//!     let next = vec![s[0] + 0.1 * s[1], s[1] + 0.1 * a[0]];
//!     transitions.push(Transition { state: s.to_vec(), action: a.to_vec(), reward: 0.0,
//!                                   next_state: next, terminal: false });
//! }
//! let data = dynamics_dataset(&transitions, DynamicsTarget::Delta).unwrap();
//! let blr = BlrConfig::new(IdentityBias::new()).build().unwrap();
//! let mut model = LearnedDynamics::new(blr, 2, 1, LearnedConfig::default()).unwrap();
//! model.fit(&data, &mut rng).unwrap();
//! let mut next = [0.0; 2];
//! model.step(&[1.0, 2.0], &[-1.0], &mut next);
//! assert!((next[0] - 1.2).abs() < 1e-6 && (next[1] - 1.9).abs() < 1e-6);
//! ```

use std::f64::consts::PI;
use std::sync::Mutex;

use mbrl_core::control::{Bounds, Dynamics, SampledDynamics};
use mbrl_core::data::{Dataset, Moments};
use mbrl_core::error::{Error, Result, check_all_finite, check_at_least, check_dim};
use mbrl_core::model::{Predictive, ProbabilisticRegressor};
use mbrl_core::replay::DynamicsTarget;
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// How [`SampledDynamics::sample_step`] draws a next state from a member.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Sampling {
    /// From the member's Gaussian `N(m_b, v_b)` (for a single model, its whole
    /// predictive variance). The default, as in PETS.
    #[default]
    Predictive,
    /// The member's mean, without noise: particles differ only by their members.
    Mean,
}

/// The configuration of [`LearnedDynamics`]; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LearnedConfig {
    /// What the regressor learns: the change `s' - s` or the next state `s'`.
    /// Default: [`DynamicsTarget::Delta`].
    pub target: DynamicsTarget,
    /// Standardise the model's inputs with the training data's column means and standard
    /// deviations. Default: `true`.
    pub normalize_inputs: bool,
    /// Standardise the model's targets likewise (predictions are mapped back). Default:
    /// `true`.
    pub normalize_targets: bool,
    /// State coordinates that are angles, wrapped into `[-pi, pi)` in the model's
    /// input (the change of state is taken on the raw states). Default: none.
    pub angles: Vec<usize>,
    /// How particles sample. Default: [`Sampling::Predictive`].
    pub sampling: Sampling,
}

impl Default for LearnedConfig {
    fn default() -> Self {
        LearnedConfig {
            target: DynamicsTarget::Delta,
            normalize_inputs: true,
            normalize_targets: true,
            angles: Vec::new(),
            sampling: Sampling::Predictive,
        }
    }
}

impl LearnedConfig {
    /// Checks the configuration for a state of `state_dim` coordinates.
    ///
    /// # Errors
    /// An angle coordinate out of range or listed twice.
    pub fn validate(&self, state_dim: usize) -> Result<()> {
        for (i, &k) in self.angles.iter().enumerate() {
            if k >= state_dim {
                return Err(Error::invalid(
                    "angles",
                    k,
                    format!("a state coordinate below state_dim = {state_dim}"),
                ));
            }
            if self.angles[..i].contains(&k) {
                return Err(Error::invalid("angles", k, "listed twice"));
            }
        }
        Ok(())
    }
}

/// Column means and scales of the model's inputs and targets.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct Scaling {
    input_mean: Vec<f64>,
    input_scale: Vec<f64>,
    target_mean: Vec<f64>,
    target_scale: Vec<f64>,
}

/// The column scale used for standardising: the standard deviation, or 1 for a column
/// that is constant (to rounding).
fn scales(m: &Moments, on: bool) -> (Vec<f64>, Vec<f64>) {
    if !on {
        return (vec![0.0; m.mean.len()], vec![1.0; m.mean.len()]);
    }
    let scale = m
        .std
        .iter()
        .zip(&m.mean)
        .map(
            |(&s, &mu)| {
                if s > 1e-12 * (1.0 + mu.abs()) { s } else { 1.0 }
            },
        )
        .collect();
    (m.mean.clone(), scale)
}

/// The buffers of one batched prediction.
#[derive(Debug, Clone, Default)]
struct Scratch {
    input: Vec<f64>,
    mean: Vec<f64>,
    var: Vec<f64>,
    epi: Vec<f64>,
    bad: Vec<bool>,
    order: Vec<usize>,
    starts: Vec<usize>,
    cursor: Vec<usize>,
    grouped: Vec<f64>,
    gmean: Vec<f64>,
    gvar: Vec<f64>,
}

impl Scratch {
    fn ensure(&mut self, rows: usize, d: usize, n: usize) {
        if self.bad.len() < rows {
            self.input.resize(rows * d, 0.0);
            self.mean.resize(rows * n, 0.0);
            self.var.resize(rows * n, 0.0);
            self.epi.resize(rows * n, 0.0);
            self.bad.resize(rows, false);
        }
    }

    fn ensure_grouped(&mut self, rows: usize, d: usize, n: usize, members: usize) {
        if self.order.len() < rows {
            self.order.resize(rows, 0);
            self.grouped.resize(rows * d, 0.0);
            self.gmean.resize(rows * n, 0.0);
            self.gvar.resize(rows * n, 0.0);
        }
        if self.starts.len() < members + 1 {
            self.starts.resize(members + 1, 0);
            self.cursor.resize(members, 0);
        }
    }
}

/// Buffers for `&self` prediction: a call pops one (or makes one, on first use), uses it
/// and pushes it back, so threads predicting at once never wait on each other's work.
#[derive(Default)]
struct Pool(Mutex<Vec<Scratch>>);

impl Pool {
    fn take(&self) -> Scratch {
        self.0
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .pop()
            .unwrap_or_default()
    }

    fn give(&self, s: Scratch) {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push(s);
    }
}

impl Clone for Pool {
    fn clone(&self) -> Self {
        Pool::default()
    }
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Pool")
    }
}

/// A [`ProbabilisticRegressor`] of the change of state, as [`Dynamics`] and
/// [`SampledDynamics`]; see the [module docs](self).
///
/// With the `serde` feature the model (configuration, regressor, normalisation)
/// serialises when the regressor does; the buffers do not.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LearnedDynamics<M> {
    model: M,
    config: LearnedConfig,
    state_dim: usize,
    action_dim: usize,
    bounds: Option<Bounds>,
    scaling: Option<Scaling>,
    members: usize,
    #[cfg_attr(feature = "serde", serde(skip))]
    pool: Pool,
}

impl<M: PartialEq> PartialEq for LearnedDynamics<M> {
    /// Same regressor, configuration, dimensions, bounds and normalisation.
    fn eq(&self, other: &Self) -> bool {
        self.model == other.model
            && self.config == other.config
            && self.state_dim == other.state_dim
            && self.action_dim == other.action_dim
            && self.bounds == other.bounds
            && self.scaling == other.scaling
            && self.members == other.members
    }
}

impl<M: ProbabilisticRegressor> LearnedDynamics<M> {
    /// An unfitted model of states of `state_dim` coordinates and actions of
    /// `action_dim`, learning with `model` (fitted or not: [`LearnedDynamics::fit`]
    /// fits it).
    ///
    /// # Errors
    /// A dimension of 0, an invalid `config` ([`LearnedConfig::validate`]), or a
    /// regressor that reports 0 members (an empty ensemble).
    pub fn new(
        model: M,
        state_dim: usize,
        action_dim: usize,
        config: LearnedConfig,
    ) -> Result<Self> {
        check_at_least("state_dim", state_dim, 1)?;
        check_at_least("action_dim", action_dim, 1)?;
        config.validate(state_dim)?;
        let members = model.n_members();
        check_members(members)?;
        Ok(LearnedDynamics {
            model,
            config,
            state_dim,
            action_dim,
            bounds: None,
            scaling: None,
            members,
            pool: Pool::default(),
        })
    }

    /// The same model with the action box `bounds` (reported by
    /// [`Dynamics::action_bounds`], so that a controller planning with it clips its
    /// candidates there).
    ///
    /// # Errors
    /// Bounds of a dimension other than `action_dim`.
    pub fn with_bounds(mut self, bounds: Bounds) -> Result<Self> {
        check_dim("bounds", self.action_dim, bounds.dim())?;
        self.bounds = Some(bounds);
        Ok(self)
    }

    /// The regressor.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The configuration.
    pub fn config(&self) -> &LearnedConfig {
        &self.config
    }

    /// `true` once [`LearnedDynamics::fit`] succeeded.
    pub fn is_fitted(&self) -> bool {
        self.scaling.is_some()
    }

    /// The length of a model input row (`state_dim + action_dim`).
    pub fn input_dim(&self) -> usize {
        self.state_dim + self.action_dim
    }

    /// Fits the regressor on `data`, whose rows are `(s, a) -> s' - s` (as made by
    /// [`mbrl_core::replay::dynamics_dataset`] with [`DynamicsTarget::Delta`]): encodes
    /// the angles, computes the normalisation and fits on the standardised rows. The
    /// regressor draws from `rng` only.
    ///
    /// # Errors
    /// Empty data; a dataset whose inputs are not `state_dim + action_dim` long or whose
    /// targets are not `state_dim` long (the message names which); an error of the
    /// regressor; a regressor that after fitting has other dimensions or 0 members. On
    /// an error the model is left unfitted.
    pub fn fit<R: Rng + ?Sized>(&mut self, data: &Dataset, rng: &mut R) -> Result<()> {
        let (n, m) = (self.state_dim, self.action_dim);
        if data.is_empty() {
            return Err(Error::Empty { name: "dataset" });
        }
        check_dim("dataset state dimension (targets)", n, data.output_dim())?;
        check_dim(
            "dataset input dimension (state + action)",
            n + m,
            data.input_dim(),
        )?;
        self.scaling = None;
        let d = n + m;
        let mut inputs = data.inputs().to_vec();
        let mut targets = data.targets().to_vec();
        for (x, y) in inputs.chunks_exact_mut(d).zip(targets.chunks_exact_mut(n)) {
            if self.config.target == DynamicsTarget::NextState {
                for (t, s) in y.iter_mut().zip(&x[..n]) {
                    *t += s;
                }
            }
            for &k in &self.config.angles {
                x[k] = wrap(x[k]);
            }
        }
        let (input_mean, input_scale) =
            scales(&Moments::of_rows(&inputs, d), self.config.normalize_inputs);
        let (target_mean, target_scale) = scales(
            &Moments::of_rows(&targets, n),
            self.config.normalize_targets,
        );
        standardize(&mut inputs, &input_mean, &input_scale);
        standardize(&mut targets, &target_mean, &target_scale);
        let scaled = Dataset::new(inputs, targets, d, n)?;
        self.model.fit(&scaled, rng)?;
        check_dim("model input dimension", d, self.model.input_dim())?;
        check_dim("model output dimension", n, self.model.output_dim())?;
        let members = self.model.n_members();
        check_members(members)?;
        self.members = members;
        self.scaling = Some(Scaling {
            input_mean,
            input_scale,
            target_mean,
            target_scale,
        });
        Ok(())
    }

    fn scaling(&self) -> Result<&Scaling> {
        self.scaling.as_ref().ok_or(Error::NotFitted)
    }

    /// Writes the standardised model inputs of `rows` rows into `s.input`, marking the
    /// rows whose state or action is not finite (their input is zeroed).
    fn encode(&self, sc: &Scaling, states: &[f64], actions: &[f64], rows: usize, s: &mut Scratch) {
        let (n, m) = (self.state_dim, self.action_dim);
        let d = n + m;
        for i in 0..rows {
            let x = &mut s.input[i * d..(i + 1) * d];
            x[..n].copy_from_slice(&states[i * n..(i + 1) * n]);
            x[n..].copy_from_slice(&actions[i * m..(i + 1) * m]);
            let bad = x.iter().any(|v| !v.is_finite());
            s.bad[i] = bad;
            if bad {
                x.fill(0.0);
                continue;
            }
            for &k in &self.config.angles {
                x[k] = wrap(x[k]);
            }
            for ((v, mu), sd) in x.iter_mut().zip(&sc.input_mean).zip(&sc.input_scale) {
                *v = (*v - mu) / sd;
            }
        }
    }

    /// The next state of row `i` from the standardised prediction `y` (and noise).
    #[inline]
    fn decode(&self, sc: &Scaling, state: &[f64], y: &[f64], next: &mut [f64]) {
        let delta = self.config.target == DynamicsTarget::Delta;
        for k in 0..self.state_dim {
            let v = sc.target_mean[k] + sc.target_scale[k] * y[k];
            next[k] = if delta { state[k] + v } else { v };
        }
    }

    /// Mean next states of a batch, or an error (the caller fills NaN).
    fn mean_batch(&self, states: &[f64], actions: &[f64], next: &mut [f64]) -> Result<()> {
        let sc = self.scaling()?;
        let (n, d) = (self.state_dim, self.input_dim());
        let rows = states.len() / n;
        let mut s = self.pool.take();
        s.ensure(rows, d, n);
        self.encode(sc, states, actions, rows, &mut s);
        let result = self
            .model
            .predict_into(&s.input[..rows * d], &mut s.mean[..rows * n]);
        if result.is_ok() {
            for i in 0..rows {
                let x = &mut next[i * n..(i + 1) * n];
                if s.bad[i] {
                    x.fill(f64::NAN);
                } else {
                    self.decode(
                        sc,
                        &states[i * n..(i + 1) * n],
                        &s.mean[i * n..(i + 1) * n],
                        x,
                    );
                }
            }
        }
        self.pool.give(s);
        result
    }

    /// Sampled next states of a batch, row `i` from member `members[i]`.
    fn sample_batch<R: Rng + ?Sized>(
        &self,
        members: &[usize],
        states: &[f64],
        actions: &[f64],
        next: &mut [f64],
        rng: &mut R,
    ) -> Result<()> {
        let sc = self.scaling()?;
        let (n, d) = (self.state_dim, self.input_dim());
        let rows = states.len() / n;
        let b = self.members;
        if let Some(&bad) = members[..rows].iter().find(|&&k| k >= b) {
            return Err(Error::invalid(
                "member",
                bad,
                format!("the model has {b} member(s)"),
            ));
        }
        let mut s = self.pool.take();
        s.ensure(rows, d, n);
        self.encode(sc, states, actions, rows, &mut s);
        let result = if b == 1 {
            // One member: the whole predictive distribution, in one call.
            let Scratch {
                input,
                mean,
                var,
                epi,
                ..
            } = &mut s;
            let r = self.model.predict_var_into(
                &input[..rows * d],
                &mut mean[..rows * n],
                &mut epi[..rows * n],
                &mut var[..rows * n],
            );
            for (v, e) in var[..rows * n].iter_mut().zip(&epi[..rows * n]) {
                *v += e;
            }
            r
        } else {
            self.predict_grouped(members, rows, &mut s)
        };
        if result.is_ok() {
            let noisy = self.config.sampling == Sampling::Predictive;
            for i in 0..rows {
                let x = &mut next[i * n..(i + 1) * n];
                if s.bad[i] {
                    x.fill(f64::NAN);
                    continue;
                }
                let mu = &mut s.mean[i * n..(i + 1) * n];
                if noisy {
                    for (m, &v) in mu.iter_mut().zip(&s.var[i * n..(i + 1) * n]) {
                        let z: f64 = rng.sample(StandardNormal);
                        *m += v.max(0.0).sqrt() * z;
                    }
                }
                self.decode(sc, &states[i * n..(i + 1) * n], mu, x);
            }
        }
        self.pool.give(s);
        result
    }

    /// Predicts each member's rows at once: groups the rows by member (a counting sort),
    /// predicts every group, and scatters the means and variances back to row order in
    /// `s.mean` and `s.var`.
    fn predict_grouped(&self, members: &[usize], rows: usize, s: &mut Scratch) -> Result<()> {
        let (n, d, b) = (self.state_dim, self.input_dim(), self.members);
        s.ensure_grouped(rows, d, n, b);
        let Scratch {
            input,
            mean,
            var,
            order,
            starts,
            cursor,
            grouped,
            gmean,
            gvar,
            ..
        } = s;
        let starts = &mut starts[..=b];
        starts.fill(0);
        for &k in &members[..rows] {
            starts[k + 1] += 1;
        }
        for k in 0..b {
            starts[k + 1] += starts[k];
        }
        // order[j] = the row at grouped position j; cursor[k] walks group k.
        let cursor = &mut cursor[..b];
        cursor.copy_from_slice(&starts[..b]);
        for (i, &k) in members[..rows].iter().enumerate() {
            order[cursor[k]] = i;
            cursor[k] += 1;
        }
        for (j, &i) in order[..rows].iter().enumerate() {
            grouped[j * d..(j + 1) * d].copy_from_slice(&input[i * d..(i + 1) * d]);
        }
        for k in 0..b {
            let (lo, hi) = (starts[k], starts[k + 1]);
            if lo == hi {
                continue;
            }
            self.model.predict_member_into(
                k,
                &grouped[lo * d..hi * d],
                &mut gmean[lo * n..hi * n],
                &mut gvar[lo * n..hi * n],
            )?;
        }
        for (j, &i) in order[..rows].iter().enumerate() {
            mean[i * n..(i + 1) * n].copy_from_slice(&gmean[j * n..(j + 1) * n]);
            var[i * n..(i + 1) * n].copy_from_slice(&gvar[j * n..(j + 1) * n]);
        }
        Ok(())
    }

    /// The predictive distribution of the next state from `(state, action)`, in state
    /// units: the mean next state and the epistemic and aleatoric variances of each
    /// coordinate.
    ///
    /// # Errors
    /// Not fitted, slices of the wrong length or not finite, or an error of the
    /// regressor.
    pub fn predict(&self, state: &[f64], action: &[f64]) -> Result<Predictive> {
        let sc = self.scaling()?;
        let (n, d) = (self.state_dim, self.input_dim());
        check_dim("state", n, state.len())?;
        check_dim("action", self.action_dim, action.len())?;
        check_all_finite("state", state)?;
        check_all_finite("action", action)?;
        let mut s = Scratch::default();
        s.ensure(1, d, n);
        self.encode(sc, state, action, 1, &mut s);
        let mut p = Predictive {
            mean: vec![0.0; n],
            epistemic: vec![0.0; n],
            aleatoric: vec![0.0; n],
        };
        self.model.predict_var_into(
            &s.input[..d],
            &mut s.mean[..n],
            &mut p.epistemic,
            &mut p.aleatoric,
        )?;
        let y = s.mean[..n].to_vec();
        self.decode(sc, state, &y, &mut p.mean);
        for k in 0..n {
            let s2 = sc.target_scale[k] * sc.target_scale[k];
            p.epistemic[k] *= s2;
            p.aleatoric[k] *= s2;
        }
        Ok(p)
    }

    /// The root mean square, over the rows of `data` (`(s, a) -> s' - s`) and the state
    /// coordinates, of the error of the mean next state: the model's one-step error in
    /// state units.
    ///
    /// # Errors
    /// Not fitted, an empty dataset or one of other dimensions, or an error of the
    /// regressor.
    pub fn one_step_rmse(&self, data: &Dataset) -> Result<f64> {
        let (n, m) = (self.state_dim, self.action_dim);
        self.scaling()?;
        if data.is_empty() {
            return Err(Error::Empty { name: "dataset" });
        }
        check_dim("dataset state dimension (targets)", n, data.output_dim())?;
        check_dim(
            "dataset input dimension (state + action)",
            n + m,
            data.input_dim(),
        )?;
        let rows = data.len();
        let mut states = Vec::with_capacity(rows * n);
        let mut actions = Vec::with_capacity(rows * m);
        for i in 0..rows {
            states.extend_from_slice(&data.input(i)[..n]);
            actions.extend_from_slice(&data.input(i)[n..]);
        }
        let mut next = vec![0.0; rows * n];
        self.mean_batch(&states, &actions, &mut next)?;
        let mut sum = 0.0;
        for i in 0..rows {
            for k in 0..n {
                let truth = states[i * n + k] + data.target(i)[k];
                sum += (next[i * n + k] - truth).powi(2);
            }
        }
        Ok((sum / (rows * n) as f64).sqrt())
    }
}

fn check_members(members: usize) -> Result<()> {
    if members == 0 {
        return Err(Error::invalid(
            "n_members",
            0,
            "the model (an ensemble) must have at least one member",
        ));
    }
    Ok(())
}

/// `theta` wrapped into `[-pi, pi)`.
#[inline]
fn wrap(theta: f64) -> f64 {
    (theta + PI).rem_euclid(2.0 * PI) - PI
}

fn standardize(rows: &mut [f64], mean: &[f64], scale: &[f64]) {
    let d = mean.len();
    for row in rows.chunks_exact_mut(d) {
        for ((v, mu), sd) in row.iter_mut().zip(mean).zip(scale) {
            *v = (*v - mu) / sd;
        }
    }
}

impl<M: ProbabilisticRegressor> Dynamics for LearnedDynamics<M> {
    fn state_dim(&self) -> usize {
        self.state_dim
    }

    fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// The mean next state; NaN when the model is not fitted or fails.
    fn step(&self, state: &[f64], action: &[f64], next: &mut [f64]) {
        if self.mean_batch(state, action, next).is_err() {
            next.fill(f64::NAN);
        }
    }

    /// The mean next states of the whole batch, in one prediction call.
    fn step_batch(&self, states: &[f64], actions: &[f64], next: &mut [f64]) {
        if self.mean_batch(states, actions, next).is_err() {
            next.fill(f64::NAN);
        }
    }

    fn action_bounds(&self) -> Option<&Bounds> {
        self.bounds.as_ref()
    }
}

impl<M: ProbabilisticRegressor> SampledDynamics for LearnedDynamics<M> {
    /// The regressor's members ([`ProbabilisticRegressor::n_members`]).
    fn n_members(&self) -> usize {
        self.members
    }

    fn sample_step<R: Rng + ?Sized>(
        &self,
        member: usize,
        state: &[f64],
        action: &[f64],
        next: &mut [f64],
        rng: &mut R,
    ) {
        if self
            .sample_batch(&[member], state, action, next, rng)
            .is_err()
        {
            next.fill(f64::NAN);
        }
    }

    /// The whole batch: one prediction call per member present in it.
    fn sample_step_batch<R: Rng + ?Sized>(
        &self,
        members: &[usize],
        states: &[f64],
        actions: &[f64],
        next: &mut [f64],
        rng: &mut R,
    ) {
        if self
            .sample_batch(members, states, actions, next, rng)
            .is_err()
        {
            next.fill(f64::NAN);
        }
    }
}
