//! Objectives, optimizers, and the driver that runs them.
//!
//! Minimise `f: R^d -> R`. The pieces:
//!
//! - [`Objective`]: `f(x)` and a batched `f` over a population; [`Gradient`] adds
//!   `grad f(x)`; [`FiniteSum`] is a loss `L(theta) = sum_i l_i(theta)` over samples, whose
//!   gradient is taken on mini-batches (stochastic gradient descent).
//! - [`AskTell`]: a population method in ask-and-tell form. `ask` fills a population of
//!   candidates `x_1..x_lambda`, the caller evaluates them however it likes (in parallel,
//!   through a simulator), and `tell` hands the costs back. Warm start sets the search
//!   distribution's mean and spread: model predictive control shifts its last plan into it.
//! - [`Minimizer`]: anything that improves a solution one iteration at a time (a
//!   population method, gradient descent, annealing over permutations). Its solution type
//!   is generic.
//! - [`minimize`] / [`minimize_with`]: the loop, with stopping rules ([`Stop`]) and an
//!   [`Observer`] that sees [`Progress`] after each iteration and may stop the run.
//!
//! ```
//! use mbrl_core::optim::{AskTell, Minimizer, Objective, Stop, from_fn, minimize, ask_tell_iteration};
//! use mbrl_core::Result;
//! use rand::{Rng, RngExt};
//!
//! /// Random search around the best point so far, in ask-and-tell form.
//! struct Local { best: Vec<f64>, best_cost: f64, step: f64, evals: u64,
//!                pop: Vec<f64>, costs: Vec<f64> }
//!
//! impl AskTell for Local {
//!     fn dim(&self) -> usize { self.best.len() }
//!     fn population_size(&self) -> usize { 8 }
//!     fn ask<R: Rng + ?Sized>(&mut self, rng: &mut R, population: &mut [f64]) -> Result<()> {
//!         for (i, x) in population.iter_mut().enumerate() {
//!             *x = self.best[i % self.best.len()] + self.step * rng.random_range(-1.0..1.0);
//!         }
//!         Ok(())
//!     }
//!     fn tell(&mut self, population: &[f64], costs: &[f64]) -> Result<()> {
//!         self.evals += costs.len() as u64;
//!         for (x, &c) in population.chunks(self.best.len()).zip(costs) {
//!             if c < self.best_cost { self.best_cost = c; self.best.copy_from_slice(x); }
//!         }
//!         Ok(())
//!     }
//!     fn mean(&self) -> &[f64] { &self.best }
//!     fn best(&self) -> Option<(&[f64], f64)> { Some((&self.best, self.best_cost)) }
//!     fn warm_start(&mut self, mean: &[f64], _spread: Option<&[f64]>) -> Result<()> {
//!         self.best.copy_from_slice(mean);
//!         self.best_cost = f64::INFINITY;
//!         Ok(())
//!     }
//! }
//!
//! impl<O: Objective + ?Sized> Minimizer<O> for Local {
//!     type Solution = Vec<f64>;
//!     fn iterate<R: Rng + ?Sized>(&mut self, f: &O, rng: &mut R) -> Result<()> {
//!         let (mut pop, mut costs) = (std::mem::take(&mut self.pop), std::mem::take(&mut self.costs));
//!         let result = ask_tell_iteration(self, f, &mut pop, &mut costs, rng);
//!         (self.pop, self.costs) = (pop, costs);
//!         result
//!     }
//!     fn best_solution(&self) -> Option<(&Vec<f64>, f64)> { Some((&self.best, self.best_cost)) }
//!     fn evaluations(&self) -> u64 { self.evals }
//! }
//!
//! let sphere = from_fn(2, |x: &[f64]| x.iter().map(|v| v * v).sum());
//! let mut opt = Local { best: vec![1.0, -1.0], best_cost: f64::INFINITY, step: 0.1,
//!                       evals: 0, pop: vec![], costs: vec![] };
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let report = minimize(&mut opt, &sphere, &Stop::new().max_iterations(500), &mut rng).unwrap();
//! assert!(report.cost < 1e-2);
//! assert_eq!(report.evaluations, 8 * 500);
//! ```

use std::time::{Duration, Instant};

use rand::Rng;

use crate::error::{Error, Result, check_dim};

/// A function to minimise over `R^dim`.
///
/// `cost` takes `&self`, so one objective can be evaluated from several threads (when it
/// is `Sync`). A cost may be NaN or infinite; optimizers rank such candidates below every
/// finite one.
pub trait Objective {
    /// The dimension `d` of a point.
    fn dim(&self) -> usize;

    /// `f(x)` for a point `x` of length `dim()`.
    fn cost(&self, x: &[f64]) -> f64;

    /// `f` for each row of `xs` (`n x dim`, row-major) into `costs` (length `n`). The
    /// default calls [`Objective::cost`] per row.
    fn cost_batch(&self, xs: &[f64], costs: &mut [f64]) {
        let d = self.dim();
        for (x, c) in xs.chunks_exact(d).zip(costs.iter_mut()) {
            *c = self.cost(x);
        }
    }
}

impl<O: Objective + ?Sized> Objective for &O {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        (**self).cost(x)
    }
    fn cost_batch(&self, xs: &[f64], costs: &mut [f64]) {
        (**self).cost_batch(xs, costs)
    }
}

/// An [`Objective`] with a gradient.
///
/// ```
/// use mbrl_core::optim::{Gradient, Objective};
/// struct Parabola;
/// impl Objective for Parabola {
///     fn dim(&self) -> usize { 1 }
///     fn cost(&self, x: &[f64]) -> f64 { (x[0] - 3.0).powi(2) }
/// }
/// impl Gradient for Parabola {
///     fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
///         grad[0] = 2.0 * (x[0] - 3.0);
///         self.cost(x)
///     }
/// }
/// let mut g = [0.0];
/// assert_eq!(Parabola.gradient(&[1.0], &mut g), 4.0);
/// assert_eq!(g, [-4.0]);
/// ```
pub trait Gradient: Objective {
    /// Writes `grad f(x)` into `grad` (length `dim()`) and returns `f(x)`.
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64;
}

impl<G: Gradient + ?Sized> Gradient for &G {
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        (**self).gradient(x, grad)
    }
}

/// A loss that is a sum over samples, `L(theta) = sum_{i < n} l_i(theta)`, with gradients
/// over mini-batches of sample indices: what stochastic gradient descent minimises.
///
/// ```
/// use mbrl_core::optim::FiniteSum;
/// /// Squared distance of theta to each of the points.
/// struct Mean(Vec<f64>);
/// impl FiniteSum for Mean {
///     fn dim(&self) -> usize { 1 }
///     fn n_samples(&self) -> usize { self.0.len() }
///     fn batch_gradient(&self, theta: &[f64], batch: &[usize], grad: &mut [f64]) -> f64 {
///         grad[0] = 0.0;
///         let mut loss = 0.0;
///         for &i in batch {
///             let r = theta[0] - self.0[i];
///             loss += r * r;
///             grad[0] += 2.0 * r;
///         }
///         loss
///     }
/// }
/// let m = Mean(vec![1.0, 3.0]);
/// let mut g = [0.0];
/// assert_eq!(m.batch_gradient(&[0.0], &[0, 1], &mut g), 10.0);
/// assert_eq!(g, [-8.0]);
/// ```
pub trait FiniteSum {
    /// The number of parameters.
    fn dim(&self) -> usize;

    /// The number of samples `n`.
    fn n_samples(&self) -> usize;

    /// Writes `sum_{i in batch} grad l_i(theta)` into `grad` (overwriting it) and returns
    /// `sum_{i in batch} l_i(theta)`. Indices may repeat (sampling with replacement).
    fn batch_gradient(&self, theta: &[f64], batch: &[usize], grad: &mut [f64]) -> f64;
}

/// An [`Objective`] from a closure; see [`from_fn`].
#[derive(Clone, Copy)]
pub struct FnObjective<F> {
    dim: usize,
    f: F,
}

impl<F> std::fmt::Debug for FnObjective<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FnObjective")
            .field("dim", &self.dim)
            .finish()
    }
}

/// Wraps a closure `f(x) -> cost` over `R^dim` as an [`Objective`].
///
/// ```
/// use mbrl_core::optim::{Objective, from_fn};
/// let f = from_fn(2, |x: &[f64]| x[0] * x[1]);
/// assert_eq!(f.cost(&[2.0, 3.0]), 6.0);
/// ```
pub fn from_fn<F: Fn(&[f64]) -> f64>(dim: usize, f: F) -> FnObjective<F> {
    FnObjective { dim, f }
}

impl<F: Fn(&[f64]) -> f64> Objective for FnObjective<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn cost(&self, x: &[f64]) -> f64 {
        (self.f)(x)
    }
}

/// A population-based optimizer in ask-and-tell form over `R^dim`.
///
/// One generation: [`AskTell::ask`] writes `population_size()` candidates into the
/// caller's buffer (`population_size x dim`, row-major); the caller evaluates them (and
/// may clip or repair them); [`AskTell::tell`] receives the candidates as evaluated and
/// their costs and updates the search distribution. No allocation is needed per
/// generation.
///
/// See the [module example](self) for an implementation.
pub trait AskTell {
    /// The dimension of a candidate.
    fn dim(&self) -> usize;

    /// The number of candidates per generation.
    fn population_size(&self) -> usize;

    /// Fills `population` (`population_size() * dim()` long) with new candidates.
    ///
    /// # Errors
    /// A buffer of the wrong length.
    fn ask<R: Rng + ?Sized>(&mut self, rng: &mut R, population: &mut [f64]) -> Result<()>;

    /// Updates the search from the evaluated `population` and its `costs` (one per row).
    /// NaN and infinite costs rank below every finite cost.
    ///
    /// # Errors
    /// Buffers of the wrong length, or (method-specific) every cost non-finite.
    fn tell(&mut self, population: &[f64], costs: &[f64]) -> Result<()>;

    /// The current centre of the search distribution (the solution estimate).
    fn mean(&self) -> &[f64];

    /// The best candidate told so far and its cost, if any.
    fn best(&self) -> Option<(&[f64], f64)>;

    /// Restarts the search from `mean`, with per-coordinate spread (standard deviation)
    /// `spread` if given (otherwise the configured initial spread). Forgets the best
    /// point.
    ///
    /// # Errors
    /// Wrong lengths, non-finite values, or a negative spread.
    fn warm_start(&mut self, mean: &[f64], spread: Option<&[f64]>) -> Result<()>;

    /// Prepares the next population to be written block by block instead of by
    /// [`AskTell::ask`]: everything random is drawn from `rng` here, and the returned
    /// [`BlockAsk`] then writes any block, in any order and from any thread, so that a
    /// caller can write each block just before it evaluates it (a planner that rolls
    /// a block out on the thread that wrote it finds the block in that thread's cache).
    /// The population written is the one [`AskTell::ask`] would write from the same
    /// generator state. The default, `None`, says the optimizer writes whole populations
    /// only; the caller then uses `ask`.
    ///
    /// # Errors
    /// As [`AskTell::ask`].
    fn ask_blocks<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Option<&dyn BlockAsk>> {
        let _ = rng;
        Ok(None)
    }
}

/// A population prepared by [`AskTell::ask_blocks`], written one block of rows at a time.
///
/// Block `b` is rows `b * block_rows()` up to `(b + 1) * block_rows()` of the population
/// ([`AskTell::population_size`] x [`AskTell::dim`], row-major; the last block may be
/// shorter). Writing a block depends only on `b`, never on which blocks were written
/// before or by which thread.
pub trait BlockAsk: Sync {
    /// The rows of a block.
    fn block_rows(&self) -> usize;

    /// Writes block `b` into `rows` (its rows times [`AskTell::dim`] numbers).
    fn fill_block(&self, b: usize, rows: &mut [f64]);
}

/// One ask-evaluate-tell generation of `optimizer` on `objective`, with the caller's
/// buffers (resized here; no allocation once they have grown).
///
/// # Errors
/// A dimension mismatch between optimizer and objective, or an error of `ask`/`tell`.
pub fn ask_tell_iteration<A, O, R>(
    optimizer: &mut A,
    objective: &O,
    population: &mut Vec<f64>,
    costs: &mut Vec<f64>,
    rng: &mut R,
) -> Result<()>
where
    A: AskTell + ?Sized,
    O: Objective + ?Sized,
    R: Rng + ?Sized,
{
    check_dim("objective dimension", optimizer.dim(), objective.dim())?;
    let lambda = optimizer.population_size();
    population.resize(lambda * optimizer.dim(), 0.0);
    costs.resize(lambda, 0.0);
    optimizer.ask(rng, population)?;
    objective.cost_batch(population, costs);
    optimizer.tell(population, costs)
}

/// An iterative method that improves a solution of a problem `P` one iteration at a time.
///
/// Implemented by every optimizer of `mbrl-optim` (population methods with
/// [`ask_tell_iteration`], gradient descent on a [`FiniteSum`], annealing over any
/// solution type). [`minimize`] drives it.
pub trait Minimizer<P: ?Sized> {
    /// What a solution is (`Vec<f64>` for real vectors; a permutation for a tour).
    type Solution: Clone;

    /// Makes one iteration (one generation, one epoch, one annealing step).
    ///
    /// # Errors
    /// Method-specific: dimension mismatches, every candidate cost non-finite.
    fn iterate<R: Rng + ?Sized>(&mut self, problem: &P, rng: &mut R) -> Result<()>;

    /// The best solution found so far and its cost.
    fn best_solution(&self) -> Option<(&Self::Solution, f64)>;

    /// Objective evaluations so far.
    fn evaluations(&self) -> u64;

    /// Evaluations that returned NaN or an infinity so far. Default: 0.
    fn non_finite_evaluations(&self) -> u64 {
        0
    }

    /// `true` when the method's own convergence test holds (a collapsed spread, a zero
    /// gradient). Default: never.
    fn converged(&self) -> bool {
        false
    }
}

/// When [`minimize`] stops. Built with the methods below; at least one of
/// `max_iterations`, `max_evaluations`, `max_time` or `stall_iterations` must be set.
///
/// ```
/// use mbrl_core::optim::Stop;
/// use std::time::Duration;
/// let stop = Stop::new().max_evaluations(10_000).target_cost(1e-8)
///     .max_time(Duration::from_secs(1));
/// assert_eq!(stop.max_evaluations, Some(10_000));
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Stop {
    /// Stop after this many iterations.
    pub max_iterations: Option<u64>,
    /// Stop once this many evaluations have been made (checked after each iteration, so
    /// the last iteration may pass it by less than one iteration's evaluations).
    pub max_evaluations: Option<u64>,
    /// Stop once the best cost is at or below this value.
    pub target_cost: Option<f64>,
    /// Stop after this many consecutive iterations in which the best cost improved by
    /// less than `min_improvement`.
    pub stall_iterations: Option<u64>,
    /// The improvement that resets the stall count (default 0: any strict improvement).
    pub min_improvement: f64,
    /// Stop after this much wall-clock time.
    pub max_time: Option<Duration>,
    /// Stop when [`Minimizer::converged`] holds (default: on, via [`Stop::new`]).
    pub on_convergence: bool,
}

impl Stop {
    /// No limits yet, stopping on the method's convergence test.
    pub fn new() -> Self {
        Stop {
            on_convergence: true,
            ..Stop::default()
        }
    }

    /// Sets [`Stop::max_iterations`].
    pub fn max_iterations(mut self, n: u64) -> Self {
        self.max_iterations = Some(n);
        self
    }

    /// Sets [`Stop::max_evaluations`].
    pub fn max_evaluations(mut self, n: u64) -> Self {
        self.max_evaluations = Some(n);
        self
    }

    /// Sets [`Stop::target_cost`].
    pub fn target_cost(mut self, cost: f64) -> Self {
        self.target_cost = Some(cost);
        self
    }

    /// Sets [`Stop::stall_iterations`] and [`Stop::min_improvement`].
    pub fn stall(mut self, iterations: u64, min_improvement: f64) -> Self {
        self.stall_iterations = Some(iterations);
        self.min_improvement = min_improvement;
        self
    }

    /// Sets [`Stop::max_time`].
    pub fn max_time(mut self, time: Duration) -> Self {
        self.max_time = Some(time);
        self
    }

    /// Sets [`Stop::on_convergence`].
    pub fn on_convergence(mut self, yes: bool) -> Self {
        self.on_convergence = yes;
        self
    }

    fn validate(&self) -> Result<()> {
        if self.max_iterations.is_none()
            && self.max_evaluations.is_none()
            && self.max_time.is_none()
            && self.stall_iterations.is_none()
        {
            return Err(Error::invalid(
                "stop",
                "no limit",
                "set max_iterations, max_evaluations, max_time or stall_iterations",
            ));
        }
        if self.max_iterations == Some(0) {
            return Err(Error::invalid("max_iterations", 0, "must be at least 1"));
        }
        if self.min_improvement.is_nan() || self.min_improvement < 0.0 {
            return Err(Error::invalid(
                "min_improvement",
                self.min_improvement,
                "must be non-negative",
            ));
        }
        if let Some(t) = self.target_cost
            && t.is_nan()
        {
            return Err(Error::invalid("target_cost", t, "must not be NaN"));
        }
        Ok(())
    }
}

/// Why [`minimize`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum StopReason {
    /// [`Stop::max_iterations`] reached.
    MaxIterations,
    /// [`Stop::max_evaluations`] reached.
    MaxEvaluations,
    /// [`Stop::target_cost`] reached.
    TargetReached,
    /// No improvement for [`Stop::stall_iterations`] iterations.
    Stalled,
    /// [`Stop::max_time`] elapsed.
    TimeLimit,
    /// The method's convergence test held.
    Converged,
    /// The observer asked to stop.
    Observer,
}

/// What an [`Observer`] sees after each iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Iterations completed (1 after the first).
    pub iteration: u64,
    /// Evaluations so far.
    pub evaluations: u64,
    /// The best cost so far (infinite before any finite cost).
    pub best_cost: f64,
    /// `true` if this iteration improved the best cost.
    pub improved: bool,
    /// Wall-clock time since the start of the run.
    pub elapsed: Duration,
}

/// What an observer tells the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on.
    Continue,
    /// Stop now ([`StopReason::Observer`]).
    Stop,
}

/// Sees the [`Progress`] of a run after every iteration: for progress reports, logging
/// learning curves, or stopping early. Closures `FnMut(&Progress) -> Control` are
/// observers.
///
/// ```
/// use mbrl_core::optim::{Control, Observer, Progress};
/// let mut costs = Vec::new();
/// let mut log = |p: &Progress| { costs.push(p.best_cost); Control::Continue };
/// # let p = Progress { iteration: 1, evaluations: 10, best_cost: 0.5, improved: true,
/// #                    elapsed: std::time::Duration::ZERO };
/// assert_eq!(log.observe(&p), Control::Continue);
/// ```
pub trait Observer {
    /// Called after each iteration.
    fn observe(&mut self, progress: &Progress) -> Control;
}

impl<F: FnMut(&Progress) -> Control> Observer for F {
    fn observe(&mut self, progress: &Progress) -> Control {
        self(progress)
    }
}

/// The observer that watches nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn observe(&mut self, _: &Progress) -> Control {
        Control::Continue
    }
}

/// The outcome of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Report<S> {
    /// The best solution found.
    pub solution: S,
    /// Its cost.
    pub cost: f64,
    /// Iterations made.
    pub iterations: u64,
    /// Evaluations made.
    pub evaluations: u64,
    /// Evaluations that were NaN or infinite.
    pub non_finite: u64,
    /// Why the run stopped.
    pub reason: StopReason,
    /// Wall-clock time of the run.
    pub elapsed: Duration,
}

/// Runs `solver` on `problem` until a rule of `stop` holds; see [`minimize_with`].
///
/// # Errors
/// As [`minimize_with`].
pub fn minimize<P, M, R>(
    solver: &mut M,
    problem: &P,
    stop: &Stop,
    rng: &mut R,
) -> Result<Report<M::Solution>>
where
    P: ?Sized,
    M: Minimizer<P>,
    R: Rng + ?Sized,
{
    minimize_with(solver, problem, stop, &mut NoObserver, rng)
}

/// Runs `solver` on `problem` until a rule of `stop` holds or `observer` stops it, and
/// reports the best solution.
///
/// The rules are checked after every iteration in this order: observer, target cost,
/// convergence, evaluations, iterations, stall, time.
///
/// # Errors
/// A `stop` without any limit, an error of the solver, or no solution at all at the end
/// (every evaluation non-finite).
pub fn minimize_with<P, M, R, Ob>(
    solver: &mut M,
    problem: &P,
    stop: &Stop,
    observer: &mut Ob,
    rng: &mut R,
) -> Result<Report<M::Solution>>
where
    P: ?Sized,
    M: Minimizer<P>,
    R: Rng + ?Sized,
    Ob: Observer + ?Sized,
{
    stop.validate()?;
    let start = Instant::now();
    let evals0 = solver.evaluations();
    let non_finite0 = solver.non_finite_evaluations();
    let mut best = solver
        .best_solution()
        .map_or(f64::INFINITY, |(_, c)| c)
        .min(f64::INFINITY);
    let mut stalled = 0u64;
    let mut iteration = 0u64;
    let reason = loop {
        solver.iterate(problem, rng)?;
        iteration += 1;
        let cost = solver.best_solution().map_or(f64::INFINITY, |(_, c)| c);
        let improved = cost < best;
        if cost < best - stop.min_improvement || (stop.min_improvement == 0.0 && improved) {
            stalled = 0;
        } else {
            stalled += 1;
        }
        if improved {
            best = cost;
        }
        let evaluations = solver.evaluations() - evals0;
        let elapsed = start.elapsed();
        let progress = Progress {
            iteration,
            evaluations,
            best_cost: best,
            improved,
            elapsed,
        };
        if observer.observe(&progress) == Control::Stop {
            break StopReason::Observer;
        }
        if stop.target_cost.is_some_and(|t| best <= t) {
            break StopReason::TargetReached;
        }
        if stop.on_convergence && solver.converged() {
            break StopReason::Converged;
        }
        if stop.max_evaluations.is_some_and(|n| evaluations >= n) {
            break StopReason::MaxEvaluations;
        }
        if stop.max_iterations.is_some_and(|n| iteration >= n) {
            break StopReason::MaxIterations;
        }
        if stop.stall_iterations.is_some_and(|n| stalled >= n) {
            break StopReason::Stalled;
        }
        if stop.max_time.is_some_and(|t| elapsed >= t) {
            break StopReason::TimeLimit;
        }
    };
    let (solution, cost) = solver.best_solution().ok_or_else(|| {
        Error::numerical("no finite cost was found: every evaluation was NaN or infinite")
    })?;
    Ok(Report {
        solution: solution.clone(),
        cost,
        iterations: iteration,
        evaluations: solver.evaluations() - evals0,
        non_finite: solver.non_finite_evaluations() - non_finite0,
        reason,
        elapsed: start.elapsed(),
    })
}

/// Ranks costs for minimisation with NaN and infinities last: a total order in which
/// every finite cost is below every non-finite one (`-inf` included, which signals a
/// broken model rather than a perfect candidate).
///
/// ```
/// use mbrl_core::optim::rank_cost;
/// let mut c = [f64::NAN, 1.0, f64::NEG_INFINITY, -2.0];
/// c.sort_by(|a, b| rank_cost(*a).total_cmp(&rank_cost(*b)));
/// assert_eq!(&c[..2], &[-2.0, 1.0]);
/// ```
#[inline]
pub fn rank_cost(cost: f64) -> f64 {
    if cost.is_finite() {
        cost
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Halves x each iteration; cost |x|; one evaluation per iteration.
    struct Halver {
        x: Vec<f64>,
        cost: f64,
        evals: u64,
    }

    impl<O: Objective + ?Sized> Minimizer<O> for Halver {
        type Solution = Vec<f64>;
        fn iterate<R: Rng + ?Sized>(&mut self, f: &O, _: &mut R) -> Result<()> {
            self.x[0] *= 0.5;
            self.cost = f.cost(&self.x);
            self.evals += 1;
            Ok(())
        }
        fn best_solution(&self) -> Option<(&Vec<f64>, f64)> {
            self.cost.is_finite().then_some((&self.x, self.cost))
        }
        fn evaluations(&self) -> u64 {
            self.evals
        }
        fn converged(&self) -> bool {
            self.x[0] < 1e-3
        }
    }

    fn halver() -> Halver {
        Halver {
            x: vec![1.0],
            cost: f64::INFINITY,
            evals: 0,
        }
    }

    fn abs() -> impl Objective {
        from_fn(1, |x: &[f64]| x[0].abs())
    }

    #[test]
    fn each_stopping_rule_stops_where_it_should() {
        let mut rng = crate::seed::rng_from_seed(0);
        let r = minimize(
            &mut halver(),
            &abs(),
            &Stop::new().max_iterations(3),
            &mut rng,
        )
        .unwrap();
        assert_eq!(
            (r.iterations, r.reason, r.cost),
            (3, StopReason::MaxIterations, 0.125)
        );
        let r = minimize(
            &mut halver(),
            &abs(),
            &Stop::new().max_evaluations(5),
            &mut rng,
        )
        .unwrap();
        assert_eq!((r.evaluations, r.reason), (5, StopReason::MaxEvaluations));
        let stop = Stop::new().max_iterations(100).target_cost(0.1);
        let r = minimize(&mut halver(), &abs(), &stop, &mut rng).unwrap();
        assert_eq!((r.iterations, r.reason), (4, StopReason::TargetReached));
        let r = minimize(
            &mut halver(),
            &abs(),
            &Stop::new().max_iterations(100),
            &mut rng,
        )
        .unwrap();
        // 2^-10 < 1e-3 <= 2^-9
        assert_eq!((r.iterations, r.reason), (10, StopReason::Converged));
        let stop = Stop::new()
            .max_iterations(100)
            .on_convergence(false)
            .stall(2, 0.1);
        let r = minimize(&mut halver(), &abs(), &stop, &mut rng).unwrap();
        // Best costs 0.5, 0.25, 0.125 improve by >= 0.1 (the count resets); 0.0625 and
        // 0.03125 improve by less and stall twice: stop after iteration 5.
        assert_eq!((r.iterations, r.reason), (5, StopReason::Stalled));
    }

    #[test]
    fn observer_sees_every_iteration_and_can_stop() {
        let mut rng = crate::seed::rng_from_seed(0);
        let mut seen = Vec::new();
        let mut obs = |p: &Progress| {
            seen.push((p.iteration, p.best_cost));
            if p.iteration == 2 {
                Control::Stop
            } else {
                Control::Continue
            }
        };
        let stop = Stop::new().max_iterations(10);
        let r = minimize_with(&mut halver(), &abs(), &stop, &mut obs, &mut rng).unwrap();
        assert_eq!(r.reason, StopReason::Observer);
        assert_eq!(seen, vec![(1, 0.5), (2, 0.25)]);
    }

    #[test]
    fn a_stop_without_limits_is_an_error() {
        let mut rng = crate::seed::rng_from_seed(0);
        let err = minimize(&mut halver(), &abs(), &Stop::new(), &mut rng).unwrap_err();
        assert!(err.to_string().contains("`stop`"), "{err}");
        let err = minimize(
            &mut halver(),
            &abs(),
            &Stop::new().max_iterations(0),
            &mut rng,
        );
        assert!(err.is_err());
    }

    #[test]
    fn no_finite_solution_is_an_error() {
        let mut rng = crate::seed::rng_from_seed(0);
        let nan = from_fn(1, |_: &[f64]| f64::NAN);
        let err = minimize(
            &mut halver(),
            &nan,
            &Stop::new().max_iterations(2),
            &mut rng,
        );
        assert!(matches!(err, Err(Error::Numerical(_))));
    }
}
