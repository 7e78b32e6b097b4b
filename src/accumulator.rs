//! Streaming (Welford) accumulators, mergeable by the pairwise combination of
//! Chan, Golub & LeVeque.

use crate::error::Error;
use crate::float::Float;
use crate::moments::TechniqueMoments;
use crate::scale::rescaled;

/// Running count, mean and sum of squared deviations of a stream of numbers.
///
/// Updates follow Welford's recurrence (in `f32` with Kahan-compensated sums,
/// the carry of each float type), merges the pairwise formula of Chan, Golub & LeVeque,
/// so per-thread accumulators combine into the one a single sequential pass
/// would give (within float rounding). Every stored field is
/// finite: an update or merge that would overflow is refused with
/// [`Error::Overflow`] and leaves the accumulator as it was.
///
/// ```
/// use misalloc::RunningMoments;
/// let mut a = RunningMoments::<f64>::new();
/// for x in [1.0, 2.0, 4.0] { a.push(x)?; }
/// assert_eq!(a.count(), 3);
/// assert!((a.mean() - 7.0 / 3.0).abs() < 1e-15);
/// assert!((a.variance().unwrap() - 7.0 / 3.0).abs() < 1e-14);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RunningMoments<F: Float = f64> {
    pub(crate) count: F::Count,
    pub(crate) mean: F,
    pub(crate) sum_sq_dev: F,
    pub(crate) carry: F::Carry,
}

impl<F: Float> RunningMoments<F> {
    /// An empty accumulator.
    #[must_use]
    pub const fn new() -> Self {
        RunningMoments {
            count: F::NO_COUNT,
            mean: F::ZERO,
            sum_sq_dev: F::ZERO,
            carry: F::NO_CARRY,
        }
    }

    /// The number of values pushed.
    pub fn count(&self) -> u64 {
        self.count.into()
    }

    /// The sample mean (0 when empty).
    pub const fn mean(&self) -> F {
        self.mean
    }

    /// The sum of squared deviations from the mean, `Σ (x − x̄)²`.
    pub const fn sum_sq_dev(&self) -> F {
        self.sum_sq_dev
    }

    /// The unbiased sample variance (`n − 1` denominator), `None` below two values.
    pub fn variance(&self) -> Option<F> {
        match self.count() {
            0 | 1 => None,
            n => Some(self.sum_sq_dev / F::from_u64(n.saturating_sub(1))),
        }
    }

    /// The mean of the squares, `Σ x² / n`, computed from the mean and the
    /// deviations (no separate sum of squares is kept). `None` when empty.
    pub fn mean_square(&self) -> Option<F> {
        match self.count() {
            0 => None,
            n => Some(self.sum_sq_dev / F::from_u64(n) + self.mean * self.mean),
        }
    }

    /// The standard error of the mean, `s / √n`; `None` below two values.
    pub fn standard_error(&self) -> Option<F> {
        self.variance().map(|v| (v / F::from_u64(self.count())).sqrt())
    }

    /// Adds one value. A NaN or infinite value ([`Error::NonFiniteValue`]), one
    /// larger in magnitude than [`Float::MAX_ABS`], or one that would make the
    /// running sum of squares (or, for `f32`, the count) overflow
    /// ([`Error::Overflow`]) is refused and nothing changes.
    ///
    /// # Errors
    ///
    /// [`Error::NonFiniteValue`] for a NaN or infinite value; [`Error::Overflow`]
    /// for one beyond [`Float::MAX_ABS`] or one that would overflow the running sum
    /// of squares (or, for `f32`, the count). Nothing changes on error.
    pub fn push(&mut self, x: F) -> Result<(), Error> {
        *self = self.pushed(x)?;
        Ok(())
    }

    /// The accumulator with `x` added, without changing `self`.
    ///
    /// # Errors
    ///
    /// Those of [`RunningMoments::push`].
    pub fn pushed(&self, x: F) -> Result<Self, Error> {
        if !x.is_finite() {
            return Err(Error::NonFiniteValue);
        }
        if x.abs() > F::MAX_ABS {
            return Err(Error::Overflow);
        }
        self.pushed_bounded(x)
    }

    /// [`RunningMoments::pushed`] for a value already known to be finite and
    /// at most [`Float::MAX_ABS`] in magnitude (a ratio that
    /// [`crate::sample::bounded`] passed): the same result, bit for bit,
    /// without checking `x` again.
    #[inline]
    pub(crate) fn pushed_bounded(&self, x: F) -> Result<Self, Error> {
        let (count, n) = F::next_count(self.count).ok_or(Error::Overflow)?;
        let (mean, sum_sq_dev, carry) = F::welford(self.mean, self.sum_sq_dev, self.carry, x, n);
        // As in `checked`. The compensated `f32` mean can step past `x` by its
        // carried error, so the mean is checked too.
        if mean.abs() <= F::MAX_ABS && sum_sq_dev.is_finite() && sum_sq_dev <= F::MAX / (F::ONE + F::ONE) {
            Ok(RunningMoments {
                count,
                mean,
                // `max(0)` as a comparison: the same value (the sum is never
                // `-0`), without a call to `fmaxf` on targets with no max instruction.
                sum_sq_dev: if sum_sq_dev < F::ZERO { F::ZERO } else { sum_sq_dev },
                carry,
            })
        } else {
            Err(Error::Overflow)
        }
    }

    /// Combines `other` into `self`, as if its values had been pushed here.
    ///
    /// # Errors
    ///
    /// [`Error::Overflow`] if the combined count or sum of squared deviations
    /// would overflow; nothing changes then.
    pub fn merge(&mut self, other: &Self) -> Result<(), Error> {
        *self = self.merged(other)?;
        Ok(())
    }

    /// The combination of `self` and `other`, without changing either.
    ///
    /// # Errors
    ///
    /// Those of [`RunningMoments::merge`].
    pub fn merged(&self, other: &Self) -> Result<Self, Error> {
        if other.count() == 0 {
            return Ok(self.clone());
        }
        if self.count() == 0 {
            return Ok(other.clone());
        }
        let count = self.count().checked_add(other.count()).ok_or(Error::Overflow)?;
        let (na, nb, n) = (
            F::from_u64(self.count()),
            F::from_u64(other.count()),
            F::from_u64(count),
        );
        let (mean_a, sum_a) = F::settle(self.mean, self.sum_sq_dev, self.carry);
        let (mean_b, sum_b) = F::settle(other.mean, other.sum_sq_dev, other.carry);
        let delta = mean_b - mean_a;
        let mean = mean_a + delta * (nb / n);
        let sum_sq_dev = sum_a + sum_b + delta * delta * (na * (nb / n));
        Self::checked(count, mean, sum_sq_dev, F::NO_CARRY)
    }

    /// The accumulator of the same values times `2^shift`: the mean times
    /// `2^shift`, the sum of squared deviations times `2^(2·shift)`, exactly
    /// unless a result is subnormal. What [`crate::SampleAllocator::merge`]
    /// does to the other state's streams when the two keep their statistics
    /// in different units ([`crate::SampleAllocator::scale_exponent`]).
    ///
    /// ```
    /// use misalloc::RunningMoments;
    /// let (mut a, mut b) = (RunningMoments::<f64>::new(), RunningMoments::<f64>::new());
    /// for x in [1.0, 2.0, 4.0] {
    ///     a.push(x)?;
    ///     b.push(x * 1024.0)?;
    /// }
    /// assert_eq!(a.rescaled(10)?, b);
    /// # Ok::<(), misalloc::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`Error::Overflow`] where a rescaled value leaves the range a stream
    /// keeps (the mean beyond [`Float::MAX_ABS`], the sum beyond `MAX / 2`);
    /// `self` is not changed.
    pub fn rescaled(&self, shift: i32) -> Result<Self, Error> {
        if shift == 0 {
            return Ok(self.clone());
        }
        Self::checked(
            self.count(),
            rescaled(self.mean, 1, shift),
            rescaled(self.sum_sq_dev, 2, shift),
            F::rescaled_carry(self.carry, shift),
        )
    }

    fn checked(count: u64, mean: F, sum_sq_dev: F, carry: F::Carry) -> Result<Self, Error> {
        // The mean square adds `mean²` to `sum_sq_dev / n`; keeping both below
        // `MAX / 2` keeps it finite too.
        let count = F::Count::try_from(count).map_err(|_| Error::Overflow)?;
        if mean.is_finite()
            && sum_sq_dev.is_finite()
            && mean.abs() <= F::MAX_ABS
            && sum_sq_dev <= F::MAX / (F::ONE + F::ONE)
        {
            Ok(RunningMoments {
                count,
                mean,
                sum_sq_dev: sum_sq_dev.max(F::ZERO),
                carry,
            })
        } else {
            Err(Error::Overflow)
        }
    }
}

/// The summation rule of a [`RunningMoments`] in each float type: plain
/// Welford in `f64`; Welford with Kahan-compensated sums in `f32`, whose mean
/// would otherwise stop following its stream after a few million values.
pub trait Compensated: Sized {
    /// What a [`crate::RunningMoments`] keeps beyond its mean and sum of
    /// squared deviations: nothing (`()`) for `f64`; for `f32`, the rounding
    /// errors of both running sums (Kahan compensation), without which an `f32`
    /// mean stops following its stream after a few million values.
    type Carry: Copy + core::fmt::Debug + Default + PartialEq + Send + Sync + 'static;
    /// No carried error.
    const NO_CARRY: Self::Carry;

    /// One step of Welford's recurrence: the new `(mean, sum_sq_dev, carry)`
    /// after value `x`, the `n`-th. For `f64` exactly
    /// `mean + (x − mean)/n` and `sum_sq_dev + (x − mean)(x − mean')`; for
    /// `f32` the same with the rounding error of each sum carried to the next step.
    fn welford(mean: Self, sum_sq_dev: Self, carry: Self::Carry, x: Self, n: Self) -> (Self, Self, Self::Carry);

    /// `(mean, sum_sq_dev)` with the carried errors folded in.
    fn settle(mean: Self, sum_sq_dev: Self, carry: Self::Carry) -> (Self, Self);

    /// The carry of a stream rescaled by `2^shift` ([`crate::scale`]).
    fn rescaled_carry(carry: Self::Carry, shift: i32) -> Self::Carry;
}

impl Compensated for f64 {
    type Carry = ();
    const NO_CARRY: () = ();
    fn welford(mean: Self, sum_sq_dev: Self, (): (), x: Self, n: Self) -> (Self, Self, ()) {
        let delta = x - mean;
        let next = mean + delta / n;
        // Both factors have the sign of `delta`, so the increment is never negative.
        (next, sum_sq_dev + delta * (x - next), ())
    }
    fn settle(mean: Self, sum_sq_dev: Self, (): ()) -> (Self, Self) {
        (mean, sum_sq_dev)
    }
    fn rescaled_carry((): (), _shift: i32) {}
}

impl Compensated for f32 {
    /// The errors of the last rounding of the mean and of the sum of squared deviations.
    type Carry = [f32; 2];
    const NO_CARRY: [f32; 2] = [0.0; 2];
    fn welford(
        mean: Self,
        sum_sq_dev: Self,
        [mean_error, sum_error]: [f32; 2],
        x: Self,
        n: Self,
    ) -> (Self, Self, [f32; 2]) {
        let delta = x - mean;
        // Kahan summation of the increments of the mean and of the sum.
        let step = delta / n - mean_error;
        let next = mean + step;
        let mean_error = (next - mean) - step;
        let increment = delta * (x - next) - sum_error;
        let sum = sum_sq_dev + increment;
        let sum_error = (sum - sum_sq_dev) - increment;
        (next, sum, [mean_error, sum_error])
    }
    fn settle(mean: Self, sum_sq_dev: Self, [mean_error, sum_error]: [f32; 2]) -> (Self, Self) {
        (mean - mean_error, sum_sq_dev - sum_error)
    }
    fn rescaled_carry([mean_error, sum_error]: [f32; 2], shift: i32) -> [f32; 2] {
        // An error too small to be normal after rescaling is lost, as a
        // rounding of the stream's own sums would lose it.
        let keep = |x: f32| if x.is_finite() { x } else { 0.0 };
        [
            keep(rescaled(mean_error, 1, shift)),
            keep(rescaled(sum_error, 2, shift)),
        ]
    }
}

/// The largest magnitude a streamed `f64` value may have: `2^510`, so that its
/// square (and the square of a difference of two such values) stays far below
/// `f64::MAX`. The limit of each float type is [`Float::MAX_ABS`]
/// (`2^62` for `f32`).
pub const MAX_ABS: f64 = <f64 as Float>::MAX_ABS;

/// The two streams one technique learns from, over the samples it drew itself:
/// `F = f(x) / Σ_k p_k(x)` and `G = f(x) / p_i(x)` ([mathematics §2](crate::mathematics)).
///
/// Both streams see the same samples, so they share one count.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TechniqueAccumulator<F: Float = f64> {
    count: F::Count,
    eq: Deviations<F>,
    own: Deviations<F>,
}

/// Mean and sum of squared deviations of one stream, its count kept outside.
/// No carry (the carry of each float type): the `f32` state's size budget leaves no
/// room for it, so technique streams are plain Welford in `f32` as in `f64`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct Deviations<F> {
    mean: F,
    sum_sq_dev: F,
}

impl<F: Float> Deviations<F> {
    /// One plain Welford step with value `x`, the `n`-th: `mean + (x − mean)/n`
    /// and `sum_sq_dev + (x − mean)(x − mean')`. The same bits as
    /// [`Compensated::welford`] with no carry, in either float type.
    ///
    /// For `|x|` and `|mean|` at most [`Float::MAX_ABS`] and the invariant that
    /// an empty stream has mean 0, the new mean lies between the old one and
    /// `x` (`n = 1`: it is `x`; `n ≥ 2`: `|fl(fl(x − mean)/n)| < |x − mean|`,
    /// and rounding to nearest keeps a value between two floats between them),
    /// so it is bounded as `x` is and the increment `δ (x − mean')` is a
    /// product of two factors of the sign of `δ` (or zero): the sum is never
    /// negative, and it is finite whenever the old one was at most `MAX / 2`
    /// (an increment is at most `(2 MAX_ABS)²`, so the new sum stays below `MAX`). Only the
    /// bound of the sum is left to check.
    #[inline]
    fn pushed(self, x: F, n: F) -> Self {
        let delta = x - self.mean;
        let mean = self.mean + delta / n;
        Deviations {
            mean,
            sum_sq_dev: self.sum_sq_dev + delta * (x - mean),
        }
    }

    fn with_count(self, count: F::Count) -> RunningMoments<F> {
        RunningMoments {
            count,
            mean: self.mean,
            sum_sq_dev: self.sum_sq_dev,
            carry: F::NO_CARRY,
        }
    }

    fn of(moments: RunningMoments<F>) -> Self {
        Deviations {
            mean: moments.mean,
            sum_sq_dev: moments.sum_sq_dev,
        }
    }
}

impl<F: Float> TechniqueAccumulator<F> {
    /// An empty accumulator.
    #[must_use]
    pub const fn new() -> Self {
        let empty = Deviations {
            mean: F::ZERO,
            sum_sq_dev: F::ZERO,
        };
        TechniqueAccumulator {
            count: F::NO_COUNT,
            eq: empty,
            own: empty,
        }
    }

    /// The number of samples of this technique.
    pub fn count(&self) -> u64 {
        self.count.into()
    }

    /// The stream of `F = f / S`.
    pub fn balance_stream(&self) -> RunningMoments<F> {
        self.eq.with_count(self.count)
    }

    /// The stream of `G = f / p_i`.
    pub fn own_stream(&self) -> RunningMoments<F> {
        self.own.with_count(self.count)
    }

    /// The accumulator with one more sample of ratios `F = f/S` and `G = f/p_i`.
    ///
    /// # Errors
    ///
    /// Those of [`RunningMoments::push`], for either ratio.
    pub fn pushed(&self, f_over_sum: F, f_over_own: F) -> Result<Self, Error> {
        let eq = self.balance_stream().pushed(f_over_sum)?;
        let own = self.own_stream().pushed(f_over_own)?;
        Ok(TechniqueAccumulator {
            count: own.count,
            eq: Deviations::of(eq),
            own: Deviations::of(own),
        })
    }

    /// [`TechniqueAccumulator::pushed`] for a checked sample, whose ratios are
    /// finite and at most [`Float::MAX_ABS`] in magnitude: the same result and
    /// the same error ([`Error::Overflow`], for the count or either sum of
    /// squares), bit for bit, with one count for both streams and without the
    /// checks that a bounded value and a bounded mean cannot fail
    /// ([`Deviations::pushed`]).
    #[inline]
    pub(crate) fn pushed_checked(&self, f_over_sum: F, f_over_own: F) -> Result<Self, Error> {
        let (count, n) = F::next_count(self.count).ok_or(Error::Overflow)?;
        let eq = self.eq.pushed(f_over_sum, n);
        let own = self.own.pushed(f_over_own, n);
        let limit = F::MAX / (F::ONE + F::ONE);
        // `≤` is false for NaN and `+∞` too.
        if eq.sum_sq_dev <= limit && own.sum_sq_dev <= limit {
            Ok(TechniqueAccumulator { count, eq, own })
        } else {
            Err(Error::Overflow)
        }
    }

    /// The combination of two accumulators of the same technique.
    ///
    /// # Errors
    ///
    /// Those of [`RunningMoments::merge`], for either stream.
    pub fn merged(&self, other: &Self) -> Result<Self, Error> {
        let eq = self.balance_stream().merged(&other.balance_stream())?;
        let own = self.own_stream().merged(&other.own_stream())?;
        Ok(TechniqueAccumulator {
            count: own.count,
            eq: Deviations::of(eq),
            own: Deviations::of(own),
        })
    }

    /// The accumulator of the same samples with `f` times `2^shift`
    /// ([`RunningMoments::rescaled`], for both streams).
    ///
    /// # Errors
    ///
    /// Those of [`RunningMoments::rescaled`], for either stream.
    pub fn rescaled(&self, shift: i32) -> Result<Self, Error> {
        let eq = self.balance_stream().rescaled(shift)?;
        let own = self.own_stream().rescaled(shift)?;
        Ok(TechniqueAccumulator {
            count: self.count,
            eq: Deviations::of(eq),
            own: Deviations::of(own),
        })
    }

    /// The estimated moments, `None` below two samples (no variance yet).
    pub fn moments(&self) -> Option<TechniqueMoments<F>> {
        let (eq, own) = (self.balance_stream(), self.own_stream());
        Some(TechniqueMoments {
            mu_eq: eq.mean(),
            sigma_eq: eq.variance()?.sqrt(),
            m_eq: eq.mean_square()?.sqrt(),
            mu: own.mean(),
            second_moment: own.mean_square()?,
            variance: own.variance()?,
        })
    }
}

impl<F: Float> TechniqueAccumulator<F> {
    /// An accumulator of `count` samples with the given means and sums of
    /// squared deviations of its two streams, unchecked: for a checkpoint
    /// that has checked them.
    #[cfg(feature = "serde")]
    pub(crate) fn from_parts(count: F::Count, balance: (F, F), own: (F, F)) -> Self {
        TechniqueAccumulator {
            count,
            eq: Deviations {
                mean: balance.0,
                sum_sq_dev: balance.1,
            },
            own: Deviations {
                mean: own.0,
                sum_sq_dev: own.1,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Deviations, RunningMoments, TechniqueAccumulator};
    use crate::error::Error;
    use crate::float::sealed::Real;
    use crate::float::Float;

    /// A push as it was before the checked-sample path: the generic Welford
    /// step with no carry and the count through `u64`, then every check of
    /// `RunningMoments::checked`.
    fn reference_stream<F: Float>(count: u64, stream: Deviations<F>, x: F) -> Result<RunningMoments<F>, Error> {
        if !x.is_finite() {
            return Err(Error::NonFiniteValue);
        }
        if x.abs() > F::MAX_ABS {
            return Err(Error::Overflow);
        }
        let count = count.checked_add(1).ok_or(Error::Overflow)?;
        let (mean, sum, carry) = F::welford(stream.mean, stream.sum_sq_dev, F::NO_CARRY, x, F::from_u64(count));
        RunningMoments::checked(count, mean, sum, carry)
    }

    fn reference<F: Float>(a: &TechniqueAccumulator<F>, s: F, g: F) -> Result<TechniqueAccumulator<F>, Error> {
        let eq = reference_stream(a.count(), a.eq, s)?;
        let own = reference_stream(a.count(), a.own, g)?;
        Ok(TechniqueAccumulator {
            count: own.count,
            eq: Deviations::of(eq),
            own: Deviations::of(own),
        })
    }

    /// Values over the whole bounded range: ordinary, tiny, subnormal, at and
    /// near `MAX_ABS`, of both signs.
    fn values<F: Float>(bits: &mut u64) -> F {
        *bits = bits
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let r = *bits >> 11;
        let magnitude = match r % 8 {
            0 => F::MAX_ABS,
            1 => F::MAX_ABS.scale_by_power_of_two(-1),
            2 => F::MIN_SUBNORMAL,
            3 => F::ZERO,
            4 => F::from_u64(r % 1000).scale_by_power_of_two(0_i32.wrapping_sub(((r >> 10) % 40) as i32)),
            _ => F::from_u64(r % 100_000).scale_by_power_of_two((((r >> 20) % 130) as i32).wrapping_sub(65)),
        };
        let magnitude = if magnitude.abs() > F::MAX_ABS {
            F::MAX_ABS
        } else {
            magnitude
        };
        if (r >> 40) & 1 == 0 {
            magnitude
        } else {
            -magnitude
        }
    }

    fn same<F: Float>(a: &TechniqueAccumulator<F>, b: &TechniqueAccumulator<F>) -> bool {
        let bits = |x: F| x.into_f64().to_bits();
        a.count == b.count
            && [a.eq.mean, a.eq.sum_sq_dev, a.own.mean, a.own.sum_sq_dev].map(bits)
                == [b.eq.mean, b.eq.sum_sq_dev, b.own.mean, b.own.sum_sq_dev].map(bits)
    }

    /// The checked-sample path and the public `pushed` give the reference's
    /// bits and errors, over streams that overflow now and then.
    fn checked_path_is_the_reference<F: Float>() {
        let mut bits = 7;
        for run in 0..200 {
            let mut a = TechniqueAccumulator::<F>::new();
            for _ in 0..=(run % 50) {
                let (s, g) = (values::<F>(&mut bits), values::<F>(&mut bits));
                let want = reference(&a, s, g);
                for got in [a.pushed_checked(s, g), a.pushed(s, g)] {
                    match (&want, &got) {
                        (Ok(w), Ok(g)) => assert!(same(w, g), "{w:?} {g:?}"),
                        (w, g) => assert_eq!(w, g),
                    }
                }
                if let Ok(next) = want {
                    a = next;
                }
            }
        }
    }

    #[test]
    fn checked_path_is_the_reference_f64() {
        checked_path_is_the_reference::<f64>();
    }

    #[test]
    fn checked_path_is_the_reference_f32() {
        checked_path_is_the_reference::<f32>();
    }

    #[test]
    fn full_count_is_refused_with_nothing_changed() {
        let mut a = TechniqueAccumulator::<f32>::new();
        a.count = u32::MAX;
        assert_eq!(a.pushed_checked(1.0, 1.0), Err(Error::Overflow));
        assert_eq!(a.pushed(1.0, 1.0), Err(Error::Overflow));
        let full = RunningMoments::<f32> {
            count: u32::MAX,
            ..RunningMoments::new()
        };
        assert_eq!(full.pushed(1.0), Err(Error::Overflow));
        assert_eq!(
            <f32 as Real>::next_count(u32::MAX - 1),
            Some((u32::MAX, 4_294_967_296.0))
        );
        assert_eq!(<f64 as Real>::next_count(u64::MAX), None);
    }
}
