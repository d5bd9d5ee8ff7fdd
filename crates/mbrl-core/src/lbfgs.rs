//! Limited-memory BFGS with box bounds: the local quasi-Newton minimiser shared by the
//! workspace (Gaussian-process hyperparameter fitting, the local search of generalized
//! annealing).
//!
//! ## The method
//!
//! Quasi-Newton methods step along `d = -H g`, where `H` approximates the inverse Hessian
//! from the last `m` steps `s_k = x_{k+1} - x_k` and gradient changes
//! `y_k = g_{k+1} - g_k`. L-BFGS (Nocedal 1980; Liu & Nocedal 1989) never forms `H`: the
//! *two-loop recursion* applies it to `g` in `O(m d)`:
//!
//! ```text
//!   q = g
//!   for k = newest..oldest:  rho_k = 1/(y_k's_k);  a_k = rho_k s_k'q;  q -= a_k y_k
//!   r = gamma q,             gamma = s'y / y'y of the newest pair
//!   for k = oldest..newest:  b = rho_k y_k'r;  r += (a_k - b) s_k
//!   d = -r
//! ```
//!
//! The step length `t` along `d` comes from a line search for the strong Wolfe conditions
//! (Nocedal & Wright, *Numerical Optimization*, Algorithms 3.5 and 3.6: bracketing, then
//! zoom by safeguarded cubic interpolation):
//!
//! ```text
//!   f(x + t d) <= f(x) + c_1 t g'd          (sufficient decrease)
//!   |g(x + t d)'d| <= c_2 |g'd|              (curvature)
//! ```
//!
//! which keeps `s'y > 0`, so `H` stays positive definite.
//!
//! Box bounds `l <= x <= u` make it a projected quasi-Newton method in the spirit of
//! L-BFGS-B (Byrd, Lu, Nocedal & Zhu 1995), without its Cauchy-point subproblem: a
//! coordinate on a bound whose gradient (or direction) points outward is *active* and held
//! fixed; the direction is computed on the free coordinates; the line search runs on
//! `[0, t_max]`, where `t_max` is the step at which the first free coordinate reaches its
//! bound (that coordinate becomes active at the next iteration).
//!
//! It stops when the projected gradient `||P(x - g) - x||_inf` is at most
//! `gradient_tolerance`, when the relative decrease of `f` in an iteration is at most
//! `cost_tolerance` (scipy's `pgtol` and `ftol`, with the same defaults), or after
//! `max_iterations`.
//!
//! ```
//! use mbrl_core::control::Bounds;
//! use mbrl_core::lbfgs::{LbfgsConfig, lbfgs};
//! use mbrl_core::optim::{Gradient, Objective};
//!
//! /// Rosenbrock in 2-D.
//! struct Rosen;
//! impl Objective for Rosen {
//!     fn dim(&self) -> usize { 2 }
//!     fn cost(&self, x: &[f64]) -> f64 {
//!         (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2)
//!     }
//! }
//! impl Gradient for Rosen {
//!     fn gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
//!         g[0] = -2.0 * (1.0 - x[0]) - 400.0 * x[0] * (x[1] - x[0] * x[0]);
//!         g[1] = 200.0 * (x[1] - x[0] * x[0]);
//!         self.cost(x)
//!     }
//! }
//!
//! let config = LbfgsConfig { gradient_tolerance: 1e-10, ..LbfgsConfig::default() };
//! let free = lbfgs(&Rosen, &[-1.2, 1.0], None, &config).unwrap();
//! assert!((free.x[0] - 1.0).abs() < 1e-6 && (free.x[1] - 1.0).abs() < 1e-6);
//!
//! // With x[0] <= 0.5 the minimum moves to the bound: x = (0.5, 0.25).
//! let bounds = Bounds::new(vec![-2.0, -2.0], vec![0.5, 2.0]).unwrap();
//! let boxed = lbfgs(&Rosen, &[-1.2, 1.0], Some(&bounds), &config).unwrap();
//! assert!((boxed.x[0] - 0.5).abs() < 1e-9 && (boxed.x[1] - 0.25).abs() < 1e-6);
//! ```

use rand::Rng;

use crate::control::Bounds;
use crate::error::{
    Error, Result, check_all_finite, check_at_least, check_dim, check_non_negative, check_positive,
};
use crate::optim::{Gradient, Minimizer};

/// Settings of [`lbfgs`] and [`Lbfgs`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LbfgsConfig {
    /// Number of `(s, y)` pairs kept. Default: 10.
    pub memory: usize,
    /// Iterations at most. Default: 15,000 (scipy's `maxiter`).
    pub max_iterations: usize,
    /// Stop when the projected gradient's largest entry is at most this. Default: 1e-5
    /// (scipy's `pgtol`).
    pub gradient_tolerance: f64,
    /// Stop when `(f_k - f_{k+1}) / max(|f_k|, |f_{k+1}|, 1)` is at most this. Default:
    /// 2.220446049250313e-9 (scipy's `ftol`); 0 turns the test off.
    pub cost_tolerance: f64,
    /// Function evaluations per line search at most. Default: 20.
    pub max_line_search: usize,
    /// The sufficient-decrease constant `c_1`. Default: 1e-4.
    pub armijo: f64,
    /// The curvature constant `c_2` (`c_1 < c_2 < 1`). Default: 0.9.
    pub wolfe: f64,
}

impl Default for LbfgsConfig {
    fn default() -> Self {
        LbfgsConfig {
            memory: 10,
            max_iterations: 15_000,
            gradient_tolerance: 1e-5,
            cost_tolerance: 2.220446049250313e-9,
            max_line_search: 20,
            armijo: 1e-4,
            wolfe: 0.9,
        }
    }
}

impl LbfgsConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// `memory == 0`, `max_iterations == 0`, `max_line_search == 0`, a negative or NaN
    /// tolerance, or not `0 < armijo < wolfe < 1`.
    pub fn validate(&self) -> Result<()> {
        check_at_least("memory", self.memory, 1)?;
        check_at_least("max_iterations", self.max_iterations, 1)?;
        check_at_least("max_line_search", self.max_line_search, 1)?;
        check_non_negative("gradient_tolerance", self.gradient_tolerance)?;
        check_non_negative("cost_tolerance", self.cost_tolerance)?;
        check_positive("armijo", self.armijo)?;
        if self.armijo >= 1.0 {
            return Err(Error::invalid("armijo", self.armijo, "must lie in (0, 1)"));
        }
        if !(self.wolfe > self.armijo && self.wolfe < 1.0) {
            return Err(Error::invalid(
                "wolfe",
                self.wolfe,
                format!("must lie in (armijo, 1) = ({}, 1)", self.armijo),
            ));
        }
        Ok(())
    }
}

/// Why [`Lbfgs`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LbfgsStatus {
    /// Still running.
    Running,
    /// The projected gradient is within [`LbfgsConfig::gradient_tolerance`].
    GradientTolerance,
    /// The relative decrease fell within [`LbfgsConfig::cost_tolerance`].
    CostTolerance,
    /// [`LbfgsConfig::max_iterations`] reached.
    MaxIterations,
    /// No step along the steepest descent direction decreased `f` (the point is
    /// stationary to working precision, or `f` is not smooth there).
    LineSearchFailed,
}

/// The result of [`lbfgs`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LbfgsResult {
    /// The final point.
    pub x: Vec<f64>,
    /// `f(x)`.
    pub cost: f64,
    /// The largest entry of the projected gradient at `x`.
    pub projected_gradient: f64,
    /// Iterations made.
    pub iterations: usize,
    /// Calls of [`Gradient::gradient`] (each gives `f` and `grad f` together).
    pub evaluations: u64,
    /// Why it stopped.
    pub status: LbfgsStatus,
}

/// L-BFGS with optional box bounds, as a [`Minimizer`] (one iteration per
/// [`Minimizer::iterate`]) for the [`crate::optim::minimize`] driver; [`lbfgs`] runs it to
/// convergence.
#[derive(Debug, Clone)]
pub struct Lbfgs {
    config: LbfgsConfig,
    bounds: Option<Bounds>,
    x: Vec<f64>,
    g: Vec<f64>,
    f: f64,
    // History, ring buffers of `memory` pairs.
    s: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    rho: Vec<f64>,
    alpha: Vec<f64>,
    head: usize,
    len: usize,
    // Scratch.
    d: Vec<f64>,
    x_new: Vec<f64>,
    g_new: Vec<f64>,
    x_keep: Vec<f64>,
    g_keep: Vec<f64>,
    free: Vec<bool>,
    iterations: usize,
    evaluations: u64,
    started: bool,
    status: LbfgsStatus,
}

impl Lbfgs {
    /// A solver starting at `x0` (projected into `bounds` if given).
    ///
    /// # Errors
    /// An invalid config, a non-finite `x0`, or bounds of another dimension.
    pub fn new(config: LbfgsConfig, x0: &[f64], bounds: Option<Bounds>) -> Result<Self> {
        config.validate()?;
        check_at_least("x0 dimension", x0.len(), 1)?;
        check_all_finite("x0", x0)?;
        let n = x0.len();
        if let Some(b) = &bounds {
            check_dim("bounds", n, b.dim())?;
        }
        let mut x = x0.to_vec();
        if let Some(b) = &bounds {
            b.clip(&mut x);
        }
        let m = config.memory;
        Ok(Lbfgs {
            config,
            bounds,
            x,
            g: vec![0.0; n],
            f: f64::INFINITY,
            s: vec![vec![0.0; n]; m],
            y: vec![vec![0.0; n]; m],
            rho: vec![0.0; m],
            alpha: vec![0.0; m],
            head: 0,
            len: 0,
            d: vec![0.0; n],
            x_new: vec![0.0; n],
            g_new: vec![0.0; n],
            x_keep: vec![0.0; n],
            g_keep: vec![0.0; n],
            free: vec![true; n],
            iterations: 0,
            evaluations: 0,
            started: false,
            status: LbfgsStatus::Running,
        })
    }

    /// The current point.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// `f` at the current point (infinite before the first iteration).
    pub fn cost(&self) -> f64 {
        self.f
    }

    /// Why the solver stopped ([`LbfgsStatus::Running`] while it has not).
    pub fn status(&self) -> LbfgsStatus {
        self.status
    }

    /// Iterations made.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// The largest entry of the projected gradient `P(x - g) - x` at the current point.
    pub fn projected_gradient(&self) -> f64 {
        projected_gradient_norm(&self.x, &self.g, self.bounds.as_ref())
    }

    fn evaluate<G: Gradient + ?Sized>(&mut self, objective: &G, at_new: bool) -> f64 {
        self.evaluations += 1;
        if at_new {
            objective.gradient(&self.x_new, &mut self.g_new)
        } else {
            objective.gradient(&self.x, &mut self.g)
        }
    }

    fn start<G: Gradient + ?Sized>(&mut self, objective: &G) -> Result<()> {
        check_dim("objective dimension", self.x.len(), objective.dim())?;
        self.f = self.evaluate(objective, false);
        if !self.f.is_finite() {
            return Err(Error::numerical(format!(
                "L-BFGS: the cost at the starting point is {}",
                self.f
            )));
        }
        check_all_finite("gradient at x0", &self.g)?;
        self.started = true;
        if self.projected_gradient() <= self.config.gradient_tolerance {
            self.status = LbfgsStatus::GradientTolerance;
        }
        Ok(())
    }

    /// Marks coordinates on a bound with the gradient pushing outward as fixed.
    fn update_free_set(&mut self) {
        match &self.bounds {
            None => self.free.fill(true),
            Some(b) => {
                for i in 0..self.x.len() {
                    let at_lower = self.x[i] <= b.lower()[i] && self.g[i] > 0.0;
                    let at_upper = self.x[i] >= b.upper()[i] && self.g[i] < 0.0;
                    self.free[i] = !(at_lower || at_upper);
                }
            }
        }
    }

    /// `d = -H g` on the free coordinates (two-loop recursion).
    fn direction(&mut self) {
        let m = self.config.memory;
        for i in 0..self.d.len() {
            self.d[i] = if self.free[i] { self.g[i] } else { 0.0 };
        }
        for j in 0..self.len {
            let k = (self.head + m - 1 - j) % m;
            let a = self.rho[k] * masked_dot(&self.s[k], &self.d, &self.free);
            self.alpha[k] = a;
            for i in 0..self.d.len() {
                if self.free[i] {
                    self.d[i] -= a * self.y[k][i];
                }
            }
        }
        if self.len > 0 {
            let k = (self.head + m - 1) % m;
            let yy = masked_dot(&self.y[k], &self.y[k], &self.free);
            let sy = masked_dot(&self.s[k], &self.y[k], &self.free);
            if yy > 0.0 && sy > 0.0 {
                let gamma = sy / yy;
                self.d.iter_mut().for_each(|v| *v *= gamma);
            }
        }
        for j in (0..self.len).rev() {
            let k = (self.head + m - 1 - j) % m;
            let b = self.rho[k] * masked_dot(&self.y[k], &self.d, &self.free);
            let coef = self.alpha[k] - b;
            for i in 0..self.d.len() {
                if self.free[i] {
                    self.d[i] += coef * self.s[k][i];
                }
            }
        }
        self.d.iter_mut().for_each(|v| *v = -*v);
    }

    fn steepest_descent(&mut self) {
        for i in 0..self.d.len() {
            self.d[i] = if self.free[i] { -self.g[i] } else { 0.0 };
        }
    }

    /// Evaluates `phi(t) = f(x + t d)` and `phi'(t)` into `x_new`, `g_new`.
    fn phi<G: Gradient + ?Sized>(&mut self, objective: &G, t: f64) -> (f64, f64) {
        for i in 0..self.x.len() {
            self.x_new[i] = self.x[i] + t * self.d[i];
        }
        if let Some(b) = &self.bounds {
            // Only round-off can leave the box for t <= t_max; clip it away.
            b.clip(&mut self.x_new);
        }
        let f = self.evaluate(objective, true);
        let slope: f64 = self.g_new.iter().zip(&self.d).map(|(g, d)| g * d).sum();
        if f.is_finite() && slope.is_finite() {
            (f, slope)
        } else {
            (f64::INFINITY, f64::NAN)
        }
    }

    fn keep(&mut self) {
        self.x_keep.copy_from_slice(&self.x_new);
        self.g_keep.copy_from_slice(&self.g_new);
    }

    fn restore(&mut self) {
        self.x_new.copy_from_slice(&self.x_keep);
        self.g_new.copy_from_slice(&self.g_keep);
    }

    /// The largest step along `d` that keeps every coordinate in the box.
    fn max_step(&self) -> f64 {
        let Some(b) = &self.bounds else {
            return f64::INFINITY;
        };
        let mut t_max = f64::INFINITY;
        for i in 0..self.x.len() {
            let d = self.d[i];
            let room = if d > 0.0 {
                (b.upper()[i] - self.x[i]) / d
            } else if d < 0.0 {
                (b.lower()[i] - self.x[i]) / d
            } else {
                continue;
            };
            t_max = t_max.min(room.max(0.0));
        }
        t_max
    }

    /// Strong Wolfe line search along `d` on `(0, t_max]` (Nocedal & Wright, Alg. 3.5
    /// and 3.6). On success `x_new`, `g_new` hold the accepted point and its cost is
    /// returned. If no Wolfe point is found within the budget, the best point with
    /// sufficient decrease is returned; `None` if there is none.
    fn line_search<G: Gradient + ?Sized>(
        &mut self,
        objective: &G,
        first_step: f64,
        slope0: f64,
    ) -> Option<f64> {
        let (f0, c1, c2) = (self.f, self.config.armijo, self.config.wolfe);
        let t_max = self.max_step();
        if t_max <= 0.0 {
            return None;
        }
        let sufficient = |t: f64, f: f64| f <= f0 + c1 * t * slope0;
        let mut best: Option<(f64, f64)> = None; // (t, f) of the best sufficient point kept
        let mut remember = |this: &mut Self, t: f64, f: f64| {
            if sufficient(t, f) && best.is_none_or(|(_, fb)| f < fb) {
                this.keep();
                best = Some((t, f));
            }
        };
        let mut budget = self.config.max_line_search;
        let (mut t_prev, mut f_prev, mut d_prev) = (0.0, f0, slope0);
        let mut t = first_step.min(t_max);
        // Bracketing phase.
        let (mut lo, mut hi) = loop {
            if budget == 0 {
                let none = (f64::NAN, f64::NAN, f64::NAN);
                break (none, none);
            }
            budget -= 1;
            let (f, dphi) = self.phi(objective, t);
            remember(self, t, f);
            if !sufficient(t, f) || (t_prev > 0.0 && f >= f_prev) {
                break ((t_prev, f_prev, d_prev), (t, f, dphi));
            }
            if dphi.abs() <= -c2 * slope0 {
                return Some(f);
            }
            if dphi >= 0.0 {
                break ((t, f, dphi), (t_prev, f_prev, d_prev));
            }
            if t >= t_max {
                // Sufficient decrease at the boundary: stop there.
                return Some(f);
            }
            (t_prev, f_prev, d_prev) = (t, f, dphi);
            t = (2.0 * t).min(t_max);
        };
        // Zoom phase between lo (sufficient decrease, lower f) and hi.
        while budget > 0 && lo.0.is_finite() {
            budget -= 1;
            let (a, b) = (lo.0.min(hi.0), lo.0.max(hi.0));
            let width = b - a;
            if width <= 1e-16 * b.max(1.0) {
                break;
            }
            let mut tj = cubic_minimizer(lo, hi).unwrap_or(0.5 * (a + b));
            if !(tj > a + 0.1 * width && tj < b - 0.1 * width) {
                tj = 0.5 * (a + b);
            }
            let (f, dphi) = self.phi(objective, tj);
            remember(self, tj, f);
            if !sufficient(tj, f) || f >= lo.1 {
                hi = (tj, f, dphi);
            } else {
                if dphi.abs() <= -c2 * slope0 {
                    return Some(f);
                }
                if dphi * (hi.0 - lo.0) >= 0.0 {
                    hi = lo;
                }
                lo = (tj, f, dphi);
            }
        }
        let (_, f) = best?;
        self.restore();
        Some(f)
    }

    fn push_pair(&mut self) {
        let m = self.config.memory;
        let (mut sy, mut yy) = (0.0, 0.0);
        for i in 0..self.x.len() {
            let si = self.x_new[i] - self.x[i];
            let yi = self.g_new[i] - self.g[i];
            sy += si * yi;
            yy += yi * yi;
        }
        if sy > 0.0 && sy > 1e-10 * yy {
            let k = self.head;
            for i in 0..self.x.len() {
                self.s[k][i] = self.x_new[i] - self.x[i];
                self.y[k][i] = self.g_new[i] - self.g[i];
            }
            self.rho[k] = 1.0 / sy;
            self.head = (self.head + 1) % m;
            self.len = (self.len + 1).min(m);
        }
    }

    /// Zeroes the direction on coordinates that sit on a bound it points out of.
    fn mask_direction(&mut self) {
        if let Some(b) = &self.bounds {
            for i in 0..self.d.len() {
                let out_low = self.x[i] <= b.lower()[i] && self.d[i] < 0.0;
                let out_high = self.x[i] >= b.upper()[i] && self.d[i] > 0.0;
                if out_low || out_high {
                    self.d[i] = 0.0;
                }
            }
        }
    }

    fn slope(&self) -> f64 {
        self.g.iter().zip(&self.d).map(|(g, d)| g * d).sum()
    }

    fn unit_first_step(&self) -> f64 {
        let norm = self.d.iter().map(|v| v * v).sum::<f64>().sqrt();
        (1.0 / norm).min(1.0)
    }

    fn step<G: Gradient + ?Sized>(&mut self, objective: &G) -> Result<()> {
        self.update_free_set();
        self.direction();
        self.mask_direction();
        let mut slope = self.slope();
        if !is_descent(slope) {
            // Not a descent direction: forget the curvature pairs.
            self.len = 0;
            self.steepest_descent();
            self.mask_direction();
            slope = self.slope();
        }
        if !is_descent(slope) {
            self.status = LbfgsStatus::GradientTolerance;
            return Ok(());
        }
        // Without curvature information, a step of unit length.
        let first = if self.len == 0 {
            self.unit_first_step()
        } else {
            1.0
        };
        let mut accepted = self.line_search(objective, first, slope);
        if accepted.is_none() && self.len > 0 {
            // Retry once along steepest descent with a fresh memory.
            self.len = 0;
            self.steepest_descent();
            self.mask_direction();
            let slope = self.slope();
            if is_descent(slope) {
                accepted = self.line_search(objective, self.unit_first_step(), slope);
            }
        }
        let Some(f_new) = accepted else {
            self.status = LbfgsStatus::LineSearchFailed;
            return Ok(());
        };
        self.push_pair();
        let f_old = self.f;
        std::mem::swap(&mut self.x, &mut self.x_new);
        std::mem::swap(&mut self.g, &mut self.g_new);
        self.f = f_new;
        self.iterations += 1;
        let scale = f_old.abs().max(f_new.abs()).max(1.0);
        if self.projected_gradient() <= self.config.gradient_tolerance {
            self.status = LbfgsStatus::GradientTolerance;
        } else if (f_old - f_new) / scale <= self.config.cost_tolerance {
            self.status = LbfgsStatus::CostTolerance;
        } else if self.iterations >= self.config.max_iterations {
            self.status = LbfgsStatus::MaxIterations;
        }
        Ok(())
    }

    /// The result so far.
    pub fn result(&self) -> LbfgsResult {
        LbfgsResult {
            x: self.x.clone(),
            cost: self.f,
            projected_gradient: self.projected_gradient(),
            iterations: self.iterations,
            evaluations: self.evaluations,
            status: self.status,
        }
    }
}

/// `true` for a (strictly) negative directional derivative; false for NaN.
fn is_descent(slope: f64) -> bool {
    slope < 0.0
}

/// The minimiser of the cubic through `(t, f, f')` at both ends, if it exists.
fn cubic_minimizer(a: (f64, f64, f64), b: (f64, f64, f64)) -> Option<f64> {
    let (ta, fa, da) = a;
    let (tb, fb, db) = b;
    let d1 = da + db - 3.0 * (fa - fb) / (ta - tb);
    let disc = d1 * d1 - da * db;
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    let d2 = (tb - ta).signum() * disc.sqrt();
    let t = tb - (tb - ta) * (db + d2 - d1) / (db - da + 2.0 * d2);
    t.is_finite().then_some(t)
}

fn masked_dot(a: &[f64], b: &[f64], free: &[bool]) -> f64 {
    a.iter()
        .zip(b)
        .zip(free)
        .filter(|(_, f)| **f)
        .map(|((x, y), _)| x * y)
        .sum()
}

fn projected_gradient_norm(x: &[f64], g: &[f64], bounds: Option<&Bounds>) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..x.len() {
        let mut p = x[i] - g[i];
        if let Some(b) = bounds {
            p = b.clip_value(i, p);
        }
        worst = worst.max((p - x[i]).abs());
    }
    worst
}

impl<G: Gradient + ?Sized> Minimizer<G> for Lbfgs {
    type Solution = Vec<f64>;

    fn iterate<R: Rng + ?Sized>(&mut self, objective: &G, _rng: &mut R) -> Result<()> {
        if !self.started {
            self.start(objective)?;
        }
        if self.status == LbfgsStatus::Running {
            self.step(objective)?;
        }
        Ok(())
    }

    fn best_solution(&self) -> Option<(&Vec<f64>, f64)> {
        self.started.then_some((&self.x, self.f))
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }

    fn converged(&self) -> bool {
        self.status != LbfgsStatus::Running
    }
}

/// Minimises `objective` from `x0` within optional `bounds` by L-BFGS until a stopping
/// test of `config` holds.
///
/// # Errors
/// An invalid config, `x0` of the wrong dimension or non-finite, or a non-finite cost or
/// gradient at the starting point. A failed line search later is not an error: the result
/// says [`LbfgsStatus::LineSearchFailed`] and holds the best point reached.
pub fn lbfgs<G: Gradient + ?Sized>(
    objective: &G,
    x0: &[f64],
    bounds: Option<&Bounds>,
    config: &LbfgsConfig,
) -> Result<LbfgsResult> {
    check_dim("x0", objective.dim(), x0.len())?;
    let mut solver = Lbfgs::new(config.clone(), x0, bounds.cloned())?;
    solver.start(objective)?;
    while solver.status == LbfgsStatus::Running {
        solver.step(objective)?;
    }
    Ok(solver.result())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::{Objective, Stop, minimize};

    /// `sum_i c_i (x_i - t_i)^2`, an ill-conditioned quadratic.
    struct Quad {
        c: Vec<f64>,
        t: Vec<f64>,
    }
    impl Objective for Quad {
        fn dim(&self) -> usize {
            self.c.len()
        }
        fn cost(&self, x: &[f64]) -> f64 {
            x.iter()
                .zip(&self.c)
                .zip(&self.t)
                .map(|((x, c), t)| c * (x - t) * (x - t))
                .sum()
        }
    }
    impl Gradient for Quad {
        fn gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
            for i in 0..x.len() {
                g[i] = 2.0 * self.c[i] * (x[i] - self.t[i]);
            }
            self.cost(x)
        }
    }

    fn quad(n: usize) -> Quad {
        Quad {
            c: (0..n)
                .map(|i| 10f64.powf(i as f64 / (n - 1) as f64 * 4.0))
                .collect(),
            t: (0..n).map(|i| i as f64 - 2.0).collect(),
        }
    }

    /// The extended Rosenbrock function `sum_i 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2`.
    struct Rosenbrock(usize);
    impl Objective for Rosenbrock {
        fn dim(&self) -> usize {
            self.0
        }
        fn cost(&self, x: &[f64]) -> f64 {
            x.windows(2)
                .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
                .sum()
        }
    }
    impl Gradient for Rosenbrock {
        fn gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
            g.fill(0.0);
            for i in 0..x.len() - 1 {
                let r = x[i + 1] - x[i] * x[i];
                g[i] += -400.0 * x[i] * r - 2.0 * (1.0 - x[i]);
                g[i + 1] += 200.0 * r;
            }
            self.cost(x)
        }
    }

    #[test]
    fn ill_conditioned_quadratic_converges_to_its_minimum() {
        let q = quad(20);
        let config = LbfgsConfig {
            gradient_tolerance: 1e-8,
            cost_tolerance: 0.0,
            ..LbfgsConfig::default()
        };
        let r = lbfgs(&q, &[5.0; 20], None, &config).unwrap();
        assert_eq!(r.status, LbfgsStatus::GradientTolerance);
        for (x, t) in r.x.iter().zip(&q.t) {
            assert!((x - t).abs() < 1e-8, "{x} vs {t}");
        }
        // Every iteration costs few evaluations: the line search mostly accepts the
        // quasi-Newton step.
        assert!(r.evaluations < 2 * r.iterations as u64, "{r:?}");
    }

    #[test]
    fn rosenbrock_converges_in_tens_of_iterations() {
        // 2-D from the classic start (-1.2, 1); 10-D from the origin. Textbook L-BFGS
        // (m = 10, Wolfe search) needs some 30-40 and some 50-60 iterations.
        let config = LbfgsConfig {
            gradient_tolerance: 1e-9,
            cost_tolerance: 0.0,
            ..LbfgsConfig::default()
        };
        let r2 = lbfgs(&Rosenbrock(2), &[-1.2, 1.0], None, &config).unwrap();
        let r10 = lbfgs(&Rosenbrock(10), &[0.0; 10], None, &config).unwrap();
        for r in [&r2, &r10] {
            assert_eq!(r.status, LbfgsStatus::GradientTolerance);
            assert!(r.x.iter().all(|v| (v - 1.0).abs() < 1e-7), "{r:?}");
        }
        assert!(r2.iterations <= 60, "2-D: {} iterations", r2.iterations);
        assert!(r10.iterations <= 100, "10-D: {} iterations", r10.iterations);
    }

    #[test]
    fn active_bounds_hold_the_solution_on_the_box() {
        let q = quad(4); // targets -2, -1, 0, 1
        let b = Bounds::new(vec![-1.5, -0.5, -0.5, -0.5], vec![0.5; 4]).unwrap();
        let config = LbfgsConfig {
            gradient_tolerance: 1e-10,
            ..LbfgsConfig::default()
        };
        let r = lbfgs(&q, &[0.0; 4], Some(&b), &config).unwrap();
        let expect = [-1.5, -0.5, 0.0, 0.5];
        for (x, e) in r.x.iter().zip(expect) {
            assert!((x - e).abs() < 1e-8, "{:?}", r.x);
        }
        assert!(r.projected_gradient <= 1e-10);
    }

    #[test]
    fn start_outside_the_box_is_projected() {
        let q = quad(2);
        let b = Bounds::uniform(2, 0.0, 1.0).unwrap();
        let r = lbfgs(&q, &[10.0, -10.0], Some(&b), &LbfgsConfig::default()).unwrap();
        assert!(b.contains(&r.x));
        assert!((r.x[0] - 0.0).abs() < 1e-12 && (r.x[1] - 0.0).abs() < 1e-12);
    }

    #[test]
    fn drives_through_minimize() {
        let q = quad(5);
        let mut solver = Lbfgs::new(LbfgsConfig::default(), &[0.0; 5], None).unwrap();
        let mut rng = crate::seed::rng_from_seed(0);
        let report =
            minimize(&mut solver, &q, &Stop::new().max_iterations(1000), &mut rng).unwrap();
        assert_eq!(report.reason, crate::optim::StopReason::Converged);
        assert!(report.cost < 1e-8);
        assert_eq!(report.evaluations, solver.evaluations);
    }

    #[test]
    fn bad_input_is_an_error() {
        let q = quad(2);
        let c = LbfgsConfig::default();
        assert!(lbfgs(&q, &[0.0; 3], None, &c).is_err());
        assert!(lbfgs(&q, &[f64::NAN, 0.0], None, &c).is_err());
        let bad = LbfgsConfig {
            memory: 0,
            ..LbfgsConfig::default()
        };
        let e = lbfgs(&q, &[0.0; 2], None, &bad).unwrap_err();
        assert!(e.to_string().contains("`memory` = 0"));
        let nan = crate::optim::from_fn(1, |_: &[f64]| f64::NAN);
        struct G<F>(F);
        impl<F: Objective> Objective for G<F> {
            fn dim(&self) -> usize {
                self.0.dim()
            }
            fn cost(&self, x: &[f64]) -> f64 {
                self.0.cost(x)
            }
        }
        impl<F: Objective> Gradient for G<F> {
            fn gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
                g.fill(0.0);
                self.0.cost(x)
            }
        }
        assert!(matches!(
            lbfgs(&G(nan), &[0.0], None, &c),
            Err(Error::Numerical(_))
        ));
    }
}
