//! Streaming (Welford) accumulators, mergeable by the pairwise combination of
//! Chan, Golub & LeVeque.

use crate::error::Error;
use crate::moments::TechniqueMoments;

/// Running count, mean and sum of squared deviations of a stream of numbers.
///
/// Updates follow Welford's recurrence, merges the pairwise formula of Chan,
/// Golub & LeVeque, so per-thread accumulators combine into the one a single
/// sequential pass would give (within float rounding). Every stored field is
/// finite: an update or merge that would overflow is refused with
/// [`Error::Overflow`] and leaves the accumulator as it was.
///
/// ```
/// use misalloc::RunningMoments;
/// let mut a = RunningMoments::new();
/// for x in [1.0, 2.0, 4.0] { a.push(x)?; }
/// assert_eq!(a.count(), 3);
/// assert!((a.mean() - 7.0 / 3.0).abs() < 1e-15);
/// assert!((a.variance().unwrap() - 7.0 / 3.0).abs() < 1e-14);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RunningMoments {
    count: u64,
    mean: f64,
    sum_sq_dev: f64,
}

impl RunningMoments {
    /// An empty accumulator.
    pub const fn new() -> Self {
        RunningMoments {
            count: 0,
            mean: 0.0,
            sum_sq_dev: 0.0,
        }
    }

    /// The number of values pushed.
    pub const fn count(&self) -> u64 {
        self.count
    }

    /// The sample mean (0 when empty).
    pub const fn mean(&self) -> f64 {
        self.mean
    }

    /// The sum of squared deviations from the mean, `Σ (x − x̄)²`.
    pub const fn sum_sq_dev(&self) -> f64 {
        self.sum_sq_dev
    }

    /// The unbiased sample variance (`n − 1` denominator), `None` below two values.
    pub fn variance(&self) -> Option<f64> {
        match self.count {
            0 | 1 => None,
            n => Some(self.sum_sq_dev / n.saturating_sub(1) as f64),
        }
    }

    /// The mean of the squares, `Σ x² / n`, computed from the mean and the
    /// deviations (no separate sum of squares is kept). `None` when empty.
    pub fn mean_square(&self) -> Option<f64> {
        match self.count {
            0 => None,
            n => Some(self.sum_sq_dev / n as f64 + self.mean * self.mean),
        }
    }

    /// The standard error of the mean, `s / √n`; `None` below two values.
    pub fn standard_error(&self) -> Option<f64> {
        self.variance().map(|v| libm::sqrt(v / self.count as f64))
    }

    /// Adds one value. A NaN or infinite value ([`Error::NonFiniteValue`]), one
    /// larger in magnitude than [`MAX_ABS`], or one that would make the running
    /// sum of squares overflow ([`Error::Overflow`]) is refused and nothing changes.
    pub fn push(&mut self, x: f64) -> Result<(), Error> {
        *self = self.pushed(x)?;
        Ok(())
    }

    /// The accumulator with `x` added, without changing `self`.
    pub fn pushed(&self, x: f64) -> Result<Self, Error> {
        if !x.is_finite() {
            return Err(Error::NonFiniteValue);
        }
        if x.abs() > MAX_ABS {
            return Err(Error::Overflow);
        }
        let count = self.count.checked_add(1).ok_or(Error::Overflow)?;
        let delta = x - self.mean;
        let mean = self.mean + delta / count as f64;
        // Both factors have the sign of `delta`, so the increment is never negative.
        let sum_sq_dev = self.sum_sq_dev + delta * (x - mean);
        Self::checked(count, mean, sum_sq_dev)
    }

    /// Combines `other` into `self`, as if its values had been pushed here.
    pub fn merge(&mut self, other: &Self) -> Result<(), Error> {
        *self = self.merged(other)?;
        Ok(())
    }

    /// The combination of `self` and `other`, without changing either.
    pub fn merged(&self, other: &Self) -> Result<Self, Error> {
        if other.count == 0 {
            return Ok(*self);
        }
        if self.count == 0 {
            return Ok(*other);
        }
        let count = self.count.checked_add(other.count).ok_or(Error::Overflow)?;
        let (na, nb, n) = (self.count as f64, other.count as f64, count as f64);
        let delta = other.mean - self.mean;
        let mean = self.mean + delta * (nb / n);
        let sum_sq_dev = self.sum_sq_dev + other.sum_sq_dev + delta * delta * (na * (nb / n));
        Self::checked(count, mean, sum_sq_dev)
    }

    fn checked(count: u64, mean: f64, sum_sq_dev: f64) -> Result<Self, Error> {
        // The mean square adds `mean²` to `sum_sq_dev / n`; keeping both below
        // `f64::MAX / 2` keeps it finite too.
        if mean.is_finite() && sum_sq_dev.is_finite() && mean.abs() <= MAX_ABS && sum_sq_dev <= f64::MAX / 2.0 {
            Ok(RunningMoments {
                count,
                mean,
                sum_sq_dev: sum_sq_dev.max(0.0),
            })
        } else {
            Err(Error::Overflow)
        }
    }
}

/// The largest magnitude a streamed value may have: `2^510`, so that its square
/// (and the square of a difference of two such values) stays far below `f64::MAX`.
pub const MAX_ABS: f64 = 3.351_951_982_485_649_3e153;

/// The two streams one technique learns from, over the samples it drew itself:
/// `F = f(x) / Σ_k p_k(x)` and `G = f(x) / p_i(x)` (SPEC §2).
///
/// Both streams see the same samples, so they share one count.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TechniqueAccumulator {
    count: u64,
    eq: Deviations,
    own: Deviations,
}

/// Mean and sum of squared deviations of one stream, its count kept outside.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct Deviations {
    mean: f64,
    sum_sq_dev: f64,
}

impl Deviations {
    fn with_count(self, count: u64) -> RunningMoments {
        RunningMoments {
            count,
            mean: self.mean,
            sum_sq_dev: self.sum_sq_dev,
        }
    }

    fn of(moments: RunningMoments) -> Self {
        Deviations {
            mean: moments.mean,
            sum_sq_dev: moments.sum_sq_dev,
        }
    }
}

impl TechniqueAccumulator {
    /// An empty accumulator.
    pub const fn new() -> Self {
        let empty = Deviations {
            mean: 0.0,
            sum_sq_dev: 0.0,
        };
        TechniqueAccumulator {
            count: 0,
            eq: empty,
            own: empty,
        }
    }

    /// The number of samples of this technique.
    pub const fn count(&self) -> u64 {
        self.count
    }

    /// The stream of `F = f / S`.
    pub fn balance_stream(&self) -> RunningMoments {
        self.eq.with_count(self.count)
    }

    /// The stream of `G = f / p_i`.
    pub fn own_stream(&self) -> RunningMoments {
        self.own.with_count(self.count)
    }

    /// The accumulator with one more sample of ratios `F = f/S` and `G = f/p_i`.
    pub fn pushed(&self, f_over_sum: f64, f_over_own: f64) -> Result<Self, Error> {
        let eq = self.balance_stream().pushed(f_over_sum)?;
        let own = self.own_stream().pushed(f_over_own)?;
        Ok(TechniqueAccumulator {
            count: own.count,
            eq: Deviations::of(eq),
            own: Deviations::of(own),
        })
    }

    /// The combination of two accumulators of the same technique.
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
    pub fn moments(&self) -> Option<TechniqueMoments> {
        let (eq, own) = (self.balance_stream(), self.own_stream());
        Some(TechniqueMoments {
            mu_eq: eq.mean(),
            sigma_eq: libm::sqrt(eq.variance()?),
            m_eq: libm::sqrt(eq.mean_square()?),
            mu: own.mean(),
            second_moment: own.mean_square()?,
            variance: own.variance()?,
        })
    }
}
