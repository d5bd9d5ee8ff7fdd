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
//! **Batched, vectorised.** A planner steps and scores hundreds of pendulums at once
//! ([`Dynamics::step_batch`], [`Cost::stage_cost_batch`]); a `libm` sine and `fmod` per
//! row, which the compiler cannot vectorise, were most of a plan's time. So the step and
//! the cost compute `sin(theta)` and `wrap(theta)` themselves, in straight-line code the
//! compiler vectorises: `theta` is reduced by `2 pi` in three parts (Cody and Waite) to
//! `[-pi, pi]`, folded to `[-pi/2, pi/2]`, and the sine summed by its Taylor series to
//! `x^21` (truncation below `2e-18`). For `|theta| < 1e6` the sine is within `5e-16` of
//! `f64::sin` and the wrapped angle within `1e-15` of `theta` modulo the exact `2 pi`
//! (tested); beyond that both fall back to `libm`. The single-row [`Dynamics::step`] and
//! [`Cost::stage_cost`] use the same functions, so they agree with the batched ones
//! bitwise.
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

/// Below this `|theta|` the step and the cost use their own sine and wrap (the
/// reduction `k * C1` is exact for `|k| < 2^20`, so up to about `6.6e6`).
const FAST_LIMIT: f64 = 1e6;

/// `2 pi` in three parts: `C1` and `C2` carry 32 significant bits each, so `k * C1` and
/// `k * C2` are exact for `|k| < 2^20`; `C1 + C2 + C3 = 2 pi` to about `4e-37`.
const TWO_PI_1: f64 = 6.283_185_306_936_502_5;
const TWO_PI_2: f64 = 2.430_840_202_521_586_4e-10;
const TWO_PI_3: f64 = 8.089_064_995_183_803e-21;
/// `pi = PI_HI + PI_LO` to about `1e-32`.
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;

/// The nearest integer to `x` (ties to even) for `|x| < 2^51`, without a `libm` call.
#[inline(always)]
fn round_near(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    (x + SHIFT) - SHIFT
}

/// `theta - 2 pi k` in `[-pi, pi]`, `k` the nearest integer to `theta / (2 pi)`, for
/// `|theta| < FAST_LIMIT` (within `1e-12` of an odd multiple of `pi` the rounded
/// quotient may pick the neighbouring turn, so `|r|` may exceed `pi` by that much).
#[inline(always)]
fn reduce(theta: f64) -> f64 {
    let k = round_near(theta * (1.0 / (2.0 * PI)));
    ((theta - k * TWO_PI_1) - k * TWO_PI_2) - k * TWO_PI_3
}

/// `(-1)^j / (2j + 1)!` for `j = 0..=10`: the Taylor series of the sine to `x^21`.
const SIN_TAYLOR: [f64; 11] = {
    let mut c = [0.0; 11];
    let mut factorial = 1.0;
    let mut j = 0;
    while j < 11 {
        if j > 0 {
            factorial *= ((2 * j) * (2 * j + 1)) as f64;
        }
        c[j] = if j % 2 == 0 { 1.0 } else { -1.0 } / factorial;
        j += 1;
    }
    c
};

/// `sin(theta)` for `|theta| < FAST_LIMIT`, in code the compiler vectorises (see the
/// [module docs](self)).
#[inline(always)]
fn fast_sin(theta: f64) -> f64 {
    let r = reduce(theta);
    // sin(r) = sin(pi - r) = sin(-pi - r): fold into [-pi/2, pi/2] (`PI - r` is exact).
    let h = if r > 0.5 * PI {
        (PI - r) + PI_LO
    } else if r < -0.5 * PI {
        (-PI - r) - PI_LO
    } else {
        r
    };
    let h2 = h * h;
    let mut acc = 0.0;
    for c in SIN_TAYLOR.iter().rev() {
        acc = acc * h2 + c;
    }
    h * acc
}

/// Whether `theta` is in the range of [`fast_sin`] and [`reduce`] (false for NaN).
#[inline(always)]
fn fast(theta: f64) -> bool {
    theta.abs() < FAST_LIMIT
}

/// `sin(theta)`: [`fast_sin`] below [`FAST_LIMIT`], else `libm`.
#[inline(always)]
fn sine(theta: f64) -> f64 {
    if fast(theta) {
        fast_sin(theta)
    } else {
        theta.sin()
    }
}

/// The angle of the cost: [`reduce`] below [`FAST_LIMIT`], else [`wrap_angle`].
#[inline(always)]
fn cost_angle(theta: f64) -> f64 {
    if fast(theta) {
        reduce(theta)
    } else {
        wrap_angle(theta)
    }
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

    /// The mean step from `sin(theta)`, the torque already clipped.
    #[inline(always)]
    fn advance(&self, theta: f64, sin_theta: f64, omega: f64, u: f64) -> (f64, f64) {
        let max_speed = self.config.max_speed;
        let omega = (omega + self.gravity_gain * sin_theta + self.torque_gain * u)
            .clamp(-max_speed, max_speed);
        (theta + omega * self.config.dt, omega)
    }

    /// The stage cost from the wrapped angle.
    #[inline(always)]
    fn cost_from(&self, angle: f64, omega: f64, u: f64) -> f64 {
        let c = &self.config;
        let u = u.clamp(-c.max_torque, c.max_torque);
        c.angle_weight * angle * angle + c.speed_weight * omega * omega + c.torque_weight * u * u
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
        let (theta, omega) = self.advance(state[0], sine(state[0]), state[1], u);
        next[0] = theta;
        next[1] = omega;
    }

    /// [`Dynamics::step`] on every row, vectorised (bitwise the same numbers).
    fn step_batch(&self, states: &[f64], actions: &[f64], next: &mut [f64]) {
        let max_torque = self.config.max_torque;
        let rows = states
            .chunks_exact(2)
            .zip(actions)
            .zip(next.chunks_exact_mut(2));
        for ((x, &u), y) in rows {
            let u = u.clamp(-max_torque, max_torque);
            (y[0], y[1]) = self.advance(x[0], fast_sin(x[0]), x[1], u);
        }
        // The rare rows beyond the fast sine's range, again with `libm`'s.
        for ((x, u), y) in states
            .chunks_exact(2)
            .zip(actions.chunks_exact(1))
            .zip(next.chunks_exact_mut(2))
        {
            if !fast(x[0]) {
                self.step(x, u, y);
            }
        }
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
        self.cost_from(cost_angle(state[0]), state[1], action[0])
    }

    /// [`Cost::stage_cost`] on every row, vectorised (bitwise the same numbers).
    fn stage_cost_batch(&self, states: &[f64], actions: &[f64], costs: &mut [f64]) {
        let rows = states.chunks_exact(2).zip(actions).zip(costs.iter_mut());
        for ((x, &u), c) in rows {
            *c = self.cost_from(reduce(x[0]), x[1], u);
        }
        let rows = states.chunks_exact(2).zip(actions.chunks_exact(1));
        for ((x, u), c) in rows.zip(costs.iter_mut()) {
            if !fast(x[0]) {
                *c = self.stage_cost(x, u);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Angles from 0 to 1e6 on a log grid, both signs, and the multiples of pi/2 (where
    /// the reduction and the fold switch) with their neighbours.
    fn angles() -> Vec<f64> {
        let mut v = Vec::new();
        for k in 0..=6000 {
            let a = 10f64.powf(-8.0 + 14.0 * k as f64 / 6000.0);
            if a < FAST_LIMIT {
                v.extend([a, -a]);
            }
        }
        for k in -2000..=2000 {
            let a = k as f64 * std::f64::consts::FRAC_PI_2;
            v.extend([a, a.next_up(), a.next_down()]);
        }
        v
    }

    #[test]
    fn the_fast_sine_is_within_5e_16_of_libm() {
        let worst = angles()
            .iter()
            .map(|&a| (fast_sin(a) - a.sin()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 5e-16, "{worst:e}");
    }

    #[test]
    fn the_cost_angle_is_theta_modulo_two_pi_in_minus_pi_to_pi() {
        for a in angles() {
            let r = reduce(a);
            // Near an odd multiple of pi the rounded quotient may pick the other turn:
            // then |r| exceeds pi by less than 1e-12, the same point either way.
            assert!(r.abs() <= PI + 1e-12, "{a}: {r}");
            // The same point of the circle: libm reduces by the exact 2 pi.
            assert!((r.sin() - a.sin()).abs() < 1e-15, "{a}");
            assert!((r.cos() - a.cos()).abs() < 1e-15, "{a}");
            if a.abs() < 100.0 {
                // `wrap_angle` itself rounds `theta + pi` and reduces by the `f64` nearest
                // 2 pi (2.4e-16 short) once per turn; at an odd multiple of pi the two
                // may land on opposite ends of [-pi, pi].
                let slack = (a.abs() + PI) * f64::EPSILON + (a.abs() / PI + 1.0) * 2.5e-16;
                let d = r - wrap_angle(a);
                let d = d - 2.0 * PI * (d / (2.0 * PI)).round();
                assert!(d.abs() < slack, "{a}");
            }
        }
    }

    #[test]
    fn batched_steps_and_costs_equal_the_single_row_ones_bitwise() {
        let p = PendulumConfig {
            max_speed: 1e9,
            ..Default::default()
        }
        .build()
        .unwrap();
        let mut states = Vec::new();
        let mut actions = Vec::new();
        for (k, a) in angles().into_iter().step_by(7).enumerate() {
            states.extend([a, (k as f64 * 0.37).sin() * 9.0]);
            actions.push((k as f64 * 0.11).cos() * 3.0);
        }
        // Beyond the fast range, and not finite.
        for a in [2e6, -3e7, f64::NAN, f64::INFINITY] {
            states.extend([a, 0.5]);
            actions.push(1.0);
        }
        let rows = actions.len();
        let (mut next, mut costs) = (vec![0.0; 2 * rows], vec![0.0; rows]);
        p.step_batch(&states, &actions, &mut next);
        p.stage_cost_batch(&states, &actions, &mut costs);
        for k in 0..rows {
            let (x, u) = (&states[2 * k..2 * k + 2], &actions[k..k + 1]);
            let mut y = [0.0; 2];
            p.step(x, u, &mut y);
            assert_eq!(y[0].to_bits(), next[2 * k].to_bits(), "row {k}");
            assert_eq!(y[1].to_bits(), next[2 * k + 1].to_bits(), "row {k}");
            assert_eq!(p.stage_cost(x, u).to_bits(), costs[k].to_bits(), "row {k}");
        }
        // Beyond the fast range the step is libm's.
        let mut y = [0.0; 2];
        p.step(&[2e6, 0.5], &[1.0], &mut y);
        let expected = 0.5 + p.gravity_gain * 2e6f64.sin() + p.torque_gain;
        assert_eq!(y[1], expected);
    }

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
