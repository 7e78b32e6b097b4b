//! The float types the crate computes in: `f64` (the default) and `f32`.

use core::fmt::Debug;
use core::hash::Hash;
use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// A float type the crate's state and functions compute in: implemented for
/// `f64` (the default of every generic type) and `f32` (for FPUs without
/// double precision, such as the Cortex-M4F), and sealed: no other type can
/// implement it, and its arithmetic is the crate's own, not part of the API.
///
/// Only `+ − × ÷`, comparisons and the correctly rounded `sqrt` and `floor` of
/// [`libm`] are used, so results are the same bits on every target.
///
/// ```
/// use misalloc::{Config, Float, Rule, SampleAllocator};
/// let mut mis = SampleAllocator::<2, f32>::new(Config::new(Rule::MEq))?;
/// mis.record(0, 1.0, &[1.0, 0.5])?;
/// assert_eq!(core::mem::size_of_val(mis.alpha()), 8);
/// // A streamed value is limited so that its square is finite.
/// assert_eq!(<f32 as Float>::MAX_ABS, 2f32.powi(62));
/// # Ok::<(), misalloc::Error>(())
/// ```
pub trait Float: sealed::Real {
    /// The largest magnitude a streamed value may have: `2^510` for `f64`,
    /// `2^62` for `f32`, so that its square (and the square of a difference of
    /// two such values) stays far below the largest float. A larger value or
    /// ratio is refused with [`crate::Error::Overflow`].
    const MAX_ABS: Self;
    /// The relative pivot below which the control-variate regression
    /// ([`crate::fit_control_variates`]) treats a direction as collinear
    /// with the ones it has kept: `2^-26 ≈ √ε` for `f64`, `2^-7` for `f32`.
    /// Rounding makes the residual pivot of an exactly collinear direction
    /// of order `√n · ε` of its variance (a random walk of `n` rounding
    /// errors); for `n ≤ 2^32` that is at most `2^16 ε`, which is `2^-7` in
    /// `f32` and far below `2^-26` in `f64`.
    const RANK_TOLERANCE: Self;
}

// The documented margin of the rank tolerance: `2^16 ε` of each type is at most it.
const _: () = assert!(65536.0 * f32::EPSILON <= <f32 as Float>::RANK_TOLERANCE);
const _: () = assert!(65536.0 * f64::EPSILON <= <f64 as Float>::RANK_TOLERANCE);

impl Float for f64 {
    /// `2^510`.
    const MAX_ABS: Self = 3.351_951_982_485_649_3e153;
    /// `2^-26`.
    const RANK_TOLERANCE: Self = 1.490_116_119_384_765_6e-8;
}

impl Float for f32 {
    /// `2^62`.
    const MAX_ABS: Self = 4.611_686e18;
    /// `2^-7`.
    const RANK_TOLERANCE: Self = 0.007_812_5;
}

pub(crate) mod sealed {
    use super::{Add, AddAssign, Debug, Div, Hash, Mul, Neg, Sub};
    use crate::accumulator::Compensated;
    use crate::exact::ExactLayout;
    use crate::selection::UniformBits;

    /// With the `serde` feature, what a checkpoint needs of the float type
    /// ([`crate::checkpoint`]); without it, nothing.
    #[cfg(feature = "serde")]
    pub use crate::checkpoint::StoredFloat as MaybeStored;
    /// Without the `serde` feature, nothing.
    #[cfg(not(feature = "serde"))]
    pub trait MaybeStored {}
    #[cfg(not(feature = "serde"))]
    impl<T> MaybeStored for T {}

    /// With the `defmt` feature, `defmt::Format`; without it, nothing.
    #[cfg(feature = "defmt")]
    pub trait MaybeFormat: defmt::Format {}
    #[cfg(feature = "defmt")]
    impl<T: defmt::Format> MaybeFormat for T {}
    /// Without the `defmt` feature, nothing.
    #[cfg(not(feature = "defmt"))]
    pub trait MaybeFormat {}
    #[cfg(not(feature = "defmt"))]
    impl<T> MaybeFormat for T {}

    /// The arithmetic the crate needs of a float type; unnameable outside the
    /// crate, so [`super::Float`] is sealed.
    pub trait Real:
        Copy
        + Debug
        + Default
        + PartialEq
        + PartialOrd
        + Add<Output = Self>
        + Sub<Output = Self>
        + Mul<Output = Self>
        + Div<Output = Self>
        + Neg<Output = Self>
        + AddAssign
        + Send
        + Sync
        + 'static
        + Compensated
        + UniformBits
        + ExactLayout
        + MaybeStored
        + MaybeFormat
    {
        /// The sample count of an accumulator: `u64` for `f64`, `u32` for `f32`
        /// (an `f32` state counts at most `2^32 − 1` samples per stream, then
        /// refuses more with [`crate::Error::Overflow`]). Public getters return `u64`.
        type Count: Copy + Debug + Default + PartialEq + Eq + Hash + Into<u64> + TryFrom<u64> + Send + Sync + 'static;
        /// The stored exponent of a state's [`crate::scale::Scale`]: `i16` for `f64`,
        /// `i8` for `f32` (one byte, which the `f32` state has spare).
        type Exponent: Copy + Debug + PartialEq + Eq + Hash + Into<i32> + TryFrom<i32> + Send + Sync + 'static;
        /// The exponent that marks a [`crate::scale::Scale`] not yet fixed: outside
        /// `±MAX_SCALE_EXPONENT`.
        const UNSET_EXPONENT: Self::Exponent;
        /// `0`: the exponent of the unit `2^0`.
        const ZERO_EXPONENT: Self::Exponent;
        /// The largest `|e|` of a [`crate::scale::Scale`]: `1022` for `f64`, `126`
        /// for `f32`, so that `2^±e` is a normal float.
        const MAX_SCALE_EXPONENT: i32;
        /// A first value whose binary exponent is at most this in magnitude
        /// leaves a [`crate::scale::Scale`] at `2^0`: `2^±64` for `f64`, `2^±16` for
        /// `f32`, where squares and fourth powers of values many decades
        /// apart stay normal.
        const SCALE_FREE_EXPONENT: i32;

        /// `0`.
        const ZERO: Self;
        /// `1`.
        const ONE: Self;
        /// `+∞`.
        const INFINITY: Self;
        /// The largest finite value.
        const MAX: Self;
        /// A quiet NaN.
        #[doc(hidden)]
        const QUIET_NAN: Self;
        /// A count of zero.
        const NO_COUNT: Self::Count;
        /// The smallest positive (subnormal) value.
        const MIN_SUBNORMAL: Self;
        /// The smallest positive normal value.
        const MIN_NORMAL: Self;
        /// The machine epsilon `2^(1−p)`: `2^-52` for `f64`, `2^-23` for `f32`.
        const MACHINE_EPSILON: Self;
        /// The tolerance of the control-variate regression per `√n`:
        /// `2^7 ε` (`2^-45` for `f64`, `2^-16` for `f32`), a margin of `2^7`
        /// over the collinear pivot's `√n · ε` (measured between `0.1` and `3`
        /// times it). Over `n` samples the tolerance is
        /// `min(RANK_NOISE · √n, Float::RANK_TOLERANCE)`. Far below the cap at
        /// small `n`: a fixed tolerance of `2^-7` dropped genuine directions of
        /// a few `f32` samples (a pivot of `4 · 10⁻⁴` over eight), losing the
        /// exactness of an integrand in the span of the pdfs.
        const RANK_NOISE: Self;

        /// The correctly rounded square root ([`libm::sqrt`], [`libm::sqrtf`]).
        #[must_use]
        fn sqrt(self) -> Self;
        /// The largest integer not above `self` ([`libm::floor`], [`libm::floorf`]).
        #[must_use]
        fn floor(self) -> Self;
        /// The magnitude.
        #[must_use]
        fn abs(self) -> Self;
        /// The larger of two values; a NaN argument loses.
        #[must_use]
        fn max(self, other: Self) -> Self;
        /// Neither infinite nor NaN.
        fn is_finite(self) -> bool;
        /// NaN.
        fn is_nan(self) -> bool;
        /// `±∞`.
        fn is_infinite(self) -> bool;
        /// `n as Self` (rounded to nearest).
        fn from_u64(n: u64) -> Self;
        /// `count + 1` and its value as `Self` (rounded to nearest, as
        /// [`Real::from_u64`] rounds it), `None` when it does not fit in
        /// [`Real::Count`]. In the count's own width: for `f32` a `u32` add
        /// and one conversion, no 64-bit arithmetic (which a Cortex-M4 links as
        /// library routines).
        fn next_count(count: Self::Count) -> Option<(Self::Count, Self)>;
        /// `n as Self` (exact for `f64`, rounded to nearest for `f32`).
        fn from_u32(n: u32) -> Self;
        /// `n as Self` (rounded to nearest).
        fn from_usize(n: usize) -> Self;
        /// `x as Self` (exact for `f64`, rounded to nearest for `f32`).
        fn from_f64(x: f64) -> Self;
        /// `self as u32`: truncated, saturating, NaN to 0.
        fn to_u32(self) -> u32;
        /// `self as f64` (exact for both types).
        fn into_f64(self) -> f64;
        /// `self · 2^exponent`, exact unless the result overflows or is subnormal
        /// ([`libm::scalbn`], [`libm::scalbnf`]).
        #[doc(hidden)]
        #[must_use]
        fn scale_by_power_of_two(self, exponent: i32) -> Self;
        /// The binary exponent `⌊log2 |self|⌋` of a finite non-zero value, subnormals
        /// included ([`libm::ilogb`], [`libm::ilogbf`]).
        #[doc(hidden)]
        fn binary_exponent(self) -> i32;
        /// `2^exponent` for `|exponent| ≤ MAX_SCALE_EXPONENT`, built from its
        /// bits (no call): the factor a [`crate::scale::Scale`] multiplies by.
        #[doc(hidden)]
        fn power_of_two(exponent: i32) -> Self;
        /// `self · 2^exponent` for any `exponent`, rounded once (the
        /// method of musl's `scalbn`, in multiplications by normal powers of
        /// two, without libm's generic code): exact unless the result is
        /// subnormal, `±∞` past the range.
        #[doc(hidden)]
        fn times_power_of_two(self, exponent: i32) -> Self;
        /// Whether `0 ≤ self` and `count · self ≤ 1`: for `f64` as `self ≤ 1/count`
        /// and `count · self ≤ 1` in rounded `f64` arithmetic; for `f32` exactly,
        /// in integer arithmetic (which is what that `f64` check gives for an
        /// `f32` value, without linking `f64` arithmetic into `f32` firmware).
        #[doc(hidden)]
        fn is_share_of(self, count: usize) -> bool;
    }
}

use sealed::Real;

/// `x · 2^n` by at most three multiplications by normal powers of two
/// (`max` and `min` the type's normal exponent range, `digits` its
/// significand's bits): while `n` is beyond the range, steps of `2^max` or of
/// `2^(min + digits)`, which keep an intermediate normal so that only the last
/// multiplication rounds (musl's `scalbn`). No call, no panic.
fn times_power_of_two<F: Real>(x: F, n: i32, max: i32, min: i32, digits: i32) -> F {
    let (mut y, mut n) = (x, n);
    if n > max {
        y = y * F::power_of_two(max);
        n = n.saturating_sub(max);
        if n > max {
            y = y * F::power_of_two(max);
            n = n.saturating_sub(max).min(max);
        }
    } else if n < min {
        // `2^min · 2^digits` keeps the intermediate at least `digits` bits
        // above the subnormal range: the final multiplication rounds once.
        let step = min.saturating_add(digits);
        y = y * F::power_of_two(step);
        n = n.saturating_sub(step);
        if n < min {
            y = y * F::power_of_two(step);
            n = n.saturating_sub(step).max(min);
        }
    }
    y * F::power_of_two(n)
}

impl Real for f64 {
    type Count = u64;
    type Exponent = i16;
    const UNSET_EXPONENT: i16 = i16::MIN;
    const ZERO_EXPONENT: i16 = 0;
    const MAX_SCALE_EXPONENT: i32 = 1022;
    const SCALE_FREE_EXPONENT: i32 = 64;
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const INFINITY: Self = f64::INFINITY;
    const MAX: Self = f64::MAX;
    const QUIET_NAN: Self = f64::NAN;
    const NO_COUNT: u64 = 0;
    const MIN_SUBNORMAL: Self = f64::from_bits(1);
    const MIN_NORMAL: Self = f64::MIN_POSITIVE;
    const MACHINE_EPSILON: Self = f64::EPSILON;
    const RANK_NOISE: Self = 2.842_170_943_040_401e-14;

    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    fn floor(self) -> Self {
        libm::floor(self)
    }
    fn abs(self) -> Self {
        f64::abs(self)
    }
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    fn is_infinite(self) -> bool {
        f64::is_infinite(self)
    }
    fn from_u64(n: u64) -> Self {
        n as f64
    }
    #[inline]
    fn next_count(count: u64) -> Option<(u64, Self)> {
        let next = count.checked_add(1)?;
        Some((next, next as f64))
    }
    fn from_u32(n: u32) -> Self {
        f64::from(n)
    }
    fn from_usize(n: usize) -> Self {
        n as f64
    }
    fn from_f64(x: f64) -> Self {
        x
    }
    fn to_u32(self) -> u32 {
        self as u32
    }
    fn into_f64(self) -> f64 {
        self
    }
    fn scale_by_power_of_two(self, exponent: i32) -> Self {
        libm::scalbn(self, exponent)
    }
    fn binary_exponent(self) -> i32 {
        libm::ilogb(self)
    }
    #[inline]
    fn power_of_two(exponent: i32) -> Self {
        // The biased exponent of a normal number, clamped so that no input
        // can build a subnormal, an infinity or a NaN.
        let biased = exponent.clamp(-1022, 1023).wrapping_add(1023) as u64;
        f64::from_bits(biased << 52)
    }
    #[inline]
    fn times_power_of_two(self, exponent: i32) -> Self {
        times_power_of_two(self, exponent, 1023, -1022, 53)
    }
    fn is_share_of(self, count: usize) -> bool {
        let n = count as f64;
        self >= 0.0 && self <= 1.0 / n && n * self <= 1.0
    }
}

impl Real for f32 {
    type Count = u32;
    type Exponent = i8;
    const UNSET_EXPONENT: i8 = i8::MIN;
    const ZERO_EXPONENT: i8 = 0;
    const MAX_SCALE_EXPONENT: i32 = 126;
    const SCALE_FREE_EXPONENT: i32 = 16;
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const INFINITY: Self = f32::INFINITY;
    const MAX: Self = f32::MAX;
    const QUIET_NAN: Self = f32::NAN;
    const NO_COUNT: u32 = 0;
    const MIN_SUBNORMAL: Self = f32::from_bits(1);
    const MIN_NORMAL: Self = f32::MIN_POSITIVE;
    const MACHINE_EPSILON: Self = f32::EPSILON;
    const RANK_NOISE: Self = 1.525_878_9e-5;

    fn sqrt(self) -> Self {
        libm::sqrtf(self)
    }
    fn floor(self) -> Self {
        libm::floorf(self)
    }
    fn abs(self) -> Self {
        f32::abs(self)
    }
    fn max(self, other: Self) -> Self {
        f32::max(self, other)
    }
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
    fn is_infinite(self) -> bool {
        f32::is_infinite(self)
    }
    fn from_u64(n: u64) -> Self {
        n as f32
    }
    #[inline]
    fn next_count(count: u32) -> Option<(u32, Self)> {
        let next = count.checked_add(1)?;
        // The same rounding as `from_u64(u64::from(next))`.
        Some((next, next as f32))
    }
    fn from_u32(n: u32) -> Self {
        n as f32
    }
    fn from_usize(n: usize) -> Self {
        n as f32
    }
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    fn to_u32(self) -> u32 {
        self as u32
    }
    fn into_f64(self) -> f64 {
        f64::from(self)
    }
    fn scale_by_power_of_two(self, exponent: i32) -> Self {
        libm::scalbnf(self, exponent)
    }
    fn binary_exponent(self) -> i32 {
        libm::ilogbf(self)
    }
    #[inline]
    fn power_of_two(exponent: i32) -> Self {
        let biased = exponent.clamp(-126, 127).wrapping_add(127) as u32;
        f32::from_bits(biased << 23)
    }
    #[inline]
    fn times_power_of_two(self, exponent: i32) -> Self {
        times_power_of_two(self, exponent, 127, -126, 24)
    }
    fn is_share_of(self, count: usize) -> bool {
        if self == 0.0 {
            return true; // also -0.0
        }
        if !(self > 0.0 && self.is_finite()) {
            return false;
        }
        // self = mantissa · 2^-shift exactly; count · self ≤ 1 ⇔ count · mantissa ≤ 2^shift.
        let bits = self.to_bits();
        let (biased, fraction) = (bits >> 23, bits & 0x007f_ffff);
        let (mantissa, shift) = if biased == 0 {
            (fraction, 149)
        } else {
            (fraction | 0x0080_0000, 150_u32.saturating_sub(biased))
        };
        // A normal value with biased exponent ≥ 150 is at least 2^23 > 1.
        if shift == 0 {
            return false;
        }
        let product = (count as u128).saturating_mul(u128::from(mantissa));
        match 1u128.checked_shl(shift) {
            Some(limit) => product <= limit,
            None => true, // 2^shift ≥ 2^128 > count · mantissa (below 2^88)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Float, Real};
    use crate::selection::UniformBits;

    #[test]
    fn times_power_of_two_is_scalbn() {
        let values = [1.0, -1.5, 3.0e-300, 1.0e300, f64::MIN_POSITIVE, 5e-324, 0.0, 0.7];
        for x in values {
            for n in [
                -2200, -2100, -1100, -1075, -1074, -1060, -1023, -1022, -60, -1, 0, 1, 60, 1023, 1024, 2000, 2100,
            ] {
                assert_eq!(
                    x.times_power_of_two(n).to_bits(),
                    libm::scalbn(x, n).to_bits(),
                    "{x:e} {n}"
                );
                let y = x as f32;
                assert_eq!(
                    y.times_power_of_two(n).to_bits(),
                    libm::scalbnf(y, n).to_bits(),
                    "{y:e} {n}"
                );
            }
        }
        assert!(f64::INFINITY.times_power_of_two(-3000).is_infinite());
    }

    #[test]
    fn max_abs_is_the_documented_power_of_two() {
        assert_eq!(<f64 as Float>::MAX_ABS, libm::ldexp(1.0, 510));
        assert_eq!(<f32 as Float>::MAX_ABS, libm::ldexpf(1.0, 62));
        assert_eq!(<f64 as Float>::RANK_TOLERANCE, libm::ldexp(1.0, -26));
        assert_eq!(<f32 as Float>::RANK_TOLERANCE, libm::ldexpf(1.0, -7));

        assert!((<f32 as Float>::MAX_ABS * 2.0).powi(2).is_finite());
    }

    #[test]
    fn rank_tolerances_are_the_documented_powers_of_two() {
        assert_eq!(<f64 as Real>::RANK_NOISE, libm::ldexp(f64::EPSILON, 7));
        assert_eq!(<f32 as Real>::RANK_NOISE, libm::ldexpf(f32::EPSILON, 7));
    }

    /// The f32 integer check gives what the f64 check gives for the same value
    /// (exact there: an f32 times N < 2^29 is an exact f64 product).
    #[test]
    fn f32_share_check_is_the_f64_check() {
        let mut bits: u32 = 0x1234_5678;
        for n in 1..=70usize {
            let third = 1.0f32 / n as f32;
            let mut cases = [
                0.0f32,
                -0.0,
                f32::MIN_POSITIVE,
                f32::from_bits(1),
                1.0,
                2.0,
                f32::INFINITY,
                f32::NAN,
                -1.0,
            ]
            .to_vec();
            for k in 0..8u32 {
                cases.push(f32::from_bits(third.to_bits().wrapping_add(k).wrapping_sub(4)));
                bits = bits.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                cases.push(f32::from_bits(bits));
            }
            for x in cases {
                assert_eq!(x.is_share_of(n), f64::from(x).is_share_of(n), "{x:e} for N = {n}");
            }
        }
    }

    #[test]
    fn unit_interval_stays_below_one() {
        assert_eq!(<f32 as UniformBits>::unit_interval(u64::MAX), 1.0 - f32::EPSILON / 2.0);
        assert_eq!(<f64 as UniformBits>::unit_interval(u64::MAX), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(<f64 as UniformBits>::unit_interval(1 << 11), libm::ldexp(1.0, -53));
    }
}
