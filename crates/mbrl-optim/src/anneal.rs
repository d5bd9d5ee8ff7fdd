//! Simulated annealing over any state type, with Metropolis acceptance, four cooling
//! schedules and reannealing from the best state.
//!
//! # The method
//!
//! Simulated annealing minimises an energy `E(s)` over any set of states `s` (real
//! vectors, permutations, graphs). From the current state `s` at temperature `T_k` it
//! draws a neighbour `s' ~ q(. | s, T_k)` and accepts it with the Metropolis probability
//!
//! ```text
//!     P(accept s') = 1                               if E(s') <= E(s),
//!                    exp(-(E(s') - E(s)) / T_k)      otherwise,
//! ```
//!
//! so that uphill moves are taken often while the system is hot and rarely once it is
//! cold. The best state seen is tracked apart from the current one. The temperature
//! follows a [`Cooling`] schedule in the step `k` since the start of the current cycle:
//!
//! ```text
//!     exponential   T_k = T_0 alpha^k                                 (Kirkpatrick et al.)
//!     linear        T_k = T_0 - (T_0 - T_end) min(k, n) / n
//!     logarithmic   T_k = T_0 ln 2 / ln(2 + k / tau)                  (Geman & Geman)
//!     fast          T_k = T_0 / (1 + k / tau)                         (Szu & Hartley)
//! ```
//!
//! With a [`Restart`] rule, `m` steps without a new best state trigger *reannealing*:
//! the current state jumps back to the best one and the schedule restarts at `k = 0`
//! from `T_0 gamma^r` after the `r`-th restart (`gamma = 1` reheats fully).
//!
//! Sources: N. Metropolis et al., "Equation of state calculations by fast computing
//! machines", J. Chem. Phys. 21 (1953); S. Kirkpatrick, C. D. Gelatt, M. P. Vecchi,
//! "Optimization by simulated annealing", Science 220 (1983); S. Geman, D. Geman,
//! "Stochastic relaxation, Gibbs distributions, and the Bayesian restoration of
//! images", IEEE PAMI 6 (1984); H. Szu, R. Hartley, "Fast simulated annealing", Phys.
//! Lett. A 122 (1987); L. Ingber, "Very fast simulated re-annealing", Math. Comput.
//! Modelling 12 (1989).
//!
//! # The pieces
//!
//! - [`SimulatedAnnealing<S, N>`]: the generic method. The state `S` is anything
//!   `Clone`; the neighbour `N` is a [`Neighbour<S>`], and every closure
//!   `FnMut(&S, f64, &mut dyn Rng) -> S` (state, temperature, generator) is one. The
//!   problem is any `Fn(&S) -> f64` energy, through the core
//!   [`Minimizer`] trait, so
//!   [`minimize`](mbrl_core::optim::minimize) drives it with its stopping rules and
//!   observer. One iteration is one step: one neighbour, one evaluation.
//! - [`GaussianAnnealing`]: the convenience for real vectors: a Gaussian neighbour
//!   whose spread shrinks as `sigma sqrt(T_k / T_0)`, reflected into optional box
//!   [`Bounds`], minimising any core [`Objective`]. Its steps allocate nothing (checked
//!   with a counting allocator in `tests/anneal_evolution_alloc.rs`).
//!
//! # Example
//!
//! A permutation state: sort a shuffled list by swapping pairs, the energy being the
//! number of elements out of place.
//!
//! ```
//! use mbrl_core::optim::{Stop, minimize};
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_optim::anneal::{AnnealConfig, Cooling, SimulatedAnnealing};
//! use rand::{Rng, RngExt};
//!
//! let start: Vec<usize> = vec![4, 2, 7, 0, 5, 1, 6, 3];
//! let swap = |s: &Vec<usize>, _t: f64, rng: &mut dyn Rng| {
//!     let mut next = s.clone();
//!     let (i, j) = (rng.random_range(0..s.len()), rng.random_range(0..s.len()));
//!     next.swap(i, j);
//!     next
//! };
//! let config = AnnealConfig { initial_temperature: 2.0,
//!                             cooling: Cooling::Exponential { rate: 0.99 },
//!                             ..AnnealConfig::default() };
//! let mut sa = SimulatedAnnealing::with_fn(config, start, swap).unwrap();
//! let misplaced = |s: &Vec<usize>| s.iter().enumerate().filter(|(i, v)| *i != **v).count() as f64;
//! let stop = Stop::new().max_iterations(5_000).target_cost(0.0);
//! let report = minimize(&mut sa, &misplaced, &stop, &mut rng_from_seed(1)).unwrap();
//! assert_eq!(report.solution, vec![0, 1, 2, 3, 4, 5, 6, 7]);
//! ```

use mbrl_core::control::Bounds;
use mbrl_core::error::{
    Error, Result, check_all_finite, check_at_least, check_dim, check_positive,
};
use mbrl_core::optim::{Minimizer, Objective};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// A cooling schedule `T_k`, in the step `k` since the start of the current cycle and the
/// cycle's starting temperature `T_0`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Cooling {
    /// `T_k = T_0 rate^k`, `0 < rate < 1` (geometric cooling, Kirkpatrick et al. 1983).
    Exponential {
        /// The factor per step.
        rate: f64,
    },
    /// `T_k = T_0 - (T_0 - final_temperature) min(k, steps) / steps`: a straight line to
    /// `final_temperature` (`0 < final_temperature <= T_0`), then constant.
    Linear {
        /// The temperature reached after `steps` steps.
        final_temperature: f64,
        /// The length of the ramp (at least 1).
        steps: u64,
    },
    /// `T_k = T_0 ln 2 / ln(2 + k / time_scale)` (Boltzmann annealing, Geman & Geman
    /// 1984): slow enough for the convergence theorem, usually too slow in practice.
    Logarithmic {
        /// Steps per unit of the schedule's clock (1 for the textbook schedule).
        time_scale: f64,
    },
    /// `T_k = T_0 / (1 + k / time_scale)` (fast or Cauchy annealing, Szu & Hartley 1987).
    Fast {
        /// Steps per unit of the schedule's clock (1 for the textbook schedule).
        time_scale: f64,
    },
}

impl Cooling {
    /// The temperature after `k` steps of a cycle that started at `t0`.
    ///
    /// ```
    /// use mbrl_optim::anneal::Cooling;
    /// assert_eq!(Cooling::Fast { time_scale: 1.0 }.temperature(2.0, 3), 0.5);
    /// assert!((Cooling::Exponential { rate: 0.5 }.temperature(8.0, 3) - 1.0).abs() < 1e-15);
    /// let lin = Cooling::Linear { final_temperature: 1.0, steps: 4 };
    /// assert_eq!((lin.temperature(5.0, 2), lin.temperature(5.0, 9)), (3.0, 1.0));
    /// ```
    pub fn temperature(&self, t0: f64, k: u64) -> f64 {
        let k = k as f64;
        match *self {
            Cooling::Exponential { rate } => t0 * rate.powf(k),
            Cooling::Linear {
                final_temperature,
                steps,
            } => {
                let frac = (k / steps as f64).min(1.0);
                t0 - (t0 - final_temperature) * frac
            }
            Cooling::Logarithmic { time_scale } => {
                t0 * std::f64::consts::LN_2 / (2.0 + k / time_scale).ln()
            }
            Cooling::Fast { time_scale } => t0 / (1.0 + k / time_scale),
        }
    }

    fn validate(&self, t0: f64) -> Result<()> {
        match *self {
            Cooling::Exponential { rate } => {
                if !(rate > 0.0 && rate < 1.0) {
                    return Err(Error::invalid("rate", rate, "must lie in (0, 1)"));
                }
            }
            Cooling::Linear {
                final_temperature,
                steps,
            } => {
                check_positive("final_temperature", final_temperature)?;
                if final_temperature > t0 {
                    return Err(Error::invalid(
                        "final_temperature",
                        final_temperature,
                        format!("must not exceed initial_temperature {t0}"),
                    ));
                }
                check_at_least("steps", steps as usize, 1)?;
            }
            Cooling::Logarithmic { time_scale } | Cooling::Fast { time_scale } => {
                check_positive("time_scale", time_scale)?;
            }
        }
        Ok(())
    }
}

/// Reannealing: when the best state has not improved for `stall_steps` steps, jump back
/// to it and restart the schedule, at `temperature_factor` times the previous cycle's
/// starting temperature.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Restart {
    /// Steps without a new best state that trigger a restart (at least 1).
    pub stall_steps: u64,
    /// The new cycle's `T_0` over the previous one's, in `(0, 1]` (1: reheat fully).
    pub temperature_factor: f64,
}

/// The configuration of [`SimulatedAnnealing`] and [`GaussianAnnealing`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AnnealConfig {
    /// `T_0`, the starting temperature, in units of the energy. Default 1.
    pub initial_temperature: f64,
    /// The schedule. Default `Exponential { rate: 0.999 }`.
    pub cooling: Cooling,
    /// Reannealing from the best state. Default `None`.
    pub restart: Option<Restart>,
}

impl Default for AnnealConfig {
    fn default() -> Self {
        AnnealConfig {
            initial_temperature: 1.0,
            cooling: Cooling::Exponential { rate: 0.999 },
            restart: None,
        }
    }
}

impl AnnealConfig {
    /// Checks every field; the error names the first bad one.
    ///
    /// # Errors
    /// A temperature `<= 0` or NaN, a rate outside `(0, 1)`, a zero ramp or stall length,
    /// a time scale `<= 0`, a restart factor outside `(0, 1]`.
    ///
    /// ```
    /// use mbrl_optim::anneal::AnnealConfig;
    /// let bad = AnnealConfig { initial_temperature: 0.0, ..AnnealConfig::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("`initial_temperature` = 0"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        check_positive("initial_temperature", self.initial_temperature)?;
        self.cooling.validate(self.initial_temperature)?;
        if let Some(r) = self.restart {
            check_at_least("stall_steps", r.stall_steps as usize, 1)?;
            if !(r.temperature_factor > 0.0 && r.temperature_factor <= 1.0) {
                return Err(Error::invalid(
                    "temperature_factor",
                    r.temperature_factor,
                    "must lie in (0, 1]",
                ));
            }
        }
        Ok(())
    }
}

/// How to propose a neighbour of a state at a temperature, from the caller's generator.
///
/// Every closure `FnMut(&S, f64, &mut dyn Rng) -> S` is a `Neighbour<S>`. Implement the
/// trait on your own type for a neighbour that is generic over the generator (no dynamic
/// dispatch per draw) or that writes into the candidate in place
/// ([`Neighbour::neighbour_into`], no allocation per step).
pub trait Neighbour<S> {
    /// A neighbour of `current` at `temperature`.
    fn neighbour<R: Rng + ?Sized>(&mut self, current: &S, temperature: f64, rng: &mut R) -> S;

    /// Writes a neighbour of `current` into `candidate` (which holds an older state of the
    /// same problem). The default assigns [`Neighbour::neighbour`]; override it to reuse
    /// `candidate`'s storage.
    fn neighbour_into<R: Rng + ?Sized>(
        &mut self,
        current: &S,
        temperature: f64,
        rng: &mut R,
        candidate: &mut S,
    ) {
        *candidate = self.neighbour(current, temperature, rng);
    }
}

impl<S, F> Neighbour<S> for F
where
    F: FnMut(&S, f64, &mut dyn Rng) -> S,
{
    fn neighbour<R: Rng + ?Sized>(&mut self, current: &S, temperature: f64, rng: &mut R) -> S {
        let mut rng = rng;
        self(current, temperature, &mut rng)
    }
}

/// Counters of an annealing run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AnnealStats {
    /// Steps made (neighbours proposed).
    pub steps: u64,
    /// Neighbours accepted.
    pub accepted: u64,
    /// Reannealing restarts made.
    pub restarts: u64,
    /// Energy evaluations (one per step, plus one for the starting state).
    pub evaluations: u64,
    /// Evaluations that were NaN or infinite (such candidates are always rejected).
    pub non_finite: u64,
}

/// Simulated annealing over states `S` with the neighbour `N`; see the
/// [module documentation](self).
///
/// The problem is an energy `P: Fn(&S) -> f64`: `minimize(&mut sa, &energy, ..)`.
#[derive(Debug, Clone)]
pub struct SimulatedAnnealing<S, N> {
    config: AnnealConfig,
    neighbour: N,
    current: S,
    current_cost: f64,
    candidate: S,
    best: S,
    best_cost: f64,
    started: bool,
    /// Steps since the start of the current cycle.
    cycle_step: u64,
    /// `T_0` of the current cycle.
    cycle_temperature: f64,
    temperature: f64,
    since_best: u64,
    stats: AnnealStats,
}

impl<S: Clone, N: Neighbour<S>> SimulatedAnnealing<S, N> {
    /// Annealing from `start` with the neighbour `neighbour`.
    ///
    /// # Errors
    /// A bad configuration (see [`AnnealConfig::validate`]).
    pub fn new(config: AnnealConfig, start: S, neighbour: N) -> Result<Self> {
        config.validate()?;
        Ok(SimulatedAnnealing {
            config,
            neighbour,
            candidate: start.clone(),
            best: start.clone(),
            current: start,
            current_cost: f64::INFINITY,
            best_cost: f64::INFINITY,
            started: false,
            cycle_step: 0,
            cycle_temperature: config.initial_temperature,
            temperature: config.initial_temperature,
            since_best: 0,
            stats: AnnealStats::default(),
        })
    }
}

impl<S: Clone, F> SimulatedAnnealing<S, F>
where
    F: FnMut(&S, f64, &mut dyn Rng) -> S,
{
    /// [`SimulatedAnnealing::new`] with a closure neighbour, so that the closure's argument
    /// types are inferred: `|s: &S, temperature, rng| -> S`.
    ///
    /// # Errors
    /// As [`SimulatedAnnealing::new`].
    pub fn with_fn(config: AnnealConfig, start: S, neighbour: F) -> Result<Self> {
        Self::new(config, start, neighbour)
    }
}

impl<S, N> SimulatedAnnealing<S, N> {
    /// The configuration.
    pub fn config(&self) -> &AnnealConfig {
        &self.config
    }

    /// The current state and its energy (infinite before the first step).
    pub fn current(&self) -> (&S, f64) {
        (&self.current, self.current_cost)
    }

    /// The best state so far and its energy (infinite before the first step).
    pub fn best(&self) -> (&S, f64) {
        (&self.best, self.best_cost)
    }

    /// The temperature of the next step.
    pub fn temperature(&self) -> f64 {
        self.temperature
    }

    /// The counters of the run so far.
    pub fn stats(&self) -> AnnealStats {
        self.stats
    }

    /// The neighbour (to inspect or retune it between steps).
    pub fn neighbour_mut(&mut self) -> &mut N {
        &mut self.neighbour
    }
}

impl<S: Clone, N: Neighbour<S>> SimulatedAnnealing<S, N> {
    /// One step on the energy `energy`: propose, evaluate, accept or reject, cool, and
    /// restart if the stall rule says so. The first call also evaluates the start.
    pub fn step<E, R>(&mut self, energy: &E, rng: &mut R)
    where
        E: Fn(&S) -> f64 + ?Sized,
        R: Rng + ?Sized,
    {
        if !self.started {
            self.started = true;
            self.current_cost = energy(&self.current);
            self.stats.evaluations += 1;
            if self.current_cost.is_finite() {
                self.best.clone_from(&self.current);
                self.best_cost = self.current_cost;
            } else {
                self.stats.non_finite += 1;
                self.current_cost = f64::INFINITY;
            }
        }
        let t = self.temperature;
        self.neighbour
            .neighbour_into(&self.current, t, rng, &mut self.candidate);
        let cost = energy(&self.candidate);
        self.stats.evaluations += 1;
        self.stats.steps += 1;
        if cost.is_finite() {
            let delta = cost - self.current_cost;
            // `delta` is -inf when the current state is non-finite: always accepted.
            if delta <= 0.0 || rng.random::<f64>() < (-delta / t).exp() {
                std::mem::swap(&mut self.current, &mut self.candidate);
                self.current_cost = cost;
                self.stats.accepted += 1;
            }
        } else {
            self.stats.non_finite += 1;
        }
        if self.current_cost < self.best_cost {
            self.best.clone_from(&self.current);
            self.best_cost = self.current_cost;
            self.since_best = 0;
        } else {
            self.since_best += 1;
        }
        self.cycle_step += 1;
        if let Some(r) = self.config.restart
            && self.since_best >= r.stall_steps
            && self.best_cost.is_finite()
        {
            self.current.clone_from(&self.best);
            self.current_cost = self.best_cost;
            self.cycle_step = 0;
            self.cycle_temperature *= r.temperature_factor;
            self.since_best = 0;
            self.stats.restarts += 1;
        }
        self.temperature = self
            .config
            .cooling
            .temperature(self.cycle_temperature, self.cycle_step);
    }
}

impl<S, N, P> Minimizer<P> for SimulatedAnnealing<S, N>
where
    S: Clone,
    N: Neighbour<S>,
    P: Fn(&S) -> f64 + ?Sized,
{
    type Solution = S;

    fn iterate<R: Rng + ?Sized>(&mut self, problem: &P, rng: &mut R) -> Result<()> {
        self.step(problem, rng);
        Ok(())
    }

    fn best_solution(&self) -> Option<(&S, f64)> {
        self.best_cost
            .is_finite()
            .then_some((&self.best, self.best_cost))
    }

    fn evaluations(&self) -> u64 {
        self.stats.evaluations
    }

    fn non_finite_evaluations(&self) -> u64 {
        self.stats.non_finite
    }
}

/// The Gaussian neighbour of real vectors: every coordinate (or one chosen at random)
/// moves by `N(0, s^2)` with `s = sigma sqrt(T / T_0)` (floored at `min_sigma`), and is
/// reflected back into the box if there is one.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaussianNeighbour {
    /// Per-coordinate spread at `T = T_0`.
    sigma: Vec<f64>,
    min_sigma: f64,
    scale_with_temperature: bool,
    one_coordinate: bool,
    initial_temperature: f64,
    bounds: Option<Bounds>,
}

impl GaussianNeighbour {
    /// Reflects `v` into `[lo, hi]` (mirror at the walls, then clamp for long jumps).
    #[inline]
    fn reflect(v: f64, lo: f64, hi: f64) -> f64 {
        let v = if v < lo {
            2.0 * lo - v
        } else if v > hi {
            2.0 * hi - v
        } else {
            return v;
        };
        v.clamp(lo, hi)
    }

    #[inline]
    fn move_coordinate<R: Rng + ?Sized>(&self, i: usize, v: f64, scale: f64, rng: &mut R) -> f64 {
        let s = (self.sigma[i] * scale).max(self.min_sigma);
        let z: f64 = rng.sample(StandardNormal);
        let w = v + s * z;
        match &self.bounds {
            Some(b) => Self::reflect(w, b.lower()[i], b.upper()[i]),
            None => w,
        }
    }
}

impl Neighbour<Vec<f64>> for GaussianNeighbour {
    fn neighbour<R: Rng + ?Sized>(&mut self, current: &Vec<f64>, t: f64, rng: &mut R) -> Vec<f64> {
        let mut out = current.clone();
        self.neighbour_into(current, t, rng, &mut out);
        out
    }

    fn neighbour_into<R: Rng + ?Sized>(
        &mut self,
        current: &Vec<f64>,
        t: f64,
        rng: &mut R,
        candidate: &mut Vec<f64>,
    ) {
        let scale = if self.scale_with_temperature {
            (t / self.initial_temperature).sqrt()
        } else {
            1.0
        };
        candidate.clone_from(current);
        if self.one_coordinate {
            let i = rng.random_range(0..current.len());
            candidate[i] = self.move_coordinate(i, current[i], scale, rng);
        } else {
            for (i, c) in candidate.iter_mut().enumerate() {
                *c = self.move_coordinate(i, *c, scale, rng);
            }
        }
    }
}

/// The Gaussian neighbour's settings, for [`GaussianAnnealing::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaussianConfig {
    /// The spread of a move at `T = T_0`, the same for every coordinate (or, with box
    /// bounds and [`GaussianConfig::relative`], as a fraction of each coordinate's width).
    /// Default 1.
    pub sigma: f64,
    /// Read `sigma` as a fraction of each coordinate's box width. Default `false`.
    pub relative: bool,
    /// Shrink the spread as `sqrt(T / T_0)`. Default `true`.
    pub scale_with_temperature: bool,
    /// The smallest spread a move has. Default 0.
    pub min_sigma: f64,
    /// Move one random coordinate per step instead of all. Default `false`.
    pub one_coordinate: bool,
}

impl Default for GaussianConfig {
    fn default() -> Self {
        GaussianConfig {
            sigma: 1.0,
            relative: false,
            scale_with_temperature: true,
            min_sigma: 0.0,
            one_coordinate: false,
        }
    }
}

/// Simulated annealing of real vectors with the [`GaussianNeighbour`] and optional box
/// bounds, on any core [`Objective`].
///
/// ```
/// use mbrl_core::control::Bounds;
/// use mbrl_core::optim::{Stop, from_fn, minimize};
/// use mbrl_core::seed::rng_from_seed;
/// use mbrl_optim::anneal::{AnnealConfig, GaussianAnnealing, GaussianConfig};
///
/// let f = from_fn(2, |x: &[f64]| (x[0] - 1.0).powi(2) + (x[1] + 0.5).powi(2));
/// let bounds = Bounds::uniform(2, -2.0, 2.0).unwrap();
/// let mut sa = GaussianAnnealing::new(AnnealConfig::default(), GaussianConfig::default(),
///                                     vec![0.0, 0.0], Some(bounds)).unwrap();
/// let report = minimize(&mut sa, &f, &Stop::new().max_evaluations(5_000),
///                       &mut rng_from_seed(0)).unwrap();
/// assert!(report.cost < 1e-3);
/// assert!(GaussianAnnealing::new(AnnealConfig::default(), GaussianConfig::default(),
///                                vec![0.0; 3], Some(Bounds::uniform(2, -1.0, 1.0).unwrap()))
///     .is_err());
/// ```
#[derive(Debug, Clone)]
pub struct GaussianAnnealing {
    inner: SimulatedAnnealing<Vec<f64>, GaussianNeighbour>,
}

impl GaussianAnnealing {
    /// Annealing from `x0` (inside `bounds` if given).
    ///
    /// # Errors
    /// A bad `config` or `gaussian` (`sigma <= 0` or NaN, `min_sigma < 0`, `relative`
    /// without bounds), an empty or non-finite `x0`, bounds of another dimension than
    /// `x0`, or `x0` outside the bounds.
    pub fn new(
        config: AnnealConfig,
        gaussian: GaussianConfig,
        x0: Vec<f64>,
        bounds: Option<Bounds>,
    ) -> Result<Self> {
        config.validate()?;
        check_positive("sigma", gaussian.sigma)?;
        if !(gaussian.min_sigma >= 0.0 && gaussian.min_sigma.is_finite()) {
            return Err(Error::invalid(
                "min_sigma",
                gaussian.min_sigma,
                "must be non-negative and finite",
            ));
        }
        if x0.is_empty() {
            return Err(Error::Empty { name: "x0" });
        }
        check_all_finite("x0", &x0)?;
        let sigma = match &bounds {
            Some(b) => {
                check_dim("x0", b.dim(), x0.len())?;
                if !b.contains(&x0) {
                    return Err(Error::invalid(
                        "x0",
                        format!("{x0:?}"),
                        "must lie inside the bounds",
                    ));
                }
                if gaussian.relative {
                    let mut s = Vec::with_capacity(x0.len());
                    for (&lo, &hi) in b.lower().iter().zip(b.upper()) {
                        let w = hi - lo;
                        if !w.is_finite() {
                            return Err(Error::invalid(
                                "relative",
                                true,
                                "needs finite bounds on every coordinate",
                            ));
                        }
                        s.push(gaussian.sigma * w);
                    }
                    s
                } else {
                    vec![gaussian.sigma; x0.len()]
                }
            }
            None => {
                if gaussian.relative {
                    return Err(Error::invalid("relative", true, "needs bounds"));
                }
                vec![gaussian.sigma; x0.len()]
            }
        };
        let neighbour = GaussianNeighbour {
            sigma,
            min_sigma: gaussian.min_sigma,
            scale_with_temperature: gaussian.scale_with_temperature,
            one_coordinate: gaussian.one_coordinate,
            initial_temperature: config.initial_temperature,
            bounds,
        };
        Ok(GaussianAnnealing {
            inner: SimulatedAnnealing::new(config, x0, neighbour)?,
        })
    }

    /// The generic annealer inside (state, temperature, counters).
    pub fn inner(&self) -> &SimulatedAnnealing<Vec<f64>, GaussianNeighbour> {
        &self.inner
    }

    /// The counters of the run so far.
    pub fn stats(&self) -> AnnealStats {
        self.inner.stats
    }

    /// One step on `objective`.
    ///
    /// # Errors
    /// An objective of another dimension than the start.
    pub fn step<O, R>(&mut self, objective: &O, rng: &mut R) -> Result<()>
    where
        O: Objective + ?Sized,
        R: Rng + ?Sized,
    {
        check_dim(
            "objective dimension",
            self.inner.current.len(),
            objective.dim(),
        )?;
        self.inner.step(&|x: &Vec<f64>| objective.cost(x), rng);
        Ok(())
    }
}

impl<O: Objective + ?Sized> Minimizer<O> for GaussianAnnealing {
    type Solution = Vec<f64>;

    fn iterate<R: Rng + ?Sized>(&mut self, problem: &O, rng: &mut R) -> Result<()> {
        self.step(problem, rng)
    }

    fn best_solution(&self) -> Option<(&Vec<f64>, f64)> {
        let (x, c) = self.inner.best();
        c.is_finite().then_some((x, c))
    }

    fn evaluations(&self) -> u64 {
        self.inner.stats.evaluations
    }

    fn non_finite_evaluations(&self) -> u64 {
        self.inner.stats.non_finite
    }
}
