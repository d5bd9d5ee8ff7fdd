//! The multilayer perceptron: parameter layout, initialisation, and the forward and
//! backward passes over whole batches as faer matrix products.
//!
//! A batch of `B` samples is a matrix with one sample per **column** (`width x B`,
//! column-major), so that the row-major `B x d` input rows of a
//! [`Dataset`](mbrl_core::data::Dataset) are already the column-major `d x B` input
//! matrix, and each sample's activations are contiguous. With `H_0 = X`,
//!
//! ```text
//!   forward:   Z_l = W_l H_{l-1} + b_l 1'      H_l = h_l(Z_l)     (l = 1 .. L)
//!              O   = W_{L+1} H_L + b_{L+1} 1'                     (the 2k raw head outputs)
//!   backward:  dW_l = dZ_l H_{l-1}'            db_l = dZ_l 1
//!              dZ_{l-1} = (W_l' dZ_l) .* h'_{l-1}(Z_{l-1})
//! ```
//!
//! `W_l` is `n_l x n_{l-1}`. Every product is one call of `faer::linalg::matmul::matmul`
//! on views of preallocated buffers (sequential: an ensemble parallelises over its
//! members, not inside one network), and the element-wise work (bias, activation and its
//! derivative, computed together in the forward pass) runs over contiguous slices.
//!
//! All parameters live in one flat vector, `[W_1, b_1, W_2, b_2, ..., W_{L+1}, b_{L+1},
//! max_logvar, min_logvar]` (each `W_l` column-major), so that one
//! [`StepState`](mbrl_core::descent::StepState) updates them all.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::activation::Activation;
use super::config::{Init, Layer};

/// Where each parameter block sits in the flat parameter vector.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct Layout {
    /// Widths `[d, n_1, ..., n_L, 2k]`.
    pub sizes: Vec<usize>,
    /// Activation of each hidden layer (`L` entries).
    pub activations: Vec<Activation>,
    /// Weight decay of each weight matrix (`L + 1` entries).
    pub decay: Vec<f64>,
    /// Offset of `W_l` (`l = 0 ..= L`, the matrix into layer `l + 1`).
    pub weight: Vec<usize>,
    /// Offset of `b_l`.
    pub bias: Vec<usize>,
    /// Offset of the `k` upper log-variance bounds.
    pub max_logvar: usize,
    /// Offset of the `k` lower log-variance bounds.
    pub min_logvar: usize,
    /// Total number of parameters.
    pub len: usize,
}

impl Layout {
    pub fn new(input_dim: usize, hidden: &[Layer], output_weight_decay: f64, k: usize) -> Self {
        let mut sizes = Vec::with_capacity(hidden.len() + 2);
        sizes.push(input_dim);
        sizes.extend(hidden.iter().map(|l| l.units));
        sizes.push(2 * k);
        let mut decay: Vec<f64> = hidden.iter().map(|l| l.weight_decay).collect();
        decay.push(output_weight_decay);
        let mut weight = Vec::with_capacity(sizes.len() - 1);
        let mut bias = Vec::with_capacity(sizes.len() - 1);
        let mut at = 0;
        for w in sizes.windows(2) {
            weight.push(at);
            at += w[0] * w[1];
            bias.push(at);
            at += w[1];
        }
        let max_logvar = at;
        let min_logvar = at + k;
        Layout {
            sizes,
            activations: hidden.iter().map(|l| l.activation).collect(),
            decay,
            weight,
            bias,
            max_logvar,
            min_logvar,
            len: min_logvar + k,
        }
    }

    /// Number of weight matrices, `L + 1`.
    #[inline]
    pub fn n_layers(&self) -> usize {
        self.sizes.len() - 1
    }

    #[inline]
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }

    /// `k`, the number of predicted outputs (the head has `2k` rows).
    #[inline]
    pub fn output_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1] / 2
    }

    /// The widest layer, input and head included.
    pub fn max_width(&self) -> usize {
        self.sizes.iter().copied().max().unwrap_or(0)
    }

    /// `W_l` as a `n_{l+1} x n_l` view.
    #[inline]
    pub fn w<'a>(&self, theta: &'a [f64], l: usize) -> MatRef<'a, f64> {
        let (rows, cols) = (self.sizes[l + 1], self.sizes[l]);
        MatRef::from_column_major_slice(&theta[self.weight[l]..self.bias[l]], rows, cols)
    }

    #[inline]
    pub fn b<'a>(&self, theta: &'a [f64], l: usize) -> &'a [f64] {
        &theta[self.bias[l]..self.bias[l] + self.sizes[l + 1]]
    }

    /// Draws the weights (biases 0) and sets the log-variance bounds.
    pub fn init<R: Rng + ?Sized>(
        &self,
        init: Init,
        max_logvar: f64,
        min_logvar: f64,
        theta: &mut [f64],
        rng: &mut R,
    ) {
        theta.fill(0.0);
        for l in 0..self.n_layers() {
            let (fan_in, fan_out) = (self.sizes[l] as f64, self.sizes[l + 1] as f64);
            let feeds_relu = self.activations.get(l) == Some(&Activation::Relu);
            let he = match init {
                Init::He => true,
                Init::Xavier => false,
                Init::Auto => feeds_relu,
            };
            let std = if he {
                (2.0 / fan_in).sqrt()
            } else {
                (2.0 / (fan_in + fan_out)).sqrt()
            };
            for w in &mut theta[self.weight[l]..self.bias[l]] {
                let z: f64 = StandardNormal.sample(rng);
                *w = std * z;
            }
        }
        let k = self.output_dim();
        theta[self.max_logvar..self.max_logvar + k].fill(max_logvar);
        theta[self.min_logvar..self.min_logvar + k].fill(min_logvar);
    }

    /// `sum_l lambda_l / 2 ||W_l||^2`, and its gradient `lambda_l W_l` added to `grad`.
    pub fn weight_decay(&self, theta: &[f64], grad: &mut [f64]) -> f64 {
        let mut penalty = 0.0;
        for l in 0..self.n_layers() {
            let lambda = self.decay[l];
            if lambda == 0.0 {
                continue;
            }
            let range = self.weight[l]..self.bias[l];
            let mut sq = 0.0;
            for (g, &w) in grad[range.clone()].iter_mut().zip(&theta[range]) {
                sq += w * w;
                *g += lambda * w;
            }
            penalty += 0.5 * lambda * sq;
        }
        penalty
    }
}

/// Buffers of the forward and backward passes for batches of up to `capacity` samples.
///
/// A [`Pnn`](super::Pnn) keeps a pool of these behind a mutex for its `&self`
/// prediction methods; callers who predict from one thread in a hot loop can hold one
/// themselves ([`Pnn::workspace`](super::Pnn::workspace),
/// [`Pnn::predict_with`](super::Pnn::predict_with)). Buffers grow on the first use with a
/// larger batch and are reused afterwards: no allocation after warm-up.
#[derive(Default)]
pub struct Workspace {
    /// The widths the buffers were made for, and their batch capacity.
    sizes: Vec<usize>,
    capacity: usize,
    training: bool,
    /// Normalised inputs of a prediction batch (`d x capacity`).
    pub(crate) input: Vec<f64>,
    /// Activations `H_l` (`l = 1 ..= L`) and the head's raw outputs (last entry).
    pub(crate) act: Vec<Vec<f64>>,
    /// `h'_l(Z_l)` of each hidden layer (training only).
    pub(crate) deriv: Vec<Vec<f64>>,
    /// Gradient with respect to the current layer's pre-activations, and the next one's.
    pub(crate) grad_cur: Vec<f64>,
    pub(crate) grad_next: Vec<f64>,
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace")
            .field("sizes", &self.sizes)
            .field("capacity", &self.capacity)
            .field("training", &self.training)
            .finish_non_exhaustive()
    }
}

impl Workspace {
    /// Makes sure the buffers fit `cols` samples of `layout` (and the backward pass if
    /// `training`). Allocates only when they do not yet.
    pub(crate) fn ensure(&mut self, layout: &Layout, cols: usize, training: bool) {
        if self.sizes != layout.sizes {
            self.capacity = 0;
            self.training = false;
        }
        if self.capacity >= cols && (self.training || !training) {
            return;
        }
        let cap = cols.max(self.capacity);
        let training = training || self.training;
        self.sizes.clone_from(&layout.sizes);
        self.capacity = cap;
        self.training = training;
        self.input = vec![0.0; layout.input_dim() * cap];
        self.act = layout.sizes[1..]
            .iter()
            .map(|&n| vec![0.0; n * cap])
            .collect();
        if training {
            let hidden = &layout.sizes[1..layout.sizes.len() - 1];
            self.deriv = hidden.iter().map(|&n| vec![0.0; n * cap]).collect();
            self.grad_cur = vec![0.0; layout.max_width() * cap];
            self.grad_next = vec![0.0; layout.max_width() * cap];
        } else {
            self.deriv = Vec::new();
            self.grad_cur = Vec::new();
            self.grad_next = Vec::new();
        }
    }

    /// The batch size the buffers currently hold.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The head's raw outputs of the last forward pass (`2k x cols`).
    #[inline]
    pub(crate) fn output(&self) -> &[f64] {
        self.act.last().map(|v| v.as_slice()).unwrap_or(&[])
    }
}

#[inline]
fn view(a: &[f64], rows: usize, cols: usize) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(&a[..rows * cols], rows, cols)
}

#[inline]
fn view_mut(a: &mut [f64], rows: usize, cols: usize) -> MatMut<'_, f64> {
    MatMut::from_column_major_slice_mut(&mut a[..rows * cols], rows, cols)
}

/// The forward pass of `cols` samples (`input`: `d x cols`, column-major). The head's raw
/// outputs end in `ws.act[L]`; with `training`, the activation derivatives are kept for
/// [`backward`]. `ws` must have been [`ensure`](Workspace::ensure)d.
pub(crate) fn forward(
    layout: &Layout,
    theta: &[f64],
    input: &[f64],
    cols: usize,
    ws: &mut Workspace,
    training: bool,
) {
    let n_layers = layout.n_layers();
    for l in 0..n_layers {
        let (rows, inner) = (layout.sizes[l + 1], layout.sizes[l]);
        let (done, rest) = ws.act.split_at_mut(l);
        let prev: &[f64] = if l == 0 { input } else { &done[l - 1] };
        let out = &mut rest[0][..rows * cols];
        let b = layout.b(theta, l);
        for col in out.chunks_exact_mut(rows) {
            col.copy_from_slice(b);
        }
        matmul(
            view_mut(out, rows, cols),
            Accum::Add,
            layout.w(theta, l),
            view(prev, inner, cols),
            1.0,
            Par::Seq,
        );
        if l + 1 < n_layers {
            let act = layout.activations[l];
            if training {
                act.forward_with_derivative(out, &mut ws.deriv[l][..rows * cols]);
            } else {
                act.forward(out);
            }
        }
    }
}

/// The backward pass after a training [`forward`]: `ws.grad_cur` holds `dL/dO` (`2k x
/// cols`); writes `dL/dW_l` and `dL/db_l` into their places in `grad` (overwriting them).
pub(crate) fn backward(
    layout: &Layout,
    theta: &[f64],
    input: &[f64],
    cols: usize,
    ws: &mut Workspace,
    grad: &mut [f64],
) {
    for l in (0..layout.n_layers()).rev() {
        let (rows, inner) = (layout.sizes[l + 1], layout.sizes[l]);
        let prev: &[f64] = if l == 0 { input } else { &ws.act[l - 1] };
        {
            let dz = &ws.grad_cur[..rows * cols];
            let (gw, gb) = grad[layout.weight[l]..layout.bias[l] + rows].split_at_mut(rows * inner);
            matmul(
                view_mut(gw, rows, inner),
                Accum::Replace,
                view(dz, rows, cols),
                view(prev, inner, cols).transpose(),
                1.0,
                Par::Seq,
            );
            gb.fill(0.0);
            for col in dz.chunks_exact(rows) {
                for (g, d) in gb.iter_mut().zip(col) {
                    *g += d;
                }
            }
        }
        if l > 0 {
            matmul(
                view_mut(&mut ws.grad_next, inner, cols),
                Accum::Replace,
                layout.w(theta, l).transpose(),
                view(&ws.grad_cur, rows, cols),
                1.0,
                Par::Seq,
            );
            let next = &mut ws.grad_next[..inner * cols];
            for (g, d) in next.iter_mut().zip(&ws.deriv[l - 1][..inner * cols]) {
                *g *= d;
            }
            std::mem::swap(&mut ws.grad_cur, &mut ws.grad_next);
        }
    }
}
