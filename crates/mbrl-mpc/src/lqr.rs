//! The linear-quadratic regulator: the exact answer MPC is measured against.
//!
//! For linear dynamics `x_{t+1} = A x_t + B u_t` and the cost
//! `sum_t x_t' Q x_t + u_t' R u_t` (`Q` symmetric positive semidefinite, `R` symmetric
//! positive definite) the optimal infinite-horizon policy is linear, `u = -K x`, with
//!
//! ```text
//!     P = Q + A'PA - A'PB (R + B'PB)^{-1} B'PA          (discrete algebraic Riccati equation)
//!     K = (R + B'PB)^{-1} B'PA,                          optimal cost from x_0:  x_0' P x_0.
//! ```
//!
//! [`Lqr::solve`] finds the stabilising `P` with the structure-preserving doubling
//! algorithm (Chu, Fan, Lin & Wang, *Structure-preserving algorithms for periodic
//! discrete-time algebraic Riccati equations*, Int. J. Control 2004; convergence: Lin &
//! Xu, SIAM J. Matrix Anal. Appl. 2006): with `G_0 = B R^{-1} B'`, `H_0 = Q`, `A_0 = A`
//! and `W_k = I + G_k H_k`,
//!
//! ```text
//!     A_{k+1} = A_k W_k^{-1} A_k,   G_{k+1} = G_k + A_k W_k^{-1} G_k A_k',   H_{k+1} = H_k + A_k' H_k W_k^{-1} A_k,
//! ```
//!
//! `H_k -> P` quadratically (each step doubles the horizon that `H_k` accounts for). It
//! stops when `||H_{k+1} - H_k||_F <= tolerance * ||H_{k+1}||_F` (default `1e-12`, at most
//! 100 doublings, that is a horizon of `2^100` steps). It is an error when the iteration
//! does not converge, produces non-finite values, or when the closed loop `A - BK` it
//! gives is not stable (an unstabilisable system, or `(A, Q)` not detectable). The linear
//! solves are faer's LU with partial pivoting.
//!
//! [`finite_horizon`] is the backward Riccati recursion over `H` steps with terminal
//! weight `Q_f`,
//!
//! ```text
//!     P_H = Q_f,   K_t = (R + B'P_{t+1}B)^{-1} B'P_{t+1}A,   P_t = Q + A'P_{t+1}(A - B K_t),
//! ```
//!
//! whose first gain `K_0` is the unconstrained receding-horizon controller of horizon `H`:
//! what MPC with a horizon of `H` (and the same terminal cost) computes when the bounds are
//! not active.
//!
//! ```
//! use mbrl_mpc::lqr::Lqr;
//!
//! // Double integrator, dt = 0.1, exact zero-order hold; Q = I, R = 1.
//! let a = [1.0, 0.1, 0.0, 1.0];
//! let b = [0.005, 0.1];
//! let lqr = Lqr::solve(&a, &b, &[1.0, 0.0, 0.0, 1.0], &[1.0]).unwrap();
//! assert!((lqr.p()[0] - 17.834931).abs() < 1e-6);
//! assert!((lqr.gain()[1] - 1.635596).abs() < 1e-6);
//! assert!((lqr.cost(&[1.0, 0.0]).unwrap() - 17.834931).abs() < 1e-6);
//! ```

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};
use mbrl_core::control::{Bounds, Dynamics};
use mbrl_core::error::{
    Error, Result, check_all_finite, check_at_least, check_dim, check_positive,
};
use mbrl_core::policy::Policy;
use rand::Rng;

/// The stopping rule of [`Lqr::solve_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LqrConfig {
    /// Stop when `||H_{k+1} - H_k||_F <= tolerance * ||H_{k+1}||_F`. Default: `1e-12`.
    pub tolerance: f64,
    /// The most doublings. Default: 100.
    pub max_iterations: usize,
}

impl Default for LqrConfig {
    fn default() -> Self {
        LqrConfig {
            tolerance: 1e-12,
            max_iterations: 100,
        }
    }
}

/// The solution of the discrete algebraic Riccati equation; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Lqr {
    n: usize,
    m: usize,
    p: Vec<f64>,
    k: Vec<f64>,
    iterations: usize,
    residual: f64,
}

/// `(n, m)` of a linear-quadratic problem, checked.
fn lq_dims(a: &[f64], b: &[f64], q: &[f64], r: &[f64]) -> Result<(usize, usize)> {
    let n = (a.len() as f64).sqrt().round() as usize;
    if n == 0 || n * n != a.len() {
        return Err(Error::invalid(
            "a",
            format!("a slice of length {}", a.len()),
            "must be a non-empty square matrix in row-major order",
        ));
    }
    if b.is_empty() || !b.len().is_multiple_of(n) {
        return Err(Error::invalid(
            "b",
            format!("a slice of length {}", b.len()),
            format!("must be n x m row-major with n = {n}"),
        ));
    }
    let m = b.len() / n;
    check_dim("q", n * n, q.len())?;
    check_dim("r", m * m, r.len())?;
    for (name, v) in [("a", a), ("b", b), ("q", q), ("r", r)] {
        check_all_finite(name, v)?;
    }
    for (name, mat, d) in [("q", q, n), ("r", r, m)] {
        for i in 0..d {
            for j in 0..i {
                let (x, y) = (mat[i * d + j], mat[j * d + i]);
                if (x - y).abs() > 1e-12 * (1.0 + x.abs().max(y.abs())) {
                    return Err(Error::invalid(
                        name,
                        format!("[{i}][{j}] = {x}, [{j}][{i}] = {y}"),
                        "must be symmetric",
                    ));
                }
            }
        }
    }
    Ok((n, m))
}

fn mat(v: &[f64], rows: usize, cols: usize) -> Mat<f64> {
    Mat::from_fn(rows, cols, |i, j| v[i * cols + j])
}

fn flat(m: MatRef<'_, f64>) -> Vec<f64> {
    let mut out = Vec::with_capacity(m.nrows() * m.ncols());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            out.push(m[(i, j)]);
        }
    }
    out
}

fn all_finite(m: MatRef<'_, f64>) -> bool {
    (0..m.nrows()).all(|i| (0..m.ncols()).all(|j| m[(i, j)].is_finite()))
}

fn symmetrize(m: &mut Mat<f64>) {
    let n = m.nrows();
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// `R` must be positive definite: checked by its Cholesky factorisation.
fn check_r(r: &Mat<f64>) -> Result<()> {
    r.llt(faer::Side::Lower).map(|_| ()).map_err(|_| {
        Error::invalid(
            "r",
            format!("{:?}", flat(r.as_ref())),
            "must be positive definite",
        )
    })
}

/// The gain `K = (R + B'PB)^{-1} B'PA`.
fn gain(a: &Mat<f64>, b: &Mat<f64>, r: &Mat<f64>, p: &Mat<f64>) -> Mat<f64> {
    let bt_p = b.transpose() * p;
    let s = r + &bt_p * b;
    s.partial_piv_lu().solve(&bt_p * a)
}

impl Lqr {
    /// Solves the Riccati equation for `A` (n x n), `B` (n x m), `Q` (n x n), `R`
    /// (m x m), all row-major, with the default [`LqrConfig`].
    ///
    /// # Errors
    /// See [`Lqr::solve_with`].
    pub fn solve(a: &[f64], b: &[f64], q: &[f64], r: &[f64]) -> Result<Lqr> {
        Lqr::solve_with(a, b, q, r, &LqrConfig::default())
    }

    /// Solves the Riccati equation with a given stopping rule.
    ///
    /// # Errors
    /// Matrices of inconsistent sizes or with non-finite entries, a `Q` or `R` that is
    /// not symmetric, an `R` that is not positive definite, a tolerance that is not
    /// positive, and [`Error::Numerical`] when the doubling does not converge within
    /// `max_iterations` or the closed loop is not stable.
    pub fn solve_with(
        a: &[f64],
        b: &[f64],
        q: &[f64],
        r: &[f64],
        config: &LqrConfig,
    ) -> Result<Lqr> {
        let (n, m) = lq_dims(a, b, q, r)?;
        check_positive("tolerance", config.tolerance)?;
        check_at_least("max_iterations", config.max_iterations, 1)?;
        let (am, bm, qm, rm) = (mat(a, n, n), mat(b, n, m), mat(q, n, n), mat(r, m, m));
        check_r(&rm)?;
        let eye = Mat::<f64>::identity(n, n);
        // G_0 = B R^{-1} B'.
        let r_inv_bt = rm.partial_piv_lu().solve(bm.transpose());
        let mut g = &bm * &r_inv_bt;
        symmetrize(&mut g);
        let mut h = qm.clone();
        let mut ak = am.clone();
        let mut converged = None;
        for it in 1..=config.max_iterations {
            let w = &eye + &g * &h;
            let lu = w.partial_piv_lu();
            let w_inv_a = lu.solve(&ak);
            let w_inv_g = lu.solve(&g);
            let a_next = &ak * &w_inv_a;
            let mut g_next = &g + &ak * &w_inv_g * ak.transpose();
            let mut h_next = &h + ak.transpose() * &h * &w_inv_a;
            symmetrize(&mut g_next);
            symmetrize(&mut h_next);
            if !all_finite(h_next.as_ref()) || !all_finite(a_next.as_ref()) {
                return Err(Error::numerical(format!(
                    "the Riccati iteration diverged at doubling {it} (is (A, B) stabilisable?)"
                )));
            }
            let change = (&h_next - &h).norm_l2();
            let size = h_next.norm_l2();
            h = h_next;
            g = g_next;
            ak = a_next;
            if change <= config.tolerance * size.max(f64::MIN_POSITIVE) {
                converged = Some(it);
                break;
            }
        }
        let iterations = converged.ok_or_else(|| {
            Error::numerical(format!(
                "the Riccati iteration did not converge to a relative change of {} in {} doublings",
                config.tolerance, config.max_iterations
            ))
        })?;
        let p = h;
        let k = gain(&am, &bm, &rm, &p);
        // Residual of the Riccati equation, relative to P.
        let closed = &am - &bm * &k;
        let res = &qm + am.transpose() * &p * &closed - &p;
        let residual = res.norm_l2() / p.norm_l2().max(1.0);
        // Stability of A - BK: its 2^40-th power vanishes iff its spectral radius < 1.
        let mut s = closed.clone();
        for _ in 0..40 {
            s = &s * &s;
            let norm = s.norm_l2();
            if !norm.is_finite() || norm > 1e150 {
                break;
            }
        }
        let sn = s.norm_l2();
        if !(sn.is_finite() && sn < 1e-6) {
            return Err(Error::numerical(
                "the Riccati solution does not stabilise the system (A - BK is not stable): \
                 (A, B) is not stabilisable or (A, Q) not detectable",
            ));
        }
        Ok(Lqr {
            n,
            m,
            p: flat(p.as_ref()),
            k: flat(k.as_ref()),
            iterations,
            residual,
        })
    }

    /// `P` (n x n, row-major).
    pub fn p(&self) -> &[f64] {
        &self.p
    }

    /// The gain `K` (m x n, row-major): the optimal action is `u = -K x`.
    pub fn gain(&self) -> &[f64] {
        &self.k
    }

    /// The state dimension `n`.
    pub fn state_dim(&self) -> usize {
        self.n
    }

    /// The action dimension `m`.
    pub fn action_dim(&self) -> usize {
        self.m
    }

    /// Doublings made.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// `||Q + A'P(A - BK) - P||_F / max(1, ||P||_F)`: how well `P` solves the equation.
    pub fn residual(&self) -> f64 {
        self.residual
    }

    /// The optimal infinite-horizon cost from `x0`, `x0' P x0`.
    ///
    /// # Errors
    /// An `x0` of the wrong dimension.
    pub fn cost(&self, x0: &[f64]) -> Result<f64> {
        check_dim("x0", self.n, x0.len())?;
        Ok(mbrl_core::control::quadratic_form(&self.p, x0))
    }

    /// The policy `u = -K x`.
    pub fn policy(&self) -> LinearPolicy {
        LinearPolicy {
            k: self.k.clone(),
            n: self.n,
            m: self.m,
            bounds: None,
        }
    }
}

/// The linear state feedback `u = -K x`, optionally clipped into a box (the "clipped
/// LQR" baseline of constrained problems).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearPolicy {
    k: Vec<f64>,
    n: usize,
    m: usize,
    bounds: Option<Bounds>,
}

impl LinearPolicy {
    /// `u = -K x` for a gain `K` (m x n, row-major).
    ///
    /// # Errors
    /// A gain whose length is not a multiple of `n`, or non-finite.
    pub fn new(k: Vec<f64>, n: usize) -> Result<Self> {
        check_at_least("n", n, 1)?;
        if k.is_empty() || !k.len().is_multiple_of(n) {
            return Err(Error::invalid(
                "k",
                format!("a slice of length {}", k.len()),
                format!("must be m x n row-major with n = {n}"),
            ));
        }
        check_all_finite("k", &k)?;
        let m = k.len() / n;
        Ok(LinearPolicy {
            k,
            n,
            m,
            bounds: None,
        })
    }

    /// The same policy with its actions clipped into `bounds`.
    ///
    /// # Errors
    /// Bounds of another dimension than the action.
    pub fn with_bounds(mut self, bounds: Bounds) -> Result<Self> {
        check_dim("bounds", self.m, bounds.dim())?;
        self.bounds = Some(bounds);
        Ok(self)
    }

    /// The gain `K`.
    pub fn gain(&self) -> &[f64] {
        &self.k
    }

    /// Writes `u = clip(-K x)` into `action`.
    ///
    /// # Errors
    /// A state or action of the wrong dimension.
    pub fn act_into(&self, state: &[f64], action: &mut [f64]) -> Result<()> {
        check_dim("state", self.n, state.len())?;
        check_dim("action", self.m, action.len())?;
        for (u, row) in action.iter_mut().zip(self.k.chunks_exact(self.n)) {
            *u = -row.iter().zip(state).map(|(k, x)| k * x).sum::<f64>();
        }
        if let Some(b) = &self.bounds {
            b.clip(action);
        }
        Ok(())
    }
}

impl Policy<[f64]> for LinearPolicy {
    type Action = Vec<f64>;

    fn act<R: Rng + ?Sized>(&mut self, state: &[f64], _rng: &mut R) -> Result<Vec<f64>> {
        let mut u = vec![0.0; self.m];
        self.act_into(state, &mut u)?;
        Ok(u)
    }
}

/// The finite-horizon solution: time-varying gains `K_0..K_{H-1}` and cost-to-go
/// matrices `P_0..P_H`; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FiniteHorizonLqr {
    n: usize,
    m: usize,
    horizon: usize,
    gains: Vec<f64>,
    values: Vec<f64>,
}

/// The finite-horizon LQR over `horizon` steps with terminal weight `qf` (`None`: 0);
/// matrices as in [`Lqr::solve`].
///
/// ```
/// use mbrl_mpc::lqr::finite_horizon;
/// // One step of x' = x + u with cost x^2 + u^2 and terminal x^2: u = -x/2.
/// let f = finite_horizon(&[1.0], &[1.0], &[1.0], &[1.0], Some(&[1.0]), 1).unwrap();
/// assert_eq!(f.gain(0), &[0.5]);
/// assert_eq!(f.value(0), &[1.5]);
/// ```
///
/// # Errors
/// As [`Lqr::solve`] for the matrices, a `qf` of the wrong size or not symmetric, a
/// horizon of 0.
pub fn finite_horizon(
    a: &[f64],
    b: &[f64],
    q: &[f64],
    r: &[f64],
    qf: Option<&[f64]>,
    horizon: usize,
) -> Result<FiniteHorizonLqr> {
    let (n, m) = lq_dims(a, b, q, r)?;
    check_at_least("horizon", horizon, 1)?;
    let (am, bm, qm, rm) = (mat(a, n, n), mat(b, n, m), mat(q, n, n), mat(r, m, m));
    check_r(&rm)?;
    let mut p = match qf {
        Some(qf) => {
            check_dim("qf", n * n, qf.len())?;
            check_all_finite("qf", qf)?;
            let mut p = mat(qf, n, n);
            symmetrize(&mut p);
            p
        }
        None => Mat::zeros(n, n),
    };
    let mut gains = vec![0.0; horizon * m * n];
    let mut values = vec![0.0; (horizon + 1) * n * n];
    values[horizon * n * n..].copy_from_slice(&flat(p.as_ref()));
    for t in (0..horizon).rev() {
        let k = gain(&am, &bm, &rm, &p);
        let mut next = &qm + am.transpose() * &p * (&am - &bm * &k);
        symmetrize(&mut next);
        p = next;
        gains[t * m * n..(t + 1) * m * n].copy_from_slice(&flat(k.as_ref()));
        values[t * n * n..(t + 1) * n * n].copy_from_slice(&flat(p.as_ref()));
    }
    if !gains.iter().chain(&values).all(|v| v.is_finite()) {
        return Err(Error::numerical(
            "the backward Riccati recursion overflowed",
        ));
    }
    Ok(FiniteHorizonLqr {
        n,
        m,
        horizon,
        gains,
        values,
    })
}

impl FiniteHorizonLqr {
    /// The horizon `H`.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// The gain `K_t` (m x n, row-major) for `t < H`.
    ///
    /// # Panics
    /// If `t >= H`.
    pub fn gain(&self, t: usize) -> &[f64] {
        let s = self.m * self.n;
        &self.gains[t * s..(t + 1) * s]
    }

    /// The cost-to-go matrix `P_t` (n x n, row-major) for `t <= H`.
    ///
    /// # Panics
    /// If `t > H`.
    pub fn value(&self, t: usize) -> &[f64] {
        let s = self.n * self.n;
        &self.values[t * s..(t + 1) * s]
    }

    /// The optimal cost of the `H`-step problem from `x0`, `x0' P_0 x0`.
    ///
    /// # Errors
    /// An `x0` of the wrong dimension.
    pub fn cost(&self, x0: &[f64]) -> Result<f64> {
        check_dim("x0", self.n, x0.len())?;
        Ok(mbrl_core::control::quadratic_form(self.value(0), x0))
    }

    /// The receding-horizon policy `u = -K_0 x`.
    pub fn receding_policy(&self) -> LinearPolicy {
        LinearPolicy {
            k: self.gain(0).to_vec(),
            n: self.n,
            m: self.m,
            bounds: None,
        }
    }
}

/// Linear dynamics `x' = A x + B u` (row-major `A`: n x n, `B`: n x m), with optional
/// action bounds: the model of [`Lqr`] as a [`Dynamics`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearDynamics {
    a: Vec<f64>,
    b: Vec<f64>,
    n: usize,
    m: usize,
    bounds: Option<Bounds>,
}

impl LinearDynamics {
    /// `x' = A x + B u`.
    ///
    /// # Errors
    /// A non-square `A`, a `B` whose length is not a multiple of `n`, non-finite entries.
    pub fn new(a: Vec<f64>, b: Vec<f64>) -> Result<Self> {
        let n = (a.len() as f64).sqrt().round() as usize;
        if n == 0 || n * n != a.len() {
            return Err(Error::invalid(
                "a",
                format!("a slice of length {}", a.len()),
                "must be a non-empty square matrix in row-major order",
            ));
        }
        if b.is_empty() || !b.len().is_multiple_of(n) {
            return Err(Error::invalid(
                "b",
                format!("a slice of length {}", b.len()),
                format!("must be n x m row-major with n = {n}"),
            ));
        }
        check_all_finite("a", &a)?;
        check_all_finite("b", &b)?;
        let m = b.len() / n;
        Ok(LinearDynamics {
            a,
            b,
            n,
            m,
            bounds: None,
        })
    }

    /// The same dynamics with an action box.
    ///
    /// # Errors
    /// Bounds of another dimension than the action.
    pub fn with_bounds(mut self, bounds: Bounds) -> Result<Self> {
        check_dim("bounds", self.m, bounds.dim())?;
        self.bounds = Some(bounds);
        Ok(self)
    }

    /// `A`, row-major.
    pub fn a(&self) -> &[f64] {
        &self.a
    }

    /// `B`, row-major.
    pub fn b(&self) -> &[f64] {
        &self.b
    }
}

impl Dynamics for LinearDynamics {
    fn state_dim(&self) -> usize {
        self.n
    }

    fn action_dim(&self) -> usize {
        self.m
    }

    #[inline]
    fn step(&self, state: &[f64], action: &[f64], next: &mut [f64]) {
        let (n, m) = (self.n, self.m);
        for (i, x) in next.iter_mut().enumerate().take(n) {
            let ar = &self.a[i * n..(i + 1) * n];
            let br = &self.b[i * m..(i + 1) * m];
            *x = ar.iter().zip(state).map(|(a, s)| a * s).sum::<f64>()
                + br.iter().zip(action).map(|(b, u)| b * u).sum::<f64>();
        }
    }

    fn action_bounds(&self) -> Option<&Bounds> {
        self.bounds.as_ref()
    }
}
