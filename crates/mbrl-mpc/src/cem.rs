//! The cross-entropy method for shooting: CEM with planning-grade noise.
//!
//! The cross-entropy method (Rubinstein & Kroese, *The cross-entropy method*, Springer
//! 2004; for MPC, Botev et al. 2013 and Chua et al. 2018) keeps a diagonal Gaussian over
//! the action sequence and repeats
//!
//! ```text
//!     U_k = mu + sigma * z_k,   z_k ~ N(0, I),  k = 1..N          (ask)
//!     E   = the K candidates of lowest cost J(U_k)                 (tell)
//!     mu    <- alpha mu    + (1 - alpha) mean_{k in E} U_k
//!     sigma <- alpha sigma + (1 - alpha) max(std_{k in E} U_k, sigma_min)
//! ```
//!
//! with `std` the population standard deviation of the elites (`ddof = 0`).
//!
//! `mbrl-optim`'s CEM is the general-purpose method (full covariance, quantile elites,
//! bounds, iCEM); any [`AskTell`] drives the controller. This one exists for speed: a
//! plan of the benchmark problem draws 50,000 normals, and that is most of its time.
//! [`ShootingCem`] draws them from a [`NoiseRng`] (wyrand and a ziggurat, several times
//! faster than ChaCha8 with `rand_distr`'s normal) seeded from the caller's generator once
//! per block of [`BLOCK`] rows and per generation. It also asks block by block
//! ([`AskTell::ask_blocks`]), so the controller writes each block just before it rolls it
//! out, and with the `parallel` feature the blocks run on the planning [team](crate::team).
//! The block seeds are drawn before the split, so the population is bitwise the same for a
//! seed whatever the number of threads.
//!
//! ```
//! use mbrl_core::optim::{AskTell, Objective, from_fn};
//! use mbrl_mpc::cem::{ShootingCem, ShootingCemConfig};
//!
//! let sphere = from_fn(3, |x: &[f64]| x.iter().map(|v| (v - 1.0).powi(2)).sum());
//! let mut cem = ShootingCem::new(3, ShootingCemConfig {
//!     population: 100, elites: 10, ..ShootingCemConfig::default()
//! }).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let (mut pop, mut costs) = (vec![0.0; 300], vec![0.0; 100]);
//! for _ in 0..30 {
//!     cem.ask(&mut rng, &mut pop).unwrap();
//!     sphere.cost_batch(&pop, &mut costs);
//!     cem.tell(&pop, &costs).unwrap();
//! }
//! assert!(cem.mean().iter().all(|m| (m - 1.0).abs() < 1e-3));
//! ```

use mbrl_core::error::{
    Error, Result, check_at_least, check_dim, check_non_negative, check_positive,
    check_unit_interval,
};
use mbrl_core::optim::{AskTell, BlockAsk, rank_cost};
use rand::Rng;

use crate::noise::{NoiseRng, draw_seeds, fill_all, warm_spread};
use crate::rollout::BLOCK;

/// The configuration of [`ShootingCem`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ShootingCemConfig {
    /// Candidates per generation `N`. Default: 500.
    pub population: usize,
    /// Elites `K` (`1 <= K <= N`). Default: 50.
    pub elites: usize,
    /// The spread (standard deviation per coordinate) a warm start without one uses.
    /// Default: 1.
    pub initial_std: f64,
    /// A floor `sigma_min` on the refitted spread. Default: 0.
    pub min_std: f64,
    /// Smoothing `alpha` in `[0, 1)` of mean and spread. Default: 0.
    pub smoothing: f64,
}

impl Default for ShootingCemConfig {
    fn default() -> Self {
        ShootingCemConfig {
            population: 500,
            elites: 50,
            initial_std: 1.0,
            min_std: 0.0,
            smoothing: 0.0,
        }
    }
}

/// The cross-entropy method with a diagonal Gaussian and fast planning noise; see the
/// [module docs](self).
#[derive(Debug, Clone)]
pub struct ShootingCem {
    config: ShootingCemConfig,
    dim: usize,
    mean: Vec<f64>,
    std: Vec<f64>,
    best: Vec<f64>,
    best_cost: f64,
    order: Vec<(u64, u32)>,
    seeds: Vec<u64>,
    elite_mean: Vec<f64>,
    elite_std: Vec<f64>,
    non_finite: u64,
    evaluations: u64,
}

impl ShootingCem {
    /// A CEM over `R^dim` (for a plan, `dim = horizon * action_dim`), starting from mean
    /// 0 and the configured initial spread.
    ///
    /// # Errors
    /// `dim` or `population` of 0, `elites` outside `1..=population`, a spread that is
    /// not positive (or a negative floor), a smoothing outside `[0, 1)`.
    pub fn new(dim: usize, config: ShootingCemConfig) -> Result<Self> {
        check_at_least("dim", dim, 1)?;
        check_at_least("population", config.population, 1)?;
        if config.population > u32::MAX as usize {
            return Err(Error::invalid(
                "population",
                config.population,
                "must fit in 32 bits",
            ));
        }
        check_at_least("elites", config.elites, 1)?;
        if config.elites > config.population {
            return Err(Error::invalid(
                "elites",
                config.elites,
                format!("must not exceed the population {}", config.population),
            ));
        }
        check_positive("initial_std", config.initial_std)?;
        check_non_negative("min_std", config.min_std)?;
        check_unit_interval("smoothing", config.smoothing)?;
        if config.smoothing >= 1.0 {
            return Err(Error::invalid(
                "smoothing",
                config.smoothing,
                "must be below 1 (1 would never move)",
            ));
        }
        let blocks = config.population.div_ceil(BLOCK);
        Ok(ShootingCem {
            dim,
            mean: vec![0.0; dim],
            std: vec![config.initial_std; dim],
            best: vec![0.0; dim],
            best_cost: f64::INFINITY,
            order: vec![(0, 0); config.population],
            seeds: vec![0; blocks],
            elite_mean: vec![0.0; dim],
            elite_std: vec![0.0; dim],
            non_finite: 0,
            evaluations: 0,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ShootingCemConfig {
        &self.config
    }

    /// The current spread (standard deviation per coordinate).
    pub fn std(&self) -> &[f64] {
        &self.std
    }

    /// Candidates told so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Told costs that were NaN or infinite so far.
    pub fn non_finite(&self) -> u64 {
        self.non_finite
    }
}

/// An order-preserving `u64` image of a cost: `a < b` iff `order_key(a) < order_key(b)`
/// for finite costs, and every NaN or infinity maps to `u64::MAX` (ranked last, as
/// [`rank_cost`] does).
#[inline]
pub(crate) fn order_key(cost: f64) -> u64 {
    let c = rank_cost(cost);
    if c == f64::INFINITY {
        return u64::MAX;
    }
    // -0.0 and 0.0 are the same cost.
    let bits = (c + 0.0).to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | (1 << 63)
    }
}

/// The population of the last [`AskTell::ask`] or [`AskTell::ask_blocks`], block by
/// block: block `b` is drawn from its own generator, seeded by the `b`-th number drawn
/// from the caller's.
impl BlockAsk for ShootingCem {
    fn block_rows(&self) -> usize {
        BLOCK
    }

    fn fill_block(&self, b: usize, rows: &mut [f64]) {
        let mut noise = NoiseRng::seed_from_u64(self.seeds[b]);
        for row in rows.chunks_exact_mut(self.dim) {
            noise.fill_gaussian_row(&self.mean, &self.std, row);
        }
    }
}

impl AskTell for ShootingCem {
    fn dim(&self) -> usize {
        self.dim
    }

    fn population_size(&self) -> usize {
        self.config.population
    }

    fn ask<R: Rng + ?Sized>(&mut self, rng: &mut R, population: &mut [f64]) -> Result<()> {
        check_dim(
            "population",
            self.config.population * self.dim,
            population.len(),
        )?;
        draw_seeds(&mut self.seeds, rng);
        fill_all(population, self.dim, self);
        Ok(())
    }

    fn ask_blocks<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Option<&dyn BlockAsk>> {
        draw_seeds(&mut self.seeds, rng);
        Ok(Some(self))
    }

    fn tell(&mut self, population: &[f64], costs: &[f64]) -> Result<()> {
        let n = self.config.population;
        let d = self.dim;
        check_dim("costs", n, costs.len())?;
        check_dim("population", n * d, population.len())?;
        self.evaluations += n as u64;
        let finite = costs.iter().filter(|c| c.is_finite()).count();
        self.non_finite += (n - finite) as u64;
        if finite == 0 {
            return Err(Error::numerical(format!(
                "every one of the {n} costs was NaN or infinite"
            )));
        }
        // Elites among the finite costs only; ties broken by index, so the choice is
        // deterministic. The keys are the costs' order-preserving bit patterns paired
        // with the row index: a branch-free comparison for the partial selection.
        let k = self.config.elites.min(finite);
        for (i, (o, &c)) in self.order.iter_mut().zip(costs).enumerate() {
            *o = (order_key(c), i as u32);
        }
        if k < n {
            self.order.select_nth_unstable(k - 1);
        }
        let elites = &self.order[..k];
        // The best told candidate so far.
        let &(_, best) = elites.iter().min().expect("k >= 1");
        let best_i = best as usize;
        if costs[best_i] < self.best_cost {
            self.best_cost = costs[best_i];
            self.best
                .copy_from_slice(&population[best_i * d..(best_i + 1) * d]);
        }
        // Mean, then spread, of the elites (two passes, row by row, in the fixed order
        // of `elites`).
        let kf = k as f64;
        let (m_new, s_new) = (&mut self.elite_mean, &mut self.elite_std);
        m_new.fill(0.0);
        for &(_, i) in elites {
            let i = i as usize;
            for (acc, &x) in m_new.iter_mut().zip(&population[i * d..(i + 1) * d]) {
                *acc += x;
            }
        }
        for v in m_new.iter_mut() {
            *v /= kf;
        }
        s_new.fill(0.0);
        for &(_, i) in elites {
            let i = i as usize;
            let row = &population[i * d..(i + 1) * d];
            for ((acc, &x), &mu) in s_new.iter_mut().zip(row).zip(m_new.iter()) {
                *acc += (x - mu) * (x - mu);
            }
        }
        let (alpha, floor) = (self.config.smoothing, self.config.min_std);
        for (((mu, sd), &mn), &vn) in self
            .mean
            .iter_mut()
            .zip(self.std.iter_mut())
            .zip(m_new.iter())
            .zip(s_new.iter())
        {
            *mu = alpha * *mu + (1.0 - alpha) * mn;
            *sd = alpha * *sd + (1.0 - alpha) * (vn / kf).sqrt().max(floor);
        }
        Ok(())
    }

    fn mean(&self) -> &[f64] {
        &self.mean
    }

    fn best(&self) -> Option<(&[f64], f64)> {
        self.best_cost
            .is_finite()
            .then_some((&self.best[..], self.best_cost))
    }

    fn warm_start(&mut self, mean: &[f64], spread: Option<&[f64]>) -> Result<()> {
        warm_spread(
            self.dim,
            mean,
            spread,
            &mut self.std,
            self.config.initial_std,
        )?;
        self.mean.copy_from_slice(mean);
        self.best_cost = f64::INFINITY;
        Ok(())
    }
}
