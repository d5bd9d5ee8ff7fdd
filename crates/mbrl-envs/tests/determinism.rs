//! Same seed, same trajectory: every stochastic environment stepped twice from the same
//! `ChaCha8Rng` seed gives the same trajectory, and another seed gives another one.

use mbrl_core::control::SampledDynamics;
use mbrl_core::mdp::Mdp;
use mbrl_envs::{Chain, LinearSystem1D, PendulumConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn linear(seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    LinearSystem1D::new()
        .collect_random_transitions(200, 0.0, &mut rng)
        .iter()
        .flat_map(|t| [t.action, t.next_state])
        .collect()
}

fn chain(seed: u64) -> Vec<usize> {
    let env = Chain::new().with_slip(0.3).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = env.initial_state(&mut rng);
    let mut path = Vec::new();
    for _ in 0..200 {
        let a = rng.random_range(0..2);
        let step = env.step(&s, &a, &mut rng);
        path.push(step.next);
        s = if step.terminal {
            env.initial_state(&mut rng)
        } else {
            step.next
        };
    }
    path
}

fn pendulum(seed: u64) -> Vec<f64> {
    let env = PendulumConfig {
        noise_std: 0.05,
        ..Default::default()
    }
    .build()
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = env.random_state(&mut rng);
    let mut next = [0.0; 2];
    let mut path = Vec::new();
    for _ in 0..200 {
        let u = rng.random_range(-2.0..2.0);
        env.sample_step(0, &x, &[u], &mut next, &mut rng);
        x = next;
        path.extend_from_slice(&x);
    }
    path
}

#[test]
fn linear_system_same_seed_same_trajectory() {
    assert_eq!(linear(42), linear(42));
    assert_ne!(linear(42), linear(43));
}

#[test]
fn slippery_chain_same_seed_same_trajectory() {
    assert_eq!(chain(42), chain(42));
    assert_ne!(chain(42), chain(43));
}

#[test]
fn noisy_pendulum_same_seed_same_trajectory() {
    assert_eq!(pendulum(42), pendulum(42));
    assert_ne!(pendulum(42), pendulum(43));
}
