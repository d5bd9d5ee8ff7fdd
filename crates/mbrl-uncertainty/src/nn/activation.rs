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
//! as much as the matrix products of a 200-unit layer. [`exp`] is a branch-free
//! Cody-Waite reduction with a degree-12 polynomial (relative error below `1e-15` on the
//! range used), written so that the compiler vectorises the loops over a batch.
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
    #[inline]
    pub(crate) fn forward(self, z: &mut [f64]) {
        match self {
            Activation::Relu => z.iter_mut().for_each(|v| *v = v.max(0.0)),
            Activation::Tanh => z.iter_mut().for_each(|v| *v = tanh(*v)),
            Activation::Silu => z.iter_mut().for_each(|v| *v *= sigmoid(*v)),
        }
    }

    /// Overwrites `z` with `h(z)` and writes `h'(z)` into `deriv` (the factor the
    /// backward pass multiplies by).
    #[inline]
    pub(crate) fn forward_with_derivative(self, z: &mut [f64], deriv: &mut [f64]) {
        debug_assert_eq!(z.len(), deriv.len());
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

/// `e^x`, for `x` clamped to `[-708, 709]` (the range of normal results), to within
/// `1e-15` relative of the exact value. Branch-free so that loops over it vectorise:
/// `x = k ln 2 + r` with `k = round(x / ln 2)` (read from the bits of a shifted sum, no
/// float-to-int conversion), `|r| <= ln 2 / 2`, `e^r` by its Taylor polynomial of degree
/// 12 (remainder below `2e-16`), and `2^k` built in the exponent bits.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // ln 2 split so that k * LN2_HI is exact for |k| < 2^11.
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 1.5 * 2^52: adding it rounds to an integer kept in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let x = x.clamp(-708.0, 709.0);
    let t = x * LOG2E + SHIFT;
    let k = t - SHIFT;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // Horner on 1/n!, n = 12 .. 0.
    let mut p = 2.087_675_698_786_81e-9; // 1/12!
    p = p * r + 2.505_210_838_544_172e-8; // 1/11!
    p = p * r + 2.755_731_922_398_589e-7; // 1/10!
    p = p * r + 2.755_731_922_398_589e-6; // 1/9!
    p = p * r + 2.480_158_730_158_73e-5; // 1/8!
    p = p * r + 1.984_126_984_126_984e-4; // 1/7!
    p = p * r + 1.388_888_888_888_889e-3; // 1/6!
    p = p * r + 8.333_333_333_333_333e-3; // 1/5!
    p = p * r + 4.166_666_666_666_666_4e-2; // 1/4!
    p = p * r + 1.666_666_666_666_666_6e-1; // 1/3!
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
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
