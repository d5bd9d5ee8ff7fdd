//! Datasets of input-target pairs, the training data of learned models.
//!
//! A [`Dataset`] holds `n` rows of inputs (each `input_dim` long) and targets (each
//! `output_dim` long), stored row-major in two flat vectors. For a dynamics model the
//! input is `(s, a)` concatenated and the target is `s'` or the change `s' - s`.
//! Construction checks every number: a NaN or an infinity is an error, not a silent
//! poison of a later fit.
//!
//! ```
//! use mbrl_core::data::Dataset;
//!
//! // Two rows of (s, a) -> s'.
//! let data = Dataset::new(vec![0.0, 1.0, 1.0, -1.0], vec![0.55, 0.40], 2, 1).unwrap();
//! assert_eq!(data.len(), 2);
//! assert_eq!(data.input(1), &[1.0, -1.0]);
//! assert_eq!(data.target(0), &[0.55]);
//! assert!(Dataset::new(vec![f64::NAN, 1.0], vec![0.0], 2, 1).is_err());
//! ```

use rand::{Rng, RngExt};

use crate::error::{Error, Result, check_all_finite, check_at_least, check_dim};

/// Rows of `(input, target)` pairs, row-major, all finite.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Dataset {
    inputs: Vec<f64>,
    targets: Vec<f64>,
    input_dim: usize,
    output_dim: usize,
}

impl Dataset {
    /// A dataset from flat row-major inputs (`n x input_dim`) and targets
    /// (`n x output_dim`).
    ///
    /// # Errors
    /// A dimension of 0, lengths that are not whole rows or disagree on `n`, or a
    /// non-finite value.
    pub fn new(
        inputs: Vec<f64>,
        targets: Vec<f64>,
        input_dim: usize,
        output_dim: usize,
    ) -> Result<Self> {
        check_at_least("input_dim", input_dim, 1)?;
        check_at_least("output_dim", output_dim, 1)?;
        if !inputs.len().is_multiple_of(input_dim) {
            return Err(Error::invalid(
                "inputs",
                format!("a slice of length {}", inputs.len()),
                format!("length must be a multiple of input_dim = {input_dim}"),
            ));
        }
        let n = inputs.len() / input_dim;
        check_dim("targets", n * output_dim, targets.len())?;
        check_all_finite("inputs", &inputs)?;
        check_all_finite("targets", &targets)?;
        Ok(Dataset {
            inputs,
            targets,
            input_dim,
            output_dim,
        })
    }

    /// An empty dataset of the given dimensions, to [`push`](Dataset::push) rows into.
    ///
    /// # Errors
    /// A dimension of 0.
    pub fn with_dims(input_dim: usize, output_dim: usize) -> Result<Self> {
        Dataset::new(Vec::new(), Vec::new(), input_dim, output_dim)
    }

    /// Appends one row.
    ///
    /// # Errors
    /// Wrong lengths or non-finite values; the dataset is unchanged then.
    pub fn push(&mut self, input: &[f64], target: &[f64]) -> Result<()> {
        check_dim("input", self.input_dim, input.len())?;
        check_dim("target", self.output_dim, target.len())?;
        check_all_finite("input", input)?;
        check_all_finite("target", target)?;
        self.inputs.extend_from_slice(input);
        self.targets.extend_from_slice(target);
        Ok(())
    }

    /// Appends every row of `other`.
    ///
    /// # Errors
    /// Dimensions that differ.
    pub fn extend(&mut self, other: &Dataset) -> Result<()> {
        check_dim("input_dim", self.input_dim, other.input_dim)?;
        check_dim("output_dim", self.output_dim, other.output_dim)?;
        self.inputs.extend_from_slice(&other.inputs);
        self.targets.extend_from_slice(&other.targets);
        Ok(())
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.inputs.len().checked_div(self.input_dim).unwrap_or(0)
    }

    /// `true` if there are no rows.
    pub fn is_empty(&self) -> bool {
        self.inputs.is_empty()
    }

    /// The length of an input row.
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// The length of a target row.
    pub fn output_dim(&self) -> usize {
        self.output_dim
    }

    /// Input row `i`.
    #[inline]
    pub fn input(&self, i: usize) -> &[f64] {
        &self.inputs[i * self.input_dim..(i + 1) * self.input_dim]
    }

    /// Target row `i`.
    #[inline]
    pub fn target(&self, i: usize) -> &[f64] {
        &self.targets[i * self.output_dim..(i + 1) * self.output_dim]
    }

    /// All inputs, row-major `len() x input_dim()`.
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// All targets, row-major `len() x output_dim()`.
    pub fn targets(&self) -> &[f64] {
        &self.targets
    }

    /// The rows at `indices` (repetitions allowed), in that order.
    ///
    /// # Errors
    /// An index out of range.
    pub fn select(&self, indices: &[usize]) -> Result<Dataset> {
        let n = self.len();
        if let Some(&bad) = indices.iter().find(|&&i| i >= n) {
            return Err(Error::invalid(
                "indices",
                bad,
                format!("row index out of range for a dataset of {n} rows"),
            ));
        }
        let mut inputs = Vec::with_capacity(indices.len() * self.input_dim);
        let mut targets = Vec::with_capacity(indices.len() * self.output_dim);
        for &i in indices {
            inputs.extend_from_slice(self.input(i));
            targets.extend_from_slice(self.target(i));
        }
        Ok(Dataset {
            inputs,
            targets,
            input_dim: self.input_dim,
            output_dim: self.output_dim,
        })
    }

    /// A bootstrap resample: `len()` rows drawn uniformly with replacement.
    ///
    /// # Errors
    /// An empty dataset.
    pub fn bootstrap<R: Rng + ?Sized>(&self, rng: &mut R) -> Result<Dataset> {
        let n = self.len();
        if n == 0 {
            return Err(Error::Empty { name: "dataset" });
        }
        let indices: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
        self.select(&indices)
    }

    /// Splits into `(first, rest)` where `first` holds the rows at the first
    /// `round(fraction * len)` positions of a random permutation (a train / validation
    /// split).
    ///
    /// # Errors
    /// `fraction` outside `[0, 1]`.
    pub fn split<R: Rng + ?Sized>(&self, fraction: f64, rng: &mut R) -> Result<(Dataset, Dataset)> {
        crate::error::check_unit_interval("fraction", fraction)?;
        let n = self.len();
        let mut order: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        let k = (fraction * n as f64).round() as usize;
        Ok((self.select(&order[..k])?, self.select(&order[k..])?))
    }

    /// Per-column mean and standard deviation of the inputs and of the targets (population
    /// std; a constant column has std 0). The statistics models use to normalise.
    pub fn column_stats(&self) -> ColumnStats {
        ColumnStats {
            input: Moments::of_rows(&self.inputs, self.input_dim),
            target: Moments::of_rows(&self.targets, self.output_dim),
        }
    }
}

/// Per-column mean and standard deviation of row-major data.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Moments {
    /// Column means.
    pub mean: Vec<f64>,
    /// Column standard deviations (population, divided by `n`).
    pub std: Vec<f64>,
}

impl Moments {
    /// The moments of the columns of `data` (`rows x dim`, row-major). Empty data gives
    /// means 0 and std 0.
    pub fn of_rows(data: &[f64], dim: usize) -> Moments {
        let mut mean = vec![0.0; dim];
        let mut std = vec![0.0; dim];
        if dim == 0 || data.is_empty() {
            return Moments { mean, std };
        }
        let n = (data.len() / dim) as f64;
        for row in data.chunks_exact(dim) {
            for (m, x) in mean.iter_mut().zip(row) {
                *m += x;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        for row in data.chunks_exact(dim) {
            for ((s, x), m) in std.iter_mut().zip(row).zip(&mean) {
                *s += (x - m) * (x - m);
            }
        }
        std.iter_mut().for_each(|s| *s = (*s / n).sqrt());
        Moments { mean, std }
    }
}

/// Column statistics of a [`Dataset`]'s inputs and targets.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ColumnStats {
    /// Moments of the input columns.
    pub input: Moments,
    /// Moments of the target columns.
    pub target: Moments,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seed::rng_from_seed;

    fn sample() -> Dataset {
        Dataset::new(
            vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            vec![10.0, 20.0, 30.0],
            2,
            1,
        )
        .unwrap()
    }

    #[test]
    fn construction_checks_shapes_and_values() {
        assert!(Dataset::new(vec![1.0, 2.0, 3.0], vec![1.0], 2, 1).is_err());
        assert!(Dataset::new(vec![1.0, 2.0], vec![1.0, 2.0], 2, 1).is_err());
        assert!(Dataset::new(vec![1.0], vec![1.0], 0, 1).is_err());
        let err = Dataset::new(vec![1.0, f64::INFINITY], vec![1.0], 2, 1).unwrap_err();
        assert!(err.to_string().contains("`inputs` at index 1"), "{err}");
        let mut d = sample();
        assert!(d.push(&[1.0], &[1.0]).is_err());
        assert!(d.push(&[1.0, f64::NAN], &[1.0]).is_err());
        assert_eq!(d.len(), 3);
        d.push(&[7.0, 8.0], &[40.0]).unwrap();
        assert_eq!(d.len(), 4);
        assert_eq!(d.target(3), &[40.0]);
    }

    #[test]
    fn select_bootstrap_split_keep_rows_intact() {
        let d = sample();
        let s = d.select(&[2, 0, 2]).unwrap();
        assert_eq!(s.inputs(), &[5.0, 6.0, 1.0, 2.0, 5.0, 6.0]);
        assert_eq!(s.targets(), &[30.0, 10.0, 30.0]);
        assert!(d.select(&[3]).is_err());
        let mut rng = rng_from_seed(5);
        let b = d.bootstrap(&mut rng).unwrap();
        assert_eq!(b.len(), 3);
        for i in 0..3 {
            // Every resampled row is one of the original rows, whole.
            assert_eq!(b.target(i)[0], 10.0 * (b.input(i)[0] + 1.0) / 2.0);
        }
        let (a, rest) = d.split(2.0 / 3.0, &mut rng).unwrap();
        assert_eq!((a.len(), rest.len()), (2, 1));
        assert!(
            Dataset::with_dims(1, 1)
                .unwrap()
                .bootstrap(&mut rng)
                .is_err()
        );
    }

    #[test]
    fn column_moments() {
        let st = sample().column_stats();
        assert_eq!(st.input.mean, vec![3.0, 4.0]);
        approx::assert_abs_diff_eq!(st.input.std[0], (8.0f64 / 3.0).sqrt(), epsilon = 1e-12);
        assert_eq!(st.target.mean, vec![20.0]);
    }
}
