//! The float types every target runs in (`f64`, the crate's default, and
//! `f32`), and what the harness needs of them beyond the oracle's
//! [`OracleFloat`] (bit patterns, ε, the exact conversion to `f64` that
//! reference computations and tolerances use): the edge cases the input codes
//! name and exact scaling by powers of two.
//!
//! Reference arithmetic: where the harness compares the crate's result with a
//! value it computes itself to a tolerance (counts against quotas, means
//! against their bounds), it converts the crate's floats to `f64` with
//! [`OracleFloat::to_f64`], which is exact for both types, and computes there.
//! For `f64` that is the arithmetic the checks always used; for `f32` the
//! reference is then far more precise than the crate (2⁻⁵³ against 2⁻²⁴), so
//! the tolerance, always a multiple of the crate's own `ε` (`F::EPSILON`),
//! bounds the crate's rounding alone. Where the harness models the crate's
//! exact bits (`f/q_α`, `Σ α_k p_k` in index order, the quotas of
//! `cost_budget`), it computes in the crate's type, as a caller would.

use crate::input::Encoder;
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::Float;
pub use misalloc_support::oracle::lit;
use misalloc_support::oracle::OracleFloat;

/// A float type the harness runs the crate in: what the oracle needs of it
/// ([`OracleFloat`]: its name, `ε`, count limit, bits and exact widening), and
/// what the input codes and the targets' models need besides.
pub trait FuzzFloat: OracleFloat {
    /// The smallest positive normal value.
    const MIN_POSITIVE: Self;
    /// NaN.
    const NAN: Self;
    /// `−∞`.
    const NEG_INFINITY: Self;
    /// The edge cases a `Num` code names with one byte (at most 64).
    const SPECIAL: &'static [Self];
    /// The exponent range of the `m · 2^e` code: `e = (i16) % EXP_SPAN`, from
    /// below the smallest subnormal to beyond overflow.
    const EXP_SPAN: i32;
    /// Sample counts the count codes name with one byte (none for `f64`, whose
    /// format predates them; for `f32` the counts around `2^24`, where
    /// `u32 → f32` starts to round, and around `u32::MAX`).
    const SPECIAL_COUNTS: &'static [u32];

    /// Reads the raw bits of a `Num` of kind 3 (8 bytes for `f64`, 4 for `f32`).
    fn raw(u: &mut Unstructured) -> Result<Self>;
    /// Writes the raw bits read by [`FuzzFloat::raw`].
    fn write_raw(self, e: &mut Encoder);
    /// `m · 2^e`, computed in exact steps so nothing overflows on the way
    /// (a single rounding at the end, if the result is subnormal).
    fn scaled(m: i8, e: i32) -> Self;
    /// `2^k` exactly, for `k` within the normal exponent range.
    fn pow2(k: i32) -> Self;
    /// Whether `2^k` is a normal number of the type.
    fn pow2_is_normal(k: i32) -> bool;
    /// Finite, non-zero and not subnormal.
    fn is_normal(self) -> bool;
    /// The smaller of two values; a NaN argument loses.
    fn min(self, other: Self) -> Self;
    /// `self^k` (std's `powi`).
    fn powi(self, k: i32) -> Self;
    /// `self^y` (std's `powf`).
    fn powf(self, y: Self) -> Self;
    /// The exponent `k` by which the `rules` target scales `f` (moments by
    /// `2^k`, second moments by `4^k`) and costs (by `4^k`), from one input
    /// byte: `b − 128` for `f64`; `(b − 128) / 2` for `f32`, so that `4^k`
    /// (`2^−128 … 2^126`) is still a float of the type.
    fn scale_exponent(byte: u8) -> i32;
}

/// `2^k` as an `f64` bit pattern (`|k| ≤ 1022`).
const fn pow2_f64(k: i32) -> f64 {
    f64::from_bits(((1023 + k) as u64) << 52)
}

/// `2^k` as an `f32` bit pattern (`|k| ≤ 126`).
const fn pow2_f32(k: i32) -> f32 {
    f32::from_bits(((127 + k) as u32) << 23)
}

/// The `f64` edge cases (the table of the original format, unchanged).
pub const SPECIAL_F64: [f64; 48] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    -f64::NAN,
    f64::MIN_POSITIVE,
    -f64::MIN_POSITIVE,
    5e-324,                                // smallest subnormal
    -5e-324,                               // negative subnormal
    f64::from_bits(0x000f_ffff_ffff_ffff), // largest subnormal
    f64::MAX,
    f64::MIN,
    f64::EPSILON,
    1.0 - f64::EPSILON / 2.0, // largest below 1
    1.0 + f64::EPSILON,
    <f64 as Float>::MAX_ABS,
    -<f64 as Float>::MAX_ABS,
    f64::from_bits(<f64 as Float>::MAX_ABS.to_bits() + 1), // next above MAX_ABS
    1.340_780_792_994_259_6e154,                           // sqrt(MAX), rounded
    f64::MAX / 2.0,
    1e-300,
    1e300,
    1e-160,
    1e160,
    1e-10,
    1e10,
    0.1,
    1.0 / 3.0,
    f64::from_bits((1.0f64 / 3.0).to_bits() + 1), // next above 1/3
    0.125,
    f64::from_bits(0.125f64.to_bits() + 1), // next above 1/8
    f64::from_bits(0.5f64.to_bits() + 1),   // next above 1/2
    0.25,
    0.0125, // default floor for N = 8
    4_294_967_295.0,
    4_294_967_296.0,
    9_007_199_254_740_992.0,      // 2^53
    18_446_744_073_709_551_616.0, // 2^64
    -2.0,
    3.0,
    1e-5,
    1e5,
    f64::from_bits(0x7ff0_0000_0000_0001), // signalling NaN
];

/// `2^62`, the `f32` magnitude limit.
const MAX_ABS_F32: f32 = <f32 as Float>::MAX_ABS;

/// The `f32` edge cases: the same kinds as the `f64` table, at `f32`'s own
/// limits, and the values where `f32` rounding changes an answer: `fl(1/3)`,
/// which is *above* 1/3 in `f32` (below it in `f64`) and the one below it,
/// the largest valid floor for N = 3; `2^24`, above which `u32 → f32` rounds;
/// `2^62` (`MAX_ABS`) and `2^64`, whose squares are just below and just above
/// `f32::MAX`; the reciprocal `2^−62` (a ratio `1/p` at exactly `MAX_ABS`).
pub const SPECIAL_F32: [f32; 52] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::NAN,
    -f32::NAN,
    f32::MIN_POSITIVE,
    -f32::MIN_POSITIVE,
    f32::from_bits(1),           // smallest subnormal, 1.4e-45
    -f32::from_bits(1),          // negative subnormal
    f32::from_bits(0x007f_ffff), // largest subnormal
    f32::MAX,
    f32::MIN,
    f32::EPSILON,
    1.0 - f32::EPSILON / 2.0, // largest below 1
    1.0 + f32::EPSILON,
    MAX_ABS_F32,
    -MAX_ABS_F32,
    f32::from_bits(MAX_ABS_F32.to_bits() + 1), // next above MAX_ABS
    f32::from_bits(0x5f7f_ffff),               // sqrt(MAX), rounded: next below 2^64
    f32::MAX / 2.0,
    1e-35,
    1e35,
    1e-19, // about sqrt(MIN_POSITIVE)
    1e19,  // about sqrt(MAX)
    1e-10,
    1e10,
    0.1,
    1.0 / 3.0,                                    // 0.33333334, above 1/3
    f32::from_bits((1.0f32 / 3.0).to_bits() + 1), // next above fl(1/3)
    0.125,
    f32::from_bits(0.125f32.to_bits() + 1), // next above 1/8
    f32::from_bits(0.5f32.to_bits() + 1),   // next above 1/2
    0.25,
    0.0125,       // default floor for N = 8
    16_777_216.0, // 2^24
    4_294_967_296.0,
    2_147_483_648.0,              // 2^31
    18_446_744_073_709_551_616.0, // 2^64
    -2.0,
    3.0,
    1e-5,
    1e5,
    f32::from_bits(0x7f80_0001),                  // signalling NaN
    f32::from_bits((1.0f32 / 3.0).to_bits() - 1), // 0.3333333, the largest f32 ≤ 1/3
    pow2_f32(63),                                 // 2^63: square 2^126, finite
    pow2_f32(-62),                                // 1 / MAX_ABS
    f32::from_bits(f32::MAX.to_bits() - 1),       // next below MAX
];

/// The counts the `f32` count codes name (see [`FuzzFloat::SPECIAL_COUNTS`]).
pub const SPECIAL_COUNTS_F32: [u32; 12] = [
    u32::MAX,
    u32::MAX - 1,
    1 << 24,
    (1 << 24) + 1,
    (1 << 24) - 1,
    (1 << 25) + 3,
    1 << 31,
    (1 << 31) + 1,
    3 << 30,
    100_000_007,
    u32::MAX / 3,
    u32::MAX - 255,
];

impl FuzzFloat for f64 {
    const MIN_POSITIVE: f64 = f64::MIN_POSITIVE;
    const NAN: f64 = f64::NAN;
    const NEG_INFINITY: f64 = f64::NEG_INFINITY;
    const SPECIAL: &'static [f64] = &SPECIAL_F64;
    const EXP_SPAN: i32 = 1100;
    const SPECIAL_COUNTS: &'static [u32] = &[];

    fn raw(u: &mut Unstructured) -> Result<Self> {
        Ok(f64::from_bits(u64::arbitrary(u)?))
    }
    fn write_raw(self, e: &mut Encoder) {
        e.u64(self.to_bits());
    }
    fn scaled(m: i8, e: i32) -> Self {
        let mut x = f64::from(m);
        let mut e = e;
        while e > 0 {
            let step = e.min(1000);
            x *= pow2_f64(step);
            e -= step;
        }
        while e < 0 {
            let step = (-e).min(1000);
            x /= pow2_f64(step);
            e += step;
        }
        x
    }
    fn pow2(k: i32) -> Self {
        assert!((-1022..=1023).contains(&k), "2^{k} is not a normal f64");
        f64::from_bits(((1023 + k) as u64) << 52)
    }
    fn pow2_is_normal(k: i32) -> bool {
        (-1022..=1023).contains(&k)
    }
    fn is_normal(self) -> bool {
        f64::is_normal(self)
    }
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    fn powi(self, k: i32) -> Self {
        f64::powi(self, k)
    }
    fn powf(self, y: Self) -> Self {
        f64::powf(self, y)
    }
    fn scale_exponent(byte: u8) -> i32 {
        i32::from(byte) - 128
    }
}

impl FuzzFloat for f32 {
    const MIN_POSITIVE: f32 = f32::MIN_POSITIVE;
    const NAN: f32 = f32::NAN;
    const NEG_INFINITY: f32 = f32::NEG_INFINITY;
    const SPECIAL: &'static [f32] = &SPECIAL_F32;
    /// `m · 2^e` with `|m| ≤ 128` spans `2^−149 … 2^128` for `e` in about
    /// `−156 … 128`; 170 reaches a little beyond both ends.
    const EXP_SPAN: i32 = 170;
    const SPECIAL_COUNTS: &'static [u32] = &SPECIAL_COUNTS_F32;

    fn raw(u: &mut Unstructured) -> Result<Self> {
        Ok(f32::from_bits(u32::arbitrary(u)?))
    }
    fn write_raw(self, e: &mut Encoder) {
        e.u32(self.to_bits());
    }
    fn scaled(m: i8, e: i32) -> Self {
        let mut x = f32::from(m);
        let mut e = e;
        while e > 0 {
            let step = e.min(100);
            x *= pow2_f32(step);
            e -= step;
        }
        while e < 0 {
            let step = (-e).min(100);
            x /= pow2_f32(step);
            e += step;
        }
        x
    }
    fn pow2(k: i32) -> Self {
        assert!((-126..=127).contains(&k), "2^{k} is not a normal f32");
        f32::from_bits(((127 + k) as u32) << 23)
    }
    fn pow2_is_normal(k: i32) -> bool {
        (-126..=127).contains(&k)
    }
    fn is_normal(self) -> bool {
        f32::is_normal(self)
    }
    fn min(self, other: Self) -> Self {
        f32::min(self, other)
    }
    fn powi(self, k: i32) -> Self {
        f32::powi(self, k)
    }
    fn powf(self, y: Self) -> Self {
        f32::powf(self, y)
    }
    fn scale_exponent(byte: u8) -> i32 {
        (i32::from(byte) - 128) / 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distinct<F: FuzzFloat>() {
        let s = F::SPECIAL;
        assert!(s.len() <= 64, "{}: {} specials", F::NAME, s.len());
        for (i, a) in s.iter().enumerate() {
            for b in &s[..i] {
                assert_ne!(a.to_bits64(), b.to_bits64(), "{}: {a:e} twice", F::NAME);
            }
        }
    }

    #[test]
    fn specials_are_distinct() {
        distinct::<f64>();
        distinct::<f32>();
    }

    #[test]
    fn f32_specials_are_what_they_say() {
        let s = SPECIAL_F32;
        assert_eq!(s[23], f32::MAX.sqrt());
        assert_eq!(s[22].to_bits(), MAX_ABS_F32.to_bits() + 1);
        assert_eq!(s[20], pow2_f32(62));
        assert!(f64::from(s[32]) > 1.0 / 3.0, "fl32(1/3) is above 1/3");
        assert!(f64::from(s[48]) < 1.0 / 3.0 && s[48] < s[32]);
        assert!((s[49] * s[49]).is_finite() && !(s[42] * s[42]).is_finite());
        assert_eq!(s[50] * MAX_ABS_F32, 1.0);
        assert_eq!(s[14].to_bits(), 0x007f_ffff);
        assert!(s[14] < f32::MIN_POSITIVE);
    }

    #[test]
    fn scaled_reaches_both_ends() {
        assert_eq!(<f32 as FuzzFloat>::scaled(1, -149), f32::from_bits(1));
        assert_eq!(<f32 as FuzzFloat>::scaled(1, 127), pow2_f32(127));
        assert_eq!(<f32 as FuzzFloat>::scaled(2, 127), f32::INFINITY);
        assert_eq!(<f32 as FuzzFloat>::scaled(-3, 2), -12.0);
        assert_eq!(<f32 as FuzzFloat>::scaled(1, -169), 0.0);
        assert_eq!(<f64 as FuzzFloat>::scaled(1, -1074), 5e-324);
    }

    /// The crate's own conversion, reached through the `Float` bound.
    fn crate_unit<F: Float>(bits: u64) -> F {
        F::unit_interval(bits)
    }

    #[test]
    fn documented_unit_is_float_unit_interval() {
        for bits in [0, 1, 1 << 11, 1 << 40, u64::MAX, 0x1234_5678_9abc_def0] {
            assert_eq!(
                <f64 as OracleFloat>::documented_unit(bits).to_bits(),
                crate_unit::<f64>(bits).to_bits()
            );
            assert_eq!(
                <f32 as OracleFloat>::documented_unit(bits).to_bits(),
                crate_unit::<f32>(bits).to_bits()
            );
        }
    }
}
