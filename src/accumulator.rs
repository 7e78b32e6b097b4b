//! Streaming (Welford) accumulators, mergeable by the pairwise combination of
//! Chan, Golub & LeVeque.

use crate::error::Error;
use crate::float::Float;
use crate::moments::TechniqueMoments;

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
        let count = self.count().checked_add(1).ok_or(Error::Overflow)?;
        let (mean, sum_sq_dev, carry) = F::welford(self.mean, self.sum_sq_dev, self.carry, x, F::from_u64(count));
        Self::checked(count, mean, sum_sq_dev, carry)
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
#[derive(Clone, Debug, PartialEq, Default)]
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
