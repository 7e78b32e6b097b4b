//! What the oracle needs of a float type beyond [`misalloc::Float`]: its name,
//! `ε`, its count limit, bit patterns, the exact conversion to `f64` that
//! reference computations and tolerances use, and `unit_interval` written out.
//!
//! Reference arithmetic: where a check compares the crate's result with a
//! value it computes itself to a tolerance (counts against quotas, sums
//! against 1), it converts the crate's floats to `f64` with
//! [`OracleFloat::to_f64`], which is exact for both types, and computes there.
//! For `f32` the reference is then far more precise than the crate (2⁻⁵³
//! against 2⁻²⁴), so the tolerance, always a multiple of the crate's own `ε`,
//! bounds the crate's rounding alone. Where a check models the crate's exact
//! bits (`Σ α_k p_k` in index order, the quotas of `cost_budget`), it
//! computes in the crate's type, as a caller would.

use core::fmt::LowerExp;
use misalloc::Float;

/// A float type the oracle checks the crate in: `f64` and `f32`.
pub trait OracleFloat: Float + LowerExp {
    /// `"f64"` or `"f32"`, for messages.
    const NAME: &'static str;
    /// The machine epsilon `2^(1−p)`: `2⁻⁵²` for `f64`, `2⁻²³` for `f32`; the
    /// unit roundoff of one correctly rounded operation is `u = ε/2`.
    const EPSILON: Self;
    /// The most samples one accumulator stream counts (`Float::Count::MAX`):
    /// `u64::MAX` for `f64`, `u32::MAX` for `f32`. One more is refused with
    /// `Error::Overflow`.
    const MAX_COUNT: u64;

    /// The bit pattern, widened to `u64`.
    fn to_bits64(self) -> u64;
    /// The value as an `f64` (exact for both types).
    fn to_f64(self) -> f64;
    /// `u ∈ [0, 1)` as `Float::unit_interval` documents it, written out:
    /// `(bits >> 11) / 2^53` for `f64`, `(bits >> 40) / 2^24` for `f32`.
    fn documented_unit(bits: u64) -> Self;

    /// `ε` as an `f64`.
    fn eps() -> f64 {
        Self::EPSILON.to_f64()
    }

    /// The spacing of subnormals (the smallest positive value) as an `f64`:
    /// the absolute rounding error of one operation below `MIN_POSITIVE`.
    fn subnormal_step() -> f64 {
        Self::MIN_SUBNORMAL.to_f64()
    }
}

/// An exactly representable constant of the type (`F::from_f64`, which for
/// `f32` rounds; used only for constants that need no rounding, or where the
/// rounded value is what is meant).
pub fn lit<F: Float>(x: f64) -> F {
    F::from_f64(x)
}

impl OracleFloat for f64 {
    const NAME: &'static str = "f64";
    const EPSILON: f64 = f64::EPSILON;
    const MAX_COUNT: u64 = u64::MAX;

    fn to_bits64(self) -> u64 {
        self.to_bits()
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn documented_unit(bits: u64) -> Self {
        (bits >> 11) as f64 / 9_007_199_254_740_992.0
    }
}

impl OracleFloat for f32 {
    const NAME: &'static str = "f32";
    const EPSILON: f32 = f32::EPSILON;
    const MAX_COUNT: u64 = u32::MAX as u64;

    fn to_bits64(self) -> u64 {
        u64::from(self.to_bits())
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn documented_unit(bits: u64) -> Self {
        (bits >> 40) as f32 / 16_777_216.0
    }
}
