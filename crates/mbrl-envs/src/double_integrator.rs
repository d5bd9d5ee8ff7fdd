//! The double integrator: a point mass pushed by a force, the first problem of optimal
//! control.
//!
//! State `x = (p, v)` (position, velocity), action `u` (acceleration). In continuous
//! time `p' = v`, `v' = u`. Holding `u` constant over a step of length `dt` (a
//! zero-order hold) the exact discrete-time dynamics are
//!
//! ```text
//!     p_{t+1} = p_t + v_t dt + u_t dt^2 / 2          x_{t+1} = A x_t + B u_t,
//!     v_{t+1} = v_t + u_t dt                          A = [1 dt; 0 1], B = [dt^2/2; dt],
//! ```
//!
//! and the forward Euler discretisation drops the `dt^2 / 2` term (`B = [0; dt]`). The
//! stage cost is the quadratic `c(x, u) = x'Qx + u'Ru` (default `Q = I`, `R = 1`), so
//! that with `A`, `B`, `Q`, `R` ([`DoubleIntegrator::a_matrix`],
//! [`DoubleIntegrator::b_matrix`], [`DoubleIntegrator::cost`]) the problem is a
//! linear-quadratic regulator whose optimal feedback solves the discrete Riccati
//! equation (Kalman, 1960; Anderson & Moore, *Optimal Control: Linear Quadratic
//! Methods*, 1990). Optional action bounds `lower <= u <= upper` are applied by clipping
//! inside [`Dynamics::step`], like an actuator that saturates.
//!
//! ```
//! use mbrl_envs::DoubleIntegrator;
//! use mbrl_core::control::{Cost, Dynamics};
//!
//! let zoh = DoubleIntegrator::new(0.1).unwrap();
//! let euler = DoubleIntegrator::euler(0.1).unwrap();
//! let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
//! zoh.step(&[1.0, 0.0], &[1.0], &mut a);
//! euler.step(&[1.0, 0.0], &[1.0], &mut b);
//! assert!((a[0] - 1.005).abs() < 1e-15 && (a[1] - 0.1).abs() < 1e-15);
//! assert_eq!(b, [1.0, 0.1]);
//! assert_eq!(zoh.stage_cost(&[1.0, 2.0], &[3.0]), 1.0 + 4.0 + 9.0);
//! ```

use mbrl_core::control::{Bounds, Cost, Dynamics, QuadraticCost};
use mbrl_core::error::{Error, Result, check_dim, check_positive};

/// How continuous time is discretised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Discretization {
    /// The exact step under a constant action: `p += v dt + u dt^2 / 2; v += u dt`.
    #[default]
    ZeroOrderHold,
    /// Forward Euler: `p += v dt; v += u dt`.
    Euler,
}

/// The double integrator; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DoubleIntegrator {
    dt: f64,
    discretization: Discretization,
    bounds: Option<Bounds>,
    cost: QuadraticCost,
    /// `B = [b0; b1]`.
    b: [f64; 2],
}

impl DoubleIntegrator {
    /// The exact (zero-order hold) double integrator with step `dt`, no action bounds,
    /// and cost `Q = I`, `R = 1`.
    ///
    /// # Errors
    /// `dt` not positive and finite.
    ///
    /// ```
    /// use mbrl_envs::DoubleIntegrator;
    /// let e = DoubleIntegrator::new(0.0).unwrap_err();
    /// assert_eq!(e.to_string(), "invalid parameter `dt` = 0: must be positive and finite");
    /// ```
    pub fn new(dt: f64) -> Result<Self> {
        check_positive("dt", dt)?;
        let cost = QuadraticCost::diagonal(&[1.0, 1.0], &[1.0])?;
        Ok(DoubleIntegrator {
            dt,
            discretization: Discretization::ZeroOrderHold,
            bounds: None,
            cost,
            b: Self::input_matrix(dt, Discretization::ZeroOrderHold),
        })
    }

    /// The forward-Euler double integrator with step `dt` (otherwise as
    /// [`DoubleIntegrator::new`]).
    ///
    /// # Errors
    /// `dt` not positive and finite.
    pub fn euler(dt: f64) -> Result<Self> {
        Ok(DoubleIntegrator::new(dt)?.with_discretization(Discretization::Euler))
    }

    fn input_matrix(dt: f64, d: Discretization) -> [f64; 2] {
        match d {
            Discretization::ZeroOrderHold => [0.5 * dt * dt, dt],
            Discretization::Euler => [0.0, dt],
        }
    }

    /// The same system with another discretisation.
    pub fn with_discretization(self, discretization: Discretization) -> Self {
        DoubleIntegrator {
            b: Self::input_matrix(self.dt, discretization),
            discretization,
            ..self
        }
    }

    /// The same system with the action clipped to `[lower, upper]`.
    ///
    /// # Errors
    /// `lower > upper` or a NaN bound (infinite bounds leave that side open).
    ///
    /// ```
    /// use mbrl_envs::DoubleIntegrator;
    /// let e = DoubleIntegrator::new(0.1).unwrap().with_action_bounds(1.0, -1.0).unwrap_err();
    /// assert!(e.to_string().contains("`lower` = 1"), "{e}");
    /// ```
    pub fn with_action_bounds(self, lower: f64, upper: f64) -> Result<Self> {
        let bounds = Bounds::new(vec![lower], vec![upper])?;
        Ok(DoubleIntegrator {
            bounds: Some(bounds),
            ..self
        })
    }

    /// The same system with the stage cost `x'Qx + r u^2` (`Q` row-major 2 x 2).
    ///
    /// # Errors
    /// `Q` not symmetric positive semi-definite or not finite; `r` not positive.
    pub fn with_weights(self, q: [f64; 4], r: f64) -> Result<Self> {
        check_positive("r", r)?;
        self.with_cost(QuadraticCost::new(q.to_vec(), vec![r], None)?)
    }

    /// The same system with a given quadratic cost (terminal weight included, if any).
    ///
    /// # Errors
    /// A cost of other dimensions than 2 (state) and 1 (action); `Q` or `Q_f` not
    /// symmetric positive semi-definite; `R` not positive.
    pub fn with_cost(self, cost: QuadraticCost) -> Result<Self> {
        check_dim("cost.state_dim", 2, cost.state_dim())?;
        check_dim("cost.action_dim", 1, cost.action_dim())?;
        check_psd_2x2("q", cost.q())?;
        if let Some(qf) = cost.qf() {
            check_psd_2x2("qf", qf)?;
        }
        check_positive("r", cost.r()[0])?;
        Ok(DoubleIntegrator { cost, ..self })
    }

    /// The time step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The discretisation.
    pub fn discretization(&self) -> Discretization {
        self.discretization
    }

    /// The quadratic cost.
    pub fn cost(&self) -> &QuadraticCost {
        &self.cost
    }

    /// `A = [1 dt; 0 1]`, row-major.
    pub fn a_matrix(&self) -> [f64; 4] {
        [1.0, self.dt, 0.0, 1.0]
    }

    /// `B`, 2 x 1: `[dt^2 / 2; dt]` (zero-order hold) or `[0; dt]` (Euler).
    pub fn b_matrix(&self) -> [f64; 2] {
        self.b
    }

    #[inline]
    fn clip(&self, u: f64) -> f64 {
        match &self.bounds {
            Some(b) => b.clip_value(0, u),
            None => u,
        }
    }
}

/// `Ok` if the row-major 2 x 2 `m` is symmetric positive semi-definite.
fn check_psd_2x2(name: &'static str, m: &[f64]) -> Result<()> {
    let [a, b, c, d] = [m[0], m[1], m[2], m[3]];
    if b != c {
        return Err(Error::invalid(name, format!("{m:?}"), "must be symmetric"));
    }
    if a < 0.0 || d < 0.0 || a * d - b * c < 0.0 {
        return Err(Error::invalid(
            name,
            format!("{m:?}"),
            "must be positive semi-definite",
        ));
    }
    Ok(())
}

impl Dynamics for DoubleIntegrator {
    fn state_dim(&self) -> usize {
        2
    }

    fn action_dim(&self) -> usize {
        1
    }

    /// `x' = A x + B clip(u)`.
    #[inline]
    fn step(&self, state: &[f64], action: &[f64], next: &mut [f64]) {
        let u = self.clip(action[0]);
        let (p, v) = (state[0], state[1]);
        next[0] = p + v * self.dt + self.b[0] * u;
        next[1] = v + self.b[1] * u;
    }

    /// The same step over rows, with the coefficients and the bounds read once.
    fn step_batch(&self, states: &[f64], actions: &[f64], next: &mut [f64]) {
        let (dt, b0, b1) = (self.dt, self.b[0], self.b[1]);
        let (lo, hi) = match &self.bounds {
            Some(b) => (b.lower()[0], b.upper()[0]),
            None => (f64::NEG_INFINITY, f64::INFINITY),
        };
        for ((x, &u), y) in states
            .chunks_exact(2)
            .zip(actions)
            .zip(next.chunks_exact_mut(2))
        {
            let u = u.clamp(lo, hi);
            y[0] = x[0] + x[1] * dt + b0 * u;
            y[1] = x[1] + b1 * u;
        }
    }

    fn action_bounds(&self) -> Option<&Bounds> {
        self.bounds.as_ref()
    }
}

impl Cost for DoubleIntegrator {
    /// `x'Qx + u'Ru` (the action as given, not clipped).
    #[inline]
    fn stage_cost(&self, state: &[f64], action: &[f64]) -> f64 {
        self.cost.stage_cost(state, action)
    }

    /// `x'Q_f x`, 0 without a terminal weight.
    #[inline]
    fn terminal_cost(&self, state: &[f64]) -> f64 {
        self.cost.terminal_cost(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrices_match_the_step() {
        for sys in [
            DoubleIntegrator::new(0.3).unwrap(),
            DoubleIntegrator::euler(0.3).unwrap(),
        ] {
            let (a, b) = (sys.a_matrix(), sys.b_matrix());
            let (x, u) = ([0.7, -1.3], 0.4);
            let mut next = [0.0; 2];
            sys.step(&x, &[u], &mut next);
            approx::assert_abs_diff_eq!(next[0], a[0] * x[0] + a[1] * x[1] + b[0] * u);
            approx::assert_abs_diff_eq!(next[1], a[2] * x[0] + a[3] * x[1] + b[1] * u);
        }
        assert_eq!(DoubleIntegrator::euler(0.3).unwrap().b_matrix(), [0.0, 0.3]);
    }

    #[test]
    fn cost_setters_are_validated() {
        let sys = DoubleIntegrator::new(0.1).unwrap();
        assert!(sys.clone().with_weights([2.0, 0.5, 0.5, 1.0], 0.1).is_ok());
        let e = sys
            .clone()
            .with_weights([1.0, 0.0, 0.0, 1.0], 0.0)
            .unwrap_err();
        assert!(e.to_string().contains("`r` = 0"), "{e}");
        let e = sys
            .clone()
            .with_weights([1.0, 2.0, 0.0, 1.0], 1.0)
            .unwrap_err();
        assert!(e.to_string().contains("`q`") && e.to_string().contains("symmetric"));
        let e = sys
            .clone()
            .with_weights([1.0, 2.0, 2.0, 1.0], 1.0)
            .unwrap_err();
        assert!(e.to_string().contains("semi-definite"), "{e}");
        let wrong = QuadraticCost::diagonal(&[1.0], &[1.0]).unwrap();
        assert!(sys.clone().with_cost(wrong).is_err());
        let with_terminal = QuadraticCost::diagonal(&[1.0, 1.0], &[1.0])
            .unwrap()
            .with_terminal(vec![10.0, 0.0, 0.0, 10.0])
            .unwrap();
        let sys = sys.with_cost(with_terminal).unwrap();
        assert_eq!(sys.terminal_cost(&[1.0, 1.0]), 20.0);
        assert!(DoubleIntegrator::new(f64::NAN).is_err());
    }
}
