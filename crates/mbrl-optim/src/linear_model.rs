//! A linear (affine) model with several outputs, and its squared loss over a dataset.
//!
//! With features `x in R^d` and outputs `y in R^m` the model is
//!
//! ```text
//!     y_j = b_j + sum_k W_jk x_k,        j = 1..m,
//! ```
//!
//! i.e. `y = W [1, x]` with `W` of shape `m x (d + 1)`. Its parameters `theta` are the
//! rows of `W` one after the other, each intercept first:
//! `theta = (b_1, W_11, ..., W_1d, b_2, W_21, ...)`, `m (d + 1)` numbers. For a
//! one-dimensional transition model `s' = w0 + w1 s + w2 a` (features `(s, a)`, one
//! output) this is `theta = (w0, w1, w2)`.
//!
//! Its squared loss over a [`Dataset`] of `n` rows `(x_i, y_i)` is the sum
//!
//! ```text
//!     L(theta) = sum_i sum_j r_ij^2,     r_ij = b_j + W_j . x_i - y_ij,
//!     dL/db_j = 2 sum_i r_ij,            dL/dW_jk = 2 sum_i r_ij x_ik,
//! ```
//!
//! (no factor 1/2), a [`FiniteSum`] over the rows, which is what [`Sgd`](crate::Sgd)
//! minimises. The loss is also an [`Objective`] and a [`Gradient`] over the whole
//! dataset, so a population method or a quasi-Newton method can fit it too.
//!
//! ```
//! use mbrl_core::data::Dataset;
//! use mbrl_core::optim::{minimize, Stop};
//! use mbrl_optim::{LearningRate, LinearModel, Sgd, SgdConfig};
//!
//! // s' = 0.1 + s + 0.5 a, observed exactly at four (s, a) pairs.
//! let inputs = vec![0.0, 1.0, 1.0, -1.0, 2.0, 1.0, -1.0, -1.0];
//! let targets: Vec<f64> = inputs.chunks(2).map(|x| 0.1 + x[0] + 0.5 * x[1]).collect();
//! let data = Dataset::new(inputs, targets, 2, 1).unwrap();
//!
//! let loss = LinearModel::squared_loss(&data);
//! let config = SgdConfig { learning_rate: LearningRate::Constant(0.1), ..SgdConfig::default() };
//! let mut sgd = Sgd::new(config, &[0.0; 3]).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let report = minimize(&mut sgd, &loss, &Stop::new().max_iterations(500), &mut rng).unwrap();
//!
//! let model = LinearModel::from_params(2, 1, report.solution).unwrap();
//! assert!((model.predict(&[3.0, 1.0]).unwrap()[0] - 3.6).abs() < 1e-6);
//! ```

use mbrl_core::data::Dataset;
use mbrl_core::error::{Result, check_all_finite, check_at_least, check_dim};
use mbrl_core::optim::{FiniteSum, Gradient, Objective};

/// `y = W [1, x]`: an affine map from `n_features` inputs to `n_outputs` outputs; see the
/// [module docs](self) for the layout of the parameters.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearModel {
    params: Vec<f64>,
    n_features: usize,
    n_outputs: usize,
}

impl LinearModel {
    /// The model with every parameter 0.
    ///
    /// # Errors
    /// `n_outputs == 0`.
    pub fn zeros(n_features: usize, n_outputs: usize) -> Result<Self> {
        check_at_least("n_outputs", n_outputs, 1)?;
        Ok(LinearModel {
            params: vec![0.0; n_outputs * (n_features + 1)],
            n_features,
            n_outputs,
        })
    }

    /// The model with parameters `params` (`n_outputs * (n_features + 1)` of them, each
    /// output's intercept first).
    ///
    /// # Errors
    /// `n_outputs == 0`, the wrong number of parameters, or a non-finite one.
    pub fn from_params(n_features: usize, n_outputs: usize, params: Vec<f64>) -> Result<Self> {
        check_at_least("n_outputs", n_outputs, 1)?;
        check_dim("params", n_outputs * (n_features + 1), params.len())?;
        check_all_finite("params", &params)?;
        Ok(LinearModel {
            params,
            n_features,
            n_outputs,
        })
    }

    /// The number of parameters of a model with these dimensions, `m (d + 1)`.
    pub fn n_params_for(n_features: usize, n_outputs: usize) -> usize {
        n_outputs * (n_features + 1)
    }

    /// The number of input features `d`.
    pub fn n_features(&self) -> usize {
        self.n_features
    }

    /// The number of outputs `m`.
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }

    /// The parameters, row by row of `W`, intercepts first.
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// Replaces the parameters.
    ///
    /// # Errors
    /// The wrong number of parameters or a non-finite one; the model is unchanged then.
    pub fn set_params(&mut self, params: &[f64]) -> Result<()> {
        check_dim("params", self.params.len(), params.len())?;
        check_all_finite("params", params)?;
        self.params.copy_from_slice(params);
        Ok(())
    }

    /// The intercept `b_j` of output `j`.
    pub fn intercept(&self, j: usize) -> f64 {
        self.params[j * (self.n_features + 1)]
    }

    /// The weights `W_j.` of output `j` (without the intercept).
    pub fn weights(&self, j: usize) -> &[f64] {
        let row = j * (self.n_features + 1);
        &self.params[row + 1..row + 1 + self.n_features]
    }

    /// Writes the prediction for one input row `x` into `y` (`n_outputs` long). No
    /// allocation.
    ///
    /// # Errors
    /// Slices of the wrong length.
    pub fn predict_into(&self, x: &[f64], y: &mut [f64]) -> Result<()> {
        check_dim("x", self.n_features, x.len())?;
        check_dim("y", self.n_outputs, y.len())?;
        predict_row(&self.params, self.n_features, x, y);
        Ok(())
    }

    /// The prediction for one input row `x`.
    ///
    /// # Errors
    /// `x` of the wrong length.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut y = vec![0.0; self.n_outputs];
        self.predict_into(x, &mut y)?;
        Ok(y)
    }

    /// The squared loss of a linear model over `data`, a [`FiniteSum`] over its rows
    /// with `output_dim (input_dim + 1)` parameters.
    pub fn squared_loss(data: &Dataset) -> SquaredLoss<'_> {
        SquaredLoss { data }
    }
}

/// `y = W [1, x]` for parameters laid out as in the module docs.
#[inline]
fn predict_row(params: &[f64], d: usize, x: &[f64], y: &mut [f64]) {
    for (yj, row) in y.iter_mut().zip(params.chunks_exact(d + 1)) {
        let mut acc = row[0];
        for (w, xk) in row[1..].iter().zip(x) {
            acc += w * xk;
        }
        *yj = acc;
    }
}

/// The squared loss `L(theta) = sum_i ||W [1, x_i] - y_i||^2` of a [`LinearModel`] over a
/// [`Dataset`] (see the [module docs](self)). Made by [`LinearModel::squared_loss`].
#[derive(Debug, Clone, Copy)]
pub struct SquaredLoss<'a> {
    data: &'a Dataset,
}

impl SquaredLoss<'_> {
    /// The dataset.
    pub fn data(&self) -> &Dataset {
        self.data
    }

    /// The loss over all rows, `L(theta)`.
    ///
    /// # Errors
    /// `theta` of the wrong length.
    pub fn value(&self, theta: &[f64]) -> Result<f64> {
        check_dim("theta", FiniteSum::dim(self), theta.len())?;
        Ok(self.sum_over(theta, 0..self.data.len(), None))
    }

    /// The residuals `W [1, x_i] - y_i` of every row (`n x m`, row-major).
    ///
    /// # Errors
    /// `theta` of the wrong length.
    pub fn residuals(&self, theta: &[f64]) -> Result<Vec<f64>> {
        check_dim("theta", FiniteSum::dim(self), theta.len())?;
        let (d, m) = (self.data.input_dim(), self.data.output_dim());
        let mut out = vec![0.0; self.data.len() * m];
        for (i, r) in out.chunks_exact_mut(m).enumerate() {
            predict_row(theta, d, self.data.input(i), r);
            for (rj, yj) in r.iter_mut().zip(self.data.target(i)) {
                *rj -= yj;
            }
        }
        Ok(out)
    }

    /// The loss over `rows`, and its gradient into `grad` (overwritten) when given.
    #[inline]
    fn sum_over(
        &self,
        theta: &[f64],
        rows: impl Iterator<Item = usize>,
        mut grad: Option<&mut [f64]>,
    ) -> f64 {
        let d = self.data.input_dim();
        if let Some(g) = grad.as_deref_mut() {
            g.fill(0.0);
        }
        let mut loss = 0.0;
        for i in rows {
            let x = self.data.input(i);
            for ((row, yj), j) in theta.chunks_exact(d + 1).zip(self.data.target(i)).zip(0..) {
                let mut r = row[0] - yj;
                for (w, xk) in row[1..].iter().zip(x) {
                    r += w * xk;
                }
                loss += r * r;
                if let Some(g) = grad.as_deref_mut() {
                    let gr = &mut g[j * (d + 1)..(j + 1) * (d + 1)];
                    let two_r = 2.0 * r;
                    gr[0] += two_r;
                    for (gk, xk) in gr[1..].iter_mut().zip(x) {
                        *gk += two_r * xk;
                    }
                }
            }
        }
        loss
    }
}

impl FiniteSum for SquaredLoss<'_> {
    fn dim(&self) -> usize {
        self.data.output_dim() * (self.data.input_dim() + 1)
    }

    fn n_samples(&self) -> usize {
        self.data.len()
    }

    fn batch_gradient(&self, theta: &[f64], batch: &[usize], grad: &mut [f64]) -> f64 {
        self.sum_over(theta, batch.iter().copied(), Some(grad))
    }
}

impl Objective for SquaredLoss<'_> {
    fn dim(&self) -> usize {
        FiniteSum::dim(self)
    }

    fn cost(&self, theta: &[f64]) -> f64 {
        self.sum_over(theta, 0..self.data.len(), None)
    }
}

impl Gradient for SquaredLoss<'_> {
    fn gradient(&self, theta: &[f64], grad: &mut [f64]) -> f64 {
        self.sum_over(theta, 0..self.data.len(), Some(grad))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn worked_data() -> Dataset {
        // (s = 0, a = +1, s' = 0.55), (s = 1, a = -1, s' = 0.40)
        Dataset::new(vec![0.0, 1.0, 1.0, -1.0], vec![0.55, 0.40], 2, 1).unwrap()
    }

    #[test]
    fn loss_and_gradient_of_the_worked_example() {
        let data = worked_data();
        let loss = LinearModel::squared_loss(&data);
        let theta = [0.2, 0.9, 0.3];
        // Predictions 0.5 and 0.8: residuals -0.05 and 0.4.
        let mut g = [0.0; 3];
        let l = loss.batch_gradient(&theta, &[0, 1], &mut g);
        assert_abs_diff_eq!(l, 0.05f64.powi(2) + 0.4f64.powi(2), epsilon = 1e-15);
        assert_abs_diff_eq!(g[0], 0.7, epsilon = 1e-15);
        assert_abs_diff_eq!(g[1], 0.8, epsilon = 1e-15);
        assert_abs_diff_eq!(g[2], -0.9, epsilon = 1e-15);
        assert_abs_diff_eq!(loss.value(&theta).unwrap(), l, epsilon = 1e-15);
        let r = loss.residuals(&theta).unwrap();
        assert_abs_diff_eq!(r[0], -0.05, epsilon = 1e-15);
        assert_abs_diff_eq!(r[1], 0.4, epsilon = 1e-15);
    }

    #[test]
    fn several_outputs_gradient_matches_central_differences() {
        let inputs: Vec<f64> = (0..12).map(|i| (i as f64 * 0.7).sin()).collect();
        let targets: Vec<f64> = (0..8).map(|i| (i as f64 * 1.3).cos()).collect();
        let data = Dataset::new(inputs, targets, 3, 2).unwrap();
        let loss = LinearModel::squared_loss(&data);
        assert_eq!(FiniteSum::dim(&loss), 8);
        let theta: Vec<f64> = (0..8).map(|i| 0.1 * i as f64 - 0.3).collect();
        let mut g = vec![0.0; 8];
        let batch = [0, 2, 2, 3];
        let l = loss.batch_gradient(&theta, &batch, &mut g);
        let h = 1e-6;
        for k in 0..8 {
            let mut tp = theta.clone();
            let mut tm = theta.clone();
            tp[k] += h;
            tm[k] -= h;
            let mut scratch = vec![0.0; 8];
            let fd = (loss.batch_gradient(&tp, &batch, &mut scratch)
                - loss.batch_gradient(&tm, &batch, &mut scratch))
                / (2.0 * h);
            assert_abs_diff_eq!(g[k], fd, epsilon = 1e-6);
        }
        assert!(l > 0.0);
        // The model predicts what the residuals say.
        let model = LinearModel::from_params(3, 2, theta.clone()).unwrap();
        let y = model.predict(data.input(1)).unwrap();
        let r = loss.residuals(&theta).unwrap();
        assert_abs_diff_eq!(y[0] - data.target(1)[0], r[2], epsilon = 1e-15);
        assert_abs_diff_eq!(y[1] - data.target(1)[1], r[3], epsilon = 1e-15);
        assert_eq!(model.intercept(1), theta[4]);
        assert_eq!(model.weights(1), &theta[5..8]);
    }

    #[test]
    fn bad_shapes_are_errors() {
        assert!(LinearModel::zeros(2, 0).is_err());
        let e = LinearModel::from_params(2, 1, vec![0.0; 4]).unwrap_err();
        assert!(e.to_string().contains("`params`"), "{e}");
        assert!(LinearModel::from_params(1, 1, vec![0.0, f64::NAN]).is_err());
        let m = LinearModel::zeros(2, 1).unwrap();
        assert!(m.predict(&[1.0]).is_err());
        let data = worked_data();
        assert!(LinearModel::squared_loss(&data).value(&[0.0; 2]).is_err());
    }
}
