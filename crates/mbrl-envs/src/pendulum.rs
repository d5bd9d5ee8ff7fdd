//! The pendulum swing-up task, as in Gymnasium's `Pendulum-v1`.
//!
//! State `x = (theta, omega)`: the angle from upright (`theta = 0` is up, `pi` hanging
//! down) and the angular speed; action `u`, a torque clipped to `[-2, 2]`. With
//! `g = 10`, `m = 1`, `l = 1` and `dt = 0.05` the step is a semi-implicit Euler step of
//! a rod pendulum,
//!
//! ```text
//!     u'        = clip(u, -u_max, u_max)
//!     omega'    = clip(omega + (3 g / (2 l) sin(theta) + 3 / (m l^2) u') dt, -8, 8)
//!     theta'    = theta + omega' dt
//! ```
//!
//! and the stage cost is
//!
//! ```text
//!     c(x, u) = wrap(theta)^2 + 0.1 omega^2 + 0.001 u'^2,      wrap(theta) in [-pi, pi),
//! ```
//!
//! at most `pi^2 + 0.1 * 8^2 + 0.001 * 2^2 = 16.2736044` per step, 0 upright at rest.
//! The torque limit is too small to lift the pendulum straight up from hanging down
//! (`3 u_max / (m l^2) = 6 < 3 g / (2 l) = 15`), so a controller has to swing it up:
//! the classic test of model predictive control and of learned dynamics (PILCO,
//! Deisenroth & Rasmussen, ICML 2011; PETS, Chua et al., NeurIPS 2018). The constants are
//! Gymnasium's `Pendulum-v1` (`gymnasium/envs/classic_control/pendulum.py`); the angle
//! is not wrapped in the state, only in the cost.
//!
//! Every parameter is in [`PendulumConfig`], validated once by [`PendulumConfig::build`].
//! Optional Gaussian process noise `N(0, sigma^2)` on both state coordinates (default
//! `sigma = 0`) is drawn by [`SampledDynamics::sample_step`]; [`Dynamics::step`] is the
//! noise-free step.
//!
//! ```
//! use mbrl_envs::Pendulum;
//! use mbrl_core::control::{Cost, Dynamics};
//!
//! let pendulum = Pendulum::new();
//! let down = Pendulum::hanging_down();
//! let mut next = [0.0; 2];
//! pendulum.step(&down, &[0.0], &mut next);
//! assert!((next[0] - std::f64::consts::PI).abs() < 1e-12); // at rest hanging down
//! assert!((pendulum.stage_cost(&down, &[0.0]) - std::f64::consts::PI.powi(2)).abs() < 1e-12);
//! assert_eq!(pendulum.stage_cost(&[0.0, 0.0], &[0.0]), 0.0); // upright at rest
//! ```

use std::f64::consts::PI;

use mbrl_core::control::{Bounds, Cost, Dynamics, SampledDynamics};
use mbrl_core::error::{Result, check_finite, check_non_negative, check_positive};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// The parameters of the [`Pendulum`], with Gymnasium's `Pendulum-v1` values as
/// defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PendulumConfig {
    /// Gravity `g`. Default 10. Finite; 0 or negative are allowed (no or inverted gravity).
    pub gravity: f64,
    /// Mass `m`. Default 1. Positive.
    pub mass: f64,
    /// Length `l`. Default 1. Positive.
    pub length: f64,
    /// Time step `dt`. Default 0.05. Positive.
    pub dt: f64,
    /// Torque limit `u_max`: torques are clipped to `[-u_max, u_max]`. Default 2.
    /// Positive.
    pub max_torque: f64,
    /// Speed limit: `omega` is clipped to `[-max_speed, max_speed]`. Default 8. Positive.
    pub max_speed: f64,
    /// Weight of `wrap(theta)^2` in the cost. Default 1. Non-negative.
    pub angle_weight: f64,
    /// Weight of `omega^2` in the cost. Default 0.1. Non-negative.
    pub speed_weight: f64,
    /// Weight of `u^2` in the cost. Default 0.001. Non-negative.
    pub torque_weight: f64,
    /// Standard deviation of the Gaussian noise added to both state coordinates by
    /// [`SampledDynamics::sample_step`]. Default 0. Non-negative.
    pub noise_std: f64,
}

impl Default for PendulumConfig {
    fn default() -> Self {
        PendulumConfig {
            gravity: 10.0,
            mass: 1.0,
            length: 1.0,
            dt: 0.05,
            max_torque: 2.0,
            max_speed: 8.0,
            angle_weight: 1.0,
            speed_weight: 0.1,
            torque_weight: 0.001,
            noise_std: 0.0,
        }
    }
}

impl PendulumConfig {
    /// Checks the parameters and builds the pendulum.
    ///
    /// # Errors
    /// A parameter outside its domain (see the fields); the message names it.
    ///
    /// ```
    /// use mbrl_envs::PendulumConfig;
    /// let e = PendulumConfig { dt: -0.05, ..Default::default() }.build().unwrap_err();
    /// assert!(e.to_string().contains("`dt` = -0.05"));
    /// ```
    pub fn build(self) -> Result<Pendulum> {
        check_finite("gravity", self.gravity)?;
        check_positive("mass", self.mass)?;
        check_positive("length", self.length)?;
        check_positive("dt", self.dt)?;
        check_positive("max_torque", self.max_torque)?;
        check_positive("max_speed", self.max_speed)?;
        check_non_negative("angle_weight", self.angle_weight)?;
        check_non_negative("speed_weight", self.speed_weight)?;
        check_non_negative("torque_weight", self.torque_weight)?;
        check_non_negative("noise_std", self.noise_std)?;
        let c = self;
        Ok(Pendulum {
            config: c,
            gravity_gain: 3.0 * c.gravity / (2.0 * c.length) * c.dt,
            torque_gain: 3.0 / (c.mass * c.length * c.length) * c.dt,
            bounds: Bounds::uniform(1, -c.max_torque, c.max_torque)?,
        })
    }
}

/// The pendulum swing-up task; see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pendulum {
    config: PendulumConfig,
    /// `3 g / (2 l) dt`.
    gravity_gain: f64,
    /// `3 / (m l^2) dt`.
    torque_gain: f64,
    bounds: Bounds,
}

impl Default for Pendulum {
    fn default() -> Self {
        Pendulum::new()
    }
}

/// `theta` wrapped into `[-pi, pi)`.
#[inline]
pub fn wrap_angle(theta: f64) -> f64 {
    (theta + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// The pendulum with the default ([`PendulumConfig::default`], `Pendulum-v1`)
    /// parameters.
    pub fn new() -> Self {
        PendulumConfig::default()
            .build()
            .expect("the default parameters are valid")
    }

    /// The parameters.
    pub fn config(&self) -> &PendulumConfig {
        &self.config
    }

    /// The state `[pi, 0]`: hanging down at rest, where a swing-up starts.
    pub fn hanging_down() -> [f64; 2] {
        [PI, 0.0]
    }

    /// The state `[0, 0]`: upright at rest, the goal.
    pub fn upright() -> [f64; 2] {
        [0.0, 0.0]
    }

    /// A random initial state as in `Pendulum-v1`: `theta` uniform in `[-pi, pi)`,
    /// `omega` uniform in `[-1, 1)`.
    pub fn random_state<R: Rng + ?Sized>(&self, rng: &mut R) -> [f64; 2] {
        [rng.random_range(-PI..PI), rng.random_range(-1.0..1.0)]
    }

    /// The mean step with the torque already clipped.
    #[inline]
    fn advance(&self, theta: f64, omega: f64, u: f64) -> (f64, f64) {
        let max_speed = self.config.max_speed;
        let omega = (omega + self.gravity_gain * theta.sin() + self.torque_gain * u)
            .clamp(-max_speed, max_speed);
        (theta + omega * self.config.dt, omega)
    }
}

impl Dynamics for Pendulum {
    fn state_dim(&self) -> usize {
        2
    }

    fn action_dim(&self) -> usize {
        1
    }

    /// The noise-free step of the [module docs](self).
    #[inline]
    fn step(&self, state: &[f64], action: &[f64], next: &mut [f64]) {
        let u = action[0].clamp(-self.config.max_torque, self.config.max_torque);
        let (theta, omega) = self.advance(state[0], state[1], u);
        next[0] = theta;
        next[1] = omega;
    }

    /// `[-u_max, u_max]`.
    fn action_bounds(&self) -> Option<&Bounds> {
        Some(&self.bounds)
    }
}

impl SampledDynamics for Pendulum {
    /// The mean step plus `N(0, sigma^2)` on each coordinate: two standard normal draws
    /// (theta first), none when `sigma = 0`.
    fn sample_step<R: Rng + ?Sized>(
        &self,
        _member: usize,
        state: &[f64],
        action: &[f64],
        next: &mut [f64],
        rng: &mut R,
    ) {
        self.step(state, action, next);
        let sigma = self.config.noise_std;
        if sigma > 0.0 {
            for x in next.iter_mut().take(2) {
                let z: f64 = rng.sample(StandardNormal);
                *x += sigma * z;
            }
        }
    }
}

impl Cost for Pendulum {
    /// `wrap(theta)^2 + 0.1 omega^2 + 0.001 clip(u)^2` (with the configured weights).
    #[inline]
    fn stage_cost(&self, state: &[f64], action: &[f64]) -> f64 {
        let c = &self.config;
        let theta = wrap_angle(state[0]);
        let u = action[0].clamp(-c.max_torque, c.max_torque);
        c.angle_weight * theta * theta
            + c.speed_weight * state[1] * state[1]
            + c.torque_weight * u * u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_lands_in_minus_pi_to_pi() {
        approx::assert_abs_diff_eq!(wrap_angle(3.0 * PI), -PI, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(wrap_angle(-0.5), -0.5, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(wrap_angle(2.0 * PI + 0.25), 0.25, epsilon = 1e-12);
        for k in -20..20 {
            let w = wrap_angle(0.37 * k as f64);
            assert!((-PI..PI).contains(&w));
        }
    }

    #[test]
    fn every_parameter_is_validated_by_name() {
        let base = PendulumConfig::default();
        let cases: [(PendulumConfig, &str); 10] = [
            (
                PendulumConfig {
                    gravity: f64::NAN,
                    ..base
                },
                "gravity",
            ),
            (PendulumConfig { mass: 0.0, ..base }, "mass"),
            (
                PendulumConfig {
                    length: -1.0,
                    ..base
                },
                "length",
            ),
            (PendulumConfig { dt: 0.0, ..base }, "dt"),
            (
                PendulumConfig {
                    max_torque: 0.0,
                    ..base
                },
                "max_torque",
            ),
            (
                PendulumConfig {
                    max_speed: -8.0,
                    ..base
                },
                "max_speed",
            ),
            (
                PendulumConfig {
                    angle_weight: -1.0,
                    ..base
                },
                "angle_weight",
            ),
            (
                PendulumConfig {
                    speed_weight: f64::NAN,
                    ..base
                },
                "speed_weight",
            ),
            (
                PendulumConfig {
                    torque_weight: -0.1,
                    ..base
                },
                "torque_weight",
            ),
            (
                PendulumConfig {
                    noise_std: -0.1,
                    ..base
                },
                "noise_std",
            ),
        ];
        for (config, name) in cases {
            let e = config.build().unwrap_err();
            assert!(e.to_string().contains(&format!("`{name}`")), "{e}");
        }
    }
}
