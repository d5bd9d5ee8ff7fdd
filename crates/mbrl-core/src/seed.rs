//! Seeding: one documented way to make every run reproducible.
//!
//! Nothing in `mbrl` reads entropy from the system. Every function that draws random
//! numbers takes `&mut R where R: Rng + ?Sized`, and the documented way to make one is
//! [`rng_from_seed`], a [`ChaCha8Rng`](rand_chacha::ChaCha8Rng) seeded from a `u64`.
//!
//! Parallel code must not share one generator between threads (the interleaving would
//! depend on the scheduler). It draws one seed per task from the caller's generator with
//! [`task_seeds`] *before* the work is split, and each task builds its own generator from
//! its seed. The result then depends on the seed only, never on the number of threads.
//!
//! ```
//! use mbrl_core::seed::{rng_from_seed, task_seeds};
//! use rand::RngExt;
//!
//! let mut a = rng_from_seed(7);
//! let mut b = rng_from_seed(7);
//! assert_eq!(a.random::<u64>(), b.random::<u64>());
//!
//! // Four tasks, four independent streams, the same whatever runs them.
//! let seeds = task_seeds(&mut a, 4);
//! assert_eq!(seeds, task_seeds(&mut b, 4));
//! ```

use rand::{Rng, RngExt, SeedableRng};

/// The generator of the workspace: ChaCha with 8 rounds, fast and of good statistical
/// quality, portable across platforms (same seed, same stream everywhere).
pub type SeedRng = rand_chacha::ChaCha8Rng;

/// A [`SeedRng`] from a `u64` seed.
pub fn rng_from_seed(seed: u64) -> SeedRng {
    SeedRng::seed_from_u64(seed)
}

/// Draws one `u64` seed per task from `rng`, for work that is split between threads.
pub fn task_seeds<R: Rng + ?Sized>(rng: &mut R, n: usize) -> Vec<u64> {
    (0..n).map(|_| rng.random::<u64>()).collect()
}

/// A fresh generator for one task, seeded from the caller's generator.
pub fn fork<R: Rng + ?Sized>(rng: &mut R) -> SeedRng {
    rng_from_seed(rng.random::<u64>())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_different_seeds_differ() {
        let mut a = rng_from_seed(1);
        let mut b = rng_from_seed(1);
        let mut c = rng_from_seed(2);
        let xa: Vec<u64> = (0..8).map(|_| a.random()).collect();
        let xb: Vec<u64> = (0..8).map(|_| b.random()).collect();
        let xc: Vec<u64> = (0..8).map(|_| c.random()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn task_seeds_are_distinct() {
        let mut rng = rng_from_seed(3);
        let mut seeds = task_seeds(&mut rng, 64);
        seeds.sort_unstable();
        seeds.dedup();
        assert_eq!(seeds.len(), 64);
    }
}
