//! Activation functions of the hidden layers, applied element-wise to whole batches.
//!
//! ```text
//!   ReLU:  h = max(z, 0)                 h' = 1[z > 0]
//!   tanh:  h = tanh z                    h' = 1 - h^2
//!   SiLU:  h = z s(z),  s = 1/(1+e^-z)   h' = s (1 + z (1 - s))     (swish, Ramachandran et al. 2017)
//! ```
//!
//! The exponentials of tanh and SiLU are the only transcendental work of a forward pass,
//! one per hidden unit and sample, and with the standard library's scalar `exp` they cost
//! several times the matrix products of a 200-unit layer. [`exp`] is a branch-free
//! Cody-Waite reduction with a degree-12 polynomial (relative error below `1e-15` on the
//! range used), and the loops over a batch run under `pulp`'s runtime dispatch, compiled
//! for AVX2 and FMA where the CPU has them (4 lanes of fused multiply-adds) and for the
//! baseline otherwise, with the same values either way (every operation is exact or
//! fused, none depends on the lane count).
//!
//! ```
//! use mbrl_uncertainty::nn::Activation;
//!
//! assert_eq!(Activation::Relu.value(-1.0), 0.0);
//! assert!((Activation::Tanh.value(0.5) - 0.5f64.tanh()).abs() < 1e-15);
//! // SiLU(z) = z / (1 + e^-z); its slope at 0 is 1/2.
//! assert!((Activation::Silu.value(1.0) - 1.0 / (1.0 + (-1.0f64).exp())).abs() < 1e-15);
//! assert!((Activation::Silu.derivative(0.0) - 0.5).abs() < 1e-15);
//! ```

/// The non-linearity of a hidden layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Activation {
    /// Rectified linear unit, `max(z, 0)`.
    Relu,
    /// Hyperbolic tangent.
    Tanh,
    /// Sigmoid-weighted linear unit (swish), `z / (1 + e^-z)`: the activation of PETS.
    /// The default.
    #[default]
    Silu,
}

impl Activation {
    /// `h(z)`.
    #[inline]
    pub fn value(self, z: f64) -> f64 {
        match self {
            Activation::Relu => z.max(0.0),
            Activation::Tanh => tanh(z),
            Activation::Silu => z * sigmoid(z),
        }
    }

    /// `h'(z)`.
    #[inline]
    pub fn derivative(self, z: f64) -> f64 {
        match self {
            Activation::Relu => {
                if z > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Activation::Tanh => {
                let h = tanh(z);
                1.0 - h * h
            }
            Activation::Silu => {
                let s = sigmoid(z);
                s * (1.0 + z * (1.0 - s))
            }
        }
    }

    /// Overwrites the pre-activations `z` with `h(z)`.
    pub(crate) fn forward(self, z: &mut [f64]) {
        pulp::Arch::new().dispatch(Lanes {
            act: self,
            z,
            deriv: None,
        })
    }

    #[inline(always)]
    fn forward_lanes(self, z: &mut [f64]) {
        match self {
            Activation::Relu => z.iter_mut().for_each(|v| *v = v.max(0.0)),
            Activation::Tanh => z.iter_mut().for_each(|v| *v = tanh(*v)),
            Activation::Silu => z.iter_mut().for_each(|v| *v *= sigmoid(*v)),
        }
    }

    /// Overwrites `z` with `h(z)` and writes `h'(z)` into `deriv` (the factor the
    /// backward pass multiplies by).
    pub(crate) fn forward_with_derivative(self, z: &mut [f64], deriv: &mut [f64]) {
        debug_assert_eq!(z.len(), deriv.len());
        pulp::Arch::new().dispatch(Lanes {
            act: self,
            z,
            deriv: Some(deriv),
        })
    }

    #[inline(always)]
    fn forward_with_derivative_lanes(self, z: &mut [f64], deriv: &mut [f64]) {
        match self {
            Activation::Relu => {
                for (v, d) in z.iter_mut().zip(deriv.iter_mut()) {
                    *d = if *v > 0.0 { 1.0 } else { 0.0 };
                    *v = v.max(0.0);
                }
            }
            Activation::Tanh => {
                for (v, d) in z.iter_mut().zip(deriv.iter_mut()) {
                    let h = tanh(*v);
                    *d = 1.0 - h * h;
                    *v = h;
                }
            }
            Activation::Silu => {
                for (v, d) in z.iter_mut().zip(deriv.iter_mut()) {
                    let s = sigmoid(*v);
                    *d = s * (1.0 + *v * (1.0 - s));
                    *v *= s;
                }
            }
        }
    }

    /// A short lowercase name (`"relu"`, `"tanh"`, `"silu"`).
    pub fn name(self) -> &'static str {
        match self {
            Activation::Relu => "relu",
            Activation::Tanh => "tanh",
            Activation::Silu => "silu",
        }
    }
}

/// One activation loop, run by `pulp` inside a function compiled for the CPU's SIMD
/// features: `with_simd` and everything it calls are inlined into it.
struct Lanes<'a> {
    act: Activation,
    z: &'a mut [f64],
    deriv: Option<&'a mut [f64]>,
}

impl pulp::WithSimd for Lanes<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        match self.deriv {
            None => self.act.forward_lanes(self.z),
            Some(d) => self.act.forward_with_derivative_lanes(self.z, d),
        }
    }
}

/// `e^x`, for `x` clamped to `[-708, 709]` (the range of normal results), to within
/// `1e-15` relative of the exact value. Branch-free so that loops over it vectorise:
/// `x = k ln 2 + r` with `k = round(x / ln 2)` (read from the bits of a shifted sum, no
/// float-to-int conversion), `|r| <= ln 2 / 2`, `e^r` by its Taylor polynomial of degree
/// 12 (remainder below `2e-16`) evaluated by Estrin's scheme (a dependency chain of 5
/// fused multiply-adds instead of Horner's 12), and `2^k` built in the exponent bits.
/// Every step is a fused multiply-add or an exact bit operation, so the value is the same
/// whether or not the loop runs on SIMD lanes.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // ln 2 split so that k * LN2_HI is exact for |k| < 2^11.
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 1.5 * 2^52: adding it rounds to an integer kept in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    // 1/n!, n = 0 .. 12.
    const C: [f64; 13] = [
        1.0,
        1.0,
        0.5,
        1.666_666_666_666_666_6e-1,
        4.166_666_666_666_666_4e-2,
        8.333_333_333_333_333e-3,
        1.388_888_888_888_889e-3,
        1.984_126_984_126_984e-4,
        2.480_158_730_158_73e-5,
        2.755_731_922_398_589e-6,
        2.755_731_922_398_589e-7,
        2.505_210_838_544_172e-8,
        2.087_675_698_786_81e-9,
    ];
    let x = x.clamp(-708.0, 709.0);
    let t = x.mul_add(LOG2E, SHIFT);
    let k = t - SHIFT;
    let r = k.mul_add(-LN2_LO, k.mul_add(-LN2_HI, x));
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p01 = C[1].mul_add(r, C[0]);
    let p23 = C[3].mul_add(r, C[2]);
    let p45 = C[5].mul_add(r, C[4]);
    let p67 = C[7].mul_add(r, C[6]);
    let p89 = C[9].mul_add(r, C[8]);
    let p1011 = C[11].mul_add(r, C[10]);
    let p03 = p23.mul_add(r2, p01);
    let p47 = p67.mul_add(r2, p45);
    let p811 = p1011.mul_add(r2, p89);
    let p812 = C[12].mul_add(r4, p811);
    let p07 = p47.mul_add(r4, p03);
    let p = p812.mul_add(r8, p07);
    // 2^k: the low bits of t hold k in two's complement; shift them into the exponent.
    let scale = f64::from_bits((t.to_bits() << 52).wrapping_add(1023u64 << 52));
    p * scale
}

/// The logistic function `1 / (1 + e^-z)`, through [`exp`].
#[inline(always)]
pub fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + exp(-z))
}

/// `tanh z = 1 - 2 / (1 + e^(2z))`, through [`exp`] (absolute error below `1e-15`).
#[inline(always)]
pub fn tanh(z: f64) -> f64 {
    1.0 - 2.0 / (1.0 + exp(2.0 * z))
}

/// `softplus(x) = ln(1 + e^x)`, without overflow: `max(x, 0) + ln(1 + e^-|x|)`.
#[inline]
pub fn softplus(x: f64) -> f64 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_matches_std() {
        let mut worst: f64 = 0.0;
        let mut x = -700.0;
        while x < 700.0 {
            let rel = (exp(x) - x.exp()).abs() / x.exp();
            worst = worst.max(rel);
            x += 0.0137;
        }
        assert!(worst < 1e-15, "worst relative error {worst:e}");
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(-1e6) > 0.0 && exp(-1e6) < 1e-300);
        assert!(exp(1e6).is_finite());
        assert!(exp(f64::NAN).is_nan());
    }

    #[test]
    fn tanh_sigmoid_softplus_match_std() {
        let mut z = -40.0;
        while z < 40.0 {
            assert!((tanh(z) - z.tanh()).abs() < 2e-16 * 8.0, "tanh({z})");
            let s = 1.0 / (1.0 + (-z).exp());
            assert!((sigmoid(z) - s).abs() <= 1e-15 * s, "sigmoid({z})");
            assert!((softplus(z) - z.exp().ln_1p()).abs() < 1e-14 * (1.0 + z.abs()));
            z += 0.01;
        }
        assert_eq!(softplus(1000.0), 1000.0);
        assert!(softplus(-1000.0) >= 0.0);
    }
}
