//! Closed-loop simulation: run a policy on a model and record what happens.
//!
//! [`simulate`] starts at `x_0`, and for `t = 0..T-1` asks the policy for `u_t`, clips it
//! into the model's action bounds (if any: the plant saturates), pays the stage cost
//! `c(x_t, u_t)` and steps `x_{t+1} = f(x_t, u_t)`; at the end it pays `c_T(x_T)`. The
//! [`Trajectory`] holds the states `x_0..x_T`, the actions applied and the costs paid:
//!
//! ```text
//!     J = sum_{t<T} c(x_t, u_t) + c_T(x_T)   ([`Trajectory::cost`]).
//! ```
//!
//! [`simulate_sampled`] does the same on a stochastic plant, sampling each next state
//! with [`SampledDynamics::sample_step`] (member 0) from the caller's generator.
//!
//! ```
//! use mbrl_core::control::{Dynamics, QuadraticCost};
//! use mbrl_mpc::lqr::Lqr;
//! use mbrl_mpc::simulate::simulate;
//! use mbrl_mpc::lqr::LinearDynamics;
//!
//! // x' = x + u, cost x^2 + u^2: LQR from x0 = 1 pays x0' P x0.
//! let model = LinearDynamics::new(vec![1.0], vec![1.0]).unwrap();
//! let lqr = Lqr::solve(&[1.0], &[1.0], &[1.0], &[1.0]).unwrap();
//! let cost = QuadraticCost::diagonal(&[1.0], &[1.0]).unwrap();
//! let mut rng = mbrl_core::seed::rng_from_seed(0);
//! let run = simulate(&model, &cost, &mut lqr.policy(), &[1.0], 60, &mut rng).unwrap();
//! assert!((run.cost() - lqr.cost(&[1.0]).unwrap()).abs() < 1e-9);
//! assert_eq!(run.len(), 60);
//! ```

use mbrl_core::control::{Cost, Dynamics, SampledDynamics};
use mbrl_core::error::{Result, check_all_finite, check_dim};
use mbrl_core::policy::Policy;
use rand::Rng;

/// A closed-loop run; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Trajectory {
    /// `x_0..x_T`, `(T + 1) x state_dim`, row-major.
    pub states: Vec<f64>,
    /// `u_0..u_{T-1}` as applied (after clipping), `T x action_dim`, row-major.
    pub actions: Vec<f64>,
    /// `c(x_t, u_t)` for `t < T`.
    pub stage_costs: Vec<f64>,
    /// `c_T(x_T)`.
    pub terminal_cost: f64,
    state_dim: usize,
    action_dim: usize,
}

impl Trajectory {
    /// The number of steps `T`.
    pub fn len(&self) -> usize {
        self.stage_costs.len()
    }

    /// `true` for a run of 0 steps.
    pub fn is_empty(&self) -> bool {
        self.stage_costs.is_empty()
    }

    /// The state `x_t`, `t <= T`.
    ///
    /// # Panics
    /// If `t > T`.
    pub fn state(&self, t: usize) -> &[f64] {
        &self.states[t * self.state_dim..(t + 1) * self.state_dim]
    }

    /// The action `u_t`, `t < T`.
    ///
    /// # Panics
    /// If `t >= T`.
    pub fn action(&self, t: usize) -> &[f64] {
        &self.actions[t * self.action_dim..(t + 1) * self.action_dim]
    }

    /// The final state `x_T`.
    pub fn final_state(&self) -> &[f64] {
        self.state(self.len())
    }

    /// `sum_t c(x_t, u_t)`: the running cost alone.
    pub fn stage_cost(&self) -> f64 {
        self.stage_costs.iter().sum()
    }

    /// `sum_t c(x_t, u_t) + c_T(x_T)`.
    pub fn cost(&self) -> f64 {
        self.stage_cost() + self.terminal_cost
    }
}

/// Runs `policy` on `dynamics` from `x0` for `steps` steps, paying `cost`; see the
/// [module docs](self).
///
/// # Errors
/// An `x0` of the wrong dimension or not finite, an action of the wrong dimension, or an
/// error of the policy.
pub fn simulate<D, C, P, R>(
    dynamics: &D,
    cost: &C,
    policy: &mut P,
    x0: &[f64],
    steps: usize,
    rng: &mut R,
) -> Result<Trajectory>
where
    D: Dynamics + ?Sized,
    C: Cost + ?Sized,
    P: Policy<[f64]> + ?Sized,
    P::Action: AsRef<[f64]>,
    R: Rng + ?Sized,
{
    closed_loop(dynamics, cost, policy, x0, steps, rng, |x, u, next, _| {
        dynamics.step(x, u, next)
    })
}

/// Runs `policy` on the stochastic plant `dynamics` (next states drawn by
/// [`SampledDynamics::sample_step`] from member 0, with `rng`) from `x0` for `steps`
/// steps, paying `cost`.
///
/// # Errors
/// As [`simulate`].
pub fn simulate_sampled<D, C, P, R>(
    dynamics: &D,
    cost: &C,
    policy: &mut P,
    x0: &[f64],
    steps: usize,
    rng: &mut R,
) -> Result<Trajectory>
where
    D: SampledDynamics + ?Sized,
    C: Cost + ?Sized,
    P: Policy<[f64]> + ?Sized,
    P::Action: AsRef<[f64]>,
    R: Rng + ?Sized,
{
    closed_loop(dynamics, cost, policy, x0, steps, rng, |x, u, next, rng| {
        dynamics.sample_step(0, x, u, next, rng)
    })
}

fn closed_loop<D, C, P, R, S>(
    dynamics: &D,
    cost: &C,
    policy: &mut P,
    x0: &[f64],
    steps: usize,
    rng: &mut R,
    mut step: S,
) -> Result<Trajectory>
where
    D: Dynamics + ?Sized,
    C: Cost + ?Sized,
    P: Policy<[f64]> + ?Sized,
    P::Action: AsRef<[f64]>,
    R: Rng + ?Sized,
    S: FnMut(&[f64], &[f64], &mut [f64], &mut R),
{
    let (n, m) = (dynamics.state_dim(), dynamics.action_dim());
    check_dim("x0", n, x0.len())?;
    check_all_finite("x0", x0)?;
    let mut states = Vec::with_capacity((steps + 1) * n);
    let mut actions = Vec::with_capacity(steps * m);
    let mut stage_costs = Vec::with_capacity(steps);
    states.extend_from_slice(x0);
    let mut next = vec![0.0; n];
    let mut u = vec![0.0; m];
    for t in 0..steps {
        let x = &states[t * n..(t + 1) * n];
        let a = policy.act(x, rng)?;
        let a = a.as_ref();
        check_dim("action", m, a.len())?;
        u.copy_from_slice(a);
        if let Some(b) = dynamics.action_bounds() {
            b.clip(&mut u);
        }
        stage_costs.push(cost.stage_cost(x, &u));
        step(x, &u, &mut next, rng);
        actions.extend_from_slice(&u);
        states.extend_from_slice(&next);
    }
    let terminal_cost = cost.terminal_cost(&states[steps * n..]);
    Ok(Trajectory {
        states,
        actions,
        stage_costs,
        terminal_cost,
        state_dim: n,
        action_dim: m,
    })
}
