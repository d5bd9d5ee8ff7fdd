//! Feature maps `phi: R^d -> R^p` for Bayesian linear regression.
//!
//! A linear model in features, `y = w' phi(x) + e`, is as expressive as its features:
//!
//! ```text
//!   IdentityBias      phi(x) = (1, x_1, ..., x_d)
//!   Polynomial(p)     phi(x) = every monomial x_1^a_1 ... x_d^a_d with a_1 + ... + a_d <= p
//!   RbfFeatures       phi(x) = (1, exp(-|x - c_1|^2 / 2l^2), ..., exp(-|x - c_k|^2 / 2l^2))
//!   RandomFourier(D)  phi(x) = sqrt(2/D) (cos(w_1'x + b_1), ..., cos(w_D'x + b_D)),
//!                     w_j ~ N(0, I / l^2), b_j ~ U[0, 2 pi)
//! ```
//!
//! Random Fourier features (Rahimi & Recht, *Random Features for Large-Scale Kernel
//! Machines*, NeurIPS 2007) make `phi(x)'phi(x')` an unbiased estimate of the RBF kernel
//! `exp(-|x - x'|^2 / 2l^2)` (Bochner's theorem), so Bayesian linear regression on them
//! approximates a GP at `O(n D^2)` instead of `O(n^3)`.
//!
//! A map is [prepared](FeatureMap::prepare) on the training inputs when the model is
//! fitted: it learns the input dimension, and the random maps draw their weights (or
//! centres) from the fit's generator.
//!
//! ```
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_uncertainty::features::{FeatureMap, Polynomial};
//!
//! let mut phi = Polynomial::new(2);
//! phi.prepare(&[0.0, 0.0], 2, &mut rng_from_seed(0)).unwrap();
//! // 1, x1, x2, x1^2, x1 x2, x2^2
//! assert_eq!(phi.n_features(), 6);
//! let mut out = [0.0; 6];
//! phi.map(&[2.0, 3.0], &mut out);
//! assert_eq!(out, [1.0, 2.0, 3.0, 4.0, 6.0, 9.0]);
//! ```

use std::fmt::Debug;

use mbrl_core::error::{check_at_least, check_dim, check_positive};
use mbrl_core::{Error, Result};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};

/// A map from inputs to features; see the [module docs](self).
pub trait FeatureMap: Clone + Debug + Send + Sync {
    /// Sets the map up for inputs of dimension `input_dim`, given the training inputs
    /// (`n x input_dim`, row-major); random maps draw from `rng`. Called by `fit`.
    ///
    /// # Errors
    /// Settings that do not fit the data (centres of another dimension, more centres
    /// than rows, too many features).
    fn prepare<R: Rng + ?Sized>(
        &mut self,
        inputs: &[f64],
        input_dim: usize,
        rng: &mut R,
    ) -> Result<()>;

    /// The number of features `p` (after [`FeatureMap::prepare`]).
    fn n_features(&self) -> usize;

    /// Writes `phi(x)` (length [`FeatureMap::n_features`]) into `out`.
    fn map(&self, x: &[f64], out: &mut [f64]);
}

/// `phi(x) = (1, x)`: ordinary linear regression with an intercept.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct IdentityBias {
    dim: usize,
}

impl IdentityBias {
    /// The map (its dimension is set by [`FeatureMap::prepare`]).
    pub fn new() -> Self {
        IdentityBias { dim: 0 }
    }
}

impl FeatureMap for IdentityBias {
    fn prepare<R: Rng + ?Sized>(&mut self, _: &[f64], input_dim: usize, _: &mut R) -> Result<()> {
        self.dim = input_dim;
        Ok(())
    }
    fn n_features(&self) -> usize {
        self.dim + 1
    }
    fn map(&self, x: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
        out[1..=self.dim].copy_from_slice(&x[..self.dim]);
    }
}

/// Every monomial of total degree at most `degree` (the constant included), ordered by
/// degree, then lexicographically.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Polynomial {
    degree: u32,
    dim: usize,
    /// Exponents, `n_features x dim`, row-major.
    exponents: Vec<u32>,
}

/// Polynomial maps with more features than this are refused.
const MAX_POLY_FEATURES: usize = 10_000;

impl Polynomial {
    /// Monomials up to `degree`.
    pub fn new(degree: u32) -> Self {
        Polynomial {
            degree,
            dim: 0,
            exponents: Vec::new(),
        }
    }

    /// The exponents of monomial `j`.
    pub fn exponents(&self, j: usize) -> &[u32] {
        &self.exponents[j * self.dim..(j + 1) * self.dim]
    }
}

/// Appends every exponent vector of `dim` entries summing to `total` in lexicographic
/// order (largest first exponent first).
fn compositions(dim: usize, total: u32, prefix: &mut Vec<u32>, out: &mut Vec<u32>) {
    if prefix.len() + 1 == dim {
        out.extend_from_slice(prefix);
        out.push(total);
        return;
    }
    for first in (0..=total).rev() {
        prefix.push(first);
        compositions(dim, total - first, prefix, out);
        prefix.pop();
    }
}

impl FeatureMap for Polynomial {
    fn prepare<R: Rng + ?Sized>(&mut self, _: &[f64], input_dim: usize, _: &mut R) -> Result<()> {
        check_at_least("input_dim", input_dim, 1)?;
        // C(d + p, p) features.
        let mut count: u128 = 1;
        for i in 1..=u128::from(self.degree) {
            count = count * (input_dim as u128 + i) / i;
            if count > MAX_POLY_FEATURES as u128 {
                return Err(Error::invalid(
                    "degree",
                    self.degree,
                    format!(
                        "gives more than {MAX_POLY_FEATURES} monomials in {input_dim} dimensions"
                    ),
                ));
            }
        }
        self.dim = input_dim;
        self.exponents.clear();
        let mut prefix = Vec::with_capacity(input_dim);
        for total in 0..=self.degree {
            compositions(input_dim, total, &mut prefix, &mut self.exponents);
        }
        Ok(())
    }
    fn n_features(&self) -> usize {
        self.exponents.len().checked_div(self.dim).unwrap_or(0)
    }
    fn map(&self, x: &[f64], out: &mut [f64]) {
        for (o, e) in out.iter_mut().zip(self.exponents.chunks_exact(self.dim)) {
            let mut v = 1.0;
            for (xi, &k) in x.iter().zip(e) {
                if k > 0 {
                    v *= xi.powi(k as i32);
                }
            }
            *o = v;
        }
    }
}

/// A bias and Gaussian bumps `exp(-|x - c|^2 / 2 l^2)` at fixed centres, or at centres
/// drawn from the training inputs.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RbfFeatures {
    /// Centres, `k x dim` row-major (empty until prepared when drawn from the data).
    centres: Vec<f64>,
    dim: usize,
    from_data: Option<usize>,
    length_scale: f64,
}

impl RbfFeatures {
    /// Bumps at the given centres (`k x input_dim`, row-major).
    pub fn new(centres: Vec<f64>, input_dim: usize, length_scale: f64) -> Self {
        RbfFeatures {
            centres,
            dim: input_dim,
            from_data: None,
            length_scale,
        }
    }

    /// `k` centres evenly spaced on `[lower, upper]` (one-dimensional inputs).
    pub fn grid(lower: f64, upper: f64, k: usize, length_scale: f64) -> Self {
        let centres = (0..k)
            .map(|i| {
                if k == 1 {
                    0.5 * (lower + upper)
                } else {
                    lower + (upper - lower) * i as f64 / (k - 1) as f64
                }
            })
            .collect();
        RbfFeatures::new(centres, 1, length_scale)
    }

    /// `k` centres drawn without replacement from the training inputs at each fit.
    pub fn from_data(k: usize, length_scale: f64) -> Self {
        RbfFeatures {
            centres: Vec::new(),
            dim: 0,
            from_data: Some(k),
            length_scale,
        }
    }

    /// The centres (`k x input_dim`, row-major).
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }
}

impl FeatureMap for RbfFeatures {
    fn prepare<R: Rng + ?Sized>(
        &mut self,
        inputs: &[f64],
        input_dim: usize,
        rng: &mut R,
    ) -> Result<()> {
        check_positive("length_scale", self.length_scale)?;
        match self.from_data {
            Some(k) => {
                check_at_least("centres", k, 1)?;
                let n = inputs.len() / input_dim.max(1);
                if k > n {
                    return Err(Error::invalid(
                        "centres",
                        k,
                        format!("more centres than the {n} training rows"),
                    ));
                }
                // Partial Fisher-Yates: the first k of a random permutation.
                let mut order: Vec<usize> = (0..n).collect();
                for i in 0..k {
                    let j = rng.random_range(i..n);
                    order.swap(i, j);
                }
                self.dim = input_dim;
                self.centres.clear();
                for &i in &order[..k] {
                    self.centres
                        .extend_from_slice(&inputs[i * input_dim..(i + 1) * input_dim]);
                }
            }
            None => {
                check_dim("input_dim", self.dim, input_dim)?;
                if self.centres.is_empty() || !self.centres.len().is_multiple_of(self.dim) {
                    return Err(Error::invalid(
                        "centres",
                        format!("a slice of length {}", self.centres.len()),
                        format!("must be whole rows of input_dim = {}", self.dim),
                    ));
                }
                mbrl_core::error::check_all_finite("centres", &self.centres)?;
            }
        }
        Ok(())
    }
    fn n_features(&self) -> usize {
        1 + self.centres.len().checked_div(self.dim).unwrap_or(0)
    }
    fn map(&self, x: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
        let g = -0.5 / (self.length_scale * self.length_scale);
        for (o, c) in out[1..].iter_mut().zip(self.centres.chunks_exact(self.dim)) {
            let r2: f64 = x.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum();
            *o = (g * r2).exp();
        }
    }
}

/// Random Fourier features of the RBF kernel with length scale `l` (Rahimi & Recht
/// 2007): `phi(x)'phi(y) ~ exp(-|x - y|^2 / 2 l^2)`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RandomFourier {
    n: usize,
    length_scale: f64,
    dim: usize,
    /// Frequencies `n x dim`, row-major.
    w: Vec<f64>,
    /// Phases.
    b: Vec<f64>,
}

impl RandomFourier {
    /// `n_features` random features of the RBF kernel of length scale `length_scale`.
    pub fn new(n_features: usize, length_scale: f64) -> Self {
        RandomFourier {
            n: n_features,
            length_scale,
            dim: 0,
            w: Vec::new(),
            b: Vec::new(),
        }
    }
}

impl FeatureMap for RandomFourier {
    fn prepare<R: Rng + ?Sized>(&mut self, _: &[f64], input_dim: usize, rng: &mut R) -> Result<()> {
        check_at_least("n_features", self.n, 1)?;
        check_positive("length_scale", self.length_scale)?;
        self.dim = input_dim;
        let inv = 1.0 / self.length_scale;
        self.w = (0..self.n * input_dim)
            .map(|_| {
                let z: f64 = StandardNormal.sample(rng);
                z * inv
            })
            .collect();
        self.b = (0..self.n)
            .map(|_| rng.random_range(0.0..std::f64::consts::TAU))
            .collect();
        Ok(())
    }
    fn n_features(&self) -> usize {
        self.b.len()
    }
    fn map(&self, x: &[f64], out: &mut [f64]) {
        let s = (2.0 / self.n as f64).sqrt();
        for ((o, w), b) in out
            .iter_mut()
            .zip(self.w.chunks_exact(self.dim))
            .zip(&self.b)
        {
            let t: f64 = w.iter().zip(x).map(|(a, b)| a * b).sum();
            *o = s * (t + b).cos();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbrl_core::seed::rng_from_seed;

    #[test]
    fn polynomial_monomials_are_complete_and_counted() {
        let mut p = Polynomial::new(3);
        p.prepare(&[], 3, &mut rng_from_seed(0)).unwrap();
        // C(6, 3) = 20
        assert_eq!(p.n_features(), 20);
        for j in 0..20 {
            assert!(p.exponents(j).iter().sum::<u32>() <= 3);
        }
        let mut seen: Vec<&[u32]> = (0..20).map(|j| p.exponents(j)).collect();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), 20);
        assert!(
            Polynomial::new(40)
                .prepare(&[], 10, &mut rng_from_seed(0))
                .is_err()
        );
    }

    #[test]
    fn random_fourier_features_approximate_the_rbf_kernel() {
        let mut rng = rng_from_seed(3);
        let mut phi = RandomFourier::new(20_000, 0.8);
        phi.prepare(&[], 2, &mut rng).unwrap();
        let (x, y) = ([0.3, -0.2], [0.9, 0.4]);
        let (mut a, mut b) = (vec![0.0; 20_000], vec![0.0; 20_000]);
        phi.map(&x, &mut a);
        phi.map(&y, &mut b);
        let approx: f64 = a.iter().zip(&b).map(|(u, v)| u * v).sum();
        let exact = (-0.72f64 / (2.0 * 0.64)).exp();
        // The estimate's standard deviation is below 1/sqrt(2 * 20000) = 0.005.
        assert!((approx - exact).abs() < 0.02, "{approx} vs {exact}");
    }

    #[test]
    fn rbf_centres_from_data_and_grid() {
        let inputs: Vec<f64> = (0..10).map(f64::from).collect();
        let mut phi = RbfFeatures::from_data(4, 1.0);
        phi.prepare(&inputs, 1, &mut rng_from_seed(1)).unwrap();
        assert_eq!(phi.n_features(), 5);
        let mut c = phi.centres().to_vec();
        c.sort_by(f64::total_cmp);
        c.dedup();
        assert_eq!(c.len(), 4);
        assert!(
            RbfFeatures::from_data(11, 1.0)
                .prepare(&inputs, 1, &mut rng_from_seed(1))
                .is_err()
        );
        let mut g = RbfFeatures::grid(-1.0, 1.0, 3, 0.5);
        g.prepare(&inputs, 1, &mut rng_from_seed(1)).unwrap();
        let mut out = [0.0; 4];
        g.map(&[1.0], &mut out);
        assert_eq!(out[0], 1.0);
        assert!((out[3] - 1.0).abs() < 1e-15 && (out[1] - (-8.0f64).exp()).abs() < 1e-15);
        assert!(g.prepare(&inputs, 2, &mut rng_from_seed(1)).is_err());
    }
}
