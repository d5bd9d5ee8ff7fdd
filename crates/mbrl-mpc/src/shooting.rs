//! Random shooting: sample sequences, keep the best.
//!
//! The simplest shooting planner (Rao, *A survey of numerical methods for optimal
//! control*, 2009; Nagabandi, Kahn, Fearing & Levine, *Neural network dynamics for
//! model-based deep reinforcement learning with model-free fine-tuning*, ICRA 2018)
//! samples `N` action sequences, rolls each out, and keeps the cheapest:
//!
//! ```text
//!     U_k ~ p(U),  k = 1..N,      U* = argmin_k J(U_k).
//! ```
//!
//! The sequences are drawn either uniformly in a box (`p = U[lower, upper]^{H m}`, the
//! classic form, [`ShootingSampler::Uniform`]) or around the warm-started plan,
//! `U_k = U_0 + sigma * z_k` ([`ShootingSampler::Gaussian`], the default). The centre
//! `U_0` is itself the first candidate of every plan, so under MPC the shifted previous
//! plan is always considered and the plan never gets worse than it. Nothing is learned
//! between generations: more generations are just more samples, and the centre does not
//! move. [`AskTell::mean`] is the best candidate so far (the centre before any).
//!
//! ```
//! use mbrl_core::optim::{AskTell, Objective, from_fn};
//! use mbrl_mpc::shooting::{RandomShooting, RandomShootingConfig};
//!
//! let f = from_fn(2, |x: &[f64]| (x[0] - 0.3).powi(2) + (x[1] + 0.2).powi(2));
//! let mut rs = RandomShooting::new(2, RandomShootingConfig::default()).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(1);
//! let (mut pop, mut costs) = (vec![0.0; 2000], vec![0.0; 1000]);
//! rs.ask(&mut rng, &mut pop).unwrap();
//! f.cost_batch(&pop, &mut costs);
//! rs.tell(&pop, &costs).unwrap();
//! assert!(rs.best().unwrap().1 < 0.02);
//! ```

use mbrl_core::control::Bounds;
use mbrl_core::error::{
    Error, Result, check_all_finite, check_at_least, check_dim, check_positive,
};
use mbrl_core::optim::{AskTell, BlockAsk};
use rand::Rng;

use crate::noise::{NoiseRng, draw_seeds, fill_all, warm_spread};
use crate::rollout::BLOCK;

/// Where random shooting draws its sequences from.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ShootingSampler {
    /// Around the centre: `U_0 + sigma * z`, `z ~ N(0, I)`, with the warm start's spread
    /// (or the configured `initial_std`). Default.
    #[default]
    Gaussian,
    /// Uniformly in a box: per action (its dimension divides the sequence's and it is
    /// repeated) or per coordinate of the sequence. Its bounds must be finite.
    Uniform(Bounds),
}

/// The configuration of [`RandomShooting`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RandomShootingConfig {
    /// Candidates per generation. Default: 1000.
    pub population: usize,
    /// The spread of Gaussian sampling when a warm start gives none. Default: 1.
    pub initial_std: f64,
    /// How candidates are drawn. Default: [`ShootingSampler::Gaussian`].
    pub sampler: ShootingSampler,
}

impl Default for RandomShootingConfig {
    fn default() -> Self {
        RandomShootingConfig {
            population: 1000,
            initial_std: 1.0,
            sampler: ShootingSampler::Gaussian,
        }
    }
}

/// Random shooting in ask-and-tell form; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct RandomShooting {
    config: RandomShootingConfig,
    dim: usize,
    centre: Vec<f64>,
    std: Vec<f64>,
    lower: Vec<f64>,
    width: Vec<f64>,
    best: Vec<f64>,
    best_cost: f64,
    include_centre: bool,
    /// Whether the population being written has the centre as its first row.
    centre_row: bool,
    seeds: Vec<u64>,
    evaluations: u64,
    non_finite: u64,
}

impl RandomShooting {
    /// Random shooting over `R^dim`, centred at 0.
    ///
    /// # Errors
    /// `dim` or `population` of 0, an `initial_std` that is not positive, uniform bounds
    /// whose dimension does not divide `dim` or that are not finite.
    pub fn new(dim: usize, config: RandomShootingConfig) -> Result<Self> {
        check_at_least("dim", dim, 1)?;
        check_at_least("population", config.population, 1)?;
        check_positive("initial_std", config.initial_std)?;
        let (mut lower, mut width) = (Vec::new(), Vec::new());
        if let ShootingSampler::Uniform(b) = &config.sampler {
            if b.dim() == 0 || !dim.is_multiple_of(b.dim()) {
                return Err(Error::invalid(
                    "sampler",
                    format!("Uniform bounds of dimension {}", b.dim()),
                    format!("the dimension must divide the sequence dimension {dim}"),
                ));
            }
            let b = b.repeat(dim / b.dim());
            check_all_finite("sampler lower bound", b.lower())?;
            check_all_finite("sampler upper bound", b.upper())?;
            lower = b.lower().to_vec();
            width = b
                .lower()
                .iter()
                .zip(b.upper())
                .map(|(l, u)| u - l)
                .collect();
        }
        Ok(RandomShooting {
            dim,
            centre: vec![0.0; dim],
            std: vec![config.initial_std; dim],
            lower,
            width,
            best: vec![0.0; dim],
            best_cost: f64::INFINITY,
            include_centre: true,
            centre_row: false,
            seeds: vec![0; config.population.div_ceil(BLOCK)],
            evaluations: 0,
            non_finite: 0,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &RandomShootingConfig {
        &self.config
    }

    /// Told costs that were NaN or infinite so far.
    pub fn non_finite(&self) -> u64 {
        self.non_finite
    }

    /// Candidates told so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The seeds of the next population, and whether its first row is the centre.
    fn draw_seeds<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        draw_seeds(&mut self.seeds, rng);
        self.centre_row = std::mem::take(&mut self.include_centre);
    }
}

/// The population of the last [`AskTell::ask`] or [`AskTell::ask_blocks`], block by
/// block: block `b` is drawn from its own generator, seeded by the `b`-th number drawn
/// from the caller's (and the first row after a warm start is the centre itself).
impl BlockAsk for RandomShooting {
    fn block_rows(&self) -> usize {
        BLOCK
    }

    fn fill_block(&self, b: usize, rows: &mut [f64]) {
        let d = self.dim;
        let g = &mut NoiseRng::seed_from_u64(self.seeds[b]);
        let uniform = matches!(self.config.sampler, ShootingSampler::Uniform(_));
        for row in rows.chunks_exact_mut(d) {
            if uniform {
                for ((x, &lo), &w) in row.iter_mut().zip(&self.lower).zip(&self.width) {
                    *x = lo + w * g.uniform01();
                }
            } else {
                g.fill_gaussian_row(&self.centre, &self.std, row);
            }
        }
        if b == 0 && self.centre_row {
            rows[..d].copy_from_slice(&self.centre);
        }
    }
}

impl AskTell for RandomShooting {
    fn dim(&self) -> usize {
        self.dim
    }

    fn population_size(&self) -> usize {
        self.config.population
    }

    fn ask<R: Rng + ?Sized>(&mut self, rng: &mut R, population: &mut [f64]) -> Result<()> {
        let d = self.dim;
        check_dim("population", self.config.population * d, population.len())?;
        self.draw_seeds(rng);
        fill_all(population, d, self);
        Ok(())
    }

    fn ask_blocks<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Option<&dyn BlockAsk>> {
        self.draw_seeds(rng);
        Ok(Some(self))
    }

    fn tell(&mut self, population: &[f64], costs: &[f64]) -> Result<()> {
        let n = self.config.population;
        let d = self.dim;
        check_dim("costs", n, costs.len())?;
        check_dim("population", n * d, population.len())?;
        self.evaluations += n as u64;
        let mut best: Option<usize> = None;
        let mut bad = 0;
        for (k, &c) in costs.iter().enumerate() {
            if !c.is_finite() {
                bad += 1;
            } else if best.is_none_or(|b| c < costs[b]) {
                best = Some(k);
            }
        }
        self.non_finite += bad;
        let Some(b) = best else {
            return Err(Error::numerical(format!(
                "every one of the {n} costs was NaN or infinite"
            )));
        };
        if costs[b] < self.best_cost {
            self.best_cost = costs[b];
            self.best.copy_from_slice(&population[b * d..(b + 1) * d]);
        }
        Ok(())
    }

    fn mean(&self) -> &[f64] {
        if self.best_cost.is_finite() {
            &self.best
        } else {
            &self.centre
        }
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
        self.centre.copy_from_slice(mean);
        self.best_cost = f64::INFINITY;
        self.include_centre = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbrl_core::optim::{Objective, from_fn};
    use mbrl_core::seed::rng_from_seed;

    #[test]
    fn uniform_samples_fill_the_box_and_the_centre_comes_first() {
        let b = Bounds::new(vec![-1.0, 0.0], vec![1.0, 4.0]).unwrap();
        let config = RandomShootingConfig {
            population: 5000,
            sampler: ShootingSampler::Uniform(b),
            ..RandomShootingConfig::default()
        };
        let mut rs = RandomShooting::new(4, config).unwrap();
        rs.warm_start(&[0.5, 1.0, 0.5, 1.0], None).unwrap();
        let mut pop = vec![0.0; 20_000];
        rs.ask(&mut rng_from_seed(0), &mut pop).unwrap();
        assert_eq!(&pop[..4], &[0.5, 1.0, 0.5, 1.0]);
        let rows = pop[4..].chunks_exact(4);
        let mean1 = rows.clone().map(|r| r[1]).sum::<f64>() / 4999.0;
        assert!((mean1 - 2.0).abs() < 0.1, "{mean1}");
        assert!(
            rows.clone()
                .all(|r| (-1.0..1.0).contains(&r[2]) && (0.0..4.0).contains(&r[3]))
        );
        // The next generation has no centre row.
        rs.ask(&mut rng_from_seed(1), &mut pop).unwrap();
        assert_ne!(&pop[..4], &[0.5, 1.0, 0.5, 1.0]);
    }

    #[test]
    fn the_best_is_kept_across_generations_and_nan_is_ranked_last() {
        let f = from_fn(
            1,
            |x: &[f64]| if x[0] > 0.0 { f64::NAN } else { x[0] * x[0] },
        );
        let mut rs = RandomShooting::new(
            1,
            RandomShootingConfig {
                population: 50,
                ..RandomShootingConfig::default()
            },
        )
        .unwrap();
        rs.warm_start(&[-1.0], None).unwrap();
        let (mut pop, mut costs) = (vec![0.0; 50], vec![0.0; 50]);
        let mut rng = rng_from_seed(3);
        let mut previous = f64::INFINITY;
        for _ in 0..5 {
            rs.ask(&mut rng, &mut pop).unwrap();
            f.cost_batch(&pop, &mut costs);
            rs.tell(&pop, &costs).unwrap();
            let (x, c) = rs.best().unwrap();
            assert!(c <= previous && x[0] <= 0.0);
            previous = c;
        }
        // P(x > 0) = P(z > 1) = 0.159 for x ~ N(-1, 1): about 40 of the 250 samples
        // (standard deviation 5.8) are NaN and counted.
        assert!((25..=55).contains(&rs.non_finite()), "{}", rs.non_finite());
        let e = rs.tell(&pop, &[f64::NAN; 50]).unwrap_err();
        assert!(matches!(e, Error::Numerical(_)));
    }

    #[test]
    fn bad_configuration_names_the_parameter() {
        let e = RandomShooting::new(
            3,
            RandomShootingConfig {
                sampler: ShootingSampler::Uniform(Bounds::uniform(2, -1.0, 1.0).unwrap()),
                ..RandomShootingConfig::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("`sampler`"), "{e}");
        let e = RandomShooting::new(
            2,
            RandomShootingConfig {
                population: 0,
                ..RandomShootingConfig::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("`population` = 0"), "{e}");
    }
}
