//! The estimators ([mathematics §4](crate::mathematics)) and their error bars.

use crate::accumulator::RunningMoments;
use crate::control::ControlVariates;
use crate::density::weighted_ratio;
use crate::error::Error;
use crate::estimator::sealed::BatchObserve;
use crate::float::Float;
use crate::sample::{bounded, check, CheckedSample};
use crate::scale::Scale;

/// An estimate of `μ = ∫ f` with its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Estimate<F = f64> {
    /// The estimate of `μ`.
    pub value: F,
    /// Its estimated standard error; `+∞` when there are too few samples to
    /// estimate one (a technique with a single sample, say). Never NaN.
    pub standard_error: F,
    /// The number of samples behind it.
    pub samples: u64,
}

impl<F: Float> Estimate<F> {
    /// The estimated variance of [`Estimate::value`], `standard_error²`.
    pub fn variance(&self) -> F {
        self.standard_error * self.standard_error
    }
}

/// The one-sample balance heuristic contribution `f(x) / q_α(x)` (paper eq. 27)
/// of a sample drawn from the mixture `q_α = Σ α_k p_k`.
///
/// Checks the sample as [`crate::SampleAllocator::record`] does, and fails with
/// [`Error::ZeroMixtureDensity`] when `q_α(x) = 0`.
///
/// ```
/// use misalloc::{one_sample_balance, Mixture};
/// let m = Mixture::from_weights([1.0, 1.0])?;
/// assert_eq!(one_sample_balance(&m, 0, 3.0, &[1.0, 2.0])?, 2.0);
/// # Ok::<(), misalloc::Error>(())
/// ```
///
/// # Errors
///
/// Those of [`crate::SampleAllocator::record`]: a sample that fails the
/// checks, [`Error::ZeroMixtureDensity`] when `q_α(x) = 0`, [`Error::Overflow`]
/// when `f/q_α` exceeds [`Float::MAX_ABS`].
pub fn one_sample_balance<const N: usize, F: Float>(
    mixture: &crate::Mixture<N, F>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) -> Result<F, Error> {
    check(technique, f, pdfs, Scale::ONE)?;
    weighted_ratio(f, mixture.as_array(), pdfs)
}

/// One batch of the multi-sample model: `N_i` samples planned for each
/// technique, evaluated by the multi-sample balance heuristic (paper eq. 12)
///
/// `F̂ = Σ_i Σ_j f(X_ij) / Σ_k N_k p_k(X_ij)`
///
/// and by the equal-weight estimator (paper eq. 19)
///
/// `F = Σ_i (1/N_i) Σ_j f(X_ij) / S(X_ij)`.
///
/// Both are sums over techniques of per-technique means, so each standard error
/// is `√(Σ_i s_i² / N_i)` from the per-technique sample variances `s_i²` (exact
/// for fixed counts). The balance heuristic is unbiased only when every planned
/// sample was recorded, so it refuses to evaluate an incomplete batch; the
/// equal-weight estimator needs a sample of every technique.
///
/// ```
/// use misalloc::Batch;
/// // Two techniques on [0, 1]: p_1 = 1, p_2 = 2x; f(x) = x.
/// let mut batch = Batch::<2>::new([1, 1]);
/// batch.record(0, 0.5, &[1.0, 1.0])?;
/// batch.record(1, 0.25, &[1.0, 0.5])?;
/// let est = batch.balance()?;
/// assert!((est.value - (0.5 / 2.0 + 0.25 / 1.5)).abs() < 1e-15);
/// # Ok::<(), misalloc::Error>(())
/// ```
///
/// With [`ControlVariates`] as the third parameter the batch also keeps the
/// co-moments of `Y = f/q_N` and `Z_k = p_k/q_N − 1` pooled over its samples,
/// with `q_N = Σ_k (N_k / Σ N) p_k`, and [`Batch::controlled`] gives the
/// control-variate estimate ([`crate::fit_control_variates`]). The pooled
/// mean of `Y` is the balance estimate itself, and `Σ_i N_i E_{p_i}[p_k/Σ_l
/// N_l p_l] = ∫ p_k = 1`, so each `Z_k` sums to zero in expectation and the
/// estimate is unbiased for any fixed `β`. Its standard error treats the
/// pooled samples as draws from `q_N`: for a fixed `β` that overstates the
/// variance of the stratified batch by the spread of the per-technique means
/// of the residual, which vanishes at the variance-optimal `β`
/// ([mathematics §9](crate::mathematics)).
///
/// ```
/// use misalloc::{Batch, ControlVariates};
/// // f = p_1 + p_2 on [0, 1] (p_1 = 1, p_2 = 2x): in the span of the pdfs, so
/// // the controlled estimate is exact: ∫ f = 2.
/// let mut batch = Batch::<2, f64, ControlVariates<2>>::with_controls([2, 2]);
/// for (i, x) in [(0, 0.2), (0, 0.7), (1, 0.5), (1, 0.9)] {
///     batch.record(i, 1.0 + 2.0 * x, &[1.0, 2.0 * x])?;
/// }
/// let est = batch.controlled()?;
/// assert!((est.value - 2.0).abs() < 1e-12);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Batch<const N: usize, F: Float = f64, C: BatchControls<N, F> = NoControlVariates> {
    pub(crate) planned: [u32; N],
    pub(crate) balance: [RunningMoments<F>; N],
    pub(crate) equal_weights: [RunningMoments<F>; N],
    pub(crate) controls: C,
}

/// What a [`Batch`] keeps beside its per-technique streams: nothing
/// ([`NoControlVariates`], the default) or the pooled co-moments of
/// [`ControlVariates`]. Sealed.
pub trait BatchControls<const N: usize, F: Float>: BatchObserve<N, F> + Clone + core::fmt::Debug + PartialEq {}

/// A [`Batch`] without control variates: no state, no work.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NoControlVariates;

impl<const N: usize, F: Float> BatchObserve<N, F> for NoControlVariates {
    fn empty() -> Self {
        NoControlVariates
    }
    #[inline]
    fn observed(&self, _f: F, _shares: &[F; N], _pdfs: &[F; N]) -> Result<Self, Error> {
        Ok(NoControlVariates)
    }
}
impl<const N: usize, F: Float> BatchControls<N, F> for NoControlVariates {}

impl<const N: usize, F: Float> BatchObserve<N, F> for ControlVariates<N, F> {
    fn empty() -> Self {
        ControlVariates::new()
    }
    fn observed(&self, f: F, shares: &[F; N], pdfs: &[F; N]) -> Result<Self, Error> {
        let mut next = self.clone();
        next.push(f, shares, pdfs)?;
        Ok(next)
    }
}
impl<const N: usize, F: Float> BatchControls<N, F> for ControlVariates<N, F> {}

impl<const N: usize, F: Float> Batch<N, F, ControlVariates<N, F>> {
    /// The control-variate estimate of a complete batch: the balance
    /// estimate corrected by the technique pdfs as control variates.
    ///
    /// # Errors
    ///
    /// [`Error::BatchIncomplete`] before every planned sample is recorded;
    /// [`Error::InvalidEstimate`] for an empty plan.
    pub fn controlled(&self) -> Result<Estimate<F>, Error> {
        if !self.is_complete() {
            return Err(Error::BatchIncomplete);
        }
        self.controls.estimate().ok_or(Error::InvalidEstimate)
    }

    /// The pooled co-moments behind [`Batch::controlled`].
    pub const fn control_variates(&self) -> &ControlVariates<N, F> {
        &self.controls
    }
}

impl<const N: usize, F: Float> Batch<N, F> {
    /// An empty batch that plans `counts[i]` samples of technique `i`, without
    /// control variates (for them, [`Batch::with_controls`]).
    #[must_use]
    pub fn new(counts: [u32; N]) -> Self {
        Self::with_controls(counts)
    }
}

impl<const N: usize, F: Float, C: BatchControls<N, F>> Batch<N, F, C> {
    /// An empty batch that plans `counts[i]` samples of technique `i`, with
    /// the controls `C`: `Batch::<3, f64, ControlVariates<3>>::with_controls(counts)`.
    #[must_use]
    pub fn with_controls(counts: [u32; N]) -> Self {
        Batch {
            planned: counts,
            balance: core::array::from_fn(|_| RunningMoments::new()),
            equal_weights: core::array::from_fn(|_| RunningMoments::new()),
            controls: C::empty(),
        }
    }

    /// The planned counts.
    pub const fn planned(&self) -> &[u32; N] {
        &self.planned
    }

    /// How many samples of `technique` were recorded (0 out of range).
    pub fn recorded(&self, technique: usize) -> u64 {
        self.balance.get(technique).map_or(0, RunningMoments::count)
    }

    /// Whether every planned sample was recorded.
    pub fn is_complete(&self) -> bool {
        self.planned
            .iter()
            .zip(&self.balance)
            .all(|(&n, b)| u64::from(n) == b.count())
    }

    /// Records a sample drawn by `technique`, with `f(x)` and every pdf at `x`.
    ///
    /// Bad input gets the errors of [`crate::SampleAllocator::record`], a sample
    /// beyond the plan [`Error::BatchFull`]; on error nothing changes.
    ///
    /// # Errors
    ///
    /// Those of [`crate::SampleAllocator::record`] for the sample (but
    /// `ZeroMixtureDensity`, which a batch cannot meet), [`Error::BatchFull`] for a
    /// sample beyond the plan; nothing changes on error.
    pub fn record(&mut self, technique: usize, f: F, pdfs: &[F; N]) -> Result<(), Error> {
        let staged = self.staged(&check(technique, f, pdfs, Scale::ONE)?, f, pdfs)?;
        self.commit(staged);
        Ok(())
    }

    /// The streams of the checked sample's technique with the sample added,
    /// computed aside so that a later error can still leave `self` as it was.
    pub(crate) fn staged(&self, sample: &CheckedSample<F>, f: F, pdfs: &[F; N]) -> Result<StagedSample<F, C>, Error> {
        let technique = sample.technique;
        let planned = self.planned.get(technique).copied().unwrap_or(0);
        if self.recorded(technique) >= u64::from(planned) {
            return Err(Error::BatchFull { technique });
        }
        // `f / Σ_k N_k p_k`, rescaled where the sum over- or underflows (large
        // counts times large pdfs); `N_i p_i > 0` is one of its terms, so it is
        // positive. The ratio is scaled by `N_i` so the balance estimate is a
        // sum of per-technique means.
        let counts = self.planned.map(F::from_u32);
        let balance_term = bounded(F::from_u32(planned) * weighted_ratio(f, &counts, pdfs)?)?;
        let (Some(b), Some(e)) = (self.balance.get(technique), self.equal_weights.get(technique)) else {
            return Err(Error::TechniqueOutOfRange { technique, count: N });
        };
        let balance = b.pushed(balance_term)?;
        let equal_weights = e.pushed(sample.f_over_sum)?;
        let controls = self.controls.observed(f, &self.shares(), pdfs)?;
        Ok(StagedSample {
            technique,
            balance,
            equal_weights,
            controls,
        })
    }

    /// The planned counts' shares `N_k / Σ N` (zeros for an empty plan).
    fn shares(&self) -> [F; N] {
        let total = self.planned.iter().fold(0u64, |s, &n| s.saturating_add(u64::from(n)));
        if total == 0 {
            return [F::ZERO; N];
        }
        let total = F::from_u64(total);
        self.planned.map(|n| F::from_u32(n) / total)
    }

    pub(crate) fn commit(&mut self, staged: StagedSample<F, C>) {
        if let (Some(b), Some(e)) = (
            self.balance.get_mut(staged.technique),
            self.equal_weights.get_mut(staged.technique),
        ) {
            *b = staged.balance;
            *e = staged.equal_weights;
            self.controls = staged.controls;
        }
    }

    /// The multi-sample balance heuristic estimate (eq. 12) of a complete batch,
    /// [`Error::BatchIncomplete`] otherwise.
    ///
    /// # Errors
    ///
    /// [`Error::BatchIncomplete`] before every planned sample is recorded;
    /// [`Error::Overflow`] if the sum of the strata overflows.
    pub fn balance(&self) -> Result<Estimate<F>, Error> {
        if !self.is_complete() {
            return Err(Error::BatchIncomplete);
        }
        stratified(&self.balance)
    }

    /// The equal-weight estimate (eq. 19) from the samples recorded so far;
    /// [`Error::MissingTechnique`] if a technique has none.
    ///
    /// # Errors
    ///
    /// [`Error::MissingTechnique`] for a technique without samples,
    /// [`Error::InvalidEstimate`] for an empty plan, [`Error::Overflow`] if the sum
    /// of the strata overflows.
    pub fn equal_weights(&self) -> Result<Estimate<F>, Error> {
        if let Some(technique) = self.equal_weights.iter().position(|e| e.count() == 0) {
            return Err(Error::MissingTechnique { technique });
        }
        stratified(&self.equal_weights)
    }
}

/// One technique's two batch streams (and the controls) with a sample added,
/// not yet committed.
#[derive(Clone, Debug)]
pub(crate) struct StagedSample<F: Float, C> {
    technique: usize,
    balance: RunningMoments<F>,
    equal_weights: RunningMoments<F>,
    controls: C,
}

/// `Σ_i mean_i` with standard error `√(Σ_i s_i² / n_i)`, over non-empty strata.
fn stratified<const N: usize, F: Float>(strata: &[RunningMoments<F>; N]) -> Result<Estimate<F>, Error> {
    let mut value = F::ZERO;
    let mut variance = F::ZERO;
    let mut samples = 0u64;
    for s in strata.iter().filter(|s| s.count() > 0) {
        value += s.mean();
        variance += s.variance().map_or(F::INFINITY, |v| v / F::from_u64(s.count()));
        samples = samples.saturating_add(s.count());
    }
    if samples == 0 {
        return Err(Error::InvalidEstimate);
    }
    if !value.is_finite() {
        return Err(Error::Overflow);
    }
    Ok(Estimate {
        value,
        standard_error: variance.sqrt(),
        samples,
    })
}

/// The running combination of independent (or adaptively chosen, each
/// unbiased) batch estimates, weighted by their sample counts:
///
/// `value = Σ n_t v_t / Σ n_t`, `variance = Σ n_t² s_t² / (Σ n_t)²`.
///
/// Each batch drawn with the `α` of its moment is unbiased on its own, so the
/// combination is too; its standard error treats the batches as independent,
/// which holds given the counts (a heuristic when the counts themselves adapt).
///
/// ```
/// use misalloc::{Estimate, RunningEstimate};
/// let mut run = RunningEstimate::new();
/// run.add(&Estimate { value: 1.0, standard_error: 0.2, samples: 100 })?;
/// run.add(&Estimate { value: 4.0, standard_error: 0.1, samples: 300 })?;
/// let est = run.estimate().unwrap();
/// assert_eq!(est.value, 3.25);
/// assert_eq!(est.samples, 400);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RunningEstimate<F = f64> {
    pub(crate) samples: u64,
    pub(crate) weighted_sum: F,
    pub(crate) weighted_variance: F,
    pub(crate) batches: u64,
}

impl<F: Float> RunningEstimate<F> {
    /// No batch yet.
    #[must_use]
    pub const fn new() -> Self {
        RunningEstimate {
            samples: 0,
            weighted_sum: F::ZERO,
            weighted_variance: F::ZERO,
            batches: 0,
        }
    }

    /// The number of batches added.
    pub const fn batches(&self) -> u64 {
        self.batches
    }

    /// Adds one batch estimate.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidEstimate`] for a non-finite value, a NaN or negative
    /// standard error, or no samples; [`Error::Overflow`] if a running sum
    /// would overflow. On error nothing changes.
    pub fn add(&mut self, estimate: &Estimate<F>) -> Result<(), Error> {
        if !(estimate.value.is_finite() && estimate.standard_error >= F::ZERO && estimate.samples > 0) {
            return Err(Error::InvalidEstimate);
        }
        let n = F::from_u64(estimate.samples);
        let weighted_variance = n * n * estimate.variance();
        // A finite standard error must not turn into an infinite one.
        if !weighted_variance.is_finite() && estimate.standard_error.is_finite() {
            return Err(Error::Overflow);
        }
        let other = RunningEstimate {
            samples: estimate.samples,
            weighted_sum: n * estimate.value,
            weighted_variance,
            batches: 1,
        };
        self.merge(&other)
    }

    /// Combines another running estimate (of another worker, say) into this one.
    ///
    /// # Errors
    ///
    /// [`Error::Overflow`] if a running sum would overflow; nothing changes then.
    pub fn merge(&mut self, other: &Self) -> Result<(), Error> {
        let weighted_sum = self.weighted_sum + other.weighted_sum;
        if !weighted_sum.is_finite() {
            return Err(Error::Overflow);
        }
        let weighted_variance = self.weighted_variance + other.weighted_variance;
        if !weighted_variance.is_finite() && self.weighted_variance.is_finite() && other.weighted_variance.is_finite() {
            return Err(Error::Overflow);
        }
        let samples = self.samples.checked_add(other.samples).ok_or(Error::Overflow)?;
        *self = RunningEstimate {
            samples,
            weighted_sum,
            weighted_variance,
            batches: self.batches.saturating_add(other.batches),
        };
        Ok(())
    }

    /// The combined estimate, `None` before the first batch.
    pub fn estimate(&self) -> Option<Estimate<F>> {
        if self.samples == 0 {
            return None;
        }
        let n = F::from_u64(self.samples);
        Some(Estimate {
            value: self.weighted_sum / n,
            standard_error: self.weighted_variance.sqrt() / n,
            samples: self.samples,
        })
    }
}
