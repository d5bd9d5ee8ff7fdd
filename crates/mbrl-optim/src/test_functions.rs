//! Standard test functions of global optimisation, in any dimension.
//!
//! Each is an [`Objective`] with an exact [`Gradient`], so that gradient methods,
//! population methods and annealing can be benchmarked on the same problems. Each also
//! states its global minimiser and the usual search box ([`TestFunction`]).
//!
//! | function | `f(x)` | minimum | usual box |
//! | --- | --- | --- | --- |
//! | [`Sphere`] | `sum_i x_i^2` | `f(0) = 0` | `[-5.12, 5.12]^n` |
//! | [`Rosenbrock`] | `sum_{i<n-1} 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2` | `f(1, ..., 1) = 0` | `[-5, 10]^n` |
//! | [`Rastrigin`] | `10 n + sum_i (x_i^2 - 10 cos(2 pi x_i))` | `f(0) = 0` | `[-5.12, 5.12]^n` |
//! | [`Ackley`] | `-20 exp(-0.2 sqrt(mean_i x_i^2)) - exp(mean_i cos(2 pi x_i)) + 20 + e` | `f(0) = 0` | `[-32.768, 32.768]^n` |
//!
//! Sphere is convex and separable (a sanity check); Rosenbrock's minimum lies at the end
//! of a long curved valley that punishes methods which cannot learn correlations;
//! Rastrigin and Ackley are highly multimodal, with about `10^n` local minima in the box
//! for Rastrigin. Definitions as in Surjanovic & Bingham, *Virtual Library of Simulation
//! Experiments: Test Functions and Datasets* (Simon Fraser University), and Hansen et
//! al., *COCO: real-parameter black-box optimization benchmarking* (2009).
//!
//! ```
//! use mbrl_optim::test_functions::{Ackley, Rastrigin, Rosenbrock, TestFunction};
//! use mbrl_core::optim::{Gradient, Objective};
//!
//! let r = Rosenbrock::new(2).unwrap();
//! assert!((r.cost(&[-1.2, 1.0]) - 24.2).abs() < 1e-12);
//! let mut g = [0.0; 2];
//! r.gradient(&r.minimizer(), &mut g);
//! assert_eq!(g, [0.0, 0.0]);
//! assert!((Rastrigin::new(2).unwrap().cost(&[0.5, 0.5]) - 40.5).abs() < 1e-12);
//! assert!((Ackley::new(2).unwrap().cost(&[1.0, 1.0]) - 3.6253849384).abs() < 1e-10);
//! ```

use std::f64::consts::{E, PI};

use mbrl_core::Result;
use mbrl_core::error::check_at_least;
use mbrl_core::optim::{Gradient, Objective};

/// What a test function knows about itself besides its value and gradient.
pub trait TestFunction: Gradient {
    /// A short name (`"sphere"`, `"rosenbrock"`, ...).
    fn name(&self) -> &'static str;
    /// The global minimiser.
    fn minimizer(&self) -> Vec<f64>;
    /// The global minimum (0 for all four functions here).
    fn minimum(&self) -> f64 {
        0.0
    }
    /// The usual search box, `[lower, upper]` in every coordinate.
    fn domain(&self) -> (f64, f64);
}

macro_rules! constructor {
    ($ty:ident, $min:expr) => {
        impl $ty {
            #[doc = concat!("The ", stringify!($ty), " function on `R^dim`.")]
            ///
            /// # Errors
            #[doc = concat!("`dim` below ", stringify!($min), ".")]
            pub fn new(dim: usize) -> Result<Self> {
                check_at_least("dim", dim, $min)?;
                Ok($ty { dim })
            }
        }
    };
}

/// `f(x) = sum_i x_i^2`, minimum `f(0) = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sphere {
    dim: usize,
}
constructor!(Sphere, 1);

impl Objective for Sphere {
    fn dim(&self) -> usize {
        self.dim
    }
    #[inline]
    fn cost(&self, x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }
}

impl Gradient for Sphere {
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        for (g, v) in grad.iter_mut().zip(x) {
            *g = 2.0 * v;
        }
        self.cost(x)
    }
}

impl TestFunction for Sphere {
    fn name(&self) -> &'static str {
        "sphere"
    }
    fn minimizer(&self) -> Vec<f64> {
        vec![0.0; self.dim]
    }
    fn domain(&self) -> (f64, f64) {
        (-5.12, 5.12)
    }
}

/// `f(x) = sum_{i<n-1} 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2`, minimum `f(1, ..., 1) = 0`
/// (Rosenbrock 1960, in the chained form of most benchmark suites).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rosenbrock {
    dim: usize,
}
constructor!(Rosenbrock, 2);

impl Objective for Rosenbrock {
    fn dim(&self) -> usize {
        self.dim
    }
    #[inline]
    fn cost(&self, x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| {
                let a = w[1] - w[0] * w[0];
                let b = 1.0 - w[0];
                100.0 * a * a + b * b
            })
            .sum()
    }
}

impl Gradient for Rosenbrock {
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        grad.iter_mut().for_each(|g| *g = 0.0);
        let mut f = 0.0;
        for i in 0..x.len().saturating_sub(1) {
            let a = x[i + 1] - x[i] * x[i];
            let b = 1.0 - x[i];
            f += 100.0 * a * a + b * b;
            grad[i] += -400.0 * a * x[i] - 2.0 * b;
            grad[i + 1] += 200.0 * a;
        }
        f
    }
}

impl TestFunction for Rosenbrock {
    fn name(&self) -> &'static str {
        "rosenbrock"
    }
    fn minimizer(&self) -> Vec<f64> {
        vec![1.0; self.dim]
    }
    fn domain(&self) -> (f64, f64) {
        (-5.0, 10.0)
    }
}

/// `f(x) = 10 n + sum_i (x_i^2 - 10 cos(2 pi x_i))`, minimum `f(0) = 0` (Rastrigin 1974).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rastrigin {
    dim: usize,
}
constructor!(Rastrigin, 1);

impl Objective for Rastrigin {
    fn dim(&self) -> usize {
        self.dim
    }
    #[inline]
    fn cost(&self, x: &[f64]) -> f64 {
        10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (2.0 * PI * v).cos())
                .sum::<f64>()
    }
}

impl Gradient for Rastrigin {
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        for (g, v) in grad.iter_mut().zip(x) {
            *g = 2.0 * v + 20.0 * PI * (2.0 * PI * v).sin();
        }
        self.cost(x)
    }
}

impl TestFunction for Rastrigin {
    fn name(&self) -> &'static str {
        "rastrigin"
    }
    fn minimizer(&self) -> Vec<f64> {
        vec![0.0; self.dim]
    }
    fn domain(&self) -> (f64, f64) {
        (-5.12, 5.12)
    }
}

/// `f(x) = -20 exp(-0.2 sqrt(mean_i x_i^2)) - exp(mean_i cos(2 pi x_i)) + 20 + e`,
/// minimum `f(0) = 0` (Ackley 1987).
///
/// The gradient is undefined at the origin (the square root's kink); it is reported as 0
/// there, the minimiser's subgradient.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ackley {
    dim: usize,
}
constructor!(Ackley, 1);

const ACKLEY_A: f64 = 20.0;
const ACKLEY_B: f64 = 0.2;

impl Ackley {
    /// `(r, m)`: `r = sqrt(mean x_i^2)`, `m = mean cos(2 pi x_i)`.
    #[inline]
    fn parts(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let (mut sq, mut cs) = (0.0, 0.0);
        for v in x {
            sq += v * v;
            cs += (2.0 * PI * v).cos();
        }
        ((sq / n).sqrt(), cs / n)
    }
}

impl Objective for Ackley {
    fn dim(&self) -> usize {
        self.dim
    }
    #[inline]
    fn cost(&self, x: &[f64]) -> f64 {
        let (r, m) = Ackley::parts(x);
        -ACKLEY_A * (-ACKLEY_B * r).exp() - m.exp() + ACKLEY_A + E
    }
}

impl Gradient for Ackley {
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        let n = x.len() as f64;
        let (r, m) = Ackley::parts(x);
        let e1 = (-ACKLEY_B * r).exp();
        let e2 = m.exp();
        // d/dx_i [-a exp(-b r)] = a b exp(-b r) x_i / (n r);
        // d/dx_i [-exp(m)] = exp(m) 2 pi sin(2 pi x_i) / n.
        let k1 = if r > 0.0 {
            ACKLEY_A * ACKLEY_B * e1 / (n * r)
        } else {
            0.0
        };
        for (g, v) in grad.iter_mut().zip(x) {
            *g = k1 * v + e2 * 2.0 * PI * (2.0 * PI * v).sin() / n;
        }
        -ACKLEY_A * e1 - e2 + ACKLEY_A + E
    }
}

impl TestFunction for Ackley {
    fn name(&self) -> &'static str {
        "ackley"
    }
    fn minimizer(&self) -> Vec<f64> {
        vec![0.0; self.dim]
    }
    fn domain(&self) -> (f64, f64) {
        (-32.768, 32.768)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use mbrl_core::seed::rng_from_seed;
    use rand::RngExt;

    #[test]
    fn spot_values() {
        let ack = Ackley::new(2).unwrap();
        // 20 (1 - exp(-0.2)) = 3.62538493844...
        assert_abs_diff_eq!(ack.cost(&[1.0, 1.0]), 3.6253849384, epsilon = 1e-10);
        assert_abs_diff_eq!(
            ack.cost(&[1.0, 1.0]),
            20.0 * (1.0 - (-0.2f64).exp()),
            epsilon = 1e-12
        );
        assert_abs_diff_eq!(ack.cost(&[0.0, 0.0]), 0.0, epsilon = 1e-12);
        let ras = Rastrigin::new(2).unwrap();
        assert_abs_diff_eq!(ras.cost(&[1.0, 1.0]), 2.0, epsilon = 1e-12);
        assert_abs_diff_eq!(ras.cost(&[0.5, 0.5]), 40.5, epsilon = 1e-12);
        assert_abs_diff_eq!(ras.cost(&[0.0, 0.0]), 0.0, epsilon = 1e-12);
        let ros = Rosenbrock::new(2).unwrap();
        assert_abs_diff_eq!(ros.cost(&[-1.2, 1.0]), 24.2, epsilon = 1e-12);
        for n in [2, 3, 10, 30] {
            let ros = Rosenbrock::new(n).unwrap();
            assert_eq!(ros.cost(&vec![1.0; n]), 0.0);
        }
        let sph = Sphere::new(3).unwrap();
        assert_eq!(sph.cost(&[1.0, -2.0, 3.0]), 14.0);
    }

    fn check_gradient<F: TestFunction>(f: &F, seed: u64) {
        let mut rng = rng_from_seed(seed);
        let (lo, hi) = f.domain();
        let d = f.dim();
        let mut g = vec![0.0; d];
        let h = 1e-6;
        for _ in 0..20 {
            let x: Vec<f64> = (0..d).map(|_| rng.random_range(lo..hi) * 0.2).collect();
            let value = f.gradient(&x, &mut g);
            assert_eq!(value, f.cost(&x), "{}: gradient returns f(x)", f.name());
            for i in 0..d {
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[i] += h;
                xm[i] -= h;
                let fd = (f.cost(&xp) - f.cost(&xm)) / (2.0 * h);
                let scale = 1.0 + fd.abs();
                assert!(
                    (g[i] - fd).abs() < 1e-5 * scale,
                    "{} at {x:?}, coordinate {i}: gradient {} vs central difference {fd}",
                    f.name(),
                    g[i]
                );
            }
        }
    }

    #[test]
    fn gradients_match_central_differences() {
        for d in [1, 2, 5] {
            check_gradient(&Sphere::new(d).unwrap(), 1);
            check_gradient(&Rastrigin::new(d).unwrap(), 2);
            check_gradient(&Ackley::new(d).unwrap(), 3);
        }
        for d in [2, 3, 6] {
            check_gradient(&Rosenbrock::new(d).unwrap(), 4);
        }
    }

    #[test]
    fn gradients_vanish_at_the_minimisers() {
        let mut g = vec![1.0; 4];
        Sphere::new(4).unwrap().gradient(&[0.0; 4], &mut g);
        assert_eq!(g, vec![0.0; 4]);
        Rosenbrock::new(4).unwrap().gradient(&[1.0; 4], &mut g);
        assert_eq!(g, vec![0.0; 4]);
        Rastrigin::new(4).unwrap().gradient(&[0.0; 4], &mut g);
        assert_eq!(g, vec![0.0; 4]);
        Ackley::new(4).unwrap().gradient(&[0.0; 4], &mut g);
        assert_eq!(g, vec![0.0; 4]);
    }

    #[test]
    fn a_dimension_too_small_is_an_error() {
        let e = Sphere::new(0).unwrap_err();
        assert!(e.to_string().contains("`dim` = 0"), "{e}");
        let e = Rosenbrock::new(1).unwrap_err();
        assert!(e.to_string().contains("`dim` = 1"), "{e}");
        assert!(Rastrigin::new(0).is_err());
        assert!(Ackley::new(0).is_err());
    }
}
