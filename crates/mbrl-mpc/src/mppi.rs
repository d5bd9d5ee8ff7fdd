//! Model predictive path integral control (MPPI).
//!
//! MPPI (Williams, Wagener, Goldfain, Drews, Rehg, Boots & Theodorou, *Information
//! theoretic MPC for model-based reinforcement learning*, ICRA 2017) perturbs the current
//! plan `U = (u_0, ..., u_{H-1})` with Gaussian noise, rolls every perturbed sequence out,
//! and moves the plan to the exponentially weighted average of the perturbations:
//!
//! ```text
//!     eps_{k,t} ~ N(0, Sigma),   V_k = U + eps_k,                       k = 1..N
//!     S_k = J(V_k) + gamma sum_t u_t' Sigma^{-1} eps_{k,t}              (control-cost term)
//!     w_k = exp(-(S_k - min_j S_j) / lambda) / eta,   eta = sum_k exp(-(S_k - min_j S_j) / lambda)
//!     U  <- U + sum_k w_k eps_k
//! ```
//!
//! The temperature `lambda` sets how greedy the average is: as `lambda -> 0` the weights
//! become one-hot on the cheapest sample (random shooting around `U`), as
//! `lambda -> inf` they become uniform. Subtracting `min S` changes nothing
//! mathematically (it cancels in `eta`) and keeps the exponentials from underflowing. The
//! control-cost term `gamma u' Sigma^{-1} eps` comes from the KL divergence between the
//! controlled and the uncontrolled noise distributions; here `gamma =
//! control_cost * lambda` (the paper's `lambda (1 - alpha)` with `alpha = 1 -
//! control_cost`), and `control_cost = 0` drops it.
//!
//! In ask-and-tell form: [`Mppi::ask`](AskTell::ask) writes the `V_k`; the caller may clip
//! them into the action box; [`Mppi::tell`](AskTell::tell) takes the perturbations as
//! evaluated (`eps_k = V_k - U`, after clipping) so the update never leaves the box.
//! Samples whose cost is NaN or infinite get weight 0 and are counted; if every cost is,
//! `tell` fails.
//!
//! The noise is `Sigma = noise_std^2 I` or a given covariance (per action, the same at
//! every step; drawn as `L z` with `L` its Cholesky factor). A warm start with a spread
//! replaces it with independent noise of that standard deviation per coordinate (which
//! is what [`crate::mpc::MpcConfig::spread`] does; use
//! [`Spread::Optimizer`](crate::mpc::Spread::Optimizer) to keep the covariance).
//!
//! ```
//! use mbrl_mpc::mppi::mppi_weights;
//!
//! let mut w = [0.0; 3];
//! mppi_weights(&[0.0, 1.0, 2.0], 1.0, &mut w).unwrap();
//! assert!((w[0] - 0.665241).abs() < 1e-6);
//! mppi_weights(&[0.0, 1.0, 2.0], 1e-3, &mut w).unwrap();
//! assert_eq!(w, [1.0, 0.0, 0.0]);
//! ```

use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use mbrl_core::error::{
    Error, Result, check_all_finite, check_at_least, check_dim, check_non_negative, check_positive,
};
use mbrl_core::optim::{AskTell, BlockAsk};
use rand::Rng;

use crate::noise::{NoiseRng, ZIGGURAT, draw_seeds, fill_all, standard_normal_with, warm_spread};
use crate::rollout::BLOCK;

/// Writes the MPPI weights `w_k = exp(-(S_k - min S) / lambda) / eta` of `costs` into
/// `weights` and returns how many costs were NaN or infinite (their weight is 0).
///
/// # Errors
/// `lambda` not positive, lengths that differ, or every cost non-finite.
pub fn mppi_weights(costs: &[f64], lambda: f64, weights: &mut [f64]) -> Result<usize> {
    check_positive("lambda", lambda)?;
    check_dim("weights", costs.len(), weights.len())?;
    let min = costs
        .iter()
        .copied()
        .filter(|c| c.is_finite())
        .fold(f64::INFINITY, f64::min);
    if !min.is_finite() {
        return Err(Error::numerical(format!(
            "every one of the {} costs was NaN or infinite",
            costs.len()
        )));
    }
    let mut eta = 0.0;
    let mut bad = 0;
    for (w, &c) in weights.iter_mut().zip(costs) {
        *w = if c.is_finite() {
            (-(c - min) / lambda).exp()
        } else {
            bad += 1;
            0.0
        };
        eta += *w;
    }
    // eta >= 1: the minimum contributes exp(0).
    for w in weights.iter_mut() {
        *w /= eta;
    }
    Ok(bad)
}

/// The configuration of [`Mppi`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MppiConfig {
    /// Samples `N` per iteration. Default: 500.
    pub population: usize,
    /// The temperature `lambda > 0`. Default: 1.
    pub lambda: f64,
    /// The noise standard deviation when `covariance` is `None`
    /// (`Sigma = noise_std^2 I`). Default: 1.
    pub noise_std: f64,
    /// The noise covariance `Sigma` of one action (`action_dim x action_dim`,
    /// row-major, symmetric positive definite). Default: `None`.
    pub covariance: Option<Vec<f64>>,
    /// The control-cost weight relative to `lambda` (`gamma = control_cost * lambda`);
    /// 0 drops the term. Default: 1.
    pub control_cost: f64,
}

impl Default for MppiConfig {
    fn default() -> Self {
        MppiConfig {
            population: 500,
            lambda: 1.0,
            noise_std: 1.0,
            covariance: None,
            control_cost: 1.0,
        }
    }
}

/// The sampling noise in force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Noise {
    /// Independent noise with the standard deviation `std` per coordinate of the plan.
    Diagonal,
    /// `L z` per action, `Sigma^{-1}` for the control cost (`chol`, `inverse`).
    Full,
}

/// MPPI in ask-and-tell form; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct Mppi {
    config: MppiConfig,
    horizon: usize,
    m: usize,
    mean: Vec<f64>,
    /// Per-coordinate standard deviation (diagonal noise).
    std: Vec<f64>,
    configured: Noise,
    noise: Noise,
    /// The Cholesky factor `L` of the configured covariance and its inverse (`m x m`,
    /// row-major; empty without a covariance).
    chol: Vec<f64>,
    inverse: Vec<f64>,
    weights: Vec<f64>,
    scores: Vec<f64>,
    update: Vec<f64>,
    seeds: Vec<u64>,
    best: Vec<f64>,
    best_cost: f64,
    evaluations: u64,
    non_finite: u64,
}

impl Mppi {
    /// MPPI over plans of `horizon` actions of `action_dim` coordinates, starting from
    /// the zero plan.
    ///
    /// # Errors
    /// A horizon, action dimension or population of 0, `lambda` or `noise_std` not
    /// positive, a negative `control_cost`, a covariance of the wrong size, not
    /// symmetric or not positive definite.
    pub fn new(horizon: usize, action_dim: usize, config: MppiConfig) -> Result<Self> {
        check_at_least("horizon", horizon, 1)?;
        check_at_least("action_dim", action_dim, 1)?;
        check_at_least("population", config.population, 1)?;
        check_positive("lambda", config.lambda)?;
        check_positive("noise_std", config.noise_std)?;
        check_non_negative("control_cost", config.control_cost)?;
        let m = action_dim;
        let dim = horizon * m;
        let (mut chol, mut inverse) = (Vec::new(), Vec::new());
        let configured = match &config.covariance {
            None => Noise::Diagonal,
            Some(cov) => {
                check_dim("covariance", m * m, cov.len())?;
                check_all_finite("covariance", cov)?;
                for i in 0..m {
                    for j in 0..i {
                        let (a, b) = (cov[i * m + j], cov[j * m + i]);
                        if (a - b).abs() > 1e-12 * (1.0 + a.abs().max(b.abs())) {
                            return Err(Error::invalid(
                                "covariance",
                                format!("[{i}][{j}] = {a}, [{j}][{i}] = {b}"),
                                "must be symmetric",
                            ));
                        }
                    }
                }
                let sigma = Mat::from_fn(m, m, |i, j| cov[i * m + j]);
                let llt = sigma.llt(faer::Side::Lower).map_err(|_| {
                    Error::invalid(
                        "covariance",
                        format!("{cov:?}"),
                        "must be positive definite",
                    )
                })?;
                let l = llt.L();
                let inv = llt.inverse();
                chol = vec![0.0; m * m];
                inverse = vec![0.0; m * m];
                for i in 0..m {
                    for j in 0..m {
                        chol[i * m + j] = if j <= i { l[(i, j)] } else { 0.0 };
                        inverse[i * m + j] = inv[(i, j)];
                    }
                }
                Noise::Full
            }
        };
        let n = config.population;
        Ok(Mppi {
            horizon,
            m,
            mean: vec![0.0; dim],
            std: vec![config.noise_std; dim],
            noise: configured,
            configured,
            chol,
            inverse,
            weights: vec![0.0; n],
            scores: vec![0.0; n],
            update: vec![0.0; dim],
            seeds: vec![0; n.div_ceil(BLOCK)],
            best: vec![0.0; dim],
            best_cost: f64::INFINITY,
            evaluations: 0,
            non_finite: 0,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MppiConfig {
        &self.config
    }

    /// The weights of the last [`tell`](AskTell::tell), one per sample.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Samples told so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Told costs that were NaN or infinite so far.
    pub fn non_finite(&self) -> u64 {
        self.non_finite
    }
}

/// The perturbed sequences of the last [`AskTell::ask`] or [`AskTell::ask_blocks`],
/// block by block: block `b` is drawn from its own generator, seeded by the `b`-th
/// number drawn from the caller's.
impl BlockAsk for Mppi {
    fn block_rows(&self) -> usize {
        BLOCK
    }

    fn fill_block(&self, b: usize, block: &mut [f64]) {
        let d = self.dim();
        let (mean, std, noise, m) = (&self.mean[..], &self.std[..], &self.noise, self.m);
        let chol = &self.chol[..];
        let g = &mut NoiseRng::seed_from_u64(self.seeds[b]);
        match noise {
            Noise::Diagonal => {
                for row in block.chunks_exact_mut(d) {
                    g.fill_gaussian_row(mean, std, row);
                }
            }
            Noise::Full => {
                let zig = &*ZIGGURAT;
                for row in block.chunks_exact_mut(d) {
                    for (a, u) in row.chunks_exact_mut(m).zip(mean.chunks_exact(m)) {
                        // a = u + L z, filling z into `a` first (L is lower triangular,
                        // so row i of L z needs z_0..z_i: go from the last row up).
                        for z in a.iter_mut() {
                            *z = standard_normal_with(g, zig);
                        }
                        for i in (0..m).rev() {
                            let mut e = 0.0;
                            for j in 0..=i {
                                e += chol[i * m + j] * a[j];
                            }
                            a[i] = u[i] + e;
                        }
                    }
                }
            }
        }
    }
}

impl AskTell for Mppi {
    fn dim(&self) -> usize {
        self.horizon * self.m
    }

    fn population_size(&self) -> usize {
        self.config.population
    }

    fn ask<R: Rng + ?Sized>(&mut self, rng: &mut R, population: &mut [f64]) -> Result<()> {
        let d = self.dim();
        check_dim("population", self.config.population * d, population.len())?;
        draw_seeds(&mut self.seeds, rng);
        fill_all(population, d, self);
        Ok(())
    }

    fn ask_blocks<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Option<&dyn BlockAsk>> {
        draw_seeds(&mut self.seeds, rng);
        Ok(Some(self))
    }

    fn tell(&mut self, population: &[f64], costs: &[f64]) -> Result<()> {
        let n = self.config.population;
        let (d, m) = (self.dim(), self.m);
        check_dim("costs", n, costs.len())?;
        check_dim("population", n * d, population.len())?;
        self.evaluations += n as u64;
        // S_k = J_k + gamma sum_t u_t' Sigma^{-1} eps_{k,t}.
        let gamma = self.config.control_cost * self.config.lambda;
        for (k, (s, &c)) in self.scores.iter_mut().zip(costs).enumerate() {
            let row = &population[k * d..(k + 1) * d];
            if c < self.best_cost {
                self.best_cost = c;
                self.best.copy_from_slice(row);
            }
            if gamma == 0.0 || !c.is_finite() {
                *s = c;
                continue;
            }
            let mut term = 0.0;
            match &self.noise {
                Noise::Diagonal => {
                    for ((&v, &u), &sd) in row.iter().zip(&self.mean).zip(&self.std) {
                        if sd > 0.0 {
                            term += u * (v - u) / (sd * sd);
                        }
                    }
                }
                Noise::Full => {
                    let inverse = &self.inverse;
                    for (v, u) in row.chunks_exact(m).zip(self.mean.chunks_exact(m)) {
                        for i in 0..m {
                            let mut acc = 0.0;
                            for j in 0..m {
                                acc += inverse[i * m + j] * (v[j] - u[j]);
                            }
                            term += u[i] * acc;
                        }
                    }
                }
            }
            *s = c + gamma * term;
        }
        let bad = mppi_weights(&self.scores, self.config.lambda, &mut self.weights)?;
        self.non_finite += bad as u64;
        self.update.fill(0.0);
        for (k, &w) in self.weights.iter().enumerate() {
            if w == 0.0 {
                continue;
            }
            let row = &population[k * d..(k + 1) * d];
            for ((acc, &v), &u) in self.update.iter_mut().zip(row).zip(&self.mean) {
                *acc += w * (v - u);
            }
        }
        for (u, du) in self.mean.iter_mut().zip(&self.update) {
            *u += du;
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
        let given = warm_spread(
            self.dim(),
            mean,
            spread,
            &mut self.std,
            self.config.noise_std,
        )?;
        // A given spread replaces the configured covariance by a diagonal one.
        self.noise = if given {
            Noise::Diagonal
        } else {
            self.configured
        };
        self.mean.copy_from_slice(mean);
        self.best_cost = f64::INFINITY;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbrl_core::optim::{Objective, from_fn};
    use mbrl_core::seed::rng_from_seed;

    #[test]
    fn weights_for_costs_0_1_2_match_the_closed_form() {
        let mut w = [0.0; 3];
        assert_eq!(mppi_weights(&[0.0, 1.0, 2.0], 1.0, &mut w).unwrap(), 0);
        // exp(-k) / (1 + e^-1 + e^-2).
        let expected = [0.665241, 0.244728, 0.090031];
        for (a, b) in w.iter().zip(expected) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
        // Shifting every cost changes nothing.
        let mut w2 = [0.0; 3];
        mppi_weights(&[100.0, 101.0, 102.0], 1.0, &mut w2).unwrap();
        for (a, b) in w.iter().zip(w2) {
            assert!((a - b).abs() < 1e-15);
        }
    }

    #[test]
    fn weights_become_one_hot_as_lambda_goes_to_zero_and_uniform_as_it_grows() {
        let mut w = [0.0; 3];
        let costs = [2.0, 0.5, 1.0];
        let mut previous = 0.0;
        for lambda in [1.0, 0.3, 0.1, 0.03, 0.01] {
            mppi_weights(&costs, lambda, &mut w).unwrap();
            assert!(
                w[1] > previous,
                "weight of the best grows as lambda shrinks"
            );
            previous = w[1];
        }
        // lambda = 0.01: the runner-up has exp(-50) = 2e-22.
        assert!((w[1] - 1.0).abs() < 1e-20 && w[2] < 1e-21, "{w:?}");
        mppi_weights(&costs, 1e-4, &mut w).unwrap();
        assert_eq!(w, [0.0, 1.0, 0.0]);
        mppi_weights(&costs, 1e6, &mut w).unwrap();
        assert!(w.iter().all(|v| (v - 1.0 / 3.0).abs() < 1e-5), "{w:?}");
    }

    #[test]
    fn non_finite_costs_get_no_weight_and_all_non_finite_is_an_error() {
        let mut w = [0.0; 4];
        let bad = mppi_weights(&[f64::NAN, 1.0, f64::INFINITY, 1.0], 1.0, &mut w).unwrap();
        assert_eq!(bad, 2);
        assert_eq!(w, [0.0, 0.5, 0.0, 0.5]);
        let e = mppi_weights(&[f64::NAN, f64::NEG_INFINITY], 1.0, &mut w[..2]).unwrap_err();
        assert!(matches!(e, Error::Numerical(_)), "{e}");
        let e = mppi_weights(&[1.0], 0.0, &mut w[..1]).unwrap_err();
        assert!(e.to_string().contains("`lambda` = 0"), "{e}");
    }

    #[test]
    fn the_update_is_the_weighted_mean_of_the_perturbations() {
        // Two samples told by hand, no control cost: U <- U + sum w_k eps_k.
        let mut mppi = Mppi::new(
            1,
            1,
            MppiConfig {
                population: 2,
                control_cost: 0.0,
                ..MppiConfig::default()
            },
        )
        .unwrap();
        mppi.warm_start(&[1.0], None).unwrap();
        mppi.tell(&[2.0, 0.0], &[0.0, 1.0]).unwrap();
        let w0 = 1.0 / (1.0 + (-1.0f64).exp());
        // eps = (+1, -1) with weights (w0, 1 - w0).
        let expected = 1.0 + w0 - (1.0 - w0);
        assert!((mppi.mean()[0] - expected).abs() < 1e-15);
        assert_eq!(mppi.best(), Some((&[2.0][..], 0.0)));
    }

    #[test]
    fn the_control_cost_term_penalises_perturbations_along_the_plan() {
        // U = 1, sigma = 1, lambda = 1, gamma = 1: S_k = J_k + u eps_k, so with equal J
        // the sample that pushes further (eps = +1) costs 1 more than eps = -1 costs.
        let mut mppi = Mppi::new(
            1,
            1,
            MppiConfig {
                population: 2,
                ..MppiConfig::default()
            },
        )
        .unwrap();
        mppi.warm_start(&[1.0], None).unwrap();
        mppi.tell(&[2.0, 0.0], &[0.0, 0.0]).unwrap();
        // S = [1, -1]: weights e^-2 / (1 + e^-2) and 1 / (1 + e^-2).
        let w = mppi.weights();
        assert!(
            (w[1] - 1.0 / (1.0 + (-2.0f64).exp())).abs() < 1e-15,
            "{w:?}"
        );
    }

    #[test]
    fn a_full_covariance_is_sampled_with_its_cholesky_factor() {
        // Sigma = [[1, 0.8], [0.8, 1]]: the sample covariance of eps matches.
        let config = MppiConfig {
            population: 20_000,
            covariance: Some(vec![1.0, 0.8, 0.8, 1.0]),
            ..MppiConfig::default()
        };
        let mut mppi = Mppi::new(1, 2, config).unwrap();
        let mut pop = vec![0.0; 40_000];
        mppi.ask(&mut rng_from_seed(2), &mut pop).unwrap();
        let (mut s00, mut s01, mut s11) = (0.0, 0.0, 0.0);
        for e in pop.chunks_exact(2) {
            s00 += e[0] * e[0];
            s01 += e[0] * e[1];
            s11 += e[1] * e[1];
        }
        let n = 20_000.0;
        assert!((s00 / n - 1.0).abs() < 0.04 && (s11 / n - 1.0).abs() < 0.04);
        assert!((s01 / n - 0.8).abs() < 0.03, "{}", s01 / n);
        let bad = MppiConfig {
            covariance: Some(vec![1.0, 2.0, 2.0, 1.0]),
            ..MppiConfig::default()
        };
        let e = Mppi::new(1, 2, bad).unwrap_err();
        assert!(e.to_string().contains("positive definite"), "{e}");
        let bad = MppiConfig {
            covariance: Some(vec![1.0, 0.5, 0.0, 1.0]),
            ..MppiConfig::default()
        };
        assert!(
            Mppi::new(1, 2, bad)
                .unwrap_err()
                .to_string()
                .contains("symmetric")
        );
    }

    #[test]
    fn mppi_minimises_a_quadratic() {
        let f = from_fn(4, |x: &[f64]| {
            x.iter().map(|v| (v - 0.5).powi(2)).sum::<f64>()
        });
        let mut mppi = Mppi::new(
            4,
            1,
            MppiConfig {
                population: 200,
                lambda: 0.01,
                noise_std: 0.3,
                control_cost: 0.0,
                ..MppiConfig::default()
            },
        )
        .unwrap();
        let mut rng = rng_from_seed(5);
        let (mut pop, mut costs) = (vec![0.0; 800], vec![0.0; 200]);
        for _ in 0..40 {
            mppi.ask(&mut rng, &mut pop).unwrap();
            f.cost_batch(&pop, &mut costs);
            mppi.tell(&pop, &costs).unwrap();
        }
        // From f = 1 at the zero plan to the noise floor of a fixed sigma = 0.3 with 200
        // samples (about 0.01).
        assert!(f.cost(mppi.mean()) < 0.03, "{:?}", mppi.mean());
    }
}
