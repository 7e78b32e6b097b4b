//! The streaming state a sampling loop feeds: it learns each technique's
//! moments and decides how the next samples are split.

use crate::accumulator::RunningMoments;
use crate::adapter::Adapter;
use crate::budget::{cost_budget, sample_budget};
use crate::config::Config;
use crate::error::Error;
use crate::estimator::Estimator;
use crate::estimators::{Batch, BatchControls, Estimate};
use crate::float::Float;
use crate::memory::{Cumulative, Memory};
use crate::mixture::Mixture;
use crate::moments::TechniqueMoments;
use crate::sample::check;
use crate::scale::Scale;
use crate::selection::{select, select_rng};

/// What [`SampleAllocator::update`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Update {
    /// `α` was recomputed by the rule (it may come out unchanged).
    Updated,
    /// Adaptation is frozen ([`SampleAllocator::freeze`]); `α` kept.
    Frozen,
    /// Some technique has fewer samples than the warm-up; `α` kept.
    WarmingUp,
    /// Every rule weight was zero (for example `f ≡ 0` so far); `α` kept.
    NoInformation,
}

/// The adaptive allocator: fixed-size state, no allocation, no panic.
///
/// It holds the configuration, what it learned of each technique (one
/// [`crate::TechniqueAccumulator`] per technique by default), the
/// current [`Mixture`] `α` (equal at first) and the running one-sample
/// estimate. `α` changes only in [`SampleAllocator::update`], and only as a
/// pure function of the accumulated moments: the same samples in the same
/// order give the same bits.
///
/// ```
/// use misalloc::{Config, Rule, SampleAllocator, Update};
/// // Two techniques on [0, 1]: p_1(x) = 1 and p_2(x) = 2x; integrand f(x) = x.
/// let mut mis = SampleAllocator::<2>::new(Config::new(Rule::MEq).with_warmup(misalloc::Warmup::new(2)?))?;
/// for k in 0..64 {
///     let u = (k as f64 + 0.5) / 64.0;
///     let i = mis.select(u);
///     let x = if i == 0 { u } else { u.sqrt() }; // inverse CDFs
///     mis.record(i, x, &[1.0, 2.0 * x])?;
/// }
/// assert_eq!(mis.update(), Update::Updated);
/// let est = mis.estimate().unwrap();
/// assert!((est.value - 0.5).abs() < 4.0 * est.standard_error);
/// # Ok::<(), misalloc::Error>(())
/// ```
///
/// The third parameter is the estimator behind [`SampleAllocator::estimate`]
/// ([`Estimator`]): the plain mean of the contributions by default,
/// [`crate::ControlVariates`] or [`crate::PrecisionWeighted`] on request. The
/// state holds only the one it names, so the default state carries no
/// control-variate co-moments.
///
/// The fourth is its [`Memory`]: every sample with equal weight
/// ([`Cumulative`], the default), or exponentially forgotten
/// ([`crate::Forgetting`], [`SampleAllocator::with_memory`]) for an integrand
/// that changes while it is sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleAllocator<
    const N: usize,
    F: Float = f64,
    E: Estimator<N, F> = RunningMoments<F>,
    M: Memory<N, F> = Cumulative<N, F>,
> {
    pub(crate) config: Config<N, F>,
    pub(crate) techniques: M,
    pub(crate) mixture: Mixture<N, F>,
    pub(crate) estimator: E,
    pub(crate) adapter: Adapter<N, F>,
}

impl<const N: usize, F: Float> SampleAllocator<N, F> {
    /// A fresh state with equal `α` and the default estimator (the plain mean
    /// of the contributions); fails if the configuration is invalid.
    ///
    /// The float type is the configuration's: `SampleAllocator::<3>::new(..)`
    /// is `f64`, `SampleAllocator::<3, f32>::new(..)` is `f32`. For another
    /// estimator, [`SampleAllocator::with_estimator`].
    ///
    /// # Errors
    ///
    /// [`Error::InvalidCost`] or [`Error::InvalidFloor`] for a configuration that
    /// [`Config::validate`] refuses.
    pub fn new(config: Config<N, F>) -> Result<Self, Error> {
        Self::with_estimator(config)
    }
}

impl<const N: usize, F: Float, M: Memory<N, F>> SampleAllocator<N, F, RunningMoments<F>, M> {
    /// A fresh state with equal `α`, the default estimator and the memory
    /// `memory`: [`crate::Forgetting`] to follow an integrand that changes.
    ///
    /// ```
    /// use misalloc::{Config, Forgetting, HalfLife, Rule, SampleAllocator};
    /// let mis = SampleAllocator::with_memory(Config::<3>::new(Rule::MEq), Forgetting::new(HalfLife::new(10_000)?))?;
    /// assert_eq!(mis.memory().half_life().samples(), 10_000);
    /// # Ok::<(), misalloc::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// Those of [`SampleAllocator::new`].
    pub fn with_memory(config: Config<N, F>, memory: M) -> Result<Self, Error> {
        Self::with_estimator_and_memory(config, memory)
    }
}

impl<const N: usize, F: Float, E: Estimator<N, F>> SampleAllocator<N, F, E> {
    /// A fresh state with equal `α` and the estimator `E`:
    /// `SampleAllocator::<3, f64, ControlVariates<3>>::with_estimator(config)`.
    ///
    /// ```
    /// use misalloc::{Config, ControlVariates, Rule, SampleAllocator};
    /// let mis = SampleAllocator::<3, f32, ControlVariates<3, f32>>::with_estimator(Config::new(Rule::MEq))?;
    /// assert_eq!(mis.estimator().count(), 0);
    /// # Ok::<(), misalloc::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// Those of [`SampleAllocator::new`].
    pub fn with_estimator(config: Config<N, F>) -> Result<Self, Error> {
        Self::with_estimator_and_memory(config, Cumulative::new())
    }
}

impl<const N: usize, F: Float, E: Estimator<N, F>, M: Memory<N, F>> SampleAllocator<N, F, E, M> {
    /// A fresh state with equal `α`, the estimator `E` and the memory `memory`.
    ///
    /// ```
    /// use misalloc::{Config, ControlVariates, Forgetting, HalfLife, Rule, SampleAllocator};
    /// let mis = SampleAllocator::<3, f32, ControlVariates<3, f32>, Forgetting<3, f32>>::with_estimator_and_memory(
    ///     Config::new(Rule::MEq),
    ///     Forgetting::new(HalfLife::new(4096)?),
    /// )?;
    /// assert_eq!(mis.samples(), [0; 3]);
    /// # Ok::<(), misalloc::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// Those of [`SampleAllocator::new`].
    pub fn with_estimator_and_memory(config: Config<N, F>, memory: M) -> Result<Self, Error> {
        config.validate()?;
        Ok(Self::without_samples(
            config,
            memory.forked(),
            Mixture::equal(),
            false,
            Scale::UNSET,
        ))
    }

    /// A state that has seen no sample, with the given configuration, memory
    /// settings, `α`, frozen flag and unit.
    fn without_samples(
        config: Config<N, F>,
        techniques: M,
        mixture: Mixture<N, F>,
        frozen: bool,
        scale: Scale<F>,
    ) -> Self {
        SampleAllocator {
            config,
            techniques,
            mixture,
            estimator: E::empty(),
            adapter: Adapter::new(frozen, scale),
        }
    }

    /// An empty state with this state's configuration, `α`, frozen flag and
    /// unit ([`SampleAllocator::scale_exponent`]): no samples, no estimate. For parallel workers: each worker samples
    /// with the `α` of the moment into its own fork, and the forks are merged
    /// back ([`SampleAllocator::merge`]) in a fixed order.
    ///
    /// ```
    /// use misalloc::{Config, Rule, SampleAllocator};
    /// let mut main = SampleAllocator::<2>::new(Config::new(Rule::MEq))?;
    /// let mut worker = main.fork();
    /// worker.record(0, 1.0, &[1.0, 0.5])?;
    /// main.merge(&worker)?;
    /// assert_eq!(main.samples(), [1, 0]);
    /// assert_eq!(worker.fork().samples(), [0, 0]);
    /// # Ok::<(), misalloc::Error>(())
    /// ```
    #[must_use]
    pub fn fork(&self) -> Self {
        Self::without_samples(
            self.config,
            self.techniques.forked(),
            self.mixture,
            self.adapter.is_frozen(),
            self.adapter.scale(),
        )
    }

    /// The configuration.
    pub const fn config(&self) -> &Config<N, F> {
        &self.config
    }

    /// The current mixture `α`.
    pub const fn mixture(&self) -> &Mixture<N, F> {
        &self.mixture
    }

    /// The current `α` as an array.
    pub const fn alpha(&self) -> &[F; N] {
        self.mixture.as_array()
    }

    /// The exponent `e` of the unit `2^e` the state keeps its statistics in,
    /// `None` before the first sample with `f ≠ 0` fixes it.
    ///
    /// A first sample whose `f/Σ_k p_k` is within `2^±64` of 1 (`2^±16` for
    /// `f32`) fixes `e = 0`; one beyond fixes `e` at its binary exponent
    /// (at most `±1022`, `±126` for `f32`), so that the squares the state
    /// accumulates stay normal numbers whatever the scale of `f` or of the
    /// pdfs. Every sample is stored as `f · 2^−e`, and what the state reports
    /// in the user's units ([`SampleAllocator::estimate`],
    /// [`SampleAllocator::moments`], the value `record` returns) is multiplied
    /// back. Multiplying by a power of two is exact unless the result is
    /// subnormal, and every computation is homogeneous in `f`: scaling `f` by
    /// `2^k` leaves `α` the same, bit for bit, and scales estimates and
    /// standard errors by `2^k`, wherever the scaled values stay normal.
    /// Samples are checked against the range in this unit: [`Error::Overflow`]
    /// for a ratio beyond [`Float::MAX_ABS`] times `2^e`.
    ///
    /// What the state keeps of each technique, its estimator's state and the
    /// gradient window ([`SampleAllocator::technique`],
    /// [`SampleAllocator::memory`], [`SampleAllocator::estimator`],
    /// [`Adapter::window`]) are in this unit.
    ///
    /// ```
    /// use misalloc::{Config, Rule, SampleAllocator};
    /// let mut mis = SampleAllocator::<2>::new(Config::new(Rule::MEq))?;
    /// assert_eq!(mis.scale_exponent(), None);
    /// for k in 0..100 {
    ///     let x = (k as f64 + 0.5) / 100.0;
    ///     mis.record(k % 2, 1e-200 * x, &[1.0, 2.0 * x])?;
    /// }
    /// assert!(mis.scale_exponent().is_some_and(|e| e < -600));
    /// let estimate = mis.estimate().unwrap();
    /// assert!((estimate.value / 5e-201 - 1.0).abs() < 4.0 * estimate.standard_error / 5e-201);
    /// assert!(estimate.standard_error > 0.0);
    /// # Ok::<(), misalloc::Error>(())
    /// ```
    pub fn scale_exponent(&self) -> Option<i32> {
        self.adapter.scale().exponent()
    }

    /// What the state keeps of one technique (a [`crate::TechniqueAccumulator`] by
    /// default), `None` out of range; in the state's unit
    /// ([`SampleAllocator::scale_exponent`]).
    pub fn technique(&self, technique: usize) -> Option<&M::Technique> {
        self.techniques.technique(technique)
    }

    /// What the state keeps of every technique: its [`Memory`], in the state's
    /// unit ([`SampleAllocator::scale_exponent`]).
    pub const fn memory(&self) -> &M {
        &self.techniques
    }

    /// The estimated moments of one technique, `None` out of range or below
    /// two samples (with [`crate::Forgetting`], while its weights allow no variance).
    ///
    /// In the user's units: the state's moments
    /// ([`SampleAllocator::scale_exponent`]) times `2^e` (means, `σ_eq`,
    /// `M_eq`) and `2^2e` (`m²`, `v`), which is `0` or `+∞` where the true
    /// value is beyond the float range.
    pub fn moments(&self, technique: usize) -> Option<TechniqueMoments<F>> {
        let m = self.techniques.moments(technique)?;
        let scale = self.adapter.scale();
        Some(TechniqueMoments {
            mu_eq: scale.reported(m.mu_eq, 1),
            sigma_eq: scale.reported(m.sigma_eq, 1),
            m_eq: scale.reported(m.m_eq, 1),
            mu: scale.reported(m.mu, 1),
            second_moment: scale.reported(m.second_moment, 2),
            variance: scale.reported(m.variance, 2),
        })
    }

    /// The number of samples each technique has learned from (with
    /// [`crate::Forgetting`], forgotten or not).
    pub fn samples(&self) -> [u64; N] {
        core::array::from_fn(|i| self.techniques.count(i))
    }

    /// One-sample model: records a sample that technique `technique` drew from
    /// the current mixture, with `f(x)` and every technique's pdf at `x`, and
    /// returns its balance-heuristic contribution `f(x) / q_α(x)` (paper eq. 27),
    /// which is also added to [`SampleAllocator::estimate`].
    ///
    /// Negative `f` is valid. Time linear in `N`.
    ///
    /// # Errors
    ///
    /// With nothing changed: [`Error::TechniqueOutOfRange`],
    /// [`Error::NonFiniteValue`], [`Error::NonFinitePdf`], [`Error::NegativePdf`],
    /// [`Error::AllPdfsZero`], [`Error::ZeroPdf`] (own pdf zero),
    /// [`Error::ZeroMixtureDensity`] (no technique with `α_k > 0` has
    /// `p_k(x) > 0`) and [`Error::Overflow`] (a ratio whose square, or a
    /// running sum of squares, would overflow; this is where subnormal pdfs
    /// with an ordinary `f` end).
    pub fn record(&mut self, technique: usize, f: F, pdfs: &[F; N]) -> Result<F, Error> {
        let sample = check(technique, f, pdfs, self.adapter.scale())?;
        let learned = self
            .techniques
            .staged(sample.technique, sample.f_over_sum, sample.f_over_own)?;
        let (ratio, adapter) = self.adapter.observe_recorded(
            self.config.strategy(),
            &self.mixture,
            sample.f,
            pdfs,
            self.estimator.residual_source(),
        )?;
        let estimator = self
            .estimator
            .observed(sample.f, ratio, self.mixture.as_array(), pdfs)?;
        // In the user's units; at the unit 2^0 (ordinary values) as it is.
        let contribution = if sample.scale.exponent_or_zero() == 0 {
            ratio
        } else {
            let c = sample.scale.reported(ratio, 1);
            if !c.is_finite() {
                return Err(Error::Overflow);
            }
            c
        };
        self.commit(learned, adapter, sample.scale);
        self.estimator = estimator;
        Ok(contribution)
    }

    /// Learns from a sample without adding it to the one-sample estimate: for
    /// samples evaluated by another estimator (a multi-sample batch, say).
    ///
    /// # Errors
    ///
    /// Those of [`SampleAllocator::record`] except [`Error::ZeroMixtureDensity`]
    /// (and an `f/q_α` beyond the float range, which only the one-sample
    /// estimate needs); nothing changes on error.
    pub fn learn(&mut self, technique: usize, f: F, pdfs: &[F; N]) -> Result<(), Error> {
        let sample = check(technique, f, pdfs, self.adapter.scale())?;
        let learned = self
            .techniques
            .staged(sample.technique, sample.f_over_sum, sample.f_over_own)?;
        let adapter = self.adapter.observe_learned(
            self.config.strategy(),
            &self.mixture,
            sample.f,
            pdfs,
            self.estimator.residual_source(),
        );
        self.commit(learned, adapter, sample.scale);
        Ok(())
    }

    /// Multi-sample model: learns from a sample and records it in `batch`, both
    /// or neither.
    ///
    /// # Errors
    ///
    /// Those of [`Batch::record`]; nothing changes on error, in `self` or in `batch`.
    pub fn record_batch<C: BatchControls<N, F>>(
        &mut self,
        batch: &mut Batch<N, F, C>,
        technique: usize,
        f: F,
        pdfs: &[F; N],
    ) -> Result<(), Error> {
        let sample = check(technique, f, pdfs, self.adapter.scale())?;
        let learned = self
            .techniques
            .staged(sample.technique, sample.f_over_sum, sample.f_over_own)?;
        // The batch has no unit of its own: it checks the sample as it comes,
        // which at the unit 2^0 is the state's check.
        let as_it_comes = if sample.scale.exponent_or_zero() == 0 {
            sample
        } else {
            check(technique, f, pdfs, Scale::ONE)?
        };
        let staged = batch.staged(&as_it_comes, f, pdfs)?;
        let adapter = self.adapter.observe_learned(
            self.config.strategy(),
            &self.mixture,
            sample.f,
            pdfs,
            self.estimator.residual_source(),
        );
        self.commit(learned, adapter, sample.scale);
        batch.commit(staged);
        Ok(())
    }

    /// Commits what the memory learned of a sample (staged aside, so that a
    /// later error could still leave `self` as it was), where the strategy
    /// observed the sample, the adapter with it, and the unit the sample was
    /// checked in (which it fixes, if it was not yet).
    fn commit(&mut self, learned: M::Staged, adapter: Option<Adapter<N, F>>, scale: Scale<F>) {
        self.techniques.commit(learned);
        if let Some(adapter) = adapter {
            self.adapter = adapter;
        }
        self.adapter.scale = scale;
    }

    /// Recomputes `α` from the moments learned so far, unless frozen, warming up
    /// or without information (see [`Update`]); then `α` is kept. Time bounded
    /// by `N` (and [`crate::MEQ_EFFICIENT_ITERATIONS`]).
    pub fn update(&mut self) -> Update {
        self.adapter.update(
            &self.config,
            &self.techniques,
            &mut self.mixture,
            self.estimator.residual_source(),
        )
    }

    /// Stops adaptation: [`SampleAllocator::update`] keeps `α` until
    /// [`SampleAllocator::unfreeze`]. Learning and estimating go on.
    pub fn freeze(&mut self) {
        self.adapter.set_frozen(true);
    }

    /// Resumes adaptation.
    pub fn unfreeze(&mut self) {
        self.adapter.set_frozen(false);
    }

    /// Whether adaptation is frozen.
    pub const fn is_frozen(&self) -> bool {
        self.adapter.is_frozen()
    }

    /// How `α` adapts: the frozen flag and the strategy's own state (the
    /// gradient window of [`crate::Strategy::Optimal`]).
    #[must_use]
    pub const fn adapter(&self) -> &Adapter<N, F> {
        &self.adapter
    }

    /// One-sample model: the technique for a uniform `u ∈ [0, 1)` ([`select`]).
    pub fn select(&self, u: F) -> usize {
        select(&self.mixture, u)
    }

    /// One-sample model: the technique for the next number of `rng` ([`select_rng`]).
    pub fn select_rng<R: rand_core::Rng + ?Sized>(&self, rng: &mut R) -> usize {
        select_rng(&self.mixture, rng)
    }

    /// Multi-sample model: counts for a sample budget from the current `α`
    /// ([`sample_budget`]).
    pub fn sample_budget(&self, budget: u32, min_per_technique: u32) -> [u32; N] {
        sample_budget(&self.mixture, budget, min_per_technique)
    }

    /// Multi-sample model: counts for a cost budget from the current `α` and the
    /// configured costs ([`cost_budget`]).
    ///
    /// # Errors
    ///
    /// Those of [`cost_budget`].
    pub fn cost_budget(&self, budget: F) -> Result<[u32; N], Error> {
        cost_budget(&self.mixture, self.config.costs(), budget)
    }

    /// A batch planned for a sample budget: `Batch::new(self.sample_budget(..))`.
    pub fn plan_batch(&self, budget: u32, min_per_technique: u32) -> Batch<N, F> {
        Batch::new(self.sample_budget(budget, min_per_technique))
    }

    /// [`SampleAllocator::plan_batch`] for a batch that also keeps the
    /// control-variate co-moments ([`Batch::controlled`]).
    pub fn plan_controlled_batch(
        &self,
        budget: u32,
        min_per_technique: u32,
    ) -> Batch<N, F, crate::ControlVariates<N, F>> {
        Batch::with_controls(self.sample_budget(budget, min_per_technique))
    }

    /// The running one-sample estimate over every sample passed to
    /// [`SampleAllocator::record`], `None` before the first. Each contribution
    /// is unbiased given the `α` it was drawn with, so the mean is unbiased
    /// under adaptation too; the standard error `s/√n` pools all contributions.
    ///
    /// With [`crate::ControlVariates`] or [`crate::PrecisionWeighted`] as the
    /// estimator, the estimate is theirs.
    ///
    /// In the user's units: the estimator's estimate (in the state's unit,
    /// [`SampleAllocator::scale_exponent`]) with its value and standard error
    /// times `2^e`; `±∞` only where that is beyond the float range (a state
    /// whose unit is near the top of the range, whose control-variate
    /// estimate extrapolates beyond its largest contribution).
    pub fn estimate(&self) -> Option<Estimate<F>> {
        self.estimator.estimate().map(|e| self.in_user_units(e))
    }

    /// An estimate in the state's unit, in the user's.
    fn in_user_units(&self, estimate: Estimate<F>) -> Estimate<F> {
        let scale = self.adapter.scale();
        Estimate {
            value: scale.reported(estimate.value, 1),
            standard_error: scale.reported(estimate.standard_error, 1),
            samples: estimate.samples,
        }
    }

    /// The estimate of the current frame, and a new frame: returns
    /// [`SampleAllocator::estimate`] over the samples recorded since the last
    /// call (or the start) and empties the estimator, while what the state
    /// learned (the techniques' moments, `α`, the strategy's window) stays.
    /// For a loop whose integrand changes between frames, whose estimate of
    /// each frame is wanted with its own standard error; `α` learns across
    /// frames (with [`crate::Forgetting`], mostly from the recent ones).
    ///
    /// With [`crate::ControlVariates`] the new frame fits its own
    /// coefficients; until it has a fit, [`crate::Strategy::Optimal`] steps on
    /// `f` itself.
    ///
    /// ```
    /// use misalloc::{Config, Rule, SampleAllocator};
    /// let mut mis = SampleAllocator::<2>::new(Config::new(Rule::MEq))?;
    /// mis.record(0, 1.0, &[1.0, 1.0])?;
    /// mis.record(1, 3.0, &[1.0, 1.0])?;
    /// assert_eq!(mis.take_estimate().map(|e| (e.value, e.samples)), Some((2.0, 2)));
    /// assert_eq!(mis.take_estimate(), None);
    /// assert_eq!(mis.samples(), [1, 1]);
    /// # Ok::<(), misalloc::Error>(())
    /// ```
    pub fn take_estimate(&mut self) -> Option<Estimate<F>> {
        let estimate = self.estimate();
        self.estimator = E::empty();
        estimate
    }

    /// The estimator's state (the co-moments of [`crate::ControlVariates`],
    /// say), in the state's unit ([`SampleAllocator::scale_exponent`]).
    pub const fn estimator(&self) -> &E {
        &self.estimator
    }

    /// Combines the samples another state learned and estimated (another
    /// thread's, say) into this one, as if they had been recorded here after
    /// this state's own. `α`, the configuration and the frozen flag stay this
    /// state's; call [`SampleAllocator::update`] afterwards. The gradient windows
    /// of [`crate::Strategy::Optimal`] combine too, weighted by their counts, which is
    /// right when both states sampled with the same `α` (a
    /// [`SampleAllocator::fork`]); under a [`crate::Rule`], whose adapter
    /// keeps no window, another strategy's window is not taken. With [`crate::Forgetting`], both are taken
    /// as gathered over the same stretch of the stream (parallel workers), and
    /// this state's half-life is kept. The unit
    /// ([`SampleAllocator::scale_exponent`]) stays this state's, or becomes
    /// the other's if this one has none yet; the other's statistics are
    /// rescaled into it, exactly unless a value becomes subnormal.
    /// [`Error::Overflow`] leaves this state unchanged.
    ///
    /// # Errors
    ///
    /// [`Error::Overflow`] if a combined stream would overflow, or one of the
    /// other's values is beyond the float range in this state's unit; this
    /// state is left unchanged.
    pub fn merge(&mut self, other: &Self) -> Result<(), Error> {
        let (mine, theirs) = (self.adapter.scale(), other.adapter.scale());
        let (scale, shift) = match (mine.exponent(), theirs.exponent()) {
            (Some(a), Some(b)) => (mine, b.saturating_sub(a)),
            // No sample with `f ≠ 0` here yet: every statistic is zero, in
            // any unit.
            (None, Some(_)) => (theirs, 0),
            _ => (mine, 0),
        };
        // Under a rule the adapter keeps no window: the other's (gathered
        // under a strategy that keeps one) is not taken. One path for every
        // shift (a shift of 0 rescales nothing): no second copy of the
        // merges in the code.
        let window = if matches!(self.config.strategy(), crate::Strategy::Rule(_)) {
            None
        } else {
            Some(other.adapter.window_rescaled(shift)?)
        };
        let techniques = self.techniques.merged(&other.techniques.rescaled(shift)?)?;
        let estimator = self.estimator.merged(&other.estimator.rescaled(shift)?)?;
        let mut adapter = self.adapter.clone();
        if let Some(window) = window {
            adapter.merge(&window);
        }
        self.techniques = techniques;
        self.estimator = estimator;
        self.adapter = adapter.with_scale(scale);
        Ok(())
    }
}
