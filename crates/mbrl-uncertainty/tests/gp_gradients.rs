//! The analytic gradient of the log marginal likelihood (R&W eq. 5.9) against central
//! finite differences, for every kernel and for sums and products of them.

use mbrl_core::seed::rng_from_seed;
use mbrl_uncertainty::gp::{
    Constant, DotProduct, Kernel, Matern32, Matern52, Rbf, White, log_marginal_likelihood,
};
use rand::RngExt;

/// 25 points in 2-D and noisy targets of a smooth function.
fn problem() -> (Vec<f64>, Vec<f64>) {
    let mut rng = rng_from_seed(11);
    let n = 25;
    let x: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-2.0..2.0)).collect();
    let y = (0..n)
        .map(|i| (1.5 * x[2 * i]).sin() + 0.3 * x[2 * i + 1] + 0.1 * rng.random_range(-1.0..1.0))
        .collect();
    (x, y)
}

fn check<K: Kernel>(name: &str, kernel: K) {
    let (x, y) = problem();
    let noise = 1e-2;
    let p = kernel.n_params();
    let mut g = vec![0.0; p];
    let f0 = log_marginal_likelihood(&kernel, &x, 2, &y, noise, Some(&mut g)).unwrap();
    assert!(f0.is_finite());
    let mut theta = vec![0.0; p];
    kernel.log_params(&mut theta);
    let h = 1e-5;
    for j in 0..p {
        let at = |delta: f64| {
            let mut k = kernel.clone();
            let mut t = theta.clone();
            t[j] += delta;
            k.set_log_params(&t);
            log_marginal_likelihood(&k, &x, 2, &y, noise, None).unwrap()
        };
        let fd = (at(h) - at(-h)) / (2.0 * h);
        let rel = (g[j] - fd).abs() / fd.abs().max(1.0);
        assert!(
            rel < 1e-5,
            "{name}: parameter {j}: analytic {} vs finite difference {fd} (rel {rel:e})",
            g[j]
        );
    }
}

#[test]
fn stationary_kernels_isotropic_and_ard() {
    check("rbf", Constant::new(1.3) * Rbf::new(0.7));
    check("rbf ard", Constant::new(0.8) * Rbf::ard(vec![0.6, 1.9]));
    check("matern32", Constant::new(1.1) * Matern32::new(0.9));
    check("matern32 ard", Matern32::ard(vec![0.5, 2.5]));
    check("matern52", Constant::new(2.0) * Matern52::new(1.2));
    check("matern52 ard", Matern52::ard(vec![0.8, 1.4]));
}

#[test]
fn constant_white_dot_product_and_compositions() {
    check("white", Rbf::new(1.0) + White::new(0.05));
    check("dot product", Constant::new(0.5) * DotProduct::new(0.7));
    check(
        "sum of products",
        Constant::new(1.2) * Rbf::new(0.8)
            + Constant::new(0.3) * Matern32::new(2.0)
            + White::new(0.02),
    );
    check(
        "product of stationary kernels",
        Rbf::ard(vec![1.0, 3.0]) * Matern52::new(1.5) * Constant::new(0.9),
    );
    check(
        "noise times constant",
        Rbf::new(0.9) + Constant::new(2.0) * White::new(0.01),
    );
}

#[test]
fn kernel_gradients_match_finite_differences_pointwise() {
    let x = [0.3, -0.4];
    let y = [-0.2, 0.9];
    let kernel = Constant::new(1.7) * Matern52::ard(vec![0.4, 1.1])
        + DotProduct::new(0.6) * Matern32::new(0.8);
    let p = kernel.n_params();
    let mut g = vec![0.0; p];
    let k0 = kernel.eval_grad(&x, &y, false, &mut g);
    assert!((k0 - kernel.eval(&x, &y, false)).abs() < 1e-15);
    let mut theta = vec![0.0; p];
    kernel.log_params(&mut theta);
    for j in 0..p {
        let at = |delta: f64| {
            let mut k = kernel.clone();
            let mut t = theta.clone();
            t[j] += delta;
            k.set_log_params(&t);
            k.eval(&x, &y, false)
        };
        let fd = (at(1e-6) - at(-1e-6)) / 2e-6;
        assert!(
            (g[j] - fd).abs() < 1e-7 * fd.abs().max(1.0),
            "{j}: {} vs {fd}",
            g[j]
        );
    }
}

/// A user kernel that implements only the required methods: the batch methods fall back
/// to the scalar ones.
#[derive(Debug, Clone)]
struct Plain<K>(K);

impl<K: Kernel> Kernel for Plain<K> {
    fn n_params(&self) -> usize {
        self.0.n_params()
    }
    fn log_params(&self, out: &mut [f64]) {
        self.0.log_params(out)
    }
    fn set_log_params(&mut self, p: &[f64]) {
        self.0.set_log_params(p)
    }
    fn describe(&self, out: &mut Vec<mbrl_uncertainty::gp::Hyperparameter>) {
        self.0.describe(out)
    }
    fn validate(&self, input_dim: Option<usize>) -> mbrl_core::Result<()> {
        self.0.validate(input_dim)
    }
    fn eval(&self, x: &[f64], y: &[f64], same: bool) -> f64 {
        self.0.eval(x, y, same)
    }
    fn eval_grad(&self, x: &[f64], y: &[f64], same: bool, g: &mut [f64]) -> f64 {
        self.0.eval_grad(x, y, same, g)
    }
}

#[test]
fn batch_kernels_agree_with_the_scalar_definitions() {
    let mut rng = rng_from_seed(4);
    let (n, d) = (37, 3);
    let xs: Vec<f64> = (0..n * d).map(|_| rng.random_range(-2.0..2.0)).collect();
    let y = xs[5 * d..6 * d].to_vec();
    let w: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    fn compare<K: Kernel>(k: K, xs: &[f64], y: &[f64], w: &[f64]) {
        let n = w.len();
        let d = y.len();
        let mut scratch = vec![0.0; k.scratch_columns() * n];
        let mut out = vec![0.0; n];
        k.eval_rows(xs, y, Some(5), &mut out, &mut scratch);
        let p = k.n_params();
        let mut acc = vec![0.0; p];
        k.grad_rows(xs, y, Some(5), w, &mut acc, &mut scratch);
        let mut want = vec![0.0; p];
        let mut g = vec![0.0; p];
        for i in 0..n {
            let x = &xs[i * d..(i + 1) * d];
            let v = k.eval(x, y, i == 5);
            assert!(
                (out[i] - v).abs() <= 1e-14 * v.abs().max(1.0),
                "{k:?} row {i}"
            );
            k.eval_grad(x, y, i == 5, &mut g);
            for j in 0..p {
                want[j] += w[i] * g[j];
            }
        }
        for j in 0..p {
            assert!(
                (acc[j] - want[j]).abs() <= 1e-12 * want[j].abs().max(1.0),
                "{k:?} param {j}"
            );
        }
    }
    compare(Rbf::ard(vec![0.5, 1.0, 2.0]), &xs, &y, &w);
    compare(
        Constant::new(2.0) * Rbf::new(0.8) + White::new(0.1),
        &xs,
        &y,
        &w,
    );
    compare(
        Matern32::ard(vec![0.7, 1.3, 0.9]) * Matern52::new(1.1),
        &xs,
        &y,
        &w,
    );
    compare(
        DotProduct::new(0.4) + Constant::new(0.5) * Matern52::ard(vec![1.0, 2.0, 3.0]),
        &xs,
        &y,
        &w,
    );
    let d1: Vec<f64> = xs[..n].to_vec();
    compare(
        Constant::new(1.5) * Matern32::new(0.6) + White::new(0.2),
        &d1,
        &d1[3..4],
        &w,
    );

    // And a kernel without batch methods gives the same likelihood and gradient.
    let (x, yv) = problem();
    let k = Constant::new(1.3) * Matern52::ard(vec![0.6, 1.9]) + White::new(0.03);
    let (mut g1, mut g2) = (vec![0.0; 4], vec![0.0; 4]);
    let a = log_marginal_likelihood(&k, &x, 2, &yv, 1e-6, Some(&mut g1)).unwrap();
    let b = log_marginal_likelihood(&Plain(k), &x, 2, &yv, 1e-6, Some(&mut g2)).unwrap();
    assert!((a - b).abs() < 1e-10 * a.abs());
    for j in 0..4 {
        assert!((g1[j] - g2[j]).abs() < 1e-9 * g1[j].abs().max(1.0));
    }
}
