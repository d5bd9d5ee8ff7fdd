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
