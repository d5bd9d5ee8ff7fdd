//! Per-column standardisation of inputs and targets, shared by every model of the crate.
//!
//! A [`Standardizer`] learns each column's mean `m_j` and standard deviation `s_j` and maps
//! `z = (x - m) / s`; a constant column (`s_j = 0`) keeps `s_j = 1`, so it is centred but
//! never divided by zero. Predictions come back through [`Standardizer::restore_mean`]
//! (`x = m + s z`) and [`Standardizer::restore_variance`] (`var_x = s^2 var_z`).
//!
//! ```
//! use mbrl_uncertainty::normalize::Standardizer;
//!
//! // Two columns: the second is constant.
//! let rows = [1.0, 5.0, 3.0, 5.0];
//! let st = Standardizer::fit(&rows, 2);
//! let mut z = rows.to_vec();
//! st.apply(&mut z);
//! assert_eq!(z, vec![-1.0, 0.0, 1.0, 0.0]);
//! st.restore_mean(&mut z);
//! assert_eq!(z, rows.to_vec());
//! ```

use mbrl_core::data::Moments;

/// Column means and scales of row-major data; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Standardizer {
    mean: Vec<f64>,
    scale: Vec<f64>,
}

impl Standardizer {
    /// The identity map on `dim` columns (mean 0, scale 1).
    pub fn identity(dim: usize) -> Self {
        Standardizer {
            mean: vec![0.0; dim],
            scale: vec![1.0; dim],
        }
    }

    /// The standardiser of the columns of `rows` (`n x dim`, row-major): population
    /// standard deviations; a scale that is zero, not finite or below `1e-300` becomes 1.
    pub fn fit(rows: &[f64], dim: usize) -> Self {
        let m = Moments::of_rows(rows, dim);
        let scale = m
            .std
            .iter()
            .map(|&s| if s.is_finite() && s > 1e-300 { s } else { 1.0 })
            .collect();
        Standardizer {
            mean: m.mean,
            scale,
        }
    }

    /// The number of columns.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Column means.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Column scales (standard deviations, 1 for constant columns).
    pub fn scale(&self) -> &[f64] {
        &self.scale
    }

    /// `true` if the map is the identity.
    pub fn is_identity(&self) -> bool {
        self.mean.iter().all(|&m| m == 0.0) && self.scale.iter().all(|&s| s == 1.0)
    }

    /// Standardises `rows` in place: `z = (x - m) / s`, column by column.
    pub fn apply(&self, rows: &mut [f64]) {
        let d = self.dim();
        if d == 0 {
            return;
        }
        for row in rows.chunks_exact_mut(d) {
            for ((x, m), s) in row.iter_mut().zip(&self.mean).zip(&self.scale) {
                *x = (*x - m) / s;
            }
        }
    }

    /// Maps standardised means back in place: `x = m + s z`.
    pub fn restore_mean(&self, rows: &mut [f64]) {
        let d = self.dim();
        if d == 0 {
            return;
        }
        for row in rows.chunks_exact_mut(d) {
            for ((x, m), s) in row.iter_mut().zip(&self.mean).zip(&self.scale) {
                *x = m + s * *x;
            }
        }
    }

    /// Maps standardised variances back in place: `var_x = s^2 var_z`.
    pub fn restore_variance(&self, rows: &mut [f64]) {
        let d = self.dim();
        if d == 0 {
            return;
        }
        for row in rows.chunks_exact_mut(d) {
            for (v, s) in row.iter_mut().zip(&self.scale) {
                *v *= s * s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standardised_columns_have_zero_mean_and_unit_std() {
        let rows: Vec<f64> = (0..20)
            .flat_map(|i| [i as f64, 3.0 * i as f64 - 7.0])
            .collect();
        let st = Standardizer::fit(&rows, 2);
        let mut z = rows.clone();
        st.apply(&mut z);
        let m = Moments::of_rows(&z, 2);
        for j in 0..2 {
            assert!(m.mean[j].abs() < 1e-12);
            assert!((m.std[j] - 1.0).abs() < 1e-12);
        }
        let mut v = vec![1.0, 1.0];
        st.restore_variance(&mut v);
        assert!((v[1] / v[0] - 9.0).abs() < 1e-9);
        assert!(!st.is_identity());
        assert!(Standardizer::identity(3).is_identity());
    }
}
