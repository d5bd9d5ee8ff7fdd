//! The cross-entropy method (CEM).
//!
//! CEM minimises `f: R^d -> R` by refitting a sampling distribution to its best samples.
//! Each generation, with `N` the population and `K` the number of elites:
//!
//! ```text
//!     x_1..x_N ~ N(mu, diag(sigma^2))                   (or N(mu, Sigma), full covariance)
//!     E = the K samples of lowest cost                 (or every sample at or below the
//!                                                        rho-quantile of the costs)
//!     mu_E = (1/K) sum_{x in E} x,    sigma_E^2 = (1/K) sum_{x in E} (x - mu_E)^2
//!     mu    <- alpha_mu    mu    + (1 - alpha_mu)    mu_E
//!     sigma <- max(alpha_sigma sigma + (1 - alpha_sigma) sigma_E, sigma_min)
//! ```
//!
//! With full covariance `Sigma_E = (1/K) sum (x - mu_E)(x - mu_E)^T`, the smoothing
//! applies to `Sigma` (`Sigma <- alpha_sigma Sigma + (1 - alpha_sigma) Sigma_E`), the
//! floor to its diagonal, and samples are `mu + L z` with `L L^T = Sigma` (faer's
//! Cholesky; a rank-deficient `Sigma_E`, as when `K <= d`, gets a small jitter on its
//! diagonal until it factors).
//!
//! The options, each a field of [`CemConfig`]:
//!
//! - **Smoothing** (`alpha`): the plain update (`alpha = 0`) can shrink the spread faster
//!   than the mean travels, so that the search freezes short of the optimum. On the
//!   worked example below (minimise `(a - 2)^2` from `mu = 0`, `sigma = 2`, 20 samples, 5
//!   elites) the plain update reaches `|mu - 2| < 0.01` for about 87% of seeds and stalls
//!   for the rest; smoothing the spread with the default `alpha_sigma = 0.4` brings
//!   `|mu - 2| < 1e-3` within 15 generations for every one of 1000 seeds tested.
//! - **A floor on the spread** (`min_std`), to keep exploring (a receding-horizon
//!   planner wants one).
//! - **Box bounds**: samples clipped into the box, or drawn from the normal truncated to
//!   the box (per coordinate, Robert's exact rejection sampler; diagonal covariance).
//! - **Elite keeping** (iCEM): the best `keep_elites * K` elites of a generation are
//!   carried into the next population and evaluated again (Pinneri et al. 2020).
//! - **What is returned**: the best sample seen, or the final elite mean (then evaluated
//!   once per generation so that its cost is known).
//!
//! NaN and infinite costs rank below every finite cost (they are never elites while a
//! finite cost is left) and are counted ([`Cem::non_finite`], and
//! [`Report::non_finite`](mbrl_core::optim::Report::non_finite) through
//! [`minimize`](mbrl_core::optim::minimize)). A generation in which every cost is
//! non-finite is an error.
//!
//! The loop allocates nothing per generation: the population, costs, elite indices,
//! kept elites and the Cholesky workspace are buffers made when the solver is built and
//! reused in place (a counting allocator checks it in `tests/cem_alloc.rs`), and elites
//! are found by partial selection (`select_nth_unstable_by`), not a sort.
//!
//! Sources: Rubinstein, *Optimization of computer simulation models with rare events*
//! (EJOR 1997); Rubinstein & Kroese, *The Cross-Entropy Method* (Springer 2004) and de
//! Boer et al., *A tutorial on the cross-entropy method* (Ann. Oper. Res. 2005), for the
//! method, the smoothing and the two-peak example; Pinneri et al., *Sample-efficient
//! cross-entropy method for real-time planning* (CoRL 2020) for elite keeping; Robert,
//! *Simulation of truncated normal variables* (Stat. Comput. 1995) for the truncated
//! normal.
//!
//! ```
//! use mbrl_core::optim::{AskTell, Stop, from_fn, minimize};
//! use mbrl_optim::{Cem, CemConfig, Elites};
//!
//! // The worked example: maximise -(a - 2)^2, i.e. minimise (a - 2)^2.
//! let f = from_fn(1, |a: &[f64]| (a[0] - 2.0).powi(2));
//! let config = CemConfig { population: 20, elites: Elites::Count(5), ..CemConfig::default() };
//! let mut cem = Cem::new(config, &[0.0], &[2.0]).unwrap(); // mu0 = 0, sigma0^2 = 4
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let report = minimize(&mut cem, &f, &Stop::new().max_iterations(15), &mut rng).unwrap();
//! assert!((cem.mean()[0] - 2.0).abs() < 1e-3);
//! assert!((report.solution[0] - 2.0).abs() < 1e-3);
//! ```

use std::mem::MaybeUninit;

use faer::Mat;
use faer::dyn_stack::MemStack;
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use mbrl_core::control::Bounds;
use mbrl_core::error::{
    Error, Result, check_all_finite, check_at_least, check_dim, check_non_negative,
    check_open_unit_interval,
};
use mbrl_core::optim::{AskTell, Minimizer, Objective, ask_tell_iteration, rank_cost};
use rand::{Rng, RngExt};
use rand_distr::{Exp1, StandardNormal};

/// The shape of the sampling distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Covariance {
    /// `N(mu, diag(sigma^2))`: `2 d` numbers, `O(N d)` per generation.
    Diagonal,
    /// `N(mu, Sigma)` with a full covariance: learns correlations (a curved valley), at
    /// `O(N d^2 + d^3)` per generation.
    Full,
}

/// Which samples are elites.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Elites {
    /// The `K` samples of lowest cost, `1 <= K <= population`.
    Count(usize),
    /// The samples whose cost is at or below the `rho`-quantile of the generation's
    /// costs, `0 < rho <= 1`: the `ceil(rho N)` best, plus any tied with the last of
    /// them (Rubinstein's level `gamma_t`).
    Quantile(f64),
}

/// How box bounds are enforced on the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum BoundHandling {
    /// Draw from the unbounded distribution, then clip into the box (mass piles up on
    /// the faces: fine for actuator limits).
    Clip,
    /// Draw each coordinate from the normal truncated to its interval (needs
    /// [`Covariance::Diagonal`]).
    TruncatedNormal,
}

/// What [`Minimizer::best_solution`] (and so [`minimize`](mbrl_core::optim::minimize))
/// returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum CemSolution {
    /// The sample of lowest cost seen so far.
    BestSeen,
    /// The current mean `mu`, evaluated once after each generation (one more
    /// evaluation per generation). Better for noisy costs, where the best sample's cost
    /// is biased low.
    EliteMean,
}

/// The configuration of [`Cem`], with documented defaults, validated by [`Cem::new`].
///
/// The default is the *regularised* update: the spread is smoothed
/// (`std_smoothing = 0.4`), the mean is not. [`CemConfig::plain`] is the textbook update
/// with no smoothing.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CemConfig {
    /// Samples per generation, `N >= 1`. Default 100.
    pub population: usize,
    /// Which samples are elites. Default `Count(10)`.
    pub elites: Elites,
    /// Diagonal or full covariance. Default [`Covariance::Diagonal`].
    pub covariance: Covariance,
    /// `alpha_mu` in `[0, 1)`: weight of the old mean. Default 0.
    pub mean_smoothing: f64,
    /// `alpha_sigma` in `[0, 1)`: weight of the old spread (standard deviations, or the
    /// covariance matrix when full). Default 0.4.
    pub std_smoothing: f64,
    /// `sigma_min >= 0`: floor on every standard deviation. Default 0.
    pub min_std: f64,
    /// A box the samples must lie in. Default `None`.
    pub bounds: Option<Bounds>,
    /// How the box is enforced. Default [`BoundHandling::Clip`].
    pub bound_handling: BoundHandling,
    /// Fraction of the elites carried into the next population (iCEM), in `[0, 1]`;
    /// `round(keep_elites * K)` rows, which must leave at least one fresh sample.
    /// Default 0.
    pub keep_elites: f64,
    /// What is returned. Default [`CemSolution::BestSeen`].
    pub solution: CemSolution,
    /// [`Minimizer::converged`] holds once every standard deviation is at or below this
    /// (with a `min_std` above it, the search never converges by this test). Default
    /// `1e-12`.
    pub std_tolerance: f64,
}

impl Default for CemConfig {
    fn default() -> Self {
        CemConfig {
            population: 100,
            elites: Elites::Count(10),
            covariance: Covariance::Diagonal,
            mean_smoothing: 0.0,
            std_smoothing: 0.4,
            min_std: 0.0,
            bounds: None,
            bound_handling: BoundHandling::Clip,
            keep_elites: 0.0,
            solution: CemSolution::BestSeen,
            std_tolerance: 1e-12,
        }
    }
}

impl CemConfig {
    /// The plain (textbook) update: `population` samples, the `elites` best refit the
    /// mean and standard deviation directly, no smoothing, no floor.
    pub fn plain(population: usize, elites: usize) -> Self {
        CemConfig {
            population,
            elites: Elites::Count(elites),
            std_smoothing: 0.0,
            ..CemConfig::default()
        }
    }

    /// The number of elites `K` the configuration asks for (before ties of a quantile).
    pub fn n_elites(&self) -> usize {
        match self.elites {
            Elites::Count(k) => k,
            Elites::Quantile(rho) => {
                ((rho * self.population as f64).ceil() as usize).clamp(1, self.population.max(1))
            }
        }
    }

    /// The number of elites carried into the next population.
    pub fn n_kept(&self) -> usize {
        (self.keep_elites * self.n_elites() as f64).round() as usize
    }

    /// Checks every field.
    ///
    /// # Errors
    /// A population of 0; elites of 0 or above the population; a quantile outside
    /// `(0, 1]`; a smoothing outside `[0, 1)`; a negative or non-finite `min_std` or
    /// `std_tolerance`; `keep_elites` outside `[0, 1]` or leaving no fresh sample; a
    /// truncated normal with full covariance.
    pub fn validate(&self) -> Result<()> {
        check_at_least("population", self.population, 1)?;
        match self.elites {
            Elites::Count(k) => {
                check_at_least("elites", k, 1)?;
                if k > self.population {
                    return Err(Error::invalid(
                        "elites",
                        k,
                        format!("must be at most population = {}", self.population),
                    ));
                }
            }
            Elites::Quantile(rho) => check_open_unit_interval("elite quantile", rho)?,
        }
        let below_one = |name: &'static str, v: f64| {
            if (0.0..1.0).contains(&v) {
                Ok(())
            } else {
                Err(Error::invalid(name, v, "must lie in [0, 1)"))
            }
        };
        below_one("mean_smoothing", self.mean_smoothing)?;
        below_one("std_smoothing", self.std_smoothing)?;
        check_non_negative("min_std", self.min_std)?;
        check_non_negative("std_tolerance", self.std_tolerance)?;
        if !(0.0..=1.0).contains(&self.keep_elites) {
            return Err(Error::invalid(
                "keep_elites",
                self.keep_elites,
                "must lie in [0, 1]",
            ));
        }
        if self.n_kept() >= self.population {
            return Err(Error::invalid(
                "keep_elites",
                self.keep_elites,
                format!(
                    "keeps {} of a population of {}: at least one sample must be fresh",
                    self.n_kept(),
                    self.population
                ),
            ));
        }
        if self.bound_handling == BoundHandling::TruncatedNormal
            && self.covariance == Covariance::Full
        {
            return Err(Error::invalid(
                "bound_handling",
                "TruncatedNormal",
                "needs covariance = Diagonal (use Clip with a full covariance)",
            ));
        }
        Ok(())
    }
}

/// The cross-entropy method; see the [module docs](self).
///
/// Implements [`AskTell`] (with warm start, for planners) and [`Minimizer`] over any
/// [`Objective`] (one generation per iteration, through
/// [`ask_tell_iteration`]).
#[derive(Debug, Clone)]
pub struct Cem {
    config: CemConfig,
    n_elites: usize,
    n_keep: usize,
    mean: Vec<f64>,
    std: Vec<f64>,
    initial_std: Vec<f64>,
    /// Full covariance: `Sigma` (symmetric), its Cholesky workspace, `L` row-major lower.
    cov: Mat<f64>,
    chol: Mat<f64>,
    lower: Vec<f64>,
    scratch: Vec<MaybeUninit<u8>>,
    elite_mean: Vec<f64>,
    order: Vec<usize>,
    kept: Vec<f64>,
    kept_rows: usize,
    best: Vec<f64>,
    best_cost: f64,
    mean_cost: f64,
    generations: u64,
    evaluations: u64,
    non_finite: u64,
    last_elites: usize,
    pop: Vec<f64>,
    costs: Vec<f64>,
}

impl Cem {
    /// CEM starting from mean `mean0` with per-coordinate standard deviations `std0`.
    ///
    /// # Errors
    /// An invalid `config` ([`CemConfig::validate`]); an empty `mean0`; `std0` of
    /// another length, negative, or not finite; non-finite `mean0`; bounds of another
    /// dimension.
    pub fn new(config: CemConfig, mean0: &[f64], std0: &[f64]) -> Result<Self> {
        config.validate()?;
        let d = mean0.len();
        check_at_least("mean0 length", d, 1)?;
        check_dim("std0", d, std0.len())?;
        check_all_finite("mean0", mean0)?;
        check_spread("std0", std0)?;
        if let Some(b) = &config.bounds {
            check_dim("bounds", d, b.dim())?;
        }
        let n = config.population;
        let n_elites = config.n_elites();
        let n_keep = config.n_kept();
        let full = config.covariance == Covariance::Full;
        let (cov, chol, lower, scratch) = if full {
            let req = cholesky_in_place_scratch::<f64>(d, faer::Par::Seq, Default::default());
            (
                Mat::zeros(d, d),
                Mat::zeros(d, d),
                vec![0.0; d * d],
                vec![MaybeUninit::new(0u8); req.unaligned_bytes_required()],
            )
        } else {
            (Mat::zeros(0, 0), Mat::zeros(0, 0), Vec::new(), Vec::new())
        };
        let mut cem = Cem {
            n_elites,
            n_keep,
            mean: mean0.to_vec(),
            std: std0.to_vec(),
            initial_std: std0.to_vec(),
            cov,
            chol,
            lower,
            scratch,
            elite_mean: vec![0.0; d],
            order: Vec::with_capacity(n),
            kept: vec![0.0; n_keep * d],
            kept_rows: 0,
            best: vec![0.0; d],
            best_cost: f64::INFINITY,
            mean_cost: f64::INFINITY,
            generations: 0,
            evaluations: 0,
            non_finite: 0,
            last_elites: 0,
            pop: Vec::with_capacity(n * d),
            costs: Vec::with_capacity(n),
            config,
        };
        if full {
            cem.reset_covariance()?;
        }
        Ok(cem)
    }

    /// CEM from `mean0` with the same standard deviation `std0` in every coordinate.
    ///
    /// # Errors
    /// As [`Cem::new`].
    pub fn isotropic(config: CemConfig, mean0: &[f64], std0: f64) -> Result<Self> {
        Cem::new(config, mean0, &vec![std0; mean0.len()])
    }

    /// The configuration.
    pub fn config(&self) -> &CemConfig {
        &self.config
    }

    /// The current standard deviations `sigma` (the square roots of `Sigma`'s diagonal
    /// with full covariance).
    pub fn std(&self) -> &[f64] {
        &self.std
    }

    /// The current covariance `Sigma` (`d x d`, row-major) when the covariance is full,
    /// `diag(sigma^2)` otherwise.
    pub fn covariance(&self) -> Vec<f64> {
        let d = self.mean.len();
        let mut out = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                out[i * d + j] = if self.config.covariance == Covariance::Full {
                    self.cov[(i, j)]
                } else if i == j {
                    self.std[i] * self.std[i]
                } else {
                    0.0
                };
            }
        }
        out
    }

    /// Generations told so far.
    pub fn generations(&self) -> u64 {
        self.generations
    }

    /// Costs told so far (plus the evaluations of the mean with
    /// [`CemSolution::EliteMean`]).
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Costs told so far that were NaN or infinite.
    pub fn non_finite(&self) -> u64 {
        self.non_finite
    }

    /// The number of elites of the last generation (`K`, or more with quantile ties, or
    /// fewer when some of the `K` best costs were non-finite).
    pub fn last_elite_count(&self) -> usize {
        self.last_elites
    }

    /// `K`, the configured number of elites.
    pub fn n_elites(&self) -> usize {
        self.n_elites
    }

    /// Rebuilds `Sigma = diag(std^2)` and its factor.
    fn reset_covariance(&mut self) -> Result<()> {
        let d = self.mean.len();
        self.cov.fill(0.0);
        for i in 0..d {
            self.cov[(i, i)] = self.std[i] * self.std[i];
        }
        self.factor()
    }

    /// Factors `Sigma` into `self.lower` (row-major lower triangle), adding a jitter to
    /// the diagonal until it is positive definite. No allocation.
    fn factor(&mut self) -> Result<()> {
        let d = self.mean.len();
        let mean_var = (0..d).map(|i| self.cov[(i, i)]).sum::<f64>() / d as f64;
        if mean_var == 0.0 {
            // Collapsed: sample the mean itself.
            self.lower.fill(0.0);
            return Ok(());
        }
        let mut jitter = 0.0;
        for _ in 0..12 {
            for j in 0..d {
                for i in 0..d {
                    self.chol[(i, j)] = self.cov[(i, j)];
                }
                self.chol[(j, j)] += jitter;
            }
            let stack = MemStack::new(&mut self.scratch);
            let ok = cholesky_in_place(
                self.chol.as_mut(),
                Default::default(),
                faer::Par::Seq,
                stack,
                Default::default(),
            )
            .is_ok();
            if ok {
                for i in 0..d {
                    for j in 0..=i {
                        self.lower[i * d + j] = self.chol[(i, j)];
                    }
                    for j in i + 1..d {
                        self.lower[i * d + j] = 0.0;
                    }
                }
                return Ok(());
            }
            jitter = if jitter == 0.0 {
                1e-12 * mean_var
            } else {
                jitter * 10.0
            };
        }
        Err(Error::numerical(format!(
            "CEM: the elite covariance is not positive definite even with a jitter of {jitter}"
        )))
    }

    /// Draws one fresh sample into `x`.
    #[inline]
    fn sample_row<R: Rng + ?Sized>(&self, rng: &mut R, x: &mut [f64]) {
        let d = self.mean.len();
        match self.config.covariance {
            Covariance::Diagonal => match (&self.config.bounds, self.config.bound_handling) {
                (Some(b), BoundHandling::TruncatedNormal) => {
                    for (j, v) in x.iter_mut().enumerate() {
                        *v = truncated_normal(
                            self.mean[j],
                            self.std[j],
                            b.lower()[j],
                            b.upper()[j],
                            rng,
                        );
                    }
                }
                (bounds, _) => {
                    for (j, v) in x.iter_mut().enumerate() {
                        let z: f64 = rng.sample(StandardNormal);
                        *v = self.mean[j] + self.std[j] * z;
                    }
                    if let Some(b) = bounds {
                        b.clip(x);
                    }
                }
            },
            Covariance::Full => {
                for v in x.iter_mut() {
                    *v = rng.sample(StandardNormal);
                }
                // x_i = mu_i + sum_{j <= i} L_ij z_j, from the last row up so that the
                // z_j still needed are not yet overwritten.
                for i in (0..d).rev() {
                    let row = &self.lower[i * d..i * d + i + 1];
                    let mut acc = self.mean[i];
                    for (l, z) in row.iter().zip(&x[..=i]) {
                        acc += l * z;
                    }
                    x[i] = acc;
                }
                if let Some(b) = &self.config.bounds {
                    b.clip(x);
                }
            }
        }
    }

    /// The elites of the told generation into `self.order[..m]`; returns `m`.
    fn select_elites(&mut self, costs: &[f64]) -> usize {
        let n = costs.len();
        let k = self.n_elites.min(n);
        self.order.clear();
        self.order.extend(0..n);
        let key = |i: &usize| rank_cost(costs[*i]);
        if k < n {
            self.order
                .select_nth_unstable_by(k - 1, |a, b| key(a).total_cmp(&key(b)));
        }
        let mut m = k;
        if let Elites::Quantile(_) = self.config.elites {
            // Rubinstein's level: every sample tied with the k-th best is an elite too.
            let gamma = key(&self.order[k - 1]);
            if gamma.is_finite() {
                for i in k..n {
                    if key(&self.order[i]) == gamma {
                        self.order.swap(m, i);
                        m += 1;
                    }
                }
            }
        }
        // Non-finite costs are never elites while a finite one is left: move them out.
        let mut finite = 0;
        for i in 0..m {
            if costs[self.order[i]].is_finite() {
                self.order.swap(finite, i);
                finite += 1;
            }
        }
        finite
    }
}

/// `Ok(())` if every entry of a spread is finite and non-negative.
fn check_spread(name: &'static str, spread: &[f64]) -> Result<()> {
    for (i, &s) in spread.iter().enumerate() {
        if !(s >= 0.0 && s.is_finite()) {
            return Err(Error::invalid(
                name,
                format!("{s} at coordinate {i}"),
                "standard deviations must be non-negative and finite",
            ));
        }
    }
    Ok(())
}

impl AskTell for Cem {
    fn dim(&self) -> usize {
        self.mean.len()
    }

    fn population_size(&self) -> usize {
        self.config.population
    }

    /// Fills `population` with `N` rows: the kept elites of the last generation first
    /// (iCEM, after the first generation), then fresh samples.
    fn ask<R: Rng + ?Sized>(&mut self, rng: &mut R, population: &mut [f64]) -> Result<()> {
        let d = self.mean.len();
        check_dim("population", self.config.population * d, population.len())?;
        let kept = self.kept_rows * d;
        population[..kept].copy_from_slice(&self.kept[..kept]);
        for x in population[kept..].chunks_exact_mut(d) {
            self.sample_row(rng, x);
        }
        Ok(())
    }

    fn tell(&mut self, population: &[f64], costs: &[f64]) -> Result<()> {
        let d = self.mean.len();
        let n = self.config.population;
        check_dim("population", n * d, population.len())?;
        check_dim("costs", n, costs.len())?;
        self.evaluations += n as u64;
        self.non_finite += costs.iter().filter(|c| !c.is_finite()).count() as u64;
        let m = self.select_elites(costs);
        if m == 0 {
            return Err(Error::numerical(format!(
                "CEM generation {}: every cost of the population was NaN or infinite",
                self.generations + 1
            )));
        }
        self.last_elites = m;
        // Best seen.
        for &i in &self.order[..m] {
            if costs[i] < self.best_cost {
                self.best_cost = costs[i];
                self.best.copy_from_slice(&population[i * d..(i + 1) * d]);
            }
        }
        // Elite mean.
        let inv_m = 1.0 / m as f64;
        self.elite_mean.fill(0.0);
        for &i in &self.order[..m] {
            for (e, x) in self
                .elite_mean
                .iter_mut()
                .zip(&population[i * d..(i + 1) * d])
            {
                *e += x;
            }
        }
        self.elite_mean.iter_mut().for_each(|e| *e *= inv_m);
        let (am, asg) = (self.config.mean_smoothing, self.config.std_smoothing);
        let floor = self.config.min_std;
        match self.config.covariance {
            Covariance::Diagonal => {
                for j in 0..d {
                    let mu_e = self.elite_mean[j];
                    let mut var = 0.0;
                    for &i in &self.order[..m] {
                        let r = population[i * d + j] - mu_e;
                        var += r * r;
                    }
                    let sigma_e = (var * inv_m).sqrt();
                    self.std[j] = (asg * self.std[j] + (1.0 - asg) * sigma_e).max(floor);
                }
            }
            Covariance::Full => {
                for a in 0..d {
                    for b in 0..=a {
                        let (ma, mb) = (self.elite_mean[a], self.elite_mean[b]);
                        let mut c = 0.0;
                        for &i in &self.order[..m] {
                            c += (population[i * d + a] - ma) * (population[i * d + b] - mb);
                        }
                        let v = asg * self.cov[(a, b)] + (1.0 - asg) * c * inv_m;
                        self.cov[(a, b)] = v;
                        self.cov[(b, a)] = v;
                    }
                }
                for j in 0..d {
                    let v = self.cov[(j, j)].max(floor * floor);
                    self.cov[(j, j)] = v;
                    self.std[j] = v.sqrt();
                }
                self.factor()?;
            }
        }
        for (mu, e) in self.mean.iter_mut().zip(&self.elite_mean) {
            *mu = am * *mu + (1.0 - am) * e;
        }
        // Elites kept for the next generation: the best n_keep, in order of cost.
        if self.n_keep > 0 {
            let elites = &mut self.order[..m];
            elites.sort_unstable_by(|a, b| costs[*a].total_cmp(&costs[*b]));
            self.kept_rows = self.n_keep.min(m);
            for (r, &i) in elites[..self.kept_rows].iter().enumerate() {
                self.kept[r * d..(r + 1) * d].copy_from_slice(&population[i * d..(i + 1) * d]);
            }
        }
        self.generations += 1;
        Ok(())
    }

    fn mean(&self) -> &[f64] {
        &self.mean
    }

    fn best(&self) -> Option<(&[f64], f64)> {
        self.best_cost
            .is_finite()
            .then_some((self.best.as_slice(), self.best_cost))
    }

    /// Restarts from `mean` with standard deviations `spread` (or the initial ones),
    /// forgetting the best point and the kept elites. A full covariance restarts as
    /// `diag(spread^2)`.
    fn warm_start(&mut self, mean: &[f64], spread: Option<&[f64]>) -> Result<()> {
        let d = self.mean.len();
        check_dim("mean", d, mean.len())?;
        check_all_finite("mean", mean)?;
        if let Some(s) = spread {
            check_dim("spread", d, s.len())?;
            check_spread("spread", s)?;
        }
        self.mean.copy_from_slice(mean);
        match spread {
            Some(s) => self.std.copy_from_slice(s),
            None => self.std.copy_from_slice(&self.initial_std),
        }
        self.best_cost = f64::INFINITY;
        self.mean_cost = f64::INFINITY;
        self.kept_rows = 0;
        if self.config.covariance == Covariance::Full {
            self.reset_covariance()?;
        }
        Ok(())
    }
}

impl<O: Objective + ?Sized> Minimizer<O> for Cem {
    type Solution = Vec<f64>;

    /// One generation: ask, evaluate with [`Objective::cost_batch`] (wrap the objective
    /// in [`Parallel`](crate::Parallel) to evaluate with rayon), tell; then, with
    /// [`CemSolution::EliteMean`], evaluate the mean.
    fn iterate<R: Rng + ?Sized>(&mut self, objective: &O, rng: &mut R) -> Result<()> {
        check_dim("mean0", objective.dim(), self.mean.len())?;
        let mut pop = std::mem::take(&mut self.pop);
        let mut costs = std::mem::take(&mut self.costs);
        let result = ask_tell_iteration(self, objective, &mut pop, &mut costs, rng);
        self.pop = pop;
        self.costs = costs;
        result?;
        if self.config.solution == CemSolution::EliteMean {
            self.mean_cost = objective.cost(&self.mean);
            self.evaluations += 1;
            if !self.mean_cost.is_finite() {
                self.non_finite += 1;
            }
        }
        Ok(())
    }

    fn best_solution(&self) -> Option<(&Vec<f64>, f64)> {
        match self.config.solution {
            CemSolution::BestSeen => self
                .best_cost
                .is_finite()
                .then_some((&self.best, self.best_cost)),
            CemSolution::EliteMean => self
                .mean_cost
                .is_finite()
                .then_some((&self.mean, self.mean_cost)),
        }
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }

    fn non_finite_evaluations(&self) -> u64 {
        self.non_finite
    }

    fn converged(&self) -> bool {
        self.generations > 0 && self.std.iter().all(|&s| s <= self.config.std_tolerance)
    }
}

/// A draw from `N(mu, sigma^2)` truncated to `[lo, hi]` (infinite ends allowed), by
/// Robert's (1995) exact rejection samplers on the standardised interval. `sigma = 0`
/// or `lo = hi` gives the point `clamp(mu, lo, hi)`.
pub fn truncated_normal<R: Rng + ?Sized>(
    mu: f64,
    sigma: f64,
    lo: f64,
    hi: f64,
    rng: &mut R,
) -> f64 {
    if sigma <= 0.0 || lo >= hi {
        return mu.clamp(lo, hi);
    }
    let a = (lo - mu) / sigma;
    let b = (hi - mu) / sigma;
    let z = truncated_standard_normal(a, b, rng);
    (mu + sigma * z).clamp(lo, hi)
}

/// A draw from the standard normal truncated to `[a, b]`, `a < b`.
fn truncated_standard_normal<R: Rng + ?Sized>(a: f64, b: f64, rng: &mut R) -> f64 {
    const SQRT_2PI: f64 = 2.506_628_274_631_000_7;
    // Every branch accepts with probability above about 0.3, so this cap is never
    // reached in practice; it only guards against an endless loop.
    const MAX_TRIES: usize = 100_000;
    if a >= 0.0 {
        return one_sided(a, b, rng);
    }
    if b <= 0.0 {
        return -one_sided(-b, -a, rng);
    }
    for _ in 0..MAX_TRIES {
        if b - a >= SQRT_2PI {
            // Normal rejection: P(a < z < b) >= 0.49 for an interval this wide around 0.
            let z: f64 = rng.sample(StandardNormal);
            if a <= z && z <= b {
                return z;
            }
        } else {
            // Uniform proposal on [a, b], accept with exp(-z^2 / 2).
            let z = a + (b - a) * rng.random::<f64>();
            if rng.random::<f64>() <= (-0.5 * z * z).exp() {
                return z;
            }
        }
    }
    0.0f64.clamp(a, b)
}

/// The standard normal truncated to `[a, b]` with `0 <= a < b` (Robert 1995, 2.2-2.3).
fn one_sided<R: Rng + ?Sized>(a: f64, b: f64, rng: &mut R) -> f64 {
    const MAX_TRIES: usize = 100_000;
    let root = (a * a + 4.0).sqrt();
    let alpha = 0.5 * (a + root);
    // The uniform proposal is the better one when the interval is short.
    let uniform_better = b < a + 2.0 * 0.5f64.exp() / (a + root) * ((a * a - a * root) / 4.0).exp();
    for _ in 0..MAX_TRIES {
        if uniform_better {
            let z = a + (b - a) * rng.random::<f64>();
            if rng.random::<f64>() <= (0.5 * (a * a - z * z)).exp() {
                return z;
            }
        } else {
            let e: f64 = rng.sample(Exp1);
            let z = a + e / alpha;
            if z <= b && rng.random::<f64>() <= (-0.5 * (z - alpha) * (z - alpha)).exp() {
                return z;
            }
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use mbrl_core::optim::{Stop, from_fn, minimize};
    use mbrl_core::seed::rng_from_seed;

    /// `int_a^b g(z) phi(z) dz` by Simpson's rule.
    fn integrate(a: f64, b: f64, g: impl Fn(f64) -> f64) -> f64 {
        let n = 20_000;
        let h = (b - a) / n as f64;
        let phi = |z: f64| (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let f = |z: f64| g(z) * phi(z);
        let mut s = f(a) + f(b);
        for i in 1..n {
            let z = a + i as f64 * h;
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(z);
        }
        s * h / 3.0
    }

    #[test]
    fn truncated_normal_has_the_moments_of_its_density() {
        let mut rng = rng_from_seed(11);
        // Intervals that exercise every branch: around 0 wide and narrow, a right tail
        // (exponential proposal), a short right interval (uniform), a left one.
        for (a, b) in [
            (-1.0, 2.0),
            (-3.0, 3.0),
            (-0.3, 0.5),
            (2.5, 9.0),
            (1.0, 1.4),
            (-4.0, -3.5),
            (0.0, 8.0),
        ] {
            let mass = integrate(a, b, |_| 1.0);
            let mean = integrate(a, b, |z| z) / mass;
            let second = integrate(a, b, |z| z * z) / mass;
            let sd = (second - mean * mean).sqrt();
            let n = 200_000;
            let (mut s1, mut s2) = (0.0, 0.0);
            for _ in 0..n {
                let z = truncated_standard_normal(a, b, &mut rng);
                assert!((a..=b).contains(&z));
                s1 += z;
                s2 += z * z;
            }
            let m = s1 / n as f64;
            let v = s2 / n as f64 - m * m;
            // 5 standard errors of the sample mean.
            let tol = 5.0 * sd / (n as f64).sqrt();
            assert!((m - mean).abs() < tol, "[{a}, {b}]: mean {m} vs {mean}");
            assert!(
                (v.sqrt() - sd).abs() < 0.01 * sd + tol,
                "[{a}, {b}]: sd {} vs {sd}",
                v.sqrt()
            );
        }
        // Degenerate cases.
        assert_eq!(truncated_normal(5.0, 0.0, -1.0, 1.0, &mut rng), 1.0);
        assert_eq!(truncated_normal(0.0, 1.0, 0.5, 0.5, &mut rng), 0.5);
        let z = truncated_normal(0.0, 1.0, f64::NEG_INFINITY, -10.0, &mut rng);
        assert!(z <= -10.0 && z > -11.0, "{z}");
    }

    fn quadratic() -> impl Objective {
        from_fn(1, |a: &[f64]| (a[0] - 2.0).powi(2))
    }

    #[test]
    fn one_generation_refits_mean_and_std_to_the_elites() {
        // Population given by hand through ask-and-tell: costs x^2 on 5 points.
        let config = CemConfig {
            population: 5,
            elites: Elites::Count(2),
            std_smoothing: 0.5,
            mean_smoothing: 0.25,
            ..CemConfig::default()
        };
        let mut cem = Cem::new(config, &[0.0], &[1.0]).unwrap();
        let pop = [3.0, -1.0, 0.5, 2.0, -4.0];
        let costs: Vec<f64> = pop.iter().map(|x| x * x).collect();
        cem.tell(&pop, &costs).unwrap();
        // Elites 0.5 and -1: mean -0.25, std 0.75.
        assert_abs_diff_eq!(cem.mean()[0], 0.75 * -0.25, epsilon = 1e-15);
        assert_abs_diff_eq!(cem.std()[0], 0.5 * 1.0 + 0.5 * 0.75, epsilon = 1e-15);
        assert_eq!(cem.best(), Some((&[0.5][..], 0.25)));
        assert_eq!(cem.last_elite_count(), 2);
    }

    #[test]
    fn quantile_elites_take_ties_and_non_finite_costs_are_never_elites() {
        let config = CemConfig {
            population: 6,
            elites: Elites::Quantile(0.3), // ceil(1.8) = 2 elites, plus ties
            std_smoothing: 0.0,
            ..CemConfig::default()
        };
        let mut cem = Cem::new(config, &[0.0], &[1.0]).unwrap();
        let pop = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let costs = [5.0, 1.0, 2.0, 2.0, f64::NAN, 9.0];
        cem.tell(&pop, &costs).unwrap();
        assert_eq!(cem.last_elite_count(), 3); // 2.0, 3.0, 4.0
        assert_abs_diff_eq!(cem.mean()[0], 3.0, epsilon = 1e-15);
        assert_eq!(cem.non_finite(), 1);
        // Count elites with non-finite costs among the best K: only finite ones count.
        let config = CemConfig {
            population: 4,
            elites: Elites::Count(3),
            ..CemConfig::default()
        };
        let mut cem = Cem::new(config, &[0.0], &[1.0]).unwrap();
        let costs = [f64::NEG_INFINITY, 1.0, f64::NAN, f64::INFINITY];
        cem.tell(&[10.0, 20.0, 30.0, 40.0], &costs).unwrap();
        assert_eq!(cem.last_elite_count(), 1);
        assert_eq!(cem.mean(), &[20.0]);
        assert_eq!(cem.best(), Some((&[20.0][..], 1.0)));
        assert_eq!(cem.non_finite(), 3);
        let e = cem.tell(&[1.0; 4], &[f64::NAN; 4]).unwrap_err();
        assert!(matches!(e, Error::Numerical(_)), "{e}");
        assert_eq!(cem.non_finite(), 7);
    }

    #[test]
    fn nan_costs_are_counted_in_the_report() {
        // NaN for a < 0: half of the first population.
        let f = from_fn(1, |a: &[f64]| {
            if a[0] < 0.0 {
                f64::NAN
            } else {
                (a[0] - 2.0).powi(2)
            }
        });
        let config = CemConfig {
            population: 20,
            elites: Elites::Count(5),
            ..CemConfig::default()
        };
        let mut cem = Cem::new(config, &[0.0], &[2.0]).unwrap();
        let r = minimize(
            &mut cem,
            &f,
            &Stop::new().max_iterations(30),
            &mut rng_from_seed(1),
        )
        .unwrap();
        assert!(r.non_finite >= 5, "{}", r.non_finite);
        assert_eq!(r.non_finite, cem.non_finite());
        assert!((r.solution[0] - 2.0).abs() < 1e-3);
    }

    #[test]
    fn bounds_clip_or_truncate_every_sample() {
        for handling in [BoundHandling::Clip, BoundHandling::TruncatedNormal] {
            let config = CemConfig {
                population: 50,
                elites: Elites::Count(5),
                bounds: Some(Bounds::uniform(2, -1.0, 0.5).unwrap()),
                bound_handling: handling,
                ..CemConfig::default()
            };
            let mut cem = Cem::new(config, &[0.0, 0.0], &[3.0, 3.0]).unwrap();
            let mut rng = rng_from_seed(2);
            let mut pop = vec![0.0; 100];
            let f = from_fn(2, |x: &[f64]| (x[0] - 2.0).powi(2) + (x[1] + 3.0).powi(2));
            let mut on_face = 0;
            for _ in 0..10 {
                cem.ask(&mut rng, &mut pop).unwrap();
                assert!(pop.iter().all(|v| (-1.0..=0.5).contains(v)));
                on_face += pop.iter().filter(|&&v| v == 0.5 || v == -1.0).count();
                let mut costs = vec![0.0; 50];
                f.cost_batch(&pop, &mut costs);
                cem.tell(&pop, &costs).unwrap();
            }
            // The constrained optimum is the corner (0.5, -1).
            assert!((cem.best().unwrap().0[0] - 0.5).abs() < 0.05);
            assert!((cem.best().unwrap().0[1] + 1.0).abs() < 0.05);
            match handling {
                BoundHandling::Clip => assert!(on_face > 100, "{on_face}"),
                BoundHandling::TruncatedNormal => assert_eq!(on_face, 0),
            }
        }
    }

    #[test]
    fn full_covariance_learns_a_correlation() {
        // A narrow valley along x0 = x1: the elite covariance turns towards it.
        let f = from_fn(2, |x: &[f64]| {
            (x[0] - x[1]).powi(2) * 100.0 + 0.01 * (x[0] + x[1] - 2.0).powi(2)
        });
        let config = CemConfig {
            population: 200,
            elites: Elites::Count(20),
            covariance: Covariance::Full,
            ..CemConfig::default()
        };
        let mut cem = Cem::new(config, &[-3.0, 3.0], &[2.0, 2.0]).unwrap();
        let mut rng = rng_from_seed(3);
        minimize(&mut cem, &f, &Stop::new().max_iterations(3), &mut rng).unwrap();
        let c = cem.covariance();
        let corr = c[1] / (c[0] * c[3]).sqrt();
        assert!(corr > 0.8, "correlation {corr}");
        assert_eq!(c[1], c[2]);
        let r = minimize(&mut cem, &f, &Stop::new().max_iterations(200), &mut rng).unwrap();
        assert!(r.cost < 1e-6, "{}", r.cost);
        // K <= d: a rank-deficient elite covariance still factors (with a jitter).
        let config = CemConfig {
            population: 10,
            elites: Elites::Count(2),
            covariance: Covariance::Full,
            ..CemConfig::default()
        };
        let mut cem = Cem::isotropic(config, &[0.0; 5], 1.0).unwrap();
        let sphere = crate::test_functions::Sphere::new(5).unwrap();
        minimize(&mut cem, &sphere, &Stop::new().max_iterations(20), &mut rng).unwrap();
        assert!(cem.std().iter().all(|s| s.is_finite()));
    }

    #[test]
    fn icem_keeps_the_best_elites_in_the_next_population() {
        let config = CemConfig {
            population: 10,
            elites: Elites::Count(4),
            keep_elites: 0.5,
            ..CemConfig::default()
        };
        assert_eq!(config.n_kept(), 2);
        let mut cem = Cem::new(config, &[0.0], &[1.0]).unwrap();
        let mut rng = rng_from_seed(4);
        let mut pop = vec![0.0; 10];
        cem.ask(&mut rng, &mut pop).unwrap();
        let costs: Vec<f64> = pop.iter().map(|x| (x - 0.3).abs()).collect();
        let mut sorted: Vec<(f64, f64)> = costs.iter().copied().zip(pop.iter().copied()).collect();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        cem.tell(&pop, &costs).unwrap();
        cem.ask(&mut rng, &mut pop).unwrap();
        assert_eq!(pop[0], sorted[0].1);
        assert_eq!(pop[1], sorted[1].1);
        // Warm start forgets them.
        cem.warm_start(&[1.0], None).unwrap();
        cem.ask(&mut rng, &mut pop).unwrap();
        assert_ne!(pop[0], sorted[0].1);
        assert_eq!(cem.std(), &[1.0]);
        assert!(cem.best().is_none());
    }

    #[test]
    fn elite_mean_solution_is_evaluated() {
        let config = CemConfig {
            population: 20,
            elites: Elites::Count(5),
            solution: CemSolution::EliteMean,
            ..CemConfig::default()
        };
        let mut cem = Cem::new(config, &[0.0], &[2.0]).unwrap();
        let f = quadratic();
        let r = minimize(
            &mut cem,
            &f,
            &Stop::new().max_iterations(10),
            &mut rng_from_seed(5),
        )
        .unwrap();
        assert_eq!(r.solution, cem.mean());
        assert_eq!(r.cost, f.cost(cem.mean()));
        assert_eq!(r.evaluations, 10 * 21);
    }

    #[test]
    fn converges_when_the_spread_collapses() {
        let mut cem = Cem::new(CemConfig::plain(20, 5), &[0.0], &[2.0]).unwrap();
        let r = minimize(
            &mut cem,
            &quadratic(),
            &Stop::new().max_iterations(10_000),
            &mut rng_from_seed(6),
        )
        .unwrap();
        assert_eq!(r.reason, mbrl_core::optim::StopReason::Converged);
        assert!(r.iterations < 200, "{}", r.iterations);
    }
}
