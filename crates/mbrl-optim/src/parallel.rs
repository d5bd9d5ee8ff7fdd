//! Parallel evaluation of population costs: the [`Parallel`] objective wrapper.
//!
//! Every population method of this crate (CEM, the genetic algorithm, CMA-ES) evaluates
//! a generation through [`Objective::cost_batch`] (via
//! [`ask_tell_iteration`](mbrl_core::optim::ask_tell_iteration)). Wrapping the objective
//! in [`Parallel`] makes `cost_batch` evaluate the rows of the population with rayon
//! when the crate's `parallel` feature is on; without the feature it evaluates them in
//! order, so code that uses the wrapper compiles either way.
//!
//! **Same results.** Only cost evaluation is split between threads; sampling, ranking
//! and the update stay on the caller's thread with the caller's generator. Each row's
//! cost is written to its own slot, so the costs (and therefore every later draw and
//! update) are bitwise the same as without the wrapper, for any number of threads, as
//! long as the objective itself is deterministic. An objective that draws random numbers
//! should derive one seed per row from the caller's generator before the batch
//! ([`mbrl_core::seed::task_seeds`]), never share a generator across rows.
//!
//! Parallelism pays when one cost is expensive (a model rollout, a simulation); for a
//! cost of a few nanoseconds the thread hand-off costs more than it saves. Use
//! [`Parallel::with_min_len`] to hand each thread at least that many rows.
//!
//! ```
//! use mbrl_core::optim::Objective;
//! use mbrl_optim::Parallel;
//! use mbrl_optim::test_functions::Sphere;
//!
//! let f = Parallel::new(Sphere::new(2).unwrap());
//! let xs = [1.0, 2.0, 3.0, 4.0, 0.0, 0.0];
//! let mut costs = [0.0; 3];
//! f.cost_batch(&xs, &mut costs);
//! assert_eq!(costs, [5.0, 25.0, 0.0]);
//! ```

use mbrl_core::optim::{Gradient, Objective};

/// An [`Objective`] whose [`cost_batch`](Objective::cost_batch) evaluates rows in
/// parallel (rayon) when the `parallel` feature is on; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Parallel<O> {
    inner: O,
    min_len: usize,
}

impl<O> Parallel<O> {
    /// Wraps `inner`, handing each rayon task at least one row.
    pub fn new(inner: O) -> Self {
        Parallel { inner, min_len: 1 }
    }

    /// Hands each rayon task at least `min_len` rows (0 counts as 1).
    pub fn with_min_len(mut self, min_len: usize) -> Self {
        self.min_len = min_len.max(1);
        self
    }

    /// The wrapped objective.
    pub fn inner(&self) -> &O {
        &self.inner
    }

    /// Unwraps the objective.
    pub fn into_inner(self) -> O {
        self.inner
    }
}

impl<O: Objective + Sync> Objective for Parallel<O> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    fn cost(&self, x: &[f64]) -> f64 {
        self.inner.cost(x)
    }

    fn cost_batch(&self, xs: &[f64], costs: &mut [f64]) {
        let d = self.inner.dim();
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            if d > 0 {
                xs.par_chunks_exact(d)
                    .zip(costs.par_iter_mut())
                    .with_min_len(self.min_len)
                    .for_each(|(x, c)| *c = self.inner.cost(x));
            }
        }
        #[cfg(not(feature = "parallel"))]
        {
            let _ = self.min_len;
            if d > 0 {
                for (x, c) in xs.chunks_exact(d).zip(costs.iter_mut()) {
                    *c = self.inner.cost(x);
                }
            }
        }
    }
}

impl<O: Gradient + Sync> Gradient for Parallel<O> {
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        self.inner.gradient(x, grad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbrl_core::optim::from_fn;

    #[test]
    fn batch_costs_equal_row_costs_bitwise() {
        let f = from_fn(3, |x: &[f64]| (x[0] * 1.1).sin() + x[1].exp() * x[2]);
        let xs: Vec<f64> = (0..300).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut seq = vec![0.0; 100];
        let mut par = vec![0.0; 100];
        f.cost_batch(&xs, &mut seq);
        Parallel::new(&f).with_min_len(7).cost_batch(&xs, &mut par);
        assert_eq!(seq, par);
        assert!(seq.iter().all(|c| c.is_finite()));
    }
}
