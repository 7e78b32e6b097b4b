//! Exponentially weighted moments for integrands that change while they are
//! sampled: each sample's weight halves every [`HalfLife`] samples of the
//! whole stream ([mathematics §11](crate::mathematics)).

use crate::error::Error;
use crate::float::Float;
use crate::memory::{sealed::Remember, Memory};
use crate::moments::TechniqueMoments;
use crate::scale::rescaled;

/// How many samples (of the whole stream, every technique's) it takes for a
/// sample's weight in [`Forgetting`] to halve: at least 1.
///
/// ```
/// use misalloc::{Error, HalfLife};
/// assert_eq!(HalfLife::new(10_000)?.samples(), 10_000);
/// assert_eq!(HalfLife::new(0), Err(Error::InvalidHalfLife));
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct HalfLife(u64);

impl HalfLife {
    /// A half-life of `samples` samples.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidHalfLife`] for 0.
    pub const fn new(samples: u64) -> Result<HalfLife, Error> {
        if samples == 0 {
            Err(Error::InvalidHalfLife)
        } else {
            Ok(HalfLife(samples))
        }
    }

    /// The half-life in samples.
    #[must_use]
    pub const fn samples(self) -> u64 {
        self.0
    }

    /// The factor `λ = 2^(−1/H)` every weight is multiplied by per sample,
    /// rounded to `F` from its `f64` value (`libm`, the same bits on every
    /// target). It is exactly 1 for half-lives of about `2^53` samples and
    /// more (`2^24` for `f32`): then nothing is forgotten, and [`Forgetting`]
    /// gives the bits of [`crate::Cumulative`] (in `f32` while a technique
    /// has fewer than `2^24` samples, where an `f32` weight stops counting).
    #[must_use]
    pub fn retention<F: Float>(self) -> F {
        // u64 → f64 rounds above 2^53, which moves λ by far less than an ulp.
        #[allow(clippy::cast_precision_loss)]
        let samples = self.0 as f64;
        F::from_f64(libm::exp2(-1.0 / samples))
    }
}

/// What [`Forgetting`] keeps of one technique: the exponentially weighted
/// count, mean and sum of squared deviations of its two streams `f/S` and
/// `f/p_i` (those of [`crate::TechniqueAccumulator`]), with the sum of the
/// squared weights for the effective sample count.
///
/// A sample's weight starts at 1 and is multiplied by the retention `λ` with
/// every later sample of the stream, whichever technique drew it. The
/// variance is the unbiased one for such (reliability) weights,
/// `S / (W − W₂/W)`, with `W = Σ w`, `W₂ = Σ w²`; the mean square
/// `S/W + mean²`. With `λ = 1` each is the unweighted formula, bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DecayingAccumulator<F: Float = f64> {
    pub(crate) count: F::Count,
    pub(crate) weight: F,
    pub(crate) square_weight: F,
    pub(crate) mean_eq: F,
    pub(crate) sum_sq_dev_eq: F,
    pub(crate) mean_own: F,
    pub(crate) sum_sq_dev_own: F,
}

impl<F: Float> DecayingAccumulator<F> {
    /// No sample yet.
    #[must_use]
    pub const fn new() -> Self {
        DecayingAccumulator {
            count: F::NO_COUNT,
            weight: F::ZERO,
            square_weight: F::ZERO,
            mean_eq: F::ZERO,
            sum_sq_dev_eq: F::ZERO,
            mean_own: F::ZERO,
            sum_sq_dev_own: F::ZERO,
        }
    }

    /// The samples of this technique since the start, forgotten or not
    /// (saturating at the count type's maximum, `u32::MAX` for `f32`, as
    /// samples are added; a merge beyond it is [`Error::Overflow`], as
    /// [`crate::RunningMoments::merge`]'s). The weight is at most the count.
    pub fn count(&self) -> u64 {
        self.count.into()
    }

    /// The total weight `W = Σ w` of its samples: at most `1/(1 − λ)`, about
    /// `1.44` half-lives, in one stream (merged states add their weights).
    pub const fn weight(&self) -> F {
        self.weight
    }

    /// The effective sample count `W² / W₂` (Kish): the number of equally
    /// weighted samples whose mean would have the same variance, between the
    /// weight and the count. 0 when empty.
    pub fn effective_samples(&self) -> F {
        if self.square_weight > F::ZERO {
            self.weight * (self.weight / self.square_weight)
        } else {
            F::ZERO
        }
    }

    /// The weighted mean of `f/S`, `μ_i,eq`'s estimate.
    pub const fn balance_mean(&self) -> F {
        self.mean_eq
    }

    /// The weighted mean of `f/p_i`, `μ_i`'s estimate.
    pub const fn own_mean(&self) -> F {
        self.mean_own
    }

    /// The estimated moments, `None` while the weights allow no variance
    /// (fewer than two samples remembered).
    pub fn moments(&self) -> Option<TechniqueMoments<F>> {
        if self.weight <= F::ZERO {
            return None;
        }
        // W − W₂/W ≥ 0, and 0 exactly when one sample is remembered.
        let denominator = self.weight - self.square_weight / self.weight;
        if denominator <= F::ZERO {
            return None;
        }
        Some(TechniqueMoments {
            mu_eq: self.mean_eq,
            sigma_eq: (self.sum_sq_dev_eq / denominator).sqrt(),
            m_eq: (self.sum_sq_dev_eq / self.weight + self.mean_eq * self.mean_eq).sqrt(),
            mu: self.mean_own,
            second_moment: self.sum_sq_dev_own / self.weight + self.mean_own * self.mean_own,
            variance: self.sum_sq_dev_own / denominator,
        })
    }

    /// Every weight multiplied by `retention` (and the squared weights by
    /// `retention_squared`): one sample of another technique went by.
    ///
    /// Once the weight would fall below `ε` (the old samples then weigh less
    /// than rounding against one new sample) it stops decaying: a uniform
    /// decay changes none of the moments, so a technique no longer drawn
    /// keeps those of its last samples instead of losing them to underflow
    /// (which would leave `update` warming up for good), and its squared
    /// weights stay normal numbers.
    fn decayed(&self, retention: F, retention_squared: F) -> Self {
        if self.weight * retention < F::MACHINE_EPSILON {
            return *self;
        }
        DecayingAccumulator {
            weight: self.weight * retention,
            square_weight: self.square_weight * retention_squared,
            sum_sq_dev_eq: self.sum_sq_dev_eq * retention,
            sum_sq_dev_own: self.sum_sq_dev_own * retention,
            ..*self
        }
    }

    /// Decayed, then with one sample of weight 1 (West's weighted Welford step).
    fn pushed(&self, retention: F, retention_squared: F, f_over_sum: F, f_over_own: F) -> Result<Self, Error> {
        let old = self.decayed(retention, retention_squared);
        let weight = old.weight + F::ONE;
        let (mean_eq, sum_sq_dev_eq) = weighted_step(old.mean_eq, old.sum_sq_dev_eq, f_over_sum, weight)?;
        let (mean_own, sum_sq_dev_own) = weighted_step(old.mean_own, old.sum_sq_dev_own, f_over_own, weight)?;
        Ok(DecayingAccumulator {
            count: saturating_increment::<F>(self.count),
            weight,
            square_weight: old.square_weight + F::ONE,
            mean_eq,
            sum_sq_dev_eq,
            mean_own,
            sum_sq_dev_own,
        })
    }

    /// The combination of two accumulators of the same technique gathered
    /// over the same stretch of time (a fork and its parent): weights add, and
    /// means and deviations combine by Chan's formula with the weights as counts.
    /// [`Error::Overflow`] if the combined count is beyond the count type:
    /// a saturated count would no longer bound the weight, which goes on
    /// adding up (the weight bounded by the count is an invariant a
    /// checkpoint is checked for).
    fn merged(&self, other: &Self) -> Result<Self, Error> {
        let total = self.count().checked_add(other.count()).ok_or(Error::Overflow)?;
        let count = F::Count::try_from(total).map_err(|_| Error::Overflow)?;
        if other.weight <= F::ZERO {
            return Ok(DecayingAccumulator { count, ..*self });
        }
        if self.weight <= F::ZERO {
            return Ok(DecayingAccumulator { count, ..*other });
        }
        let weight = self.weight + other.weight;
        let share = other.weight / weight;
        let cross = self.weight * share;
        let combine = |(mean_a, sum_a): (F, F), (mean_b, sum_b): (F, F)| {
            let delta = mean_b - mean_a;
            checked(mean_a + delta * share, sum_a + sum_b + delta * delta * cross)
        };
        let (mean_eq, sum_sq_dev_eq) =
            combine((self.mean_eq, self.sum_sq_dev_eq), (other.mean_eq, other.sum_sq_dev_eq))?;
        let (mean_own, sum_sq_dev_own) = combine(
            (self.mean_own, self.sum_sq_dev_own),
            (other.mean_own, other.sum_sq_dev_own),
        )?;
        Ok(DecayingAccumulator {
            count,
            weight,
            square_weight: self.square_weight + other.square_weight,
            mean_eq,
            sum_sq_dev_eq,
            mean_own,
            sum_sq_dev_own,
        })
    }
}

impl<F: Float> DecayingAccumulator<F> {
    /// This accumulator's streams, stored in a unit `2^shift` times another's,
    /// in the other's ([`crate::scale`]): means times `2^shift`, squared
    /// deviations times `2^2·shift`, weights unchanged.
    fn rescaled(&self, shift: i32) -> Result<Self, Error> {
        let (mean_eq, sum_sq_dev_eq) =
            checked(rescaled(self.mean_eq, 1, shift), rescaled(self.sum_sq_dev_eq, 2, shift))?;
        let (mean_own, sum_sq_dev_own) = checked(
            rescaled(self.mean_own, 1, shift),
            rescaled(self.sum_sq_dev_own, 2, shift),
        )?;
        Ok(DecayingAccumulator {
            mean_eq,
            sum_sq_dev_eq,
            mean_own,
            sum_sq_dev_own,
            ..*self
        })
    }
}

/// `count + 1`, or `count` at the count type's maximum.
fn saturating_increment<F: Float>(count: F::Count) -> F::Count {
    let n: u64 = count.into();
    F::Count::try_from(n.saturating_add(1)).unwrap_or(count)
}

/// One weighted Welford step: a value `x` of weight 1 joins values of total
/// weight `weight − 1` with mean `mean` and squared deviations `sum_sq_dev`.
/// For `weight = n` it is [`crate::RunningMoments`]' step, bit for bit.
fn weighted_step<F: Float>(mean: F, sum_sq_dev: F, x: F, weight: F) -> Result<(F, F), Error> {
    let delta = x - mean;
    let next = mean + delta / weight;
    // Both factors have the sign of `delta`, so the increment is never negative.
    checked(next, sum_sq_dev + delta * (x - next))
}

/// `(mean, sum_sq_dev)` if both are finite and within the bounds a
/// [`crate::RunningMoments`] keeps, else [`Error::Overflow`].
fn checked<F: Float>(mean: F, sum_sq_dev: F) -> Result<(F, F), Error> {
    if mean.is_finite()
        && sum_sq_dev.is_finite()
        && mean.abs() <= F::MAX_ABS
        && sum_sq_dev <= F::MAX / (F::ONE + F::ONE)
    {
        Ok((mean, sum_sq_dev.max(F::ZERO)))
    } else {
        Err(Error::Overflow)
    }
}

/// A memory that forgets: each technique's moments are exponentially weighted,
/// every sample's weight halving with each [`HalfLife`] of samples of the
/// whole stream, so `α` follows an integrand that changes. Fixed-size: one
/// [`DecayingAccumulator`] per technique and the retention factor.
///
/// A sample, whichever technique drew it, multiplies every technique's
/// weights by `λ = 2^(−1/H)` ([`HalfLife::retention`]) before its own is
/// added, so a technique that draws rarely forgets at the pace of the stream,
/// not of its own samples. A [`crate::SampleAllocator::record`] costs `O(N)`
/// more multiplications than with [`crate::Cumulative`].
///
/// What forgetting changes: the moments the rules read, and with them `α`,
/// and the horizon of [`crate::Strategy::Optimal`]'s step schedule (the
/// effective weight remembered instead of every sample since the start).
/// What it does not change: the estimate ([`crate::SampleAllocator::estimate`]
/// keeps every recorded sample; for the estimate of the current frame, with
/// its standard error, [`crate::SampleAllocator::take_estimate`]).
///
/// ```
/// use misalloc::{Config, Forgetting, HalfLife, Memory, Rule, SampleAllocator};
/// let mut mis = SampleAllocator::with_memory(Config::<2>::new(Rule::MEq), Forgetting::new(HalfLife::new(1)?))?;
/// mis.record(0, 1.0, &[1.0, 1.0])?;
/// mis.record(1, 1.0, &[1.0, 1.0])?;
/// // With a half-life of one sample, technique 0's sample now weighs 1/2.
/// assert_eq!(mis.memory().technique(0).map(|t| t.weight()), Some(0.5));
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Debug, PartialEq)]
pub struct Forgetting<const N: usize, F: Float = f64> {
    pub(crate) techniques: [DecayingAccumulator<F>; N],
    pub(crate) half_life: HalfLife,
    pub(crate) retention: F,
}

/// A copy of the arrays, not an element-wise clone (see [`crate::Cumulative`]'s).
impl<const N: usize, F: Float> Clone for Forgetting<N, F> {
    fn clone(&self) -> Self {
        Forgetting { ..*self }
    }
}

impl<const N: usize, F: Float> Forgetting<N, F> {
    /// No sample yet, forgetting with `half_life`.
    #[must_use]
    pub fn new(half_life: HalfLife) -> Self {
        Forgetting {
            techniques: [DecayingAccumulator::new(); N],
            half_life,
            retention: half_life.retention(),
        }
    }

    /// The half-life.
    #[must_use]
    pub const fn half_life(&self) -> HalfLife {
        self.half_life
    }

    /// The retention factor `λ` ([`HalfLife::retention`]).
    #[must_use]
    pub const fn retention(&self) -> F {
        self.retention
    }
}

impl<const N: usize, F: Float> Memory<N, F> for Forgetting<N, F> {
    type Technique = DecayingAccumulator<F>;
    fn technique(&self, technique: usize) -> Option<&DecayingAccumulator<F>> {
        self.techniques.get(technique)
    }
}

impl<const N: usize, F: Float> Remember<N, F> for Forgetting<N, F> {
    /// Every technique's accumulator changes.
    type Staged = [DecayingAccumulator<F>; N];

    fn forked(&self) -> Self {
        Self::new(self.half_life)
    }

    fn staged(&self, technique: usize, f_over_sum: F, f_over_own: F) -> Result<Self::Staged, Error> {
        let (retention, retention_squared) = (self.retention, self.retention * self.retention);
        let mut next = self.techniques;
        let slot = next
            .get_mut(technique)
            .ok_or(Error::TechniqueOutOfRange { technique, count: N })?;
        *slot = slot.pushed(retention, retention_squared, f_over_sum, f_over_own)?;
        for (k, t) in next.iter_mut().enumerate() {
            if k != technique {
                *t = t.decayed(retention, retention_squared);
            }
        }
        Ok(next)
    }

    fn commit(&mut self, staged: Self::Staged) {
        self.techniques = staged;
    }

    fn moments(&self, technique: usize) -> Option<TechniqueMoments<F>> {
        self.techniques.get(technique)?.moments()
    }

    fn count(&self, technique: usize) -> u64 {
        self.techniques.get(technique).map_or(0, DecayingAccumulator::count)
    }

    fn remembered(&self) -> u64 {
        let weight = self.techniques.iter().fold(F::ZERO, |s, t| s + t.weight);
        // Non-negative and finite (at most N/(1 − λ) samples per stream
        // merged in); `as` saturates, so a total beyond `u64::MAX` is the
        // maximum, as `Cumulative`'s saturating sum of the counts.
        weight.floor().into_f64() as u64
    }

    fn merged(&self, other: &Self) -> Result<Self, Error> {
        let mut techniques = self.techniques;
        for (t, o) in techniques.iter_mut().zip(&other.techniques) {
            *t = t.merged(o)?;
        }
        Ok(Forgetting { techniques, ..*self })
    }

    fn rescaled(&self, shift: i32) -> Result<Self, Error> {
        if shift == 0 {
            return Ok(self.clone());
        }
        let mut techniques = self.techniques;
        for t in &mut techniques {
            *t = t.rescaled(shift)?;
        }
        Ok(Forgetting { techniques, ..*self })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::{Forgetting, HalfLife};
    use crate::{Config, Float, Rule, SampleAllocator, Update, Warmup};

    /// A technique no longer drawn keeps the moments of its last samples,
    /// however long the others are sampled: its weight stops decaying below
    /// `ε`, its squared weights stay normal, and `update` goes on.
    fn a_forgotten_technique_keeps_its_moments<F: Float>() {
        let config = Config::<2, F>::new(Rule::InverseVariance)
            .with_floor(F::ZERO)
            .with_warmup(Warmup::new(2).unwrap());
        let mut mis = SampleAllocator::with_memory(config, Forgetting::new(HalfLife::new(1).unwrap())).unwrap();
        let one = [F::ONE; 2];
        for k in 0..4 {
            mis.learn(0, F::ONE, &one).unwrap();
            mis.learn(1, F::from_u32(k), &one).unwrap();
        }
        let last = mis.moments(1).unwrap();
        for n in 0..3000 {
            mis.learn(0, F::ONE + F::from_u32(n % 2), &one).unwrap();
            let t = mis.technique(1).unwrap();
            assert!(t.weight() >= F::MACHINE_EPSILON * F::from_f64(0.5));
            assert!(t.effective_samples() >= t.weight());
            assert_eq!(mis.moments(1), Some(last), "after {n}");
        }
        assert_eq!(mis.update(), Update::Updated);
    }

    #[test]
    fn a_forgotten_technique_keeps_its_moments_f64() {
        a_forgotten_technique_keeps_its_moments::<f64>();
    }

    #[test]
    fn a_forgotten_technique_keeps_its_moments_f32() {
        a_forgotten_technique_keeps_its_moments::<f32>();
    }

    /// A merge beyond the count type is `Overflow` and changes nothing: the
    /// count never saturates under a weight that goes on adding up.
    /// `merges` self-merges of two samples fit (`2 · 2^merges = last`), the
    /// next is beyond the count type.
    fn a_merge_beyond_the_count_type_overflows<F: Float>(merges: u32, last: u64) {
        let mut mis = SampleAllocator::with_memory(
            Config::<1, F>::new(Rule::MEq),
            Forgetting::new(HalfLife::new(u64::MAX).unwrap()),
        )
        .unwrap();
        mis.learn(0, F::ONE, &[F::ONE]).unwrap();
        mis.learn(0, F::ONE + F::ONE, &[F::ONE]).unwrap();
        for _ in 0..merges {
            let copy = mis.clone();
            mis.merge(&copy).unwrap();
        }
        assert_eq!(mis.samples(), [last]);
        let (before, copy) = (mis.clone(), mis.clone());
        assert_eq!(mis.merge(&copy), Err(crate::Error::Overflow));
        assert_eq!(mis, before);
        let weight = mis.technique(0).unwrap().weight().into_f64();
        assert!(weight <= mis.samples()[0] as f64, "{weight:e}");
    }

    #[test]
    fn a_merge_beyond_the_count_type_overflows_f64() {
        a_merge_beyond_the_count_type_overflows::<f64>(62, 1 << 63);
    }

    #[test]
    fn a_merge_beyond_the_count_type_overflows_f32() {
        a_merge_beyond_the_count_type_overflows::<f32>(30, 1 << 31);
    }
}
