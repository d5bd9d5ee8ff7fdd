//! Evolutionary algorithms: a real-valued genetic algorithm and CMA-ES.
//!
//! Both are population methods over `R^n`: each generation samples `lambda` candidates,
//! evaluates them, and moves the population (or the search distribution) towards the
//! cheaper ones. Both implement the core [`AskTell`](mbrl_core::optim::AskTell) trait
//! (the caller evaluates the population however it likes; warm start restarts the
//! search around a given mean and spread) and
//! [`Minimizer`](mbrl_core::optim::Minimizer) (one generation per iteration, evaluated
//! through [`Objective::cost_batch`](mbrl_core::optim::Objective::cost_batch), so that
//! [`Parallel`](crate::Parallel) spreads it over threads).
//!
//! - [`GeneticAlgorithm`] ([`genetic`]): selection by tournament, crossover (blend,
//!   simulated binary or uniform), Gaussian mutation, elitism. Robust, simple, slow to
//!   converge finely; good on rugged, separable landscapes.
//! - [`Cmaes`] ([`cmaes`]): samples `N(m, sigma^2 C)` and learns `C` from the selected
//!   steps (rank-one and rank-mu updates) and `sigma` from the length of the evolution
//!   path. Invariant to rotations and scalings of the search space: on ill-conditioned
//!   smooth problems it converges like a second-order method. IPOP restarts with a
//!   growing population handle multimodal functions.
//!
//! Once their buffers have grown (the first generation or two), a generation of either
//! allocates nothing, the eigendecompositions of CMA-ES included (checked with a counting
//! allocator in `tests/anneal_evolution_alloc.rs`).
//!
//! ```
//! use mbrl_core::optim::{Stop, minimize};
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_optim::evolution::{Cmaes, CmaesConfig};
//! use mbrl_optim::test_functions::Sphere;
//!
//! let mut es = Cmaes::new(CmaesConfig::default(), vec![3.0; 5]).unwrap();
//! let stop = Stop::new().max_evaluations(5_000).target_cost(1e-10);
//! let report = minimize(&mut es, &Sphere::new(5).unwrap(), &stop, &mut rng_from_seed(0)).unwrap();
//! assert!(report.cost < 1e-10);
//! ```

pub mod cmaes;
pub mod genetic;

pub use cmaes::{Cmaes, CmaesConfig, CmaesTermination, Ipop};
pub use genetic::{Crossover, GaConfig, GeneticAlgorithm};
