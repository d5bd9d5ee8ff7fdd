//! Continuous control: dynamics `x_{t+1} = f(x_t, u_t)`, costs, and action bounds.
//!
//! States and actions are `&[f64]` slices of fixed dimensions ([`Dynamics::state_dim`],
//! [`Dynamics::action_dim`]); stepping writes into a buffer the caller owns, so a planner
//! that rolls out thousands of candidate sequences allocates nothing per step.
//!
//! Control *minimises* a cost `J = sum_{t<T} c(x_t, u_t) + c_T(x_T)` ([`Cost`]); a reward
//! is a negative cost. [`QuadraticCost`] is `x'Qx + u'Ru` (with an optional terminal
//! `x'Q_f x`), the cost of linear-quadratic regulation.
//!
//! Stochastic and learned models implement [`SampledDynamics`]: besides the mean step
//! they sample a next state, optionally from one member of an ensemble (the trajectory
//! sampling of PETS keeps one member per particle).
//!
//! ```
//! use mbrl_core::control::{Cost, Dynamics, QuadraticCost};
//!
//! /// x' = x + u (one dimension).
//! struct Integrator;
//! impl Dynamics for Integrator {
//!     fn state_dim(&self) -> usize { 1 }
//!     fn action_dim(&self) -> usize { 1 }
//!     fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) { next[0] = x[0] + u[0]; }
//! }
//!
//! let cost = QuadraticCost::new(vec![1.0], vec![0.5], None).unwrap();
//! let mut next = [0.0];
//! Integrator.step(&[2.0], &[-1.0], &mut next);
//! assert_eq!(next, [1.0]);
//! assert_eq!(cost.stage_cost(&[2.0], &[-1.0]), 4.0 + 0.5);
//! ```

use rand::Rng;

use crate::error::{Error, Result, check_all_finite, check_dim};

/// A box `lower <= u <= upper`, per coordinate.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Bounds {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Bounds {
    /// A box from its corners.
    ///
    /// # Errors
    /// Lengths that differ, NaN bounds, or `lower[i] > upper[i]` (the message names the
    /// coordinate and both values). Infinite bounds are allowed (an unbounded side).
    ///
    /// ```
    /// use mbrl_core::control::Bounds;
    /// let b = Bounds::new(vec![-1.0], vec![1.0]).unwrap();
    /// assert_eq!(b.clip_value(0, 3.0), 1.0);
    /// assert!(Bounds::new(vec![1.0], vec![-1.0]).is_err());
    /// ```
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Result<Self> {
        check_dim("upper", lower.len(), upper.len())?;
        for (i, (&lo, &hi)) in lower.iter().zip(&upper).enumerate() {
            if lo.is_nan() || hi.is_nan() {
                return Err(Error::invalid(
                    "bounds",
                    format!("[{lo}, {hi}] at coordinate {i}"),
                    "bounds must not be NaN",
                ));
            }
            if lo > hi {
                return Err(Error::invalid(
                    "lower",
                    lo,
                    format!("lower bound above upper bound {hi} at coordinate {i}"),
                ));
            }
        }
        Ok(Bounds { lower, upper })
    }

    /// The same interval `[lower, upper]` for each of `dim` coordinates.
    ///
    /// # Errors
    /// As [`Bounds::new`].
    pub fn uniform(dim: usize, lower: f64, upper: f64) -> Result<Self> {
        Bounds::new(vec![lower; dim], vec![upper; dim])
    }

    /// The number of coordinates.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// The lower corner.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// The upper corner.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// Clips coordinate `i` of a value into the box.
    #[inline]
    pub fn clip_value(&self, i: usize, value: f64) -> f64 {
        value.clamp(self.lower[i], self.upper[i])
    }

    /// Clips `x` into the box in place; `x` may be a multiple of `dim()` long (a sequence
    /// of actions), each block clipped by the same box.
    #[inline]
    pub fn clip(&self, x: &mut [f64]) {
        let d = self.dim();
        for block in x.chunks_mut(d) {
            for ((v, &lo), &hi) in block.iter_mut().zip(&self.lower).zip(&self.upper) {
                *v = v.clamp(lo, hi);
            }
        }
    }

    /// `true` if every coordinate of `x` lies in the box.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .all(|(v, (lo, hi))| *lo <= *v && *v <= *hi)
    }

    /// This box repeated `times` times: the bounds of a sequence of `times` actions.
    pub fn repeat(&self, times: usize) -> Bounds {
        Bounds {
            lower: self.lower.repeat(times),
            upper: self.upper.repeat(times),
        }
    }
}

/// Deterministic (or mean) discrete-time dynamics `x' = f(x, u)`.
pub trait Dynamics {
    /// The dimension of a state.
    fn state_dim(&self) -> usize;

    /// The dimension of an action.
    fn action_dim(&self) -> usize;

    /// Writes `f(state, action)` into `next`. The slices have the dimensions above; no
    /// allocation is expected.
    fn step(&self, state: &[f64], action: &[f64], next: &mut [f64]);

    /// Steps a batch: `states` is `n x state_dim`, `actions` is `n x action_dim`, `next`
    /// is `n x state_dim`, all row-major. The default calls [`Dynamics::step`] per row;
    /// models that are faster on whole batches (neural networks) override it.
    fn step_batch(&self, states: &[f64], actions: &[f64], next: &mut [f64]) {
        let (n, m) = (self.state_dim(), self.action_dim());
        for ((s, a), x) in states
            .chunks_exact(n)
            .zip(actions.chunks_exact(m))
            .zip(next.chunks_exact_mut(n))
        {
            self.step(s, a, x);
        }
    }

    /// The box the actions must stay in, if there is one. Default: unbounded.
    fn action_bounds(&self) -> Option<&Bounds> {
        None
    }
}

/// Dynamics that can sample a next state: stochastic simulators and learned models.
///
/// The supertrait's [`Dynamics::step`] is the mean (or nominal) step. A model made of
/// several members (an ensemble) reports [`SampledDynamics::n_members`] and samples from
/// the member it is given, so that planners can keep one member per particle for a whole
/// trajectory (TS-infinity) or draw one per step (TS1). Single models ignore `member`.
///
/// ```
/// use mbrl_core::control::{Dynamics, SampledDynamics};
/// use rand::{Rng, RngExt};
///
/// /// x' = x + u + uniform noise in [-0.1, 0.1].
/// struct Noisy;
/// impl Dynamics for Noisy {
///     fn state_dim(&self) -> usize { 1 }
///     fn action_dim(&self) -> usize { 1 }
///     fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) { next[0] = x[0] + u[0]; }
/// }
/// impl SampledDynamics for Noisy {
///     fn sample_step<R: Rng + ?Sized>(
///         &self, _member: usize, x: &[f64], u: &[f64], next: &mut [f64], rng: &mut R,
///     ) {
///         next[0] = x[0] + u[0] + rng.random_range(-0.1..0.1);
///     }
/// }
///
/// let mut rng = mbrl_core::seed::rng_from_seed(1);
/// let mut next = [0.0];
/// Noisy.sample_step(0, &[0.0], &[1.0], &mut next, &mut rng);
/// assert!((next[0] - 1.0).abs() <= 0.1);
/// ```
pub trait SampledDynamics: Dynamics {
    /// The number of members a particle can be assigned to. Default: 1.
    fn n_members(&self) -> usize {
        1
    }

    /// Samples `x' ~ p(. | state, action)` from member `member` (in `0..n_members()`)
    /// into `next`.
    fn sample_step<R: Rng + ?Sized>(
        &self,
        member: usize,
        state: &[f64],
        action: &[f64],
        next: &mut [f64],
        rng: &mut R,
    );

    /// Samples a batch, row `i` from member `members[i]`. Layouts as in
    /// [`Dynamics::step_batch`]. The default calls [`SampledDynamics::sample_step`] per row.
    fn sample_step_batch<R: Rng + ?Sized>(
        &self,
        members: &[usize],
        states: &[f64],
        actions: &[f64],
        next: &mut [f64],
        rng: &mut R,
    ) {
        let (n, m) = (self.state_dim(), self.action_dim());
        for (((&k, s), a), x) in members
            .iter()
            .zip(states.chunks_exact(n))
            .zip(actions.chunks_exact(m))
            .zip(next.chunks_exact_mut(n))
        {
            self.sample_step(k, s, a, x, rng);
        }
    }
}

/// A cost to minimise over a trajectory: `sum_t c(x_t, u_t) + c_T(x_T)`.
///
/// ```
/// use mbrl_core::control::Cost;
/// /// Distance of x[0] from 1, no action cost.
/// struct Target;
/// impl Cost for Target {
///     fn stage_cost(&self, x: &[f64], _u: &[f64]) -> f64 { (x[0] - 1.0).powi(2) }
/// }
/// assert_eq!(Target.stage_cost(&[3.0], &[0.0]), 4.0);
/// assert_eq!(Target.terminal_cost(&[3.0]), 0.0);
/// ```
pub trait Cost {
    /// The stage cost `c(x, u)`.
    fn stage_cost(&self, state: &[f64], action: &[f64]) -> f64;

    /// The terminal cost `c_T(x)`. Default: 0.
    fn terminal_cost(&self, _state: &[f64]) -> f64 {
        0.0
    }

    /// Stage costs of a batch: `costs[i] = c(x_i, u_i)` for the `k = costs.len()` rows
    /// of `states` (`k x state_dim`) and `actions` (`k x action_dim`), row-major as in
    /// [`Dynamics::step_batch`]. The default calls [`Cost::stage_cost`] per row; costs
    /// that are faster on whole batches (a quadratic form with its weights held in
    /// registers, a neural network) override it. Planners roll out whole populations
    /// through it.
    fn stage_cost_batch(&self, states: &[f64], actions: &[f64], costs: &mut [f64]) {
        let k = costs.len();
        if k == 0 {
            return;
        }
        let (n, m) = (states.len() / k, actions.len() / k);
        for (i, c) in costs.iter_mut().enumerate() {
            *c = self.stage_cost(&states[i * n..(i + 1) * n], &actions[i * m..(i + 1) * m]);
        }
    }
}

/// The quadratic cost `c(x, u) = x'Qx + u'Ru`, terminal cost `x'Q_f x` (0 without `Q_f`).
///
/// Matrices are row-major, square, of the state and action dimensions.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct QuadraticCost {
    q: Vec<f64>,
    r: Vec<f64>,
    qf: Option<Vec<f64>>,
    n: usize,
    m: usize,
}

impl QuadraticCost {
    /// From `Q` (n x n), `R` (m x m) and an optional terminal `Q_f` (n x n), row-major.
    ///
    /// # Errors
    /// A matrix that is not square (its length is not a perfect square), a `Q_f` of
    /// another size than `Q`, or a non-finite entry.
    pub fn new(q: Vec<f64>, r: Vec<f64>, qf: Option<Vec<f64>>) -> Result<Self> {
        let n = square_side("q", &q)?;
        let m = square_side("r", &r)?;
        check_all_finite("q", &q)?;
        check_all_finite("r", &r)?;
        if let Some(qf) = &qf {
            check_dim("qf", n * n, qf.len())?;
            check_all_finite("qf", qf)?;
        }
        Ok(QuadraticCost { q, r, qf, n, m })
    }

    /// Diagonal weights: `Q = diag(q)`, `R = diag(r)`.
    ///
    /// # Errors
    /// As [`QuadraticCost::new`].
    pub fn diagonal(q: &[f64], r: &[f64]) -> Result<Self> {
        QuadraticCost::new(diag(q), diag(r), None)
    }

    /// The same cost with terminal weight `Q_f` (n x n, row-major).
    ///
    /// # Errors
    /// A `Q_f` of the wrong size or with a non-finite entry.
    pub fn with_terminal(self, qf: Vec<f64>) -> Result<Self> {
        QuadraticCost::new(self.q, self.r, Some(qf))
    }

    /// `Q`, row-major.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// `R`, row-major.
    pub fn r(&self) -> &[f64] {
        &self.r
    }

    /// `Q_f`, row-major, if set.
    pub fn qf(&self) -> Option<&[f64]> {
        self.qf.as_deref()
    }

    /// The state dimension `n`.
    pub fn state_dim(&self) -> usize {
        self.n
    }

    /// The action dimension `m`.
    pub fn action_dim(&self) -> usize {
        self.m
    }
}

fn diag(d: &[f64]) -> Vec<f64> {
    let n = d.len();
    let mut out = vec![0.0; n * n];
    for (i, &v) in d.iter().enumerate() {
        out[i * n + i] = v;
    }
    out
}

fn square_side(name: &'static str, a: &[f64]) -> Result<usize> {
    let n = (a.len() as f64).sqrt().round() as usize;
    if n * n != a.len() || n == 0 {
        return Err(Error::invalid(
            name,
            format!("a slice of length {}", a.len()),
            "must be a non-empty square matrix in row-major order",
        ));
    }
    Ok(n)
}

/// `v' M v` for a row-major square `M`.
#[inline]
pub fn quadratic_form(m: &[f64], v: &[f64]) -> f64 {
    let n = v.len();
    let mut total = 0.0;
    for (i, &vi) in v.iter().enumerate() {
        let row = &m[i * n..(i + 1) * n];
        let mut acc = 0.0;
        for (mij, vj) in row.iter().zip(v) {
            acc += mij * vj;
        }
        total += vi * acc;
    }
    total
}

impl Cost for QuadraticCost {
    #[inline]
    fn stage_cost(&self, state: &[f64], action: &[f64]) -> f64 {
        quadratic_form(&self.q, state) + quadratic_form(&self.r, action)
    }

    #[inline]
    fn terminal_cost(&self, state: &[f64]) -> f64 {
        self.qf.as_ref().map_or(0.0, |qf| quadratic_form(qf, state))
    }

    /// The same sums as [`QuadraticCost::stage_cost`] (bitwise), with the matrices
    /// unrolled for state dimensions up to 4 and action dimensions up to 2.
    fn stage_cost_batch(&self, states: &[f64], actions: &[f64], costs: &mut [f64]) {
        let (q, r) = (&self.q[..], &self.r[..]);
        match (self.n, self.m) {
            (1, 1) => quadratic_batch::<1, 1>(q, r, states, actions, costs),
            (2, 1) => quadratic_batch::<2, 1>(q, r, states, actions, costs),
            (2, 2) => quadratic_batch::<2, 2>(q, r, states, actions, costs),
            (3, 1) => quadratic_batch::<3, 1>(q, r, states, actions, costs),
            (3, 2) => quadratic_batch::<3, 2>(q, r, states, actions, costs),
            (4, 1) => quadratic_batch::<4, 1>(q, r, states, actions, costs),
            (4, 2) => quadratic_batch::<4, 2>(q, r, states, actions, costs),
            (n, m) => {
                for ((c, x), u) in costs
                    .iter_mut()
                    .zip(states.chunks_exact(n))
                    .zip(actions.chunks_exact(m))
                {
                    *c = quadratic_form(q, x) + quadratic_form(r, u);
                }
            }
        }
    }
}

/// `x'Qx + u'Ru` per row with `Q` (N x N) and `R` (M x M) copied into arrays, summed in
/// the order of [`quadratic_form`].
#[inline]
fn quadratic_batch<const N: usize, const M: usize>(
    q: &[f64],
    r: &[f64],
    states: &[f64],
    actions: &[f64],
    costs: &mut [f64],
) {
    let mut qa = [[0.0; N]; N];
    for (i, row) in qa.iter_mut().enumerate() {
        row.copy_from_slice(&q[i * N..(i + 1) * N]);
    }
    let mut ra = [[0.0; M]; M];
    for (i, row) in ra.iter_mut().enumerate() {
        row.copy_from_slice(&r[i * M..(i + 1) * M]);
    }
    for ((c, x), u) in costs
        .iter_mut()
        .zip(states.chunks_exact(N))
        .zip(actions.chunks_exact(M))
    {
        let mut tx = 0.0;
        for i in 0..N {
            let mut acc = 0.0;
            for j in 0..N {
                acc += qa[i][j] * x[j];
            }
            tx += x[i] * acc;
        }
        let mut tu = 0.0;
        for i in 0..M {
            let mut acc = 0.0;
            for j in 0..M {
                acc += ra[i][j] * u[j];
            }
            tu += u[i] * acc;
        }
        *c = tx + tu;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_validate_and_clip() {
        let err = Bounds::new(vec![0.0, 2.0], vec![1.0, 1.0]).unwrap_err();
        assert!(err.to_string().contains("`lower` = 2"), "{err}");
        assert!(Bounds::new(vec![0.0], vec![1.0, 2.0]).is_err());
        assert!(Bounds::new(vec![f64::NAN], vec![1.0]).is_err());
        let b = Bounds::uniform(2, -1.0, 1.0).unwrap();
        let mut seq = [2.0, -3.0, 0.5, 0.25];
        b.clip(&mut seq);
        assert_eq!(seq, [1.0, -1.0, 0.5, 0.25]);
        assert!(b.contains(&[0.0, 1.0]));
        assert_eq!(b.repeat(3).dim(), 6);
    }

    #[test]
    fn quadratic_cost_matches_hand_computation() {
        // Q = [[2, 1], [1, 3]], x = (1, -1): x'Qx = 2 - 1 - 1 + 3 = 3.
        let c = QuadraticCost::new(vec![2.0, 1.0, 1.0, 3.0], vec![0.1], None).unwrap();
        approx::assert_abs_diff_eq!(c.stage_cost(&[1.0, -1.0], &[2.0]), 3.4, epsilon = 1e-12);
        assert_eq!(c.terminal_cost(&[1.0, -1.0]), 0.0);
        let c = c.with_terminal(vec![1.0, 0.0, 0.0, 1.0]).unwrap();
        assert_eq!(c.terminal_cost(&[1.0, -1.0]), 2.0);
        assert!(QuadraticCost::new(vec![1.0, 2.0], vec![1.0], None).is_err());
        assert!(QuadraticCost::diagonal(&[1.0, f64::NAN], &[1.0]).is_err());
    }

    #[test]
    fn batched_stage_costs_equal_row_costs_bitwise() {
        // Every unrolled (n, m) and the generic fallback, against stage_cost and against
        // the default method of the trait.
        struct PerRow<'a>(&'a QuadraticCost);
        impl Cost for PerRow<'_> {
            fn stage_cost(&self, x: &[f64], u: &[f64]) -> f64 {
                self.0.stage_cost(x, u)
            }
        }
        for (n, m) in [
            (1, 1),
            (2, 1),
            (2, 2),
            (3, 1),
            (3, 2),
            (4, 1),
            (4, 2),
            (5, 3),
        ] {
            let entry = |i: usize, k: usize| ((i * 7 + k * 3) % 11) as f64 / 7.0 - 0.6;
            let q: Vec<f64> = (0..n * n).map(|i| entry(i, 1)).collect();
            let r: Vec<f64> = (0..m * m).map(|i| entry(i, 2) + 1.0).collect();
            let c = QuadraticCost::new(q, r, None).unwrap();
            let rows = 9;
            let xs: Vec<f64> = (0..rows * n).map(|i| entry(i, 5) * 3.1).collect();
            let us: Vec<f64> = (0..rows * m).map(|i| entry(i, 4) * 1.7).collect();
            let (mut fast, mut slow) = (vec![0.0; rows], vec![0.0; rows]);
            c.stage_cost_batch(&xs, &us, &mut fast);
            PerRow(&c).stage_cost_batch(&xs, &us, &mut slow);
            for i in 0..rows {
                let one = c.stage_cost(&xs[i * n..(i + 1) * n], &us[i * m..(i + 1) * m]);
                assert_eq!(fast[i].to_bits(), one.to_bits(), "({n}, {m}) row {i}");
                assert_eq!(slow[i].to_bits(), one.to_bits(), "({n}, {m}) row {i}");
            }
        }
        let c = QuadraticCost::diagonal(&[1.0], &[1.0]).unwrap();
        c.stage_cost_batch(&[], &[], &mut []);
    }

    #[test]
    fn default_batch_step_matches_single_steps() {
        struct Rot;
        impl Dynamics for Rot {
            fn state_dim(&self) -> usize {
                2
            }
            fn action_dim(&self) -> usize {
                1
            }
            fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) {
                next[0] = -x[1] + u[0];
                next[1] = x[0];
            }
        }
        let states = [1.0, 2.0, 3.0, 4.0];
        let actions = [0.5, -0.5];
        let mut next = [0.0; 4];
        Rot.step_batch(&states, &actions, &mut next);
        assert_eq!(next, [-1.5, 1.0, -4.5, 3.0]);
    }
}
