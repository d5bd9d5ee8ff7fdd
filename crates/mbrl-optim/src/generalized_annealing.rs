//! Generalized simulated annealing with a local search: the method of scipy's
//! `dual_annealing` (Tsallis & Stariolo; Xiang et al.), for box-bounded real vectors.
//!
//! # The method
//!
//! Plain annealing with a Gaussian neighbour explores too locally for functions with
//! many minima (10-D Rastrigin has about `10^10` in its box). Generalized simulated
//! annealing (GSA) draws its moves from the heavy-tailed **visiting distribution** of
//! Tsallis statistics with parameter `q_v` (in 1-D):
//!
//! ```text
//!     g(dx; T) ∝ T^(-1/(3 - q_v)) / [1 + (q_v - 1) dx^2 / T^(2/(3 - q_v))]^(1/(q_v - 1) - 1/2)
//! ```
//!
//! (`q_v -> 1` is Gaussian, `q_v = 2` Cauchy; the default 2.62 has heavier tails still),
//! sampled as `dx = sigma(T) x / |y|^((q_v - 1)/(3 - q_v))` with `x, y ~ N(0, 1)`
//! (Mantegna's algorithm). Moves leave the box and wrap back in (`lower + (x - lower) mod
//! width`). The temperature falls as
//!
//! ```text
//!     T(t) = T_0 (2^(q_v - 1) - 1) / ((1 + t)^(q_v - 1) - 1),        t = 1, 2, ...
//! ```
//!
//! and a move that raises the energy by `dE` is accepted with the **generalized
//! Metropolis** probability of parameter `q_a < 1`,
//!
//! ```text
//!     p = [1 - (1 - q_a) dE / T_a]^(1/(1 - q_a))   (0 if the bracket is negative),
//!     T_a = T(t) / t,
//! ```
//!
//! which tends to `exp(-dE / T_a)` as `q_a -> 1`. An iteration is a *Markov chain* of
//! `2n` moves: `n` that move every coordinate, then `n` that move one coordinate each.
//! When the chain improves the best point, a local search (box-bounded L-BFGS from
//! [`mbrl_core::lbfgs`]) polishes it; when `n` chains in a row bring nothing (1000 at
//! the start), a local search runs from the best point of the current chain. When
//! `T(t)` falls below `T_0 * restart_temperature_ratio`, the annealing restarts from a
//! uniform random point (the best point is kept).
//!
//! The defaults are scipy's (`initial_temp = 5230`, `restart_temp_ratio = 2e-5`,
//! `visit = 2.62`, `accept = -5`, L-BFGS capped at `min(max(6n, 100), 1000)`
//! iterations). One difference: when the chain accepts an uphill move, scipy records
//! the new point as the chain's best without its energy; here both are recorded.
//! scipy also computes a probability of a local search from the current point that,
//! with its constants (`K = 100 n`, tested against `90 n`), is never used; it is left
//! out.
//!
//! # Counting evaluations
//!
//! The annealing calls [`Objective::cost`]; the local search calls
//! [`Gradient::gradient`], which returns the cost with the gradient. Both count as one
//! evaluation in [`Minimizer::evaluations`]; [`GsaStats`] keeps them apart. scipy's
//! local search differentiates numerically, so each of its gradients costs `n + 1`
//! evaluations of `f`: [`GsaStats::finite_difference_evaluations`] is our count on that
//! footing, and [`FiniteDifference`] wraps an objective without a gradient so that the
//! run really is on that footing.
//!
//! Sources: C. Tsallis, D. A. Stariolo, "Generalized simulated annealing", Physica A
//! 233 (1996); Y. Xiang, D. Y. Sun, W. Fan, X. G. Gong, "Generalized simulated annealing
//! algorithm and its application to the Thomson model", Phys. Lett. A 233 (1997);
//! Y. Xiang, S. Gubian, B. Suomela, J. Hoeng, "Generalized simulated annealing for
//! global optimization: the GenSA package", The R Journal 5 (2013); R. N. Mantegna,
//! "Fast, accurate algorithm for numerical simulation of Lévy stable stochastic
//! processes", Phys. Rev. E 49 (1994).
//!
//! # Example
//!
//! ```
//! use mbrl_core::control::Bounds;
//! use mbrl_core::optim::{Stop, minimize};
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_optim::generalized_annealing::{GeneralizedAnnealing, GsaConfig};
//! use mbrl_optim::test_functions::Rastrigin;
//!
//! let f = Rastrigin::new(4).unwrap();
//! let bounds = Bounds::uniform(4, -5.12, 5.12).unwrap();
//! let mut gsa = GeneralizedAnnealing::new(GsaConfig::default(), bounds, None).unwrap();
//! let stop = Stop::new().max_iterations(1000).target_cost(1e-10);
//! let report = minimize(&mut gsa, &f, &stop, &mut rng_from_seed(0)).unwrap();
//! assert!(report.cost < 1e-10);
//! ```

use mbrl_core::control::Bounds;
use mbrl_core::error::{Error, Result, check_all_finite, check_dim, check_positive};
use mbrl_core::lbfgs::{LbfgsConfig, lbfgs};
use mbrl_core::optim::{Gradient, Minimizer, Objective};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// Visits beyond this are redrawn uniformly within it (scipy's `TAIL_LIMIT`).
const TAIL_LIMIT: f64 = 1e8;
/// A visit this close to a lower bound is nudged inside (scipy's `MIN_VISIT_BOUND`).
const MIN_VISIT_BOUND: f64 = 1e-10;

/// The configuration of [`GeneralizedAnnealing`]; the defaults are scipy's.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GsaConfig {
    /// `T_0` (> 0). Default 5230.
    pub initial_temperature: f64,
    /// Restart when `T(t) < T_0 * restart_temperature_ratio`, in `(0, 1)`. Default 2e-5.
    pub restart_temperature_ratio: f64,
    /// The visiting parameter `q_v`, in `(1, 3)`. Default 2.62.
    pub visiting: f64,
    /// The acceptance parameter `q_a` (< 1; scipy allows `(-1e4, -5]`). Default -5.
    pub acceptance: f64,
    /// Polish with L-BFGS (needs a [`Gradient`]; see [`FiniteDifference`]). Default `true`.
    pub local_search: bool,
    /// The L-BFGS settings; `None` for the core defaults with `max_iterations =
    /// min(max(6n, 100), 1000)` (scipy's). Default `None`.
    pub lbfgs: Option<LbfgsConfig>,
}

impl Default for GsaConfig {
    fn default() -> Self {
        GsaConfig {
            initial_temperature: 5230.0,
            restart_temperature_ratio: 2e-5,
            visiting: 2.62,
            acceptance: -5.0,
            local_search: true,
            lbfgs: None,
        }
    }
}

impl GsaConfig {
    /// Checks every field; the error names the first bad one.
    ///
    /// # Errors
    /// A temperature `<= 0` or NaN, a ratio outside `(0, 1)`, `q_v` outside `(1, 3)`,
    /// `q_a >= 1` or NaN, or a bad L-BFGS configuration.
    ///
    /// ```
    /// use mbrl_optim::generalized_annealing::GsaConfig;
    /// let bad = GsaConfig { initial_temperature: -1.0, ..GsaConfig::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("`initial_temperature` = -1"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        check_positive("initial_temperature", self.initial_temperature)?;
        let r = self.restart_temperature_ratio;
        if !(r > 0.0 && r < 1.0) {
            return Err(Error::invalid(
                "restart_temperature_ratio",
                r,
                "must lie in (0, 1)",
            ));
        }
        if !(self.visiting > 1.0 && self.visiting < 3.0) {
            return Err(Error::invalid(
                "visiting",
                self.visiting,
                "must lie in (1, 3)",
            ));
        }
        if self.acceptance.is_nan() || self.acceptance >= 1.0 {
            return Err(Error::invalid(
                "acceptance",
                self.acceptance,
                "must be below 1",
            ));
        }
        if let Some(c) = &self.lbfgs {
            c.validate()?;
        }
        Ok(())
    }
}

/// Counters of a [`GeneralizedAnnealing`] run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GsaStats {
    /// Iterations (Markov chains of `2n` moves).
    pub iterations: u64,
    /// Calls of [`Objective::cost`] (moves, starting and restart points).
    pub cost_evaluations: u64,
    /// Calls of [`Gradient::gradient`] (cost and gradient) by the local search.
    pub gradient_evaluations: u64,
    /// Local searches run.
    pub local_searches: u64,
    /// Restarts from a random point (the temperature fell below the restart level).
    pub restarts: u64,
    /// Costs that were NaN or infinite (such moves are rejected).
    pub non_finite: u64,
    /// The dimension `n` (for the finite-difference count).
    pub dim: u64,
}

impl GsaStats {
    /// `cost_evaluations + gradient_evaluations`: every call of the objective counted
    /// once (what [`Minimizer::evaluations`] reports).
    pub fn evaluations(&self) -> u64 {
        self.cost_evaluations + self.gradient_evaluations
    }

    /// `cost_evaluations + (n + 1) gradient_evaluations`: the evaluations of `f` the run
    /// would have cost had each gradient been taken by forward differences, as scipy's
    /// `dual_annealing` does (and counts).
    pub fn finite_difference_evaluations(&self) -> u64 {
        self.cost_evaluations + (self.dim + 1) * self.gradient_evaluations
    }
}

/// Generalized simulated annealing; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct GeneralizedAnnealing {
    config: GsaConfig,
    lbfgs: LbfgsConfig,
    bounds: Bounds,
    width: Vec<f64>,
    n: usize,
    x0: Option<Vec<f64>>,
    /// `sqrt(pi) f2 / (f3 (3 - q_v))` of the visiting spread.
    factor4_p: f64,
    /// `pi (1 - f5) / sin(pi (1 - f5)) / Gamma(2 - f5)`.
    factor6: f64,
    /// `2^(q_v - 1) - 1`.
    t1: f64,
    started: bool,
    current: Vec<f64>,
    current_cost: f64,
    candidate: Vec<f64>,
    best: Vec<f64>,
    best_cost: f64,
    /// The best point of the recent chains (start of the stall local search).
    xmin: Vec<f64>,
    emin: f64,
    cycle_step: u64,
    not_improved: u64,
    not_improved_max: u64,
    stats: GsaStats,
}

impl GeneralizedAnnealing {
    /// GSA in the box `bounds` (finite on every side), from `x0` or (with `None`) a
    /// uniform random point drawn at the first iteration.
    ///
    /// # Errors
    /// A bad configuration (see [`GsaConfig::validate`]), empty or infinite bounds, a
    /// zero-width coordinate, or an `x0` of another dimension, non-finite, or outside
    /// the bounds.
    pub fn new(config: GsaConfig, bounds: Bounds, x0: Option<Vec<f64>>) -> Result<Self> {
        config.validate()?;
        let n = bounds.dim();
        if n == 0 {
            return Err(Error::Empty { name: "bounds" });
        }
        check_all_finite("lower", bounds.lower())?;
        check_all_finite("upper", bounds.upper())?;
        let width: Vec<f64> = bounds
            .lower()
            .iter()
            .zip(bounds.upper())
            .map(|(l, u)| u - l)
            .collect();
        if let Some(i) = width.iter().position(|&w| w.is_nan() || w <= 0.0) {
            return Err(Error::invalid(
                "bounds",
                format!(
                    "[{}, {}] at coordinate {i}",
                    bounds.lower()[i],
                    bounds.upper()[i]
                ),
                "every coordinate needs a positive width",
            ));
        }
        if let Some(x) = &x0 {
            check_dim("x0", n, x.len())?;
            check_all_finite("x0", x)?;
            if !bounds.contains(x) {
                return Err(Error::invalid(
                    "x0",
                    format!("{x:?}"),
                    "must lie inside the bounds",
                ));
            }
        }
        let lbfgs = match &config.lbfgs {
            Some(c) => c.clone(),
            None => LbfgsConfig {
                max_iterations: (6 * n).clamp(100, 1000),
                ..LbfgsConfig::default()
            },
        };
        let qv = config.visiting;
        let pi = std::f64::consts::PI;
        let factor2 = ((4.0 - qv) * (qv - 1.0).ln()).exp();
        let factor3 = ((2.0 - qv) * 2f64.ln() / (qv - 1.0)).exp();
        let factor4_p = pi.sqrt() * factor2 / (factor3 * (3.0 - qv));
        let factor5 = 1.0 / (qv - 1.0) - 0.5;
        let d1 = 2.0 - factor5;
        let factor6 = pi * (1.0 - factor5) / (pi * (1.0 - factor5)).sin() / ln_gamma(d1).exp();
        let t1 = ((qv - 1.0) * 2f64.ln()).exp() - 1.0;
        let start = x0.clone().unwrap_or_else(|| bounds.lower().to_vec());
        Ok(GeneralizedAnnealing {
            config,
            lbfgs,
            width,
            n,
            x0,
            factor4_p,
            factor6,
            t1,
            started: false,
            candidate: start.clone(),
            best: start.clone(),
            xmin: start.clone(),
            current: start,
            current_cost: f64::INFINITY,
            best_cost: f64::INFINITY,
            emin: f64::INFINITY,
            cycle_step: 0,
            not_improved: 0,
            not_improved_max: 1000,
            stats: GsaStats {
                dim: n as u64,
                ..GsaStats::default()
            },
            bounds,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GsaConfig {
        &self.config
    }

    /// The L-BFGS settings of the local search.
    pub fn lbfgs_config(&self) -> &LbfgsConfig {
        &self.lbfgs
    }

    /// The counters of the run so far.
    pub fn stats(&self) -> GsaStats {
        self.stats
    }

    /// The temperature `T(t)` at step `t >= 1` of a cycle.
    ///
    /// ```
    /// use mbrl_core::control::Bounds;
    /// use mbrl_optim::generalized_annealing::{GeneralizedAnnealing, GsaConfig};
    /// let gsa = GeneralizedAnnealing::new(GsaConfig::default(),
    ///                                     Bounds::uniform(1, -1.0, 1.0).unwrap(), None).unwrap();
    /// assert!((gsa.temperature(1) - 5230.0).abs() < 1e-9);
    /// assert!(gsa.temperature(100) < 5230.0 * 0.01);
    /// ```
    pub fn temperature(&self, t: u64) -> f64 {
        let s = t as f64 + 1.0;
        let t2 = ((self.config.visiting - 1.0) * s.ln()).exp() - 1.0;
        self.config.initial_temperature * self.t1 / t2
    }

    /// The scale `sigma(T)` of the visiting distribution at temperature `T`: a draw is
    /// `sigma(T) x / |y|^((q_v - 1)/(3 - q_v))` with `x, y ~ N(0, 1)`. For `q_v = 2` the
    /// draws are Cauchy with scale `sigma(T) = T`.
    ///
    /// ```
    /// use mbrl_core::control::Bounds;
    /// use mbrl_optim::generalized_annealing::{GeneralizedAnnealing, GsaConfig};
    /// let config = GsaConfig { visiting: 2.0, ..GsaConfig::default() };
    /// let gsa = GeneralizedAnnealing::new(config, Bounds::uniform(1, 0.0, 1.0).unwrap(), None)
    ///     .unwrap();
    /// assert!((gsa.visiting_scale(0.7) - 0.7).abs() < 1e-12);
    /// ```
    pub fn visiting_scale(&self, temperature: f64) -> f64 {
        let qv = self.config.visiting;
        let factor1 = (temperature.ln() / (qv - 1.0)).exp();
        let factor4 = self.factor4_p * factor1;
        (-(qv - 1.0) * (self.factor6 / factor4).ln() / (3.0 - qv)).exp()
    }

    /// One draw of the visiting distribution (a 1-D move) at `temperature`; draws beyond
    /// `1e8` in size are redrawn uniformly within it, as scipy does.
    pub fn sample_visit<R: Rng + ?Sized>(&self, temperature: f64, rng: &mut R) -> f64 {
        self.visit(self.visiting_scale(temperature), rng)
    }

    /// One draw with the scale `sigma` already computed.
    #[inline]
    fn visit<R: Rng + ?Sized>(&self, sigma: f64, rng: &mut R) -> f64 {
        let qv = self.config.visiting;
        let x: f64 = rng.sample::<f64, _>(StandardNormal) * sigma;
        let y: f64 = rng.sample(StandardNormal);
        let v = x / y.abs().powf((qv - 1.0) / (3.0 - qv));
        if v > TAIL_LIMIT {
            TAIL_LIMIT * rng.random::<f64>()
        } else if v < -TAIL_LIMIT {
            -TAIL_LIMIT * rng.random::<f64>()
        } else if v.is_nan() {
            0.0
        } else {
            v
        }
    }

    /// `x` wrapped into coordinate `i`'s interval: `lower + (x - lower) mod width`
    /// (computed with `floor`, which is much faster than `fmod` for the long jumps of a
    /// hot chain), nudged off the lower bound as scipy does.
    #[inline]
    fn wrap(&self, i: usize, x: f64) -> f64 {
        let lo = self.bounds.lower()[i];
        let w = self.width[i];
        let a = x - lo;
        let mut r = if (0.0..w).contains(&a) {
            a
        } else {
            let r = a - w * (a / w).floor();
            // Round-off may land on `w` (or just below 0) for huge jumps.
            if r >= w || r < 0.0 { 0.0 } else { r }
        };
        if r < MIN_VISIT_BOUND {
            r += MIN_VISIT_BOUND;
        }
        lo + r
    }

    /// A uniform random point of the box, evaluated (redrawn up to 1000 times while its
    /// cost is not finite).
    fn reset<O, R>(&mut self, objective: &O, rng: &mut R, from_x0: bool)
    where
        O: Objective + ?Sized,
        R: Rng + ?Sized,
    {
        for attempt in 0..1000 {
            match (&self.x0, from_x0 && attempt == 0) {
                (Some(x0), true) => self.current.copy_from_slice(x0),
                _ => {
                    for i in 0..self.n {
                        self.current[i] =
                            self.bounds.lower()[i] + self.width[i] * rng.random::<f64>();
                    }
                }
            }
            let c = objective.cost(&self.current);
            self.stats.cost_evaluations += 1;
            if c.is_finite() {
                self.current_cost = c;
                return;
            }
            self.stats.non_finite += 1;
        }
        self.current_cost = f64::INFINITY;
    }

    /// L-BFGS from `x`; `Some((cost, point))` if it ends at a finite point in the box.
    fn local_search<O: Gradient + ?Sized>(
        &mut self,
        objective: &O,
        x: &[f64],
    ) -> Option<(f64, Vec<f64>)> {
        self.stats.local_searches += 1;
        match lbfgs(objective, x, Some(&self.bounds), &self.lbfgs) {
            Ok(r) => {
                self.stats.gradient_evaluations += r.evaluations;
                let valid = r.cost.is_finite()
                    && r.x.iter().all(|v| v.is_finite())
                    && self.bounds.contains(&r.x);
                valid.then_some((r.cost, r.x))
            }
            // A start where the cost or the gradient is not finite: one evaluation.
            Err(_) => {
                self.stats.gradient_evaluations += 1;
                None
            }
        }
    }

    /// One iteration: a Markov chain of `2n` moves and the local searches it calls for.
    fn iteration<O, R>(&mut self, objective: &O, rng: &mut R) -> Result<()>
    where
        O: Gradient + ?Sized,
        R: Rng + ?Sized,
    {
        check_dim("objective dimension", self.n, objective.dim())?;
        let n = self.n;
        if !self.started {
            self.started = true;
            self.reset(objective, rng, true);
            self.best.copy_from_slice(&self.current);
            self.best_cost = self.current_cost;
            self.xmin.copy_from_slice(&self.current);
            self.emin = self.current_cost;
        }
        let mut temperature = self.temperature(self.cycle_step + 1);
        if temperature < self.config.initial_temperature * self.config.restart_temperature_ratio {
            self.reset(objective, rng, false);
            self.stats.restarts += 1;
            self.cycle_step = 0;
            temperature = self.temperature(1);
        }
        let step = self.cycle_step;
        let t_accept = temperature / (step as f64 + 1.0);
        let qa = self.config.acceptance;
        self.not_improved += 1;
        let mut improved = step == 0;
        let sigma = self.visiting_scale(temperature);
        for j in 0..2 * n {
            if j < n {
                for i in 0..n {
                    let v = self.visit(sigma, rng);
                    self.candidate[i] = self.wrap(i, self.current[i] + v);
                }
            } else {
                let i = j - n;
                self.candidate.copy_from_slice(&self.current);
                let v = self.visit(sigma, rng);
                self.candidate[i] = self.wrap(i, self.current[i] + v);
            }
            let e = objective.cost(&self.candidate);
            self.stats.cost_evaluations += 1;
            if !e.is_finite() {
                self.stats.non_finite += 1;
            } else if e < self.current_cost {
                std::mem::swap(&mut self.current, &mut self.candidate);
                self.current_cost = e;
                if e < self.best_cost {
                    self.best.copy_from_slice(&self.current);
                    self.best_cost = e;
                    improved = true;
                    self.not_improved = 0;
                }
            } else {
                let r: f64 = rng.random();
                let base = 1.0 - (1.0 - qa) * (e - self.current_cost) / t_accept;
                let p = if base <= 0.0 {
                    0.0
                } else {
                    (base.ln() / (1.0 - qa)).exp()
                };
                if r <= p {
                    std::mem::swap(&mut self.current, &mut self.candidate);
                    self.current_cost = e;
                    self.xmin.copy_from_slice(&self.current);
                    self.emin = e;
                }
            }
            if self.not_improved >= self.not_improved_max
                && (j == 0 || self.current_cost < self.emin)
            {
                self.emin = self.current_cost;
                self.xmin.copy_from_slice(&self.current);
            }
        }
        if self.config.local_search {
            if improved && self.best_cost.is_finite() {
                let start = self.best.clone();
                if let Some((e, x)) = self.local_search(objective, &start)
                    && e < self.best_cost
                {
                    self.not_improved = 0;
                    self.best.copy_from_slice(&x);
                    self.best_cost = e;
                    self.current.copy_from_slice(&x);
                    self.current_cost = e;
                }
            }
            if self.not_improved >= self.not_improved_max && self.emin.is_finite() {
                let start = self.xmin.clone();
                if let Some((e, x)) = self.local_search(objective, &start)
                    && e < self.emin
                {
                    self.xmin.copy_from_slice(&x);
                    self.emin = e;
                }
                self.not_improved = 0;
                self.not_improved_max = n as u64;
                if self.emin < self.best_cost {
                    self.best.copy_from_slice(&self.xmin);
                    self.best_cost = self.emin;
                    self.current.copy_from_slice(&self.xmin);
                    self.current_cost = self.emin;
                }
            }
        }
        self.cycle_step += 1;
        self.stats.iterations += 1;
        Ok(())
    }
}

impl<O: Gradient + ?Sized> Minimizer<O> for GeneralizedAnnealing {
    type Solution = Vec<f64>;

    fn iterate<R: Rng + ?Sized>(&mut self, problem: &O, rng: &mut R) -> Result<()> {
        self.iteration(problem, rng)
    }

    fn best_solution(&self) -> Option<(&Vec<f64>, f64)> {
        self.best_cost
            .is_finite()
            .then_some((&self.best, self.best_cost))
    }

    /// Calls of the objective: costs and (local search) cost-with-gradient, each once.
    fn evaluations(&self) -> u64 {
        self.stats.evaluations()
    }

    fn non_finite_evaluations(&self) -> u64 {
        self.stats.non_finite
    }
}

/// An [`Objective`] with a forward-difference [`Gradient`]: `g_i = (f(x + h_i e_i) -
/// f(x)) / h_i`, `h_i = sqrt(eps) max(1, |x_i|)`, stepping backwards where a forward step
/// would leave the bounds. A gradient costs `n + 1` evaluations of `f`, as scipy's
/// default (`'2-point'`) does.
///
/// ```
/// use mbrl_core::optim::{Gradient, from_fn};
/// use mbrl_optim::generalized_annealing::FiniteDifference;
/// let f = FiniteDifference::new(from_fn(2, |x: &[f64]| x[0] * x[0] + 3.0 * x[1]));
/// let mut g = [0.0; 2];
/// assert_eq!(f.gradient(&[1.0, 2.0], &mut g), 7.0);
/// assert!((g[0] - 2.0).abs() < 1e-6 && (g[1] - 3.0).abs() < 1e-6);
/// ```
#[derive(Debug, Clone)]
pub struct FiniteDifference<O> {
    inner: O,
    bounds: Option<Bounds>,
}

impl<O: Objective> FiniteDifference<O> {
    /// Wraps `inner`.
    pub fn new(inner: O) -> Self {
        FiniteDifference {
            inner,
            bounds: None,
        }
    }

    /// Steps backwards where a forward step would leave `bounds`.
    pub fn with_bounds(mut self, bounds: Bounds) -> Self {
        self.bounds = Some(bounds);
        self
    }

    /// The wrapped objective.
    pub fn inner(&self) -> &O {
        &self.inner
    }
}

impl<O: Objective> Objective for FiniteDifference<O> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        self.inner.cost(x)
    }
    fn cost_batch(&self, xs: &[f64], costs: &mut [f64]) {
        self.inner.cost_batch(xs, costs)
    }
}

impl<O: Objective> Gradient for FiniteDifference<O> {
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        let f0 = self.inner.cost(x);
        let mut xh = x.to_vec();
        let sqrt_eps = f64::EPSILON.sqrt();
        for i in 0..x.len() {
            let mut h = sqrt_eps * x[i].abs().max(1.0);
            if let Some(b) = &self.bounds
                && x[i] + h > b.upper()[i]
            {
                h = -h;
            }
            xh[i] = x[i] + h;
            let hi = xh[i] - x[i];
            grad[i] = (self.inner.cost(&xh) - f0) / hi;
            xh[i] = x[i];
        }
        f0
    }
}

/// `ln Gamma(x)` for `x > 0` (Lanczos, g = 7, nine terms; relative error about 1e-15).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Gamma(x) Gamma(1 - x) = pi / sin(pi x).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_closed_forms() {
        let pi = std::f64::consts::PI;
        assert!((ln_gamma(0.5) - pi.sqrt().ln()).abs() < 1e-13);
        assert!((ln_gamma(1.0)).abs() < 1e-13);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(1.5) - (pi.sqrt() / 2.0).ln()).abs() < 1e-13);
        assert!((ln_gamma(0.25) - 3.625_609_908_221_908_f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn wrapping_keeps_visits_in_the_box() {
        let b = Bounds::uniform(1, -5.12, 5.12).unwrap();
        let g = GeneralizedAnnealing::new(GsaConfig::default(), b, None).unwrap();
        for &x in &[-1e7, -30.0, -5.12, 0.3, 5.12, 17.5, 3e8] {
            let v = g.wrap(0, x);
            assert!((-5.12..=5.12).contains(&v), "{x} -> {v}");
        }
        // Inside the box a point maps to itself; a full width later to itself too.
        assert!((g.wrap(0, 0.3) - 0.3).abs() < 1e-12);
        assert!((g.wrap(0, 0.3 + 10.24) - 0.3).abs() < 1e-12);
    }
}
