//! Covariance functions (kernels) of Gaussian processes, and their hyperparameters.
//!
//! A kernel `k(x, x')` is the prior covariance of the latent function at two inputs.
//! With `r^2 = sum_d (x_d - x'_d)^2 / l_d^2` (one length scale `l`, or one per input
//! dimension: *automatic relevance determination*, ARD):
//!
//! ```text
//!   Rbf          k = exp(-r^2 / 2)
//!   Matern32     k = (1 + sqrt(3) r) exp(-sqrt(3) r)
//!   Matern52     k = (1 + sqrt(5) r + 5 r^2 / 3) exp(-sqrt(5) r)
//!   Constant     k = c                      (a signal variance, as a factor)
//!   White        k = s  if x and x' are the same training sample, else 0   (noise)
//!   DotProduct   k = sigma_0^2 + x . x'     (Bayesian linear regression)
//!   Sum          k = k_a + k_b
//!   Product      k = k_a k_b
//! ```
//!
//! (Rasmussen & Williams, *Gaussian Processes for Machine Learning*, 2006, ch. 4.)
//! Kernels compose with `+` and `*`, and a number times a kernel is a [`Constant`] times
//! it, as in scikit-learn: `1.0 * Rbf::new(1.0) + White::new(0.01)`.
//!
//! Every hyperparameter `theta` is positive and lives on a log scale: the optimiser moves
//! `log theta` within `[log lower, log upper]` (default bounds `[1e-5, 1e5]`, scikit-learn's
//! default), and [`Kernel::eval_grad`] gives `dk / d log theta`. For the stationary
//! kernels, `dk / d log l_d = -r dk/dr * (x_d - x'_d)^2 / (l_d^2 r^2)`:
//!
//! ```text
//!   Rbf          dk/dlog l_d = k (x_d - x'_d)^2 / l_d^2
//!   Matern32     dk/dlog l_d = 3 exp(-sqrt(3) r) (x_d - x'_d)^2 / l_d^2
//!   Matern52     dk/dlog l_d = 5/3 (1 + sqrt(5) r) exp(-sqrt(5) r) (x_d - x'_d)^2 / l_d^2
//! ```
//!
//! A hyperparameter can be held [fixed](Rbf::fixed): it keeps its value when the GP fits
//! the others.
//!
//! ```
//! use mbrl_uncertainty::gp::{Kernel, Rbf, White};
//!
//! let k = 2.0 * Rbf::new(0.5) + White::new(0.01);
//! // Signal variance 2, length scale 0.5, noise 0.01.
//! assert_eq!(k.n_params(), 3);
//! let (x, y) = ([0.0], [0.5]);
//! assert!((k.eval(&x, &y, false) - 2.0 * (-0.5f64).exp()).abs() < 1e-15);
//! // The noise appears only on a training sample's own diagonal entry.
//! assert!((k.eval(&x, &x, true) - 2.01).abs() < 1e-15);
//! assert_eq!(k.hyperparameters()[1].name, "rbf.length_scale");
//! ```

use std::fmt::Debug;

use mbrl_core::{Error, Result};

/// The default bounds of every hyperparameter, scikit-learn's `(1e-5, 1e5)`.
pub const DEFAULT_BOUNDS: (f64, f64) = (1e-5, 1e5);

/// One hyperparameter as the user sees it: its name, value and bounds (natural units).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Hyperparameter {
    /// A name such as `rbf.length_scale[1]`.
    pub name: String,
    /// Its value.
    pub value: f64,
    /// Lower bound used when fitting.
    pub lower: f64,
    /// Upper bound used when fitting.
    pub upper: f64,
    /// `true` if fitting leaves it at its value.
    pub fixed: bool,
}

/// A covariance function with hyperparameters on a log scale; see the
/// [module docs](self).
///
/// Implement it for a kernel of your own: the evaluation methods are called once per
/// pair of inputs in the hot loops (kernel matrices, gradients), so they should be
/// `#[inline]` and allocation-free. `Sum` and `Product` combine any two kernels.
pub trait Kernel: Clone + Debug + Send + Sync {
    /// The number of hyperparameters.
    fn n_params(&self) -> usize;

    /// Writes `log theta` (length [`Kernel::n_params`]) into `out`.
    fn log_params(&self, out: &mut [f64]);

    /// Sets the hyperparameters from `log theta` (length [`Kernel::n_params`]).
    fn set_log_params(&mut self, log_params: &[f64]);

    /// Appends a description of each hyperparameter, in the order of
    /// [`Kernel::log_params`].
    fn describe(&self, out: &mut Vec<Hyperparameter>);

    /// Checks the hyperparameters (positive, finite, within their bounds unless fixed)
    /// and, if `input_dim` is given, that the kernel takes inputs of that dimension.
    ///
    /// # Errors
    /// An invalid value or bound, or an ARD kernel with another number of length scales.
    fn validate(&self, input_dim: Option<usize>) -> Result<()>;

    /// `k(x, y)`. `same_sample` is `true` only for a training sample with itself (the
    /// diagonal of the training covariance), where white noise appears; cross
    /// covariances and prior variances at test points pass `false`.
    fn eval(&self, x: &[f64], y: &[f64], same_sample: bool) -> f64;

    /// `k(x, y)`, and its gradient with respect to `log theta` written into `grad`
    /// (length [`Kernel::n_params`]).
    fn eval_grad(&self, x: &[f64], y: &[f64], same_sample: bool, grad: &mut [f64]) -> f64;

    /// The prior variance at `x`, split into the latent part `k(x, x)` without noise and
    /// the noise part (what [`White`] and the like add on a sample's own diagonal).
    fn diag(&self, x: &[f64]) -> (f64, f64) {
        let latent = self.eval(x, x, false);
        let total = self.eval(x, x, true);
        (latent, (total - latent).max(0.0))
    }

    /// The hyperparameters, named, with their bounds.
    fn hyperparameters(&self) -> Vec<Hyperparameter> {
        let mut v = Vec::with_capacity(self.n_params());
        self.describe(&mut v);
        v
    }

    /// `log lower` and `log upper` of each hyperparameter, and whether it is fixed.
    fn log_bounds(&self) -> Vec<(f64, f64, bool)> {
        self.hyperparameters()
            .into_iter()
            .map(|h| (h.lower.ln(), h.upper.ln(), h.fixed))
            .collect()
    }

    /// The scratch columns (each as long as the batch) that [`Kernel::eval_rows`] and
    /// [`Kernel::grad_rows`] use. Default: 0.
    fn scratch_columns(&self) -> usize {
        0
    }

    /// `out[i] = k(x_i, y)` for the rows `x_i` of `xs` (each `y.len()` long, row-major),
    /// where row `same` (if any) is the same training sample as `y`. `scratch` holds at
    /// least [`Kernel::scratch_columns`]` * out.len()` numbers. This is what kernel
    /// matrices are built with, one column at a time. The default calls
    /// [`Kernel::eval`] per row; the kernels of this crate override it with vectorised
    /// code.
    fn eval_rows(
        &self,
        xs: &[f64],
        y: &[f64],
        same: Option<usize>,
        out: &mut [f64],
        scratch: &mut [f64],
    ) {
        let _ = scratch;
        let d = y.len();
        for (i, (o, x)) in out.iter_mut().zip(xs.chunks_exact(d)).enumerate() {
            *o = self.eval(x, y, same == Some(i));
        }
    }

    /// `acc[p] += sum_i w_i dk(x_i, y) / dlog theta_p` over the rows `x_i` of `xs` (as
    /// in [`Kernel::eval_rows`]): one column's share of the traces `tr(W dK/dtheta)` of
    /// the log-marginal-likelihood gradient. The default calls [`Kernel::eval_grad`] per
    /// row (and allocates one gradient buffer).
    fn grad_rows(
        &self,
        xs: &[f64],
        y: &[f64],
        same: Option<usize>,
        w: &[f64],
        acc: &mut [f64],
        scratch: &mut [f64],
    ) {
        let _ = scratch;
        let d = y.len();
        let mut g = vec![0.0; self.n_params()];
        for (i, (wi, x)) in w.iter().zip(xs.chunks_exact(d)).enumerate() {
            self.eval_grad(x, y, same == Some(i), &mut g);
            for (a, gk) in acc.iter_mut().zip(&g) {
                *a += wi * gk;
            }
        }
    }
}

/// `sum_i a_i` with four partial sums (vectorisable, and the same on every run).
#[inline(always)]
pub(crate) fn sum(a: &[f64]) -> f64 {
    let mut s = [0.0; 4];
    let chunks = a.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            s[k] += c[k];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for v in rest {
        t += v;
    }
    t
}

/// `sum_i a_i b_i` with four partial sums.
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0; 4];
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

fn check_hyper(name: &'static str, value: f64, bounds: (f64, f64), fixed: bool) -> Result<()> {
    if !(value.is_finite() && value > 0.0) {
        return Err(Error::invalid(name, value, "must be positive and finite"));
    }
    let (lo, hi) = bounds;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
        return Err(Error::invalid(
            name,
            format!("bounds [{lo}, {hi}]"),
            "bounds must be positive, finite and ordered",
        ));
    }
    if !fixed && !(lo..=hi).contains(&value) {
        return Err(Error::invalid(
            name,
            value,
            format!("must lie within its bounds [{lo}, {hi}] (or be fixed)"),
        ));
    }
    Ok(())
}

/// Length scales of a stationary kernel: one (isotropic) or one per input dimension.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
struct LengthScales {
    values: Vec<f64>,
    inv: Vec<f64>,
    bounds: (f64, f64),
    fixed: bool,
}

impl LengthScales {
    fn new(values: Vec<f64>) -> Self {
        let inv = values.iter().map(|l| 1.0 / l).collect();
        LengthScales {
            values,
            inv,
            bounds: DEFAULT_BOUNDS,
            fixed: false,
        }
    }

    fn set_log(&mut self, p: &[f64]) {
        for ((v, i), &q) in self.values.iter_mut().zip(&mut self.inv).zip(p) {
            *v = q.exp();
            *i = (-q).exp();
        }
    }

    /// `r^2 = sum_d (x_d - y_d)^2 / l_d^2`.
    #[inline(always)]
    fn r2(&self, x: &[f64], y: &[f64]) -> f64 {
        if self.inv.len() == 1 {
            let mut s = 0.0;
            for (a, b) in x.iter().zip(y) {
                let d = a - b;
                s += d * d;
            }
            s * self.inv[0] * self.inv[0]
        } else {
            let mut s = 0.0;
            for ((a, b), i) in x.iter().zip(y).zip(&self.inv) {
                let d = (a - b) * i;
                s += d * d;
            }
            s
        }
    }

    /// Writes `c * (x_d - y_d)^2 / l_d^2` into `grad` (one entry, `c r^2`, if isotropic).
    #[inline(always)]
    fn grad(&self, x: &[f64], y: &[f64], r2: f64, c: f64, grad: &mut [f64]) {
        if self.inv.len() == 1 {
            grad[0] = c * r2;
        } else {
            for (((g, a), b), i) in grad.iter_mut().zip(x).zip(y).zip(&self.inv) {
                let d = (a - b) * i;
                *g = c * d * d;
            }
        }
    }

    /// `out[i] = r^2(x_i, y)` for the rows of `xs`.
    #[inline(always)]
    fn r2_rows(&self, xs: &[f64], y: &[f64], out: &mut [f64]) {
        /// The same with the input dimension known at compile time: the loop over the
        /// rows vectorises.
        #[inline(always)]
        fn fixed<const D: usize>(ls: &LengthScales, xs: &[f64], y: &[f64], out: &mut [f64]) {
            let mut inv = [ls.inv[0]; D];
            if ls.inv.len() == D {
                inv.copy_from_slice(&ls.inv);
            }
            let mut yy = [0.0; D];
            yy.copy_from_slice(&y[..D]);
            for (o, x) in out.iter_mut().zip(xs.chunks_exact(D)) {
                let mut acc = 0.0;
                for k in 0..D {
                    let t = (x[k] - yy[k]) * inv[k];
                    acc += t * t;
                }
                *o = acc;
            }
        }
        match y.len() {
            1 => fixed::<1>(self, xs, y, out),
            2 => fixed::<2>(self, xs, y, out),
            3 => fixed::<3>(self, xs, y, out),
            4 => fixed::<4>(self, xs, y, out),
            5 => fixed::<5>(self, xs, y, out),
            6 => fixed::<6>(self, xs, y, out),
            d => {
                let iso = self.inv.len() == 1;
                for (o, x) in out.iter_mut().zip(xs.chunks_exact(d)) {
                    let mut acc = 0.0;
                    for (k, (a, b)) in x.iter().zip(y).enumerate() {
                        let t = (a - b) * self.inv[if iso { 0 } else { k }];
                        acc += t * t;
                    }
                    *o = acc;
                }
            }
        }
    }

    /// `acc[0] += sum_i c_i r^2_i` (isotropic) or `acc[k] += sum_i c_i (x_ik - y_k)^2 /
    /// l_k^2` (ARD), where `cr` holds `c_i r^2_i` and `c` holds `c_i`; `tmp` is scratch.
    #[inline(always)]
    fn grad_rows(
        &self,
        xs: &[f64],
        y: &[f64],
        c: &[f64],
        cr: &[f64],
        tmp: &mut [f64],
        acc: &mut [f64],
    ) {
        if self.inv.len() == 1 {
            acc[0] += sum(cr);
        } else {
            let d = y.len();
            for (k, a) in acc.iter_mut().enumerate().take(d) {
                let (yk, ik) = (y[k], self.inv[k]);
                for (t, x) in tmp.iter_mut().zip(xs.chunks_exact(d)) {
                    let u = (x[k] - yk) * ik;
                    *t = u * u;
                }
                *a += dot(c, tmp);
            }
        }
    }

    fn describe(&self, kernel: &str, out: &mut Vec<Hyperparameter>) {
        let many = self.values.len() > 1;
        for (j, &v) in self.values.iter().enumerate() {
            out.push(Hyperparameter {
                name: if many {
                    format!("{kernel}.length_scale[{j}]")
                } else {
                    format!("{kernel}.length_scale")
                },
                value: v,
                lower: self.bounds.0,
                upper: self.bounds.1,
                fixed: self.fixed,
            });
        }
    }

    fn validate(&self, input_dim: Option<usize>) -> Result<()> {
        if self.values.is_empty() {
            return Err(Error::Empty {
                name: "length_scales",
            });
        }
        if let Some(input_dim) = input_dim
            && self.values.len() != 1
            && self.values.len() != input_dim
        {
            return Err(Error::invalid(
                "length_scales",
                format!("{} length scales", self.values.len()),
                format!("an ARD kernel needs one per input dimension ({input_dim})"),
            ));
        }
        for &v in &self.values {
            check_hyper("length_scale", v, self.bounds, self.fixed)?;
        }
        Ok(())
    }
}

macro_rules! stationary {
    ($(#[$doc:meta])* $name:ident, $key:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        pub struct $name {
            ls: LengthScales,
        }

        impl $name {
            /// An isotropic kernel with one length scale for every input dimension.
            pub fn new(length_scale: f64) -> Self {
                $name { ls: LengthScales::new(vec![length_scale]) }
            }

            /// An ARD kernel with one length scale per input dimension.
            pub fn ard(length_scales: Vec<f64>) -> Self {
                $name { ls: LengthScales::new(length_scales) }
            }

            /// The length scales (one if isotropic).
            pub fn length_scales(&self) -> &[f64] {
                &self.ls.values
            }

            /// Sets the bounds of the length scales used when fitting.
            pub fn with_bounds(mut self, lower: f64, upper: f64) -> Self {
                self.ls.bounds = (lower, upper);
                self
            }

            /// Holds the length scales fixed when fitting.
            pub fn fixed(mut self) -> Self {
                self.ls.fixed = true;
                self
            }
        }

        impl Kernel for $name {
            fn n_params(&self) -> usize {
                self.ls.values.len()
            }
            fn log_params(&self, out: &mut [f64]) {
                for (o, v) in out.iter_mut().zip(&self.ls.values) {
                    *o = v.ln();
                }
            }
            fn set_log_params(&mut self, p: &[f64]) {
                self.ls.set_log(p);
            }
            fn describe(&self, out: &mut Vec<Hyperparameter>) {
                self.ls.describe($key, out);
            }
            fn validate(&self, input_dim: Option<usize>) -> Result<()> {
                self.ls.validate(input_dim)
            }
            #[inline]
            fn eval(&self, x: &[f64], y: &[f64], _same: bool) -> f64 {
                Self::profile(self.ls.r2(x, y)).0
            }
            #[inline]
            fn eval_grad(&self, x: &[f64], y: &[f64], _same: bool, grad: &mut [f64]) -> f64 {
                let r2 = self.ls.r2(x, y);
                let (k, c) = Self::profile(r2);
                self.ls.grad(x, y, r2, c, grad);
                k
            }
            #[inline]
            fn diag(&self, _x: &[f64]) -> (f64, f64) {
                (1.0, 0.0)
            }
            fn scratch_columns(&self) -> usize {
                3
            }
            fn eval_rows(
                &self,
                xs: &[f64],
                y: &[f64],
                _same: Option<usize>,
                out: &mut [f64],
                _scratch: &mut [f64],
            ) {
                struct Op<'a> {
                    ls: &'a LengthScales,
                    xs: &'a [f64],
                    y: &'a [f64],
                    out: &'a mut [f64],
                }
                impl pulp::WithSimd for Op<'_> {
                    type Output = ();
                    #[inline(always)]
                    fn with_simd<S: pulp::Simd>(self, _: S) {
                        self.ls.r2_rows(self.xs, self.y, self.out);
                        for o in self.out.iter_mut() {
                            *o = $name::profile(*o).0;
                        }
                    }
                }
                pulp::Arch::new().dispatch(Op { ls: &self.ls, xs, y, out });
            }
            fn grad_rows(
                &self,
                xs: &[f64],
                y: &[f64],
                _same: Option<usize>,
                w: &[f64],
                acc: &mut [f64],
                scratch: &mut [f64],
            ) {
                let n = w.len();
                let (c, rest) = scratch.split_at_mut(n);
                let (cr, rest) = rest.split_at_mut(n);
                let tmp = &mut rest[..n];
                struct Op<'a> {
                    ls: &'a LengthScales,
                    xs: &'a [f64],
                    y: &'a [f64],
                    w: &'a [f64],
                    c: &'a mut [f64],
                    cr: &'a mut [f64],
                    tmp: &'a mut [f64],
                    acc: &'a mut [f64],
                }
                impl pulp::WithSimd for Op<'_> {
                    type Output = ();
                    #[inline(always)]
                    fn with_simd<S: pulp::Simd>(self, _: S) {
                        let n = self.w.len();
                        let (c, cr, w) = (&mut self.c[..n], &mut self.cr[..n], self.w);
                        self.ls.r2_rows(self.xs, self.y, cr);
                        for i in 0..n {
                            let ci = w[i] * $name::profile(cr[i]).1;
                            c[i] = ci;
                            cr[i] *= ci;
                        }
                        self.ls.grad_rows(self.xs, self.y, c, cr, self.tmp, self.acc);
                    }
                }
                pulp::Arch::new().dispatch(Op { ls: &self.ls, xs, y, w, c, cr, tmp, acc });
            }
        }
    };
}

stationary!(
    /// The squared-exponential kernel `exp(-r^2 / 2)` (radial basis function), isotropic
    /// or ARD. Infinitely smooth sample paths.
    Rbf,
    "rbf"
);

stationary!(
    /// The Matern kernel with `nu = 3/2`: `(1 + sqrt(3) r) exp(-sqrt(3) r)`. Sample paths
    /// once differentiable.
    Matern32,
    "matern32"
);

stationary!(
    /// The Matern kernel with `nu = 5/2`: `(1 + sqrt(5) r + 5 r^2 / 3) exp(-sqrt(5) r)`.
    /// Sample paths twice differentiable.
    Matern52,
    "matern52"
);

impl Rbf {
    /// `(k, c)` with `k(r^2)` and `dk/dlog l_d = c (x_d - y_d)^2 / l_d^2`.
    #[inline(always)]
    fn profile(r2: f64) -> (f64, f64) {
        let k = crate::simd::exp(-0.5 * r2);
        (k, k)
    }
}

impl Matern32 {
    #[inline(always)]
    fn profile(r2: f64) -> (f64, f64) {
        let s = (3.0 * r2).sqrt();
        let e = crate::simd::exp(-s);
        ((1.0 + s) * e, 3.0 * e)
    }
}

impl Matern52 {
    #[inline(always)]
    fn profile(r2: f64) -> (f64, f64) {
        let s = (5.0 * r2).sqrt();
        let e = crate::simd::exp(-s);
        ((1.0 + s + s * s / 3.0) * e, 5.0 / 3.0 * (1.0 + s) * e)
    }
}

/// A positive constant `c`: as a factor, the signal variance of the kernel it multiplies
/// (scikit-learn's `ConstantKernel`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Constant {
    value: f64,
    bounds: (f64, f64),
    fixed: bool,
}

impl Constant {
    /// The constant `value`.
    pub fn new(value: f64) -> Self {
        Constant {
            value,
            bounds: DEFAULT_BOUNDS,
            fixed: false,
        }
    }

    /// The constant.
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Sets its bounds used when fitting.
    pub fn with_bounds(mut self, lower: f64, upper: f64) -> Self {
        self.bounds = (lower, upper);
        self
    }

    /// Holds it fixed when fitting.
    pub fn fixed(mut self) -> Self {
        self.fixed = true;
        self
    }
}

impl Kernel for Constant {
    fn n_params(&self) -> usize {
        1
    }
    fn log_params(&self, out: &mut [f64]) {
        out[0] = self.value.ln();
    }
    fn set_log_params(&mut self, p: &[f64]) {
        self.value = p[0].exp();
    }
    fn describe(&self, out: &mut Vec<Hyperparameter>) {
        out.push(Hyperparameter {
            name: "constant.value".into(),
            value: self.value,
            lower: self.bounds.0,
            upper: self.bounds.1,
            fixed: self.fixed,
        });
    }
    fn validate(&self, _input_dim: Option<usize>) -> Result<()> {
        check_hyper("constant.value", self.value, self.bounds, self.fixed)
    }
    #[inline(always)]
    fn eval(&self, _x: &[f64], _y: &[f64], _same: bool) -> f64 {
        self.value
    }
    #[inline(always)]
    fn eval_grad(&self, _x: &[f64], _y: &[f64], _same: bool, grad: &mut [f64]) -> f64 {
        grad[0] = self.value;
        self.value
    }
    #[inline]
    fn diag(&self, _x: &[f64]) -> (f64, f64) {
        (self.value, 0.0)
    }
    fn eval_rows(&self, _: &[f64], _: &[f64], _: Option<usize>, out: &mut [f64], _: &mut [f64]) {
        out.fill(self.value);
    }
    fn grad_rows(
        &self,
        _: &[f64],
        _: &[f64],
        _: Option<usize>,
        w: &[f64],
        acc: &mut [f64],
        _: &mut [f64],
    ) {
        acc[0] += self.value * sum(w);
    }
}

/// White noise of variance `s`: `s` on a training sample's own diagonal entry, 0
/// elsewhere (scikit-learn's `WhiteKernel`). Its variance is the GP's fitted noise level,
/// reported as aleatoric variance.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct White {
    noise: f64,
    bounds: (f64, f64),
    fixed: bool,
}

impl White {
    /// White noise of variance `noise`.
    pub fn new(noise: f64) -> Self {
        White {
            noise,
            bounds: DEFAULT_BOUNDS,
            fixed: false,
        }
    }

    /// The noise variance.
    pub fn noise(&self) -> f64 {
        self.noise
    }

    /// Sets its bounds used when fitting.
    pub fn with_bounds(mut self, lower: f64, upper: f64) -> Self {
        self.bounds = (lower, upper);
        self
    }

    /// Holds it fixed when fitting.
    pub fn fixed(mut self) -> Self {
        self.fixed = true;
        self
    }
}

impl Kernel for White {
    fn n_params(&self) -> usize {
        1
    }
    fn log_params(&self, out: &mut [f64]) {
        out[0] = self.noise.ln();
    }
    fn set_log_params(&mut self, p: &[f64]) {
        self.noise = p[0].exp();
    }
    fn describe(&self, out: &mut Vec<Hyperparameter>) {
        out.push(Hyperparameter {
            name: "white.noise".into(),
            value: self.noise,
            lower: self.bounds.0,
            upper: self.bounds.1,
            fixed: self.fixed,
        });
    }
    fn validate(&self, _input_dim: Option<usize>) -> Result<()> {
        check_hyper("white.noise", self.noise, self.bounds, self.fixed)
    }
    #[inline(always)]
    fn eval(&self, _x: &[f64], _y: &[f64], same: bool) -> f64 {
        if same { self.noise } else { 0.0 }
    }
    #[inline(always)]
    fn eval_grad(&self, _x: &[f64], _y: &[f64], same: bool, grad: &mut [f64]) -> f64 {
        let k = if same { self.noise } else { 0.0 };
        grad[0] = k;
        k
    }
    #[inline]
    fn diag(&self, _x: &[f64]) -> (f64, f64) {
        (0.0, self.noise)
    }
    fn eval_rows(&self, _: &[f64], _: &[f64], same: Option<usize>, out: &mut [f64], _: &mut [f64]) {
        out.fill(0.0);
        if let Some(j) = same {
            out[j] = self.noise;
        }
    }
    fn grad_rows(
        &self,
        _: &[f64],
        _: &[f64],
        same: Option<usize>,
        w: &[f64],
        acc: &mut [f64],
        _: &mut [f64],
    ) {
        if let Some(j) = same {
            acc[0] += self.noise * w[j];
        }
    }
}

/// The (inhomogeneous) linear kernel `sigma_0^2 + x . y` (scikit-learn's `DotProduct`):
/// a GP with it, times a constant `1 / alpha`, is Bayesian linear regression on the
/// features `(1, x)` with prior precision `alpha` (for `sigma_0 = 1`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DotProduct {
    sigma0: f64,
    bounds: (f64, f64),
    fixed: bool,
}

impl DotProduct {
    /// The kernel with offset `sigma_0`.
    pub fn new(sigma0: f64) -> Self {
        DotProduct {
            sigma0,
            bounds: DEFAULT_BOUNDS,
            fixed: false,
        }
    }

    /// The offset `sigma_0`.
    pub fn sigma0(&self) -> f64 {
        self.sigma0
    }

    /// Sets its bounds used when fitting.
    pub fn with_bounds(mut self, lower: f64, upper: f64) -> Self {
        self.bounds = (lower, upper);
        self
    }

    /// Holds it fixed when fitting.
    pub fn fixed(mut self) -> Self {
        self.fixed = true;
        self
    }
}

impl Kernel for DotProduct {
    fn n_params(&self) -> usize {
        1
    }
    fn log_params(&self, out: &mut [f64]) {
        out[0] = self.sigma0.ln();
    }
    fn set_log_params(&mut self, p: &[f64]) {
        self.sigma0 = p[0].exp();
    }
    fn describe(&self, out: &mut Vec<Hyperparameter>) {
        out.push(Hyperparameter {
            name: "dot_product.sigma0".into(),
            value: self.sigma0,
            lower: self.bounds.0,
            upper: self.bounds.1,
            fixed: self.fixed,
        });
    }
    fn validate(&self, _input_dim: Option<usize>) -> Result<()> {
        check_hyper("dot_product.sigma0", self.sigma0, self.bounds, self.fixed)
    }
    #[inline(always)]
    fn eval(&self, x: &[f64], y: &[f64], _same: bool) -> f64 {
        let mut s = self.sigma0 * self.sigma0;
        for (a, b) in x.iter().zip(y) {
            s += a * b;
        }
        s
    }
    #[inline(always)]
    fn eval_grad(&self, x: &[f64], y: &[f64], same: bool, grad: &mut [f64]) -> f64 {
        grad[0] = 2.0 * self.sigma0 * self.sigma0;
        self.eval(x, y, same)
    }
    fn grad_rows(
        &self,
        _: &[f64],
        _: &[f64],
        _: Option<usize>,
        w: &[f64],
        acc: &mut [f64],
        _: &mut [f64],
    ) {
        acc[0] += 2.0 * self.sigma0 * self.sigma0 * sum(w);
    }
}

/// `k_a + k_b`. Hyperparameters: those of `a`, then those of `b`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sum<A, B> {
    a: A,
    b: B,
    na: usize,
}

impl<A: Kernel, B: Kernel> Sum<A, B> {
    /// The sum of two kernels.
    pub fn new(a: A, b: B) -> Self {
        let na = a.n_params();
        Sum { a, b, na }
    }

    /// The two terms.
    pub fn parts(&self) -> (&A, &B) {
        (&self.a, &self.b)
    }
}

impl<A: Kernel, B: Kernel> Kernel for Sum<A, B> {
    fn n_params(&self) -> usize {
        self.na + self.b.n_params()
    }
    fn log_params(&self, out: &mut [f64]) {
        let (l, r) = out.split_at_mut(self.na);
        self.a.log_params(l);
        self.b.log_params(r);
    }
    fn set_log_params(&mut self, p: &[f64]) {
        let (l, r) = p.split_at(self.na);
        self.a.set_log_params(l);
        self.b.set_log_params(r);
    }
    fn describe(&self, out: &mut Vec<Hyperparameter>) {
        self.a.describe(out);
        self.b.describe(out);
    }
    fn validate(&self, input_dim: Option<usize>) -> Result<()> {
        self.a.validate(input_dim)?;
        self.b.validate(input_dim)
    }
    #[inline(always)]
    fn eval(&self, x: &[f64], y: &[f64], same: bool) -> f64 {
        self.a.eval(x, y, same) + self.b.eval(x, y, same)
    }
    #[inline(always)]
    fn eval_grad(&self, x: &[f64], y: &[f64], same: bool, grad: &mut [f64]) -> f64 {
        let (l, r) = grad.split_at_mut(self.na);
        self.a.eval_grad(x, y, same, l) + self.b.eval_grad(x, y, same, r)
    }
    #[inline]
    fn diag(&self, x: &[f64]) -> (f64, f64) {
        let (la, na) = self.a.diag(x);
        let (lb, nb) = self.b.diag(x);
        (la + lb, na + nb)
    }
    fn scratch_columns(&self) -> usize {
        1 + self.a.scratch_columns().max(self.b.scratch_columns())
    }
    fn eval_rows(
        &self,
        xs: &[f64],
        y: &[f64],
        same: Option<usize>,
        out: &mut [f64],
        scratch: &mut [f64],
    ) {
        let (tmp, rest) = scratch.split_at_mut(out.len());
        self.a.eval_rows(xs, y, same, out, rest);
        self.b.eval_rows(xs, y, same, tmp, rest);
        for (o, t) in out.iter_mut().zip(tmp.iter()) {
            *o += t;
        }
    }
    fn grad_rows(
        &self,
        xs: &[f64],
        y: &[f64],
        same: Option<usize>,
        w: &[f64],
        acc: &mut [f64],
        scratch: &mut [f64],
    ) {
        let (l, r) = acc.split_at_mut(self.na);
        self.a.grad_rows(xs, y, same, w, l, scratch);
        self.b.grad_rows(xs, y, same, w, r, scratch);
    }
}

/// `k_a k_b`. Hyperparameters: those of `a`, then those of `b`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Product<A, B> {
    a: A,
    b: B,
    na: usize,
}

impl<A: Kernel, B: Kernel> Product<A, B> {
    /// The product of two kernels.
    pub fn new(a: A, b: B) -> Self {
        let na = a.n_params();
        Product { a, b, na }
    }

    /// The two factors.
    pub fn parts(&self) -> (&A, &B) {
        (&self.a, &self.b)
    }
}

impl<A: Kernel, B: Kernel> Kernel for Product<A, B> {
    fn n_params(&self) -> usize {
        self.na + self.b.n_params()
    }
    fn log_params(&self, out: &mut [f64]) {
        let (l, r) = out.split_at_mut(self.na);
        self.a.log_params(l);
        self.b.log_params(r);
    }
    fn set_log_params(&mut self, p: &[f64]) {
        let (l, r) = p.split_at(self.na);
        self.a.set_log_params(l);
        self.b.set_log_params(r);
    }
    fn describe(&self, out: &mut Vec<Hyperparameter>) {
        self.a.describe(out);
        self.b.describe(out);
    }
    fn validate(&self, input_dim: Option<usize>) -> Result<()> {
        self.a.validate(input_dim)?;
        self.b.validate(input_dim)
    }
    #[inline(always)]
    fn eval(&self, x: &[f64], y: &[f64], same: bool) -> f64 {
        self.a.eval(x, y, same) * self.b.eval(x, y, same)
    }
    #[inline(always)]
    fn eval_grad(&self, x: &[f64], y: &[f64], same: bool, grad: &mut [f64]) -> f64 {
        let (l, r) = grad.split_at_mut(self.na);
        let ka = self.a.eval_grad(x, y, same, l);
        let kb = self.b.eval_grad(x, y, same, r);
        for g in l.iter_mut() {
            *g *= kb;
        }
        for g in r.iter_mut() {
            *g *= ka;
        }
        ka * kb
    }
    #[inline]
    fn diag(&self, x: &[f64]) -> (f64, f64) {
        let (la, na) = self.a.diag(x);
        let (lb, nb) = self.b.diag(x);
        let latent = la * lb;
        (latent, ((la + na) * (lb + nb) - latent).max(0.0))
    }
    fn scratch_columns(&self) -> usize {
        2 + self.a.scratch_columns().max(self.b.scratch_columns())
    }
    fn eval_rows(
        &self,
        xs: &[f64],
        y: &[f64],
        same: Option<usize>,
        out: &mut [f64],
        scratch: &mut [f64],
    ) {
        let (tmp, rest) = scratch.split_at_mut(out.len());
        self.a.eval_rows(xs, y, same, out, rest);
        self.b.eval_rows(xs, y, same, tmp, rest);
        for (o, t) in out.iter_mut().zip(tmp.iter()) {
            *o *= t;
        }
    }
    fn grad_rows(
        &self,
        xs: &[f64],
        y: &[f64],
        same: Option<usize>,
        w: &[f64],
        acc: &mut [f64],
        scratch: &mut [f64],
    ) {
        // d(k_a k_b) = k_b dk_a + k_a dk_b: each factor's traces with weights w * (the
        // other factor).
        let n = w.len();
        let (ka, rest) = scratch.split_at_mut(n);
        let (kb, rest) = rest.split_at_mut(n);
        self.a.eval_rows(xs, y, same, ka, rest);
        self.b.eval_rows(xs, y, same, kb, rest);
        for (v, wi) in ka.iter_mut().zip(w) {
            *v *= wi;
        }
        for (v, wi) in kb.iter_mut().zip(w) {
            *v *= wi;
        }
        let (l, r) = acc.split_at_mut(self.na);
        self.a.grad_rows(xs, y, same, kb, l, rest);
        self.b.grad_rows(xs, y, same, ka, r, rest);
    }
}

macro_rules! kernel_ops {
    ($($t:ty),*) => {$(
        impl<R: Kernel> std::ops::Add<R> for $t {
            type Output = Sum<$t, R>;
            fn add(self, rhs: R) -> Self::Output {
                Sum::new(self, rhs)
            }
        }
        impl<R: Kernel> std::ops::Mul<R> for $t {
            type Output = Product<$t, R>;
            fn mul(self, rhs: R) -> Self::Output {
                Product::new(self, rhs)
            }
        }
        impl std::ops::Mul<$t> for f64 {
            type Output = Product<Constant, $t>;
            fn mul(self, rhs: $t) -> Self::Output {
                Product::new(Constant::new(self), rhs)
            }
        }
    )*};
}

kernel_ops!(Rbf, Matern32, Matern52, Constant, White, DotProduct);

macro_rules! combinator_ops {
    ($($t:ident),*) => {$(
        impl<A: Kernel, B: Kernel, R: Kernel> std::ops::Add<R> for $t<A, B> {
            type Output = Sum<$t<A, B>, R>;
            fn add(self, rhs: R) -> Self::Output {
                Sum::new(self, rhs)
            }
        }
        impl<A: Kernel, B: Kernel, R: Kernel> std::ops::Mul<R> for $t<A, B> {
            type Output = Product<$t<A, B>, R>;
            fn mul(self, rhs: R) -> Self::Output {
                Product::new(self, rhs)
            }
        }
        impl<A: Kernel, B: Kernel> std::ops::Mul<$t<A, B>> for f64 {
            type Output = Product<Constant, $t<A, B>>;
            fn mul(self, rhs: $t<A, B>) -> Self::Output {
                Product::new(Constant::new(self), rhs)
            }
        }
    )*};
}

combinator_ops!(Sum, Product);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn composition_orders_hyperparameters_left_to_right() {
        let k = 1.5 * Rbf::ard(vec![0.5, 2.0]) + White::new(0.1);
        let names: Vec<String> = k.hyperparameters().into_iter().map(|h| h.name).collect();
        assert_eq!(
            names,
            [
                "constant.value",
                "rbf.length_scale[0]",
                "rbf.length_scale[1]",
                "white.noise"
            ]
        );
        let mut p = vec![0.0; 4];
        k.log_params(&mut p);
        assert!((p[0] - 1.5f64.ln()).abs() < 1e-15 && (p[2] - 2f64.ln()).abs() < 1e-15);
        let mut k2 = k.clone();
        k2.set_log_params(&[0.0, 0.0, 0.0, 0.0]);
        assert_eq!(k2.hyperparameters()[3].value, 1.0);
        // ARD with 2 length scales cannot take 3-D inputs.
        assert!(k.validate(Some(2)).is_ok());
        assert!(k.validate(Some(3)).is_err());
    }

    #[test]
    fn known_values() {
        let x = [0.0, 0.0];
        let y = [1.0, 0.0];
        // r = 1 for unit length scales.
        assert!((Rbf::new(1.0).eval(&x, &y, false) - (-0.5f64).exp()).abs() < 1e-15);
        let s3 = 3f64.sqrt();
        assert!((Matern32::new(1.0).eval(&x, &y, false) - (1.0 + s3) * (-s3).exp()).abs() < 1e-15);
        let s5 = 5f64.sqrt();
        let m52 = (1.0 + s5 + 5.0 / 3.0) * (-s5).exp();
        assert!((Matern52::new(1.0).eval(&x, &y, false) - m52).abs() < 1e-15);
        assert_eq!(
            DotProduct::new(2.0).eval(&[1.0, 2.0], &[3.0, 4.0], false),
            15.0
        );
        let k = 2.0 * White::new(0.5);
        assert_eq!(k.diag(&x), (0.0, 1.0));
        assert_eq!(k.eval(&x, &x, false), 0.0);
    }

    #[test]
    fn bad_hyperparameters_are_errors() {
        assert!(Rbf::new(-1.0).validate(Some(1)).is_err());
        assert!(Rbf::new(f64::NAN).validate(Some(1)).is_err());
        let err = White::new(1e-7).validate(Some(1)).unwrap_err();
        assert!(err.to_string().contains("white.noise"), "{err}");
        assert!(White::new(1e-7).fixed().validate(Some(1)).is_ok());
        assert!(
            Constant::new(1.0)
                .with_bounds(2.0, 1.0)
                .validate(Some(1))
                .is_err()
        );
        assert!(Rbf::ard(vec![]).validate(Some(1)).is_err());
    }
}
