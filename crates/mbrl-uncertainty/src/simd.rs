//! Vectorised elementwise arithmetic for the kernel matrices.
//!
//! Building a kernel matrix evaluates `exp` once per pair of points: a million times for
//! 1000 training and 1000 test points. The scalar `libm` call cannot be vectorised; the
//! [`exp`] below is branch-free arithmetic that the compiler turns into SIMD code when the
//! loop that calls it is compiled for a wider instruction set: the kernels run their
//! column loops inside `pulp::Arch::dispatch` (AVX2 and FMA on x86-64, detected at run
//! time), 4 lanes wide. Every operation is IEEE-rounded (no fused multiply-add is
//! formed), so the values are the same on every instruction set.

/// `e^x` for `x <= 709`, within 2 ulp of the exact value (about `4e-16` relative);
/// results below `e^-708` (`~3e-308`) are flushed to 0.
///
/// Cody-Waite reduction `x = n ln 2 + r`, `|r| <= ln 2 / 2`, then the degree-12 Taylor
/// polynomial of `e^r` (truncation error `r^13 / 13! < 2e-16`) and the exponent `2^n` set
/// in the bits of the result.
#[inline(always)]
pub(crate) fn exp(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 1.5 * 2^52: adding it rounds to an integer held in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let xc = x.clamp(-708.0, 709.0);
    let t = xc * LOG2E + SHIFT;
    let n = t - SHIFT;
    let r = (xc - n * LN2_HI) - n * LN2_LO;
    let mut p = 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    let scale = f64::from_bits(((k + 1023) << 52) as u64);
    let v = p * scale;
    if x < -708.0 { 0.0 } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_is_accurate_to_two_ulp_on_the_kernel_range() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = -(i as f64) * 3.5e-3 + 1.0;
            let (a, b) = (exp(x), x.exp());
            if b > 1e-300 {
                worst = worst.max(((a - b) / b).abs());
            }
        }
        assert!(worst < 5e-16, "worst relative error {worst:e}");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-1e-300), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(-800.0), 0.0);
        assert!(exp(f64::NAN).is_nan());
    }
}
