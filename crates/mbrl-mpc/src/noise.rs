//! Planning noise: a fast generator seeded from the caller's, and standard normals by the
//! ziggurat method.
//!
//! A shooting planner draws `population x horizon x action_dim` normals per iteration
//! (50,000 per plan for the benchmark problem of this crate), and drawing them is the
//! largest single cost of a plan. Two things make it cheap:
//!
//! - **The generator.** [`NoiseRng`] is wyrand (Wang Yi's generator of the wyhash family,
//!   version 4.2, also Go's runtime generator): a 64-bit Weyl sequence
//!   `s <- s + 0xa0761d6478bd642f`, whose output folds the 128-bit product
//!   `s * (s XOR 0xe7037ed1a0b428db)` into 64 bits (high half XOR low half). One
//!   addition and one multiplication per 64-bit draw, its state a single register; it
//!   passes TestU01's BigCrush and PractRand. Its period (`2^64` per stream) is far
//!   beyond what a block uses (a few thousand draws). It is *not* a cryptographic
//!   generator and does not replace the workspace's
//!   [`SeedRng`](mbrl_core::seed::SeedRng): every `NoiseRng` is seeded from the caller's
//!   generator ([`NoiseRng::from_rng`]) at the start of a block of work, so the seed of the
//!   run still decides every draw and parallel blocks each get their own stream. (It
//!   replaced xoshiro256++ here, which made a plan of the benchmark problem 6% slower:
//!   its four words of state did not stay in registers across the ziggurat's loop.)
//! - **The normal.** [`NoiseRng::standard_normal`] is the 256-layer ziggurat of Marsaglia
//!   & Tsang (*The ziggurat method for generating random variables*, J. Stat. Softw.
//!   2000), as in `rand_distr`: one 64-bit draw gives the layer `i` (8 bits) and a
//!   uniform `u in [-1, 1)` (52 bits); `x = u x_i` is returned at once when
//!   `|x| < x_{i+1}` (98.8% of draws), otherwise the wedge is tested against the density
//!   `exp(-x^2/2)`, and the base layer samples the tail beyond `r = 3.6542` with
//!   Marsaglia's exponential method.
//!
//! ```
//! use mbrl_mpc::noise::NoiseRng;
//!
//! let mut caller = mbrl_core::seed::rng_from_seed(7);
//! let mut noise = NoiseRng::from_rng(&mut caller);
//! let mut z = vec![0.0; 100_000];
//! noise.fill_standard_normal(&mut z);
//! let mean = z.iter().sum::<f64>() / z.len() as f64;
//! let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / z.len() as f64;
//! assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.01);
//!
//! // Same caller seed, same noise.
//! let mut again = NoiseRng::from_rng(&mut mbrl_core::seed::rng_from_seed(7));
//! assert_eq!(again.standard_normal(), z[0]);
//! ```

use std::convert::Infallible;
use std::sync::LazyLock;

use rand::{Rng, TryRng};

use mbrl_core::optim::BlockAsk;

use crate::team::{self, ChunksMut};

/// The wyrand generator, for planning noise; see the [module docs](self).
///
/// It implements [`rand::Rng`], so it can be passed wherever a generator is expected (a
/// [`SampledDynamics`](mbrl_core::control::SampledDynamics) model's noise, say).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NoiseRng {
    s: u64,
}

/// The increment of wyrand's Weyl sequence.
const WY_ADD: u64 = 0xa076_1d64_78bd_642f;
/// The constant wyrand multiplies by (XORed into the state).
const WY_XOR: u64 = 0xe703_7ed1_a0b4_28db;

/// One wyrand step: advances `s` and returns 64 random bits.
#[inline(always)]
fn wyrand(s: &mut u64) -> u64 {
    *s = s.wrapping_add(WY_ADD);
    let t = (*s as u128).wrapping_mul((*s ^ WY_XOR) as u128);
    (t >> 64) as u64 ^ t as u64
}

/// One step of SplitMix64, which scrambles a seed before it starts a stream.
#[inline]
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl NoiseRng {
    /// A generator from a 64-bit seed (scrambled with SplitMix64, so that nearby seeds
    /// start far apart on the sequence).
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut state = seed;
        NoiseRng {
            s: splitmix64(&mut state),
        }
    }

    /// A generator seeded with one `u64` drawn from `rng`.
    pub fn from_rng<R: Rng + ?Sized>(rng: &mut R) -> Self {
        NoiseRng::seed_from_u64(rng.next_u64())
    }

    /// The next 64 random bits.
    #[inline(always)]
    pub fn next_bits(&mut self) -> u64 {
        wyrand(&mut self.s)
    }

    /// A uniform draw from the open interval `(0, 1)` (53 bits).
    #[inline]
    pub fn open01(&mut self) -> f64 {
        ((self.next_bits() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform draw from `[0, 1)` (53 bits).
    #[inline]
    pub fn uniform01(&mut self) -> f64 {
        (self.next_bits() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform index in `0..n` (`n >= 1`), by Lemire's multiply-shift (bias below
    /// `n / 2^64`, far below anything a planner can see).
    #[inline]
    pub fn index(&mut self, n: usize) -> usize {
        ((self.next_bits() as u128 * n as u128) >> 64) as usize
    }

    /// A standard normal draw (ziggurat).
    #[inline]
    pub fn standard_normal(&mut self) -> f64 {
        standard_normal_with(self, &ZIGGURAT)
    }

    /// Fills `out` with independent standard normal draws.
    pub fn fill_standard_normal(&mut self, out: &mut [f64]) {
        self.fill_with(out, |_, z| z);
    }

    /// Fills `out[j] = mean[j] + std[j] * z_j` for one row, `z_j` standard normal: the
    /// inner loop of Gaussian shooting. The three slices have the same length.
    #[inline]
    pub fn fill_gaussian_row(&mut self, mean: &[f64], std: &[f64], out: &mut [f64]) {
        self.fill_with(out, |j, z| mean[j] + std[j] * z);
    }

    /// `out[j] = f(j, z_j)` with `z_j` standard normal. The generator's state is held in
    /// a local for the loop (so that it stays in a register) and written back around the
    /// rare slow path of the ziggurat.
    #[inline(always)]
    fn fill_with(&mut self, out: &mut [f64], f: impl Fn(usize, f64) -> f64) {
        let z = &*ZIGGURAT;
        let mut s = self.s;
        for (j, o) in out.iter_mut().enumerate() {
            let bits = wyrand(&mut s);
            let i = (bits & 0xff) as usize;
            let u = f64::from_bits((bits >> 12) | 0x4000_0000_0000_0000) - 3.0;
            let x = u * z.x[i];
            let v = if x.abs() < z.x[i + 1] {
                x
            } else {
                self.s = s;
                let v = slow_normal(self, z, i, u, x);
                s = self.s;
                v
            };
            *o = f(j, v);
        }
        self.s = s;
    }
}

impl TryRng for NoiseRng {
    type Error = Infallible;

    #[inline]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok((self.next_bits() >> 32) as u32)
    }

    #[inline]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.next_bits())
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        let mut chunks = dst.chunks_exact_mut(8);
        for c in &mut chunks {
            c.copy_from_slice(&self.next_bits().to_le_bytes());
        }
        let rest = chunks.into_remainder();
        if !rest.is_empty() {
            let bytes = self.next_bits().to_le_bytes();
            rest.copy_from_slice(&bytes[..rest.len()]);
        }
        Ok(())
    }
}

/// The ziggurat of the standard normal: layer edges `x` and densities `f(x) = exp(-x^2/2)`.
pub(crate) struct Ziggurat {
    x: [f64; 257],
    f: [f64; 257],
}

/// `r`, the start of the tail (256 layers).
const ZIG_R: f64 = 3.654_152_885_361_009;
/// `v`, the area of every layer under the unnormalised density.
const ZIG_V: f64 = 0.004_928_673_233_99;

impl Ziggurat {
    fn new() -> Self {
        let pdf = |x: f64| (-0.5 * x * x).exp();
        let mut x = [0.0; 257];
        x[0] = ZIG_V / pdf(ZIG_R);
        x[1] = ZIG_R;
        for i in 2..256 {
            x[i] = (-2.0 * (ZIG_V / x[i - 1] + pdf(x[i - 1])).ln()).sqrt();
        }
        x[256] = 0.0;
        let mut f = [0.0; 257];
        for i in 0..257 {
            f[i] = pdf(x[i]);
        }
        Ziggurat { x, f }
    }
}

pub(crate) static ZIGGURAT: LazyLock<Ziggurat> = LazyLock::new(Ziggurat::new);

#[inline(always)]
pub(crate) fn standard_normal_with(rng: &mut NoiseRng, z: &Ziggurat) -> f64 {
    let bits = rng.next_bits();
    let i = (bits & 0xff) as usize;
    // 52 high bits as a float in [2, 4), minus 3: a uniform in [-1, 1).
    let u = f64::from_bits((bits >> 12) | 0x4000_0000_0000_0000) - 3.0;
    let x = u * z.x[i];
    if x.abs() < z.x[i + 1] {
        return x;
    }
    slow_normal(rng, z, i, u, x)
}

/// The rare cases of the ziggurat (1.2% of draws): the tail and the wedges.
#[cold]
#[inline(never)]
fn slow_normal(rng: &mut NoiseRng, z: &Ziggurat, mut i: usize, mut u: f64, mut x: f64) -> f64 {
    loop {
        if i == 0 {
            // The tail beyond r (Marsaglia 1964): x = -ln(U1)/r, y = -ln(U2), accept when
            // 2y >= x^2; the sample is r + x with the sign of u.
            loop {
                let xt = -rng.open01().ln() / ZIG_R;
                let yt = -rng.open01().ln();
                if 2.0 * yt >= xt * xt {
                    return if u < 0.0 { -(ZIG_R + xt) } else { ZIG_R + xt };
                }
            }
        }
        if z.f[i + 1] + (z.f[i] - z.f[i + 1]) * rng.uniform01() < (-0.5 * x * x).exp() {
            return x;
        }
        let bits = rng.next_bits();
        i = (bits & 0xff) as usize;
        u = f64::from_bits((bits >> 12) | 0x4000_0000_0000_0000) - 3.0;
        x = u * z.x[i];
        if x.abs() < z.x[i + 1] {
            return x;
        }
    }
}

/// A seed per block for the next population, drawn from the caller's generator before
/// any block is written (so the blocks' streams do not depend on where they run).
pub(crate) fn draw_seeds<R: Rng + ?Sized>(seeds: &mut [u64], rng: &mut R) {
    for s in seeds {
        *s = rng.next_u64();
    }
}

/// Writes every block of `population` (rows of `d` numbers) with `fill`, on the
/// planning thread's [team] with the `parallel` feature; the numbers are
/// the same either way, since a block's are fixed by its index.
pub(crate) fn fill_all(population: &mut [f64], d: usize, fill: &dyn BlockAsk) {
    let width = (fill.block_rows() * d).max(1);
    let blocks = population.len().div_ceil(width);
    team::for_each(blocks, ChunksMut::new(population, width), |b, block| {
        fill.fill_block(b, block)
    });
}

/// The checks and the spread of a sampler's `warm_start`: `mean` has `d` finite
/// entries; `spread`, when given, has `d` entries that are finite and non-negative and
/// is copied into `std`, else `std` is filled with `default`. Returns whether a spread
/// was given.
pub(crate) fn warm_spread(
    d: usize,
    mean: &[f64],
    spread: Option<&[f64]>,
    std: &mut [f64],
    default: f64,
) -> mbrl_core::Result<bool> {
    use mbrl_core::error::{check_all_finite, check_dim};
    check_dim("mean", d, mean.len())?;
    check_all_finite("mean", mean)?;
    match spread {
        Some(s) => {
            check_dim("spread", d, s.len())?;
            if let Some(i) = s.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(mbrl_core::Error::invalid(
                    "spread",
                    s[i],
                    format!("must be non-negative and finite (coordinate {i})"),
                ));
            }
            std.copy_from_slice(s);
            Ok(true)
        }
        None => {
            std.fill(default);
            Ok(false)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn wyrand_follows_its_definition() {
        // The first outputs from the state 1, computed with Python's big integers from
        // the published algorithm: s += 0xa0761d6478bd642f;
        // t = s * (s ^ 0xe7037ed1a0b428db) (128 bits); out = (t >> 64) ^ (t mod 2^64).
        let mut g = NoiseRng { s: 1 };
        let expected: [u64; 5] = [
            14839104130206199084,
            7050053486739369280,
            10158010531033381599,
            410858439827017610,
            113766859181174372,
        ];
        for e in expected {
            assert_eq!(g.next_bits(), e);
        }
    }

    #[test]
    fn seeding_is_deterministic_and_streams_differ() {
        let a: Vec<u64> = {
            let mut g = NoiseRng::seed_from_u64(0);
            (0..4).map(|_| g.next_bits()).collect()
        };
        let b: Vec<u64> = {
            let mut g = NoiseRng::seed_from_u64(0);
            (0..4).map(|_| g.next_bits()).collect()
        };
        let c: Vec<u64> = {
            let mut g = NoiseRng::seed_from_u64(1);
            (0..4).map(|_| g.next_bits()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn ziggurat_layers_have_equal_area() {
        let z = Ziggurat::new();
        // Each layer i >= 1 is the rectangle x_i * (f(x_{i+1}) - f(x_i)) of area v; the
        // last edge is 0 with f = 1.
        for i in 1..255 {
            let area = z.x[i] * (z.f[i + 1] - z.f[i]);
            assert!((area - ZIG_V).abs() < 1e-12, "layer {i}: {area}");
        }
        assert!(z.x[255] > 0.0 && z.x[255] < 0.3, "{}", z.x[255]);
    }

    /// Two-sample Kolmogorov-Smirnov statistic of sorted samples.
    fn ks(a: &[f64], b: &[f64]) -> f64 {
        let (mut i, mut j, mut d) = (0, 0, 0.0f64);
        while i < a.len() && j < b.len() {
            if a[i] <= b[j] {
                i += 1;
            } else {
                j += 1;
            }
            d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
        }
        d
    }

    #[test]
    fn normals_match_rand_distr_in_distribution_and_moments() {
        let n = 400_000;
        let mut g = NoiseRng::seed_from_u64(11);
        let mut ours = vec![0.0; n];
        g.fill_standard_normal(&mut ours);
        let mut reference_rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let mut theirs: Vec<f64> = (0..n)
            .map(|_| StandardNormal.sample(&mut reference_rng))
            .collect();
        let nf = n as f64;
        let m1 = ours.iter().sum::<f64>() / nf;
        let m2 = ours.iter().map(|x| x * x).sum::<f64>() / nf;
        let m4 = ours.iter().map(|x| x.powi(4)).sum::<f64>() / nf;
        // Standard errors: 1/sqrt(n) = 0.0016 for the mean, sqrt(2/n) = 0.0022 for the
        // second moment, sqrt(96/n) = 0.015 for the fourth (E z^8 - 9 = 96).
        assert!(m1.abs() < 0.008, "mean {m1}");
        assert!((m2 - 1.0).abs() < 0.011, "variance {m2}");
        assert!((m4 - 3.0).abs() < 0.075, "fourth moment {m4}");
        // The tail beyond r = 3.654 has probability 2.58e-4 (both sides): about 103
        // draws; the tail sampler is exercised and its rate is right.
        let tail = ours.iter().filter(|x| x.abs() > ZIG_R).count() as f64;
        assert!((tail - 103.3).abs() < 5.0 * 103.3f64.sqrt(), "tail {tail}");
        ours.sort_by(f64::total_cmp);
        theirs.sort_by(f64::total_cmp);
        // KS critical value at alpha = 0.001 for two samples of n: 1.95 sqrt(2/n).
        let d = ks(&ours, &theirs);
        assert!(d < 1.95 * (2.0 / nf).sqrt(), "KS distance {d}");
    }

    #[test]
    fn uniform_helpers_stay_in_range() {
        let mut g = NoiseRng::seed_from_u64(3);
        for _ in 0..10_000 {
            let u = g.open01();
            assert!(u > 0.0 && u < 1.0);
            let v = g.uniform01();
            assert!((0.0..1.0).contains(&v));
            assert!(g.index(7) < 7);
        }
        let mut bytes = [0u8; 13];
        g.try_fill_bytes(&mut bytes).unwrap();
        assert!(bytes.iter().any(|&b| b != 0));
    }
}
