//! A real-valued genetic algorithm: tournament selection, blend (BLX-alpha), simulated
//! binary (SBX) or uniform crossover, Gaussian mutation, and elitism.
//!
//! # The method
//!
//! A population `P = {x_1..x_N}` of real vectors evolves by generations. The `E` best
//! (the elites) pass unchanged into the next generation; the other `N - E` places are
//! filled by children:
//!
//! 1. **Selection** (tournament of size `k`): draw `k` members uniformly with
//!    replacement; the cheapest is a parent. Two tournaments give two parents `a`, `b`.
//! 2. **Crossover** (with probability `p_c`, else the children copy the parents), per
//!    coordinate `i`:
//!    - blend, BLX-alpha (Eshelman & Schaffer 1993): `c_i ~ U[lo - alpha d, hi + alpha d]`
//!      with `lo, hi = min, max(a_i, b_i)` and `d = hi - lo`;
//!    - simulated binary, SBX-eta (Deb & Agrawal 1995): `u ~ U(0, 1)`,
//!      `beta = (2u)^(1/(eta+1))` if `u <= 1/2` else `(2(1 - u))^(-1/(eta+1))`,
//!      `c_i = ((1 + beta) a_i + (1 - beta) b_i) / 2` and its mirror
//!      `((1 - beta) a_i + (1 + beta) b_i) / 2`;
//!    - uniform: `c_i` is `a_i` or `b_i` with probability 1/2 each (and the mirror child
//!      takes the other).
//! 3. **Mutation**: each coordinate, with probability `p_m`, gets `+ N(0, s_g^2)` with
//!    `s_g = s_0 rho^g` (`rho = 1` keeps the spread constant); children are reflected into
//!    the box if there is one.
//!
//! Only the `N - E` children are evaluated each generation: the elites' costs are known,
//! so a generation costs `N - E` evaluations (the first costs `N`).
//!
//! Sources: J. H. Holland, *Adaptation in Natural and Artificial Systems* (1975);
//! L. J. Eshelman, J. D. Schaffer, "Real-coded genetic algorithms and interval-schemata",
//! FOGA 2 (1993); K. Deb, R. B. Agrawal, "Simulated binary crossover for continuous
//! search space", Complex Systems 9 (1995); B. L. Miller, D. E. Goldberg, "Genetic
//! algorithms, tournament selection, and the effects of noise", Complex Systems 9 (1995).
//!
//! # Example
//!
//! ```
//! use mbrl_core::control::Bounds;
//! use mbrl_core::optim::{Stop, minimize};
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_optim::evolution::{GaConfig, GeneticAlgorithm};
//! use mbrl_optim::test_functions::Sphere;
//!
//! let bounds = Bounds::uniform(3, -5.0, 5.0).unwrap();
//! let mut ga = GeneticAlgorithm::uniform(GaConfig::default(), bounds).unwrap();
//! let stop = Stop::new().max_evaluations(10_000).target_cost(1e-4);
//! let report = minimize(&mut ga, &Sphere::new(3).unwrap(), &stop, &mut rng_from_seed(0)).unwrap();
//! assert!(report.cost < 1e-4);
//! ```

use mbrl_core::control::Bounds;
use mbrl_core::error::{
    Error, Result, check_all_finite, check_at_least, check_dim, check_non_negative, check_positive,
    check_unit_interval,
};
use mbrl_core::optim::{AskTell, Minimizer, Objective, rank_cost};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// How two parents make two children.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Crossover {
    /// BLX-alpha: each coordinate uniform on the parents' interval widened by `alpha`
    /// times its length on both sides (`alpha >= 0`; 0.5 keeps the spread of the
    /// parents in expectation).
    Blend {
        /// The widening factor.
        alpha: f64,
    },
    /// SBX with distribution index `eta >= 0` (larger: children closer to the parents).
    SimulatedBinary {
        /// The distribution index.
        eta: f64,
    },
    /// Each coordinate from one parent or the other with probability 1/2.
    Uniform,
}

/// The configuration of [`GeneticAlgorithm`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaConfig {
    /// The population `N` (at least 2). Default 50.
    pub population: usize,
    /// Elites `E` kept unchanged, `0 <= E < N`. Default 2.
    pub elites: usize,
    /// Tournament size `k` (at least 1; 1 is uniform random selection). Default 2.
    pub tournament: usize,
    /// The crossover operator. Default `Blend { alpha: 0.5 }`.
    pub crossover: Crossover,
    /// Probability `p_c` that a pair of parents is crossed. Default 0.9.
    pub crossover_rate: f64,
    /// Probability `p_m` that a coordinate mutates; `None` for `1 / n`. Default `None`.
    pub mutation_rate: Option<f64>,
    /// Spread `s_0 > 0` of a Gaussian mutation. Default 0.1.
    pub mutation_sigma: f64,
    /// Factor `rho` in `(0, 1]` of the mutation spread per generation. Default 1.
    pub mutation_decay: f64,
}

impl Default for GaConfig {
    fn default() -> Self {
        GaConfig {
            population: 50,
            elites: 2,
            tournament: 2,
            crossover: Crossover::Blend { alpha: 0.5 },
            crossover_rate: 0.9,
            mutation_rate: None,
            mutation_sigma: 0.1,
            mutation_decay: 1.0,
        }
    }
}

impl GaConfig {
    /// Checks every field; the error names the first bad one.
    ///
    /// # Errors
    /// A population below 2, elites not below the population, a tournament of 0, a
    /// probability outside `[0, 1]`, `mutation_sigma <= 0` or NaN, a decay outside
    /// `(0, 1]`, a negative or NaN `alpha` or `eta`.
    ///
    /// ```
    /// use mbrl_optim::evolution::GaConfig;
    /// let bad = GaConfig { population: 0, ..GaConfig::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("`population` = 0"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        check_at_least("population", self.population, 2)?;
        if self.elites >= self.population {
            return Err(Error::invalid(
                "elites",
                self.elites,
                format!("must be below the population {}", self.population),
            ));
        }
        check_at_least("tournament", self.tournament, 1)?;
        check_unit_interval("crossover_rate", self.crossover_rate)?;
        if let Some(p) = self.mutation_rate {
            check_unit_interval("mutation_rate", p)?;
        }
        check_positive("mutation_sigma", self.mutation_sigma)?;
        if !(self.mutation_decay > 0.0 && self.mutation_decay <= 1.0) {
            return Err(Error::invalid(
                "mutation_decay",
                self.mutation_decay,
                "must lie in (0, 1]",
            ));
        }
        match self.crossover {
            Crossover::Blend { alpha } => check_non_negative("alpha", alpha)?,
            Crossover::SimulatedBinary { eta } => check_non_negative("eta", eta)?,
            Crossover::Uniform => {}
        }
        Ok(())
    }
}

/// How the first population is drawn.
#[derive(Debug, Clone, PartialEq)]
enum Init {
    /// `N(mean, diag(spread^2))`, reflected into the bounds.
    Gaussian { mean: Vec<f64>, spread: Vec<f64> },
    /// Uniform in the (finite) bounds.
    Uniform,
}

/// The genetic algorithm; see the [module documentation](super::genetic).
#[derive(Debug, Clone)]
pub struct GeneticAlgorithm {
    config: GaConfig,
    n: usize,
    bounds: Option<Bounds>,
    init: Init,
    mutation_rate: f64,
    /// The current population (`N x n`) and its costs; empty before the first `tell`.
    pop: Vec<f64>,
    costs: Vec<f64>,
    /// Scratch: the next population, indices for the elites.
    next_pop: Vec<f64>,
    next_costs: Vec<f64>,
    index: Vec<usize>,
    mean: Vec<f64>,
    best_x: Vec<f64>,
    best_cost: f64,
    generation: u64,
    evaluations: u64,
    non_finite: u64,
    ask_buf: Vec<f64>,
    cost_buf: Vec<f64>,
}

impl GeneticAlgorithm {
    /// A first population drawn from `N(mean, diag(spread^2))` (reflected into `bounds`
    /// if given).
    ///
    /// # Errors
    /// A bad configuration (see [`GaConfig::validate`]), an empty or non-finite `mean`,
    /// a `spread` of another length or with an entry `<= 0`, bounds of another
    /// dimension, or a mean outside the bounds.
    pub fn new(
        config: GaConfig,
        mean: Vec<f64>,
        spread: Vec<f64>,
        bounds: Option<Bounds>,
    ) -> Result<Self> {
        if mean.is_empty() {
            return Err(Error::Empty { name: "mean" });
        }
        check_all_finite("mean", &mean)?;
        check_dim("spread", mean.len(), spread.len())?;
        for &s in &spread {
            check_positive("spread", s)?;
        }
        if let Some(b) = &bounds {
            check_dim("mean", b.dim(), mean.len())?;
            if !b.contains(&mean) {
                return Err(Error::invalid(
                    "mean",
                    format!("{mean:?}"),
                    "must lie inside the bounds",
                ));
            }
        }
        let n = mean.len();
        Self::build(config, n, bounds, Init::Gaussian { mean, spread })
    }

    /// A first population uniform in the box `bounds` (finite on every side).
    ///
    /// # Errors
    /// A bad configuration, empty bounds, or an infinite bound.
    pub fn uniform(config: GaConfig, bounds: Bounds) -> Result<Self> {
        if bounds.dim() == 0 {
            return Err(Error::Empty { name: "bounds" });
        }
        check_all_finite("lower", bounds.lower())?;
        check_all_finite("upper", bounds.upper())?;
        let n = bounds.dim();
        Self::build(config, n, Some(bounds), Init::Uniform)
    }

    fn build(config: GaConfig, n: usize, bounds: Option<Bounds>, init: Init) -> Result<Self> {
        config.validate()?;
        let mean = match &init {
            Init::Gaussian { mean, .. } => mean.clone(),
            Init::Uniform => {
                let b = bounds.as_ref().expect("uniform init has bounds");
                b.lower()
                    .iter()
                    .zip(b.upper())
                    .map(|(l, u)| 0.5 * (l + u))
                    .collect()
            }
        };
        Ok(GeneticAlgorithm {
            config,
            n,
            bounds,
            init,
            mutation_rate: config.mutation_rate.unwrap_or(1.0 / n as f64),
            pop: Vec::new(),
            costs: Vec::new(),
            next_pop: Vec::new(),
            next_costs: Vec::new(),
            index: Vec::new(),
            best_x: mean.clone(),
            mean,
            best_cost: f64::INFINITY,
            generation: 0,
            evaluations: 0,
            non_finite: 0,
            ask_buf: Vec::new(),
            cost_buf: Vec::new(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GaConfig {
        &self.config
    }

    /// Generations told so far.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The current population (`N x n`, row-major) and its costs (empty before the
    /// first generation).
    pub fn population(&self) -> (&[f64], &[f64]) {
        (&self.pop, &self.costs)
    }

    #[inline]
    fn reflect(&self, i: usize, v: f64) -> f64 {
        match &self.bounds {
            None => v,
            Some(b) => {
                let (lo, hi) = (b.lower()[i], b.upper()[i]);
                let w = if v < lo {
                    2.0 * lo - v
                } else if v > hi {
                    2.0 * hi - v
                } else {
                    return v;
                };
                w.clamp(lo, hi)
            }
        }
    }

    /// The index of a tournament winner.
    #[inline]
    fn tournament<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let size = self.costs.len();
        let mut best = rng.random_range(0..size);
        for _ in 1..self.config.tournament {
            let j = rng.random_range(0..size);
            if rank_cost(self.costs[j]) < rank_cost(self.costs[best]) {
                best = j;
            }
        }
        best
    }

    fn sample_initial<R: Rng + ?Sized>(&self, rng: &mut R, population: &mut [f64]) {
        let n = self.n;
        for row in population.chunks_exact_mut(n) {
            match &self.init {
                Init::Gaussian { mean, spread } => {
                    for i in 0..n {
                        let z: f64 = rng.sample(StandardNormal);
                        row[i] = self.reflect(i, mean[i] + spread[i] * z);
                    }
                }
                Init::Uniform => {
                    let b = self.bounds.as_ref().expect("uniform init has bounds");
                    for ((v, &lo), &hi) in row.iter_mut().zip(b.lower()).zip(b.upper()) {
                        *v = lo + (hi - lo) * rng.random::<f64>();
                    }
                }
            }
        }
    }

    fn iterate_objective<O, R>(&mut self, objective: &O, rng: &mut R) -> Result<()>
    where
        O: Objective + ?Sized,
        R: Rng + ?Sized,
    {
        check_dim("objective dimension", self.n, objective.dim())?;
        let size = self.population_size();
        let mut pop = std::mem::take(&mut self.ask_buf);
        let mut costs = std::mem::take(&mut self.cost_buf);
        pop.resize(size * self.n, 0.0);
        costs.resize(size, 0.0);
        let result = self.ask(rng, &mut pop).and_then(|()| {
            objective.cost_batch(&pop, &mut costs);
            self.tell(&pop, &costs)
        });
        self.ask_buf = pop;
        self.cost_buf = costs;
        result
    }
}

impl AskTell for GeneticAlgorithm {
    fn dim(&self) -> usize {
        self.n
    }

    /// `N` for the first generation, `N - E` (the children) afterwards.
    fn population_size(&self) -> usize {
        if self.costs.is_empty() {
            self.config.population
        } else {
            self.config.population - self.config.elites
        }
    }

    fn ask<R: Rng + ?Sized>(&mut self, rng: &mut R, population: &mut [f64]) -> Result<()> {
        let n = self.n;
        check_dim("population", self.population_size() * n, population.len())?;
        if self.costs.is_empty() {
            self.sample_initial(rng, population);
            return Ok(());
        }
        let sigma =
            self.config.mutation_sigma * self.config.mutation_decay.powf(self.generation as f64);
        let p_m = self.mutation_rate;
        let rows = population.len() / n;
        let mut r = 0;
        while r < rows {
            let a = self.tournament(rng);
            let b = self.tournament(rng);
            let cross = rng.random::<f64>() < self.config.crossover_rate;
            let (pa, pb) = (&self.pop[a * n..(a + 1) * n], &self.pop[b * n..(b + 1) * n]);
            let two = r + 1 < rows;
            let (first, rest) = population[r * n..].split_at_mut(n);
            let second = if two { Some(&mut rest[..n]) } else { None };
            let mut second = second;
            for i in 0..n {
                let (u, v) = (pa[i], pb[i]);
                let (c1, c2) = if !cross {
                    (u, v)
                } else {
                    match self.config.crossover {
                        Crossover::Blend { alpha } => {
                            let (lo, hi) = if u < v { (u, v) } else { (v, u) };
                            let d = hi - lo;
                            let (l, w) = (lo - alpha * d, d * (1.0 + 2.0 * alpha));
                            (l + w * rng.random::<f64>(), l + w * rng.random::<f64>())
                        }
                        Crossover::SimulatedBinary { eta } => {
                            let q: f64 = rng.random();
                            let beta = if q <= 0.5 {
                                (2.0 * q).powf(1.0 / (eta + 1.0))
                            } else {
                                (2.0 * (1.0 - q)).powf(-1.0 / (eta + 1.0))
                            };
                            (
                                0.5 * ((1.0 + beta) * u + (1.0 - beta) * v),
                                0.5 * ((1.0 - beta) * u + (1.0 + beta) * v),
                            )
                        }
                        Crossover::Uniform => {
                            if rng.random::<bool>() {
                                (u, v)
                            } else {
                                (v, u)
                            }
                        }
                    }
                };
                let mutate = |c: f64, rng: &mut R| {
                    if rng.random::<f64>() < p_m {
                        let z: f64 = rng.sample(StandardNormal);
                        c + sigma * z
                    } else {
                        c
                    }
                };
                let c1 = mutate(c1, rng);
                first[i] = self.reflect(i, c1);
                if let Some(s) = second.as_deref_mut() {
                    let c2 = mutate(c2, rng);
                    s[i] = self.reflect(i, c2);
                }
            }
            r += 2;
        }
        Ok(())
    }

    fn tell(&mut self, population: &[f64], costs: &[f64]) -> Result<()> {
        let n = self.n;
        let size = self.population_size();
        check_dim("population", size * n, population.len())?;
        check_dim("costs", size, costs.len())?;
        self.evaluations += size as u64;
        self.non_finite += costs.iter().filter(|c| !c.is_finite()).count() as u64;
        for (x, &c) in population.chunks_exact(n).zip(costs) {
            if rank_cost(c) < self.best_cost {
                self.best_cost = c;
                self.best_x.copy_from_slice(x);
            }
        }
        if self.costs.is_empty() {
            self.pop.clear();
            self.pop.extend_from_slice(population);
            self.costs.clear();
            self.costs.extend_from_slice(costs);
        } else {
            // Elites of the old population, then the children.
            let e = self.config.elites;
            self.index.clear();
            self.index.extend(0..self.costs.len());
            if e > 0 && e < self.index.len() {
                let costs_old = &self.costs;
                self.index.select_nth_unstable_by(e - 1, |&a, &b| {
                    rank_cost(costs_old[a]).total_cmp(&rank_cost(costs_old[b]))
                });
            }
            self.next_pop.clear();
            self.next_costs.clear();
            for &k in &self.index[..e] {
                self.next_pop
                    .extend_from_slice(&self.pop[k * n..(k + 1) * n]);
                self.next_costs.push(self.costs[k]);
            }
            self.next_pop.extend_from_slice(population);
            self.next_costs.extend_from_slice(costs);
            std::mem::swap(&mut self.pop, &mut self.next_pop);
            std::mem::swap(&mut self.costs, &mut self.next_costs);
        }
        let rows = self.costs.len() as f64;
        self.mean.fill(0.0);
        for x in self.pop.chunks_exact(n) {
            for (m, v) in self.mean.iter_mut().zip(x) {
                *m += v / rows;
            }
        }
        self.generation += 1;
        Ok(())
    }

    /// The mean of the current population.
    fn mean(&self) -> &[f64] {
        &self.mean
    }

    fn best(&self) -> Option<(&[f64], f64)> {
        self.best_cost
            .is_finite()
            .then_some((self.best_x.as_slice(), self.best_cost))
    }

    /// Draws a new first population from `N(mean, diag(spread^2))` (or the configured
    /// initial spread, or a tenth of the box width for a uniform start), forgetting the
    /// population and the best point.
    fn warm_start(&mut self, mean: &[f64], spread: Option<&[f64]>) -> Result<()> {
        check_dim("mean", self.n, mean.len())?;
        check_all_finite("mean", mean)?;
        let spread = match spread {
            Some(s) => {
                check_dim("spread", self.n, s.len())?;
                for &v in s {
                    check_positive("spread", v)?;
                }
                s.to_vec()
            }
            None => match &self.init {
                Init::Gaussian { spread, .. } => spread.clone(),
                Init::Uniform => {
                    let b = self.bounds.as_ref().expect("uniform init has bounds");
                    b.lower()
                        .iter()
                        .zip(b.upper())
                        .map(|(l, u)| 0.1 * (u - l))
                        .collect()
                }
            },
        };
        self.init = Init::Gaussian {
            mean: mean.to_vec(),
            spread,
        };
        self.pop.clear();
        self.costs.clear();
        self.mean.copy_from_slice(mean);
        self.best_x.copy_from_slice(mean);
        self.best_cost = f64::INFINITY;
        self.generation = 0;
        Ok(())
    }
}

impl<O: Objective + ?Sized> Minimizer<O> for GeneticAlgorithm {
    type Solution = Vec<f64>;

    fn iterate<R: Rng + ?Sized>(&mut self, problem: &O, rng: &mut R) -> Result<()> {
        self.iterate_objective(problem, rng)
    }

    fn best_solution(&self) -> Option<(&Vec<f64>, f64)> {
        self.best_cost
            .is_finite()
            .then_some((&self.best_x, self.best_cost))
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }

    fn non_finite_evaluations(&self) -> u64 {
        self.non_finite
    }
}
