//! The log marginal likelihood of a GP, its gradient, and hyperparameter fitting.
//!
//! For targets `y` (`n x m`, one column per output, all sharing the kernel) and
//! `K = K_theta(X, X) + s^2 I` (Rasmussen & Williams eq. 5.8, summed over the columns):
//!
//! ```text
//!   log p(Y | X, theta) = sum_c [ -1/2 y_c' K^-1 y_c ] - m sum_i log L_ii - n m / 2 log 2 pi
//! ```
//!
//! and its gradient (R&W eq. 5.9) with `A = K^-1 Y` (the `alpha` of Algorithm 2.1):
//!
//! ```text
//!   d log p / d theta_j = 1/2 tr( (A A' - m K^-1) dK/dtheta_j )
//! ```
//!
//! `W = A A' - m K^-1` is formed once per evaluation (`K^-1 = L^-T L^-1`: a triangular
//! inverse and a triangular product, `2 n^3 / 3` flops beside the `n^3 / 3` of the
//! Cholesky), and the traces are one pass over the lower triangle of the pairs,
//! `sum_{i >= j} w_ij dk(x_i, x_j)/dtheta`, without forming any `dK/dtheta_j`.

use std::cell::RefCell;

use mbrl_core::control::Bounds;
use mbrl_core::lbfgs::{LbfgsConfig, LbfgsStatus, lbfgs};
use mbrl_core::optim::{Gradient, Objective};
use mbrl_core::{Error, Result};
use rand::{Rng, RngExt};

use super::kernel::Kernel;
use crate::linalg::{self, Scratch};

const LN_2PI: f64 = 1.837_877_066_409_345_3;

/// Columns handled per parallel task (a fixed split: the same result with any number of
/// threads).
#[cfg(feature = "parallel")]
const TASK_COLUMNS: usize = 16;

/// Writes the lower triangle of `K(X, X) + diag_add I` into `out` (`n x n`,
/// column-major); `x` is `n x d` row-major. `scratch` is grown as the kernel needs.
pub(crate) fn gram_lower<K: Kernel>(
    kernel: &K,
    x: &[f64],
    n: usize,
    d: usize,
    diag_add: f64,
    out: &mut [f64],
    scratch: &mut Vec<f64>,
) {
    let cols = kernel.scratch_columns();
    let fill = |j: usize, col: &mut [f64], scratch: &mut [f64]| {
        let xj = &x[j * d..(j + 1) * d];
        kernel.eval_rows(&x[j * d..n * d], xj, Some(0), &mut col[j..], scratch);
        col[j] += diag_add;
    };
    if n == 0 {
        return;
    }
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        let _ = &scratch;
        out[..n * n]
            .par_chunks_mut(n * TASK_COLUMNS)
            .enumerate()
            .for_each(|(b, block)| {
                let mut scratch = vec![0.0; cols * n];
                for (k, col) in block.chunks_mut(n).enumerate() {
                    fill(b * TASK_COLUMNS + k, col, &mut scratch);
                }
            });
    }
    #[cfg(not(feature = "parallel"))]
    {
        scratch.resize(cols * n, 0.0);
        for (j, col) in out[..n * n].chunks_mut(n).enumerate() {
            fill(j, col, scratch);
        }
    }
}

/// `1/2 tr(W dK/dlog theta)` for a symmetric `W` given by its lower triangle (which is
/// overwritten: its diagonal is halved): `sum_{i >= j} w_ij dk(x_i, x_j)/dlog theta`
/// with the diagonal weighted by 1/2, one column at a time.
fn contract_gradient<K: Kernel>(
    kernel: &K,
    x: &[f64],
    n: usize,
    d: usize,
    w: &mut [f64],
    grad: &mut [f64],
    scratch: &mut Vec<f64>,
) {
    let p = kernel.n_params();
    let cols = kernel.scratch_columns();
    let column = |j: usize, col: &mut [f64], acc: &mut [f64], scratch: &mut [f64]| {
        let xj = &x[j * d..(j + 1) * d];
        col[j] *= 0.5;
        kernel.grad_rows(&x[j * d..n * d], xj, Some(0), &col[j..], acc, scratch);
    };
    grad[..p].fill(0.0);
    if n == 0 {
        return;
    }
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        let _ = &scratch;
        let parts: Vec<Vec<f64>> = w[..n * n]
            .par_chunks_mut(n * TASK_COLUMNS)
            .enumerate()
            .map(|(b, block)| {
                let mut acc = vec![0.0; p];
                let mut scratch = vec![0.0; cols * n];
                for (k, col) in block.chunks_mut(n).enumerate() {
                    column(b * TASK_COLUMNS + k, col, &mut acc, &mut scratch);
                }
                acc
            })
            .collect();
        for part in parts {
            for (a, v) in grad.iter_mut().zip(part) {
                *a += v;
            }
        }
    }
    #[cfg(not(feature = "parallel"))]
    {
        scratch.resize(cols * n, 0.0);
        for (j, col) in w[..n * n].chunks_mut(n).enumerate() {
            column(j, col, grad, scratch);
        }
    }
}

/// Buffers of one log-marginal-likelihood evaluation, reused across evaluations: two
/// `n x n` matrices (the factor, then `W`; the triangular inverse) and `n x m` targets.
#[derive(Debug, Default, Clone)]
pub(crate) struct LmlWorkspace {
    k: Vec<f64>,
    tmp: Vec<f64>,
    alpha: Vec<f64>,
    scratch: Scratch,
    columns: Vec<f64>,
}

impl LmlWorkspace {
    fn ensure(&mut self, n: usize, m: usize, with_grad: bool) {
        self.k.resize(n * n, 0.0);
        self.alpha.resize(n * m, 0.0);
        if with_grad {
            self.tmp.resize(n * n, 0.0);
        }
    }
}

/// The problem of one GP fit: training inputs and the target columns it models.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Problem<'a> {
    /// `n x d` row-major inputs.
    pub x: &'a [f64],
    pub n: usize,
    pub d: usize,
    /// `n x m` column-major targets.
    pub y: &'a [f64],
    pub m: usize,
    /// Variance added to the diagonal.
    pub diag_add: f64,
}

/// The log marginal likelihood at `kernel`'s hyperparameters, and its gradient with
/// respect to the log hyperparameters if `grad` is given. `None` if `K` is not
/// numerically positive definite.
pub(crate) fn evaluate<K: Kernel>(
    kernel: &K,
    pb: &Problem<'_>,
    ws: &mut LmlWorkspace,
    grad: Option<&mut [f64]>,
) -> Option<f64> {
    let Problem {
        x,
        n,
        d,
        y,
        m,
        diag_add,
    } = *pb;
    ws.ensure(n, m, grad.is_some());
    gram_lower(kernel, x, n, d, diag_add, &mut ws.k, &mut ws.columns);
    if !linalg::cholesky_in_place(&mut ws.k, n, &mut ws.scratch) {
        return None;
    }
    ws.alpha.copy_from_slice(&y[..n * m]);
    linalg::cholesky_solve(&ws.k, n, &mut ws.alpha, m);
    let fit: f64 = y[..n * m].iter().zip(&ws.alpha).map(|(a, b)| a * b).sum();
    let lml =
        -0.5 * fit - m as f64 * linalg::half_log_det(&ws.k, n) - 0.5 * (n * m) as f64 * LN_2PI;
    if !lml.is_finite() {
        return None;
    }
    if let Some(grad) = grad {
        // K^-1 = L^-T L^-1 into ws.k (the factor is no longer needed), then
        // W = A A' - m K^-1 on the lower triangle.
        linalg::cholesky_inverse_in_place(&mut ws.k, &mut ws.tmp, n);
        let scale = -(m as f64);
        for j in 0..n {
            for v in &mut ws.k[j * n + j..(j + 1) * n] {
                *v *= scale;
            }
        }
        linalg::add_outer_lower(&mut ws.k, n, &ws.alpha, m, 1.0);
        contract_gradient(kernel, x, n, d, &mut ws.k, grad, &mut ws.columns);
        if grad.iter().any(|g| !g.is_finite()) {
            return None;
        }
    }
    Some(lml)
}

/// The log marginal likelihood of a GP with `kernel` on inputs `x` (`n x d` row-major)
/// and one target column `y` (length `n`), with `noise` added to the diagonal; with its
/// gradient with respect to the log hyperparameters written into `grad` if given
/// (R&W eqs. 5.8 and 5.9).
///
/// ```
/// use mbrl_uncertainty::gp::{Rbf, log_marginal_likelihood};
///
/// let x = [0.0, 1.0, 2.0];
/// let y = [0.0, 1.0, 0.0];
/// let mut g = [0.0];
/// let lml = log_marginal_likelihood(&Rbf::new(1.0), &x, 1, &y, 1e-2, Some(&mut g)).unwrap();
/// assert!(lml.is_finite() && g[0].is_finite());
/// ```
///
/// # Errors
/// Empty data, lengths that disagree, non-finite data, an invalid kernel or noise, or a
/// kernel matrix that is not positive definite.
pub fn log_marginal_likelihood<K: Kernel>(
    kernel: &K,
    x: &[f64],
    input_dim: usize,
    y: &[f64],
    noise: f64,
    grad: Option<&mut [f64]>,
) -> Result<f64> {
    mbrl_core::error::check_at_least("input_dim", input_dim, 1)?;
    if y.is_empty() {
        return Err(Error::Empty { name: "y" });
    }
    mbrl_core::error::check_dim("x", y.len() * input_dim, x.len())?;
    mbrl_core::error::check_all_finite("x", x)?;
    mbrl_core::error::check_all_finite("y", y)?;
    mbrl_core::error::check_non_negative("noise", noise)?;
    kernel.validate(Some(input_dim))?;
    if let Some(g) = &grad {
        mbrl_core::error::check_dim("grad", kernel.n_params(), g.len())?;
    }
    let pb = Problem {
        x,
        n: y.len(),
        d: input_dim,
        y,
        m: 1,
        diag_add: noise,
    };
    evaluate(kernel, &pb, &mut LmlWorkspace::default(), grad).ok_or_else(|| {
        Error::numerical("the kernel matrix is not positive definite (add noise or jitter)")
    })
}

/// `-log p` as a function of the free log hyperparameters: what L-BFGS minimises.
struct NegLml<'a, K> {
    kernel: RefCell<K>,
    full: RefCell<(Vec<f64>, Vec<f64>)>,
    free: Vec<usize>,
    pb: Problem<'a>,
    ws: RefCell<LmlWorkspace>,
}

impl<K: Kernel> NegLml<'_, K> {
    fn run(&self, theta: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let mut kernel = self.kernel.borrow_mut();
        let mut full = self.full.borrow_mut();
        let (params, full_grad) = &mut *full;
        for (&i, &t) in self.free.iter().zip(theta) {
            params[i] = t;
        }
        kernel.set_log_params(params);
        let mut ws = self.ws.borrow_mut();
        match grad {
            None => evaluate(&*kernel, &self.pb, &mut ws, None).map_or(f64::INFINITY, |l| -l),
            Some(g) => match evaluate(&*kernel, &self.pb, &mut ws, Some(full_grad)) {
                Some(l) => {
                    for (gi, &i) in g.iter_mut().zip(&self.free) {
                        *gi = -full_grad[i];
                    }
                    -l
                }
                None => {
                    g.fill(0.0);
                    f64::INFINITY
                }
            },
        }
    }
}

impl<K: Kernel> Objective for NegLml<'_, K> {
    fn dim(&self) -> usize {
        self.free.len()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        self.run(x, None)
    }
}

impl<K: Kernel> Gradient for NegLml<'_, K> {
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        self.run(x, Some(grad))
    }
}

/// What hyperparameter fitting did, for one group of outputs sharing a kernel.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FitReport {
    /// The log marginal likelihood at the fitted hyperparameters (of the normalised
    /// targets if targets are normalised).
    pub log_marginal_likelihood: f64,
    /// Optimiser runs made (the initial hyperparameters, then random restarts).
    pub starts: usize,
    /// Runs that could not start (the kernel matrix not positive definite there).
    pub failed_starts: usize,
    /// Log-marginal-likelihood-and-gradient evaluations over all runs.
    pub evaluations: u64,
    /// L-BFGS iterations over all runs.
    pub iterations: usize,
    /// How the best run stopped (`None` without optimisation).
    pub status: Option<LbfgsStatus>,
    /// Jitter added to the diagonal beyond the configured noise to factor `K`.
    pub jitter: f64,
}

/// Maximises the log marginal likelihood over the free hyperparameters of `kernel`,
/// from its current values and from `restarts` points drawn log-uniformly within the
/// bounds; leaves the best hyperparameters in `kernel`.
pub(crate) fn optimize<K: Kernel, R: Rng + ?Sized>(
    kernel: &mut K,
    pb: &Problem<'_>,
    restarts: usize,
    config: &LbfgsConfig,
    rng: &mut R,
) -> Result<FitReport> {
    let p = kernel.n_params();
    let mut params = vec![0.0; p];
    kernel.log_params(&mut params);
    let bounds = kernel.log_bounds();
    let free: Vec<usize> = (0..p).filter(|&i| !bounds[i].2).collect();
    let mut report = FitReport {
        log_marginal_likelihood: f64::NAN,
        starts: 0,
        failed_starts: 0,
        evaluations: 0,
        iterations: 0,
        status: None,
        jitter: 0.0,
    };
    if free.is_empty() {
        return Ok(report);
    }
    let lower: Vec<f64> = free.iter().map(|&i| bounds[i].0).collect();
    let upper: Vec<f64> = free.iter().map(|&i| bounds[i].1).collect();
    let box_ = Bounds::new(lower.clone(), upper.clone())?;
    // Every start point is drawn before the first run, so the draws do not depend on
    // how the runs go.
    let mut starts: Vec<Vec<f64>> = vec![free.iter().map(|&i| params[i]).collect()];
    for _ in 0..restarts {
        starts.push(
            lower
                .iter()
                .zip(&upper)
                .map(|(&lo, &hi)| {
                    if hi > lo {
                        rng.random_range(lo..=hi)
                    } else {
                        lo
                    }
                })
                .collect(),
        );
    }
    let objective = NegLml {
        kernel: RefCell::new(kernel.clone()),
        full: RefCell::new((params.clone(), vec![0.0; p])),
        free: free.clone(),
        pb: *pb,
        ws: RefCell::new(LmlWorkspace::default()),
    };
    let mut best: Option<(f64, Vec<f64>, LbfgsStatus)> = None;
    for x0 in &starts {
        report.starts += 1;
        match lbfgs(&objective, x0, Some(&box_), config) {
            Ok(r) => {
                report.evaluations += r.evaluations;
                report.iterations += r.iterations;
                if r.cost.is_finite() && best.as_ref().is_none_or(|(c, _, _)| r.cost < *c) {
                    best = Some((r.cost, r.x, r.status));
                }
            }
            Err(_) => {
                report.failed_starts += 1;
                report.evaluations += 1;
            }
        }
    }
    let Some((cost, x, status)) = best else {
        return Err(Error::numerical(format!(
            "hyperparameter fitting failed: the kernel matrix is not positive definite at \
             any of the {} start points",
            starts.len()
        )));
    };
    for (&i, &t) in free.iter().zip(&x) {
        params[i] = t;
    }
    kernel.set_log_params(&params);
    report.log_marginal_likelihood = -cost;
    report.status = Some(status);
    Ok(report)
}
