//! The Gaussian head: a mean and a log-variance kept between learned soft bounds, and
//! the loss it is trained on (Chua et al., *Deep Reinforcement Learning in a Handful of
//! Trials using Probabilistic Dynamics Models*, NeurIPS 2018, appendix A.1 and its code).
//!
//! The last layer outputs `2k` numbers per sample: the means `mu_i` and raw
//! log-variances `r_i`. The raw value is squashed softly into `[min_i, max_i]`, two
//! vectors of parameters learned with the weights:
//!
//! ```text
//!   a    = max - softplus(max - r)          (at most max, ~ r well below it)
//!   s    = min + softplus(a - min)          (at least min, ~ a well above it)
//!   var  = e^s
//! ```
//!
//! so that the variance can neither collapse to zero on the training data nor blow up
//! away from it (`s` lies in `(min, max + softplus(min - max))`, the outer softplus
//! lifting the top by `e^{min - max}` at most). The loss of a batch of `B` samples (PETS's, which is twice the mean
//! Gaussian negative log-likelihood per output, less its constant) adds the weight decay
//! of each weight matrix and a small pull of the bounds towards each other:
//!
//! ```text
//!   L = 1/(B k) sum_{j,i} [ (mu_ji - y_ji)^2 e^{-s_ji} + s_ji ]
//!       + sum_l lambda_l / 2 ||W_l||^2  +  c (sum_i max_i - sum_i min_i)
//! ```
//!
//! with `c = 0.01` in PETS. Its derivatives, with `e = e^{-s}`, `u = max - r`,
//! `v = a - min` and the logistic `sigma`:
//!
//! ```text
//!   dL/dmu  = 2 (mu - y) e / (B k)          dL/ds = (1 - (mu - y)^2 e) / (B k)
//!   dL/dr   = dL/ds sigma(v) sigma(u)
//!   dL/dmax = sum_j dL/ds sigma(v) (1 - sigma(u)) + c
//!   dL/dmin = sum_j dL/ds (1 - sigma(v)) - c
//! ```

use super::activation::softplus;

#[inline]
fn logistic(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// The soft-bounded log-variance `s(r; max, min)` of the [module docs](self).
#[inline]
pub fn bounded_logvar(raw: f64, max: f64, min: f64) -> f64 {
    let a = max - softplus(max - raw);
    min + softplus(a - min)
}

/// `s` and its partial derivatives with respect to `raw`, `max` and `min`.
#[inline]
fn bounded_logvar_grad(raw: f64, max: f64, min: f64) -> (f64, f64, f64, f64) {
    let u = max - raw;
    let a = max - softplus(u);
    let v = a - min;
    let s = min + softplus(v);
    let (su, sv) = (logistic(u), logistic(v));
    (s, sv * su, sv * (1.0 - su), 1.0 - sv)
}

/// The data part of the loss of `cols` samples, `sum (mu - y)^2 e^{-s} + s` scaled by
/// `1/(cols k)`, with its gradient: `dout` (`2k x cols`) receives `dL/dmu` and `dL/dr`,
/// and `dmax`, `dmin` (length `k`) are overwritten with the bounds' gradients (the
/// penalty `c` not included).
#[allow(clippy::too_many_arguments)]
pub(crate) fn loss_grad(
    out: &[f64],
    targets: &[f64],
    cols: usize,
    max: &[f64],
    min: &[f64],
    dout: &mut [f64],
    dmax: &mut [f64],
    dmin: &mut [f64],
) -> f64 {
    let k = max.len();
    let scale = 1.0 / (cols * k) as f64;
    dmax.fill(0.0);
    dmin.fill(0.0);
    let mut sum = 0.0;
    for ((o, y), d) in out[..2 * k * cols]
        .chunks_exact(2 * k)
        .zip(targets.chunks_exact(k))
        .zip(dout[..2 * k * cols].chunks_exact_mut(2 * k))
    {
        let (mu, raw) = o.split_at(k);
        let (dmu, draw) = d.split_at_mut(k);
        for i in 0..k {
            let (s, ds_dr, ds_dmax, ds_dmin) = bounded_logvar_grad(raw[i], max[i], min[i]);
            let inv_var = (-s).exp();
            let r = mu[i] - y[i];
            let q = r * r * inv_var;
            sum += q + s;
            let dl_ds = (1.0 - q) * scale;
            dmu[i] = 2.0 * r * inv_var * scale;
            draw[i] = dl_ds * ds_dr;
            dmax[i] += dl_ds * ds_dmax;
            dmin[i] += dl_ds * ds_dmin;
        }
    }
    sum * scale
}

/// `sum_{j,i} (mu - y)^2 e^{-s} + s` over `cols` samples (no scaling, no gradient): the
/// validation loss.
pub(crate) fn loss_sum(out: &[f64], targets: &[f64], cols: usize, max: &[f64], min: &[f64]) -> f64 {
    let k = max.len();
    let mut sum = 0.0;
    for (o, y) in out[..2 * k * cols]
        .chunks_exact(2 * k)
        .zip(targets.chunks_exact(k))
    {
        let (mu, raw) = o.split_at(k);
        for i in 0..k {
            let s = bounded_logvar(raw[i], max[i], min[i]);
            let r = mu[i] - y[i];
            sum += r * r * (-s).exp() + s;
        }
    }
    sum
}

/// Writes the means (`k x cols`) and, if given, the variances `e^s` of `cols` samples
/// from the head's raw outputs.
pub(crate) fn predictive(
    out: &[f64],
    cols: usize,
    max: &[f64],
    min: &[f64],
    mean: &mut [f64],
    var: Option<&mut [f64]>,
) {
    let k = max.len();
    for (o, m) in out[..2 * k * cols]
        .chunks_exact(2 * k)
        .zip(mean[..k * cols].chunks_exact_mut(k))
    {
        m.copy_from_slice(&o[..k]);
    }
    if let Some(var) = var {
        for (o, v) in out[..2 * k * cols]
            .chunks_exact(2 * k)
            .zip(var[..k * cols].chunks_exact_mut(k))
        {
            for i in 0..k {
                v[i] = bounded_logvar(o[k + i], max[i], min[i]).exp();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_hold_and_are_soft() {
        let (max, min) = (0.5, -10.0);
        // The outer softplus lifts the upper bound by at most softplus(min - max).
        let top = max + softplus(min - max);
        for r in [-100.0, -20.0, -10.0, -3.0, 0.0, 0.5, 3.0, 100.0] {
            let s = bounded_logvar(r, max, min);
            assert!(s >= min && s <= top + 1e-12, "s({r}) = {s}");
        }
        // Well inside the bounds the map is nearly the identity.
        assert!((bounded_logvar(-4.0, max, min) - -4.0).abs() < 0.02);
        // Far outside it saturates at the bounds.
        assert!((bounded_logvar(50.0, max, min) - top).abs() < 1e-12);
        assert!((bounded_logvar(-50.0, max, min) - min).abs() < 1e-12);
    }

    #[test]
    fn partials_match_central_differences() {
        let h = 1e-6;
        for &(r, mx, mn) in &[(0.3, 0.5, -2.0), (1.5, 0.5, -1.0), (-3.0, 0.2, -2.5)] {
            let (_, dr, dmax, dmin) = bounded_logvar_grad(r, mx, mn);
            let fd_r = (bounded_logvar(r + h, mx, mn) - bounded_logvar(r - h, mx, mn)) / (2.0 * h);
            let fd_max =
                (bounded_logvar(r, mx + h, mn) - bounded_logvar(r, mx - h, mn)) / (2.0 * h);
            let fd_min =
                (bounded_logvar(r, mx, mn + h) - bounded_logvar(r, mx, mn - h)) / (2.0 * h);
            assert!((dr - fd_r).abs() < 1e-8);
            assert!((dmax - fd_max).abs() < 1e-8);
            assert!((dmin - fd_min).abs() < 1e-8);
        }
    }
}
