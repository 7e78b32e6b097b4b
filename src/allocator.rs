//! The streaming state a sampling loop feeds: it learns each technique's
//! moments and decides how the next samples are split.

use crate::accumulator::{RunningMoments, TechniqueAccumulator};
use crate::budget::{cost_budget, sample_budget};
use crate::config::Config;
use crate::density::{weighted_density, weighted_ratio};
use crate::error::Error;
use crate::estimators::{Batch, Estimate};
use crate::float::Float;
use crate::mixture::Mixture;
use crate::moments::TechniqueMoments;
use crate::optimal::{merge_gradient, optimal_step, push_gradient};
use crate::rules::{allocate, Rule};
use crate::sample::{check, CheckedSample};
use crate::selection::{select, select_rng};

/// A staged gradient window of [`Rule::Optimal`] (its means and count), or
/// `None` where there is nothing to commit.
type Window<const N: usize, F> = Option<([F; N], u16)>;

/// What [`SampleAllocator::update`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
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
/// It holds the configuration, one [`TechniqueAccumulator`] per technique, the
/// current [`Mixture`] `α` (equal at first) and the running one-sample
/// estimate. `α` changes only in [`SampleAllocator::update`], and only as a
/// pure function of the accumulated moments: the same samples in the same
/// order give the same bits.
///
/// ```
/// use misalloc::{Config, Rule, SampleAllocator, Update};
/// // Two techniques on [0, 1]: p_1(x) = 1 and p_2(x) = 2x; integrand f(x) = x.
/// let mut mis = SampleAllocator::<2>::new(Config::new(Rule::MEq).warmup(2))?;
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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleAllocator<const N: usize, F: Float = f64> {
    config: Config<N, F>,
    techniques: [TechniqueAccumulator<F>; N],
    mixture: Mixture<N, F>,
    one_sample: RunningMoments<F>,
    /// Rule::Optimal's gradient terms since the last update and their count,
    /// kept as two fields (not a struct) so no padding is wasted.
    gradient: [F; N],
    gradient_count: u16,
    frozen: bool,
}

impl<const N: usize, F: Float> SampleAllocator<N, F> {
    /// A fresh state with equal `α`; fails if the configuration is invalid.
    ///
    /// The float type is the configuration's: `SampleAllocator::<3>::new(..)`
    /// is `f64`, `SampleAllocator::<3, f32>::new(..)` is `f32`.
    pub fn new(config: Config<N, F>) -> Result<Self, Error> {
        config.validate()?;
        Ok(Self::without_samples(config, Mixture::uniform(), false))
    }

    /// A state that has seen no sample, with the given configuration, `α` and
    /// frozen flag.
    fn without_samples(config: Config<N, F>, mixture: Mixture<N, F>, frozen: bool) -> Self {
        SampleAllocator {
            config,
            techniques: [TechniqueAccumulator::empty(); N],
            mixture,
            one_sample: RunningMoments::empty(),
            gradient: [F::ZERO; N],
            gradient_count: 0,
            frozen,
        }
    }

    /// An empty state with this state's configuration, `α` and frozen flag:
    /// no samples, no estimate. For parallel workers: each worker samples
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
    pub fn fork(&self) -> Self {
        Self::without_samples(self.config, self.mixture, self.frozen)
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

    /// The accumulator of one technique, `None` out of range.
    pub fn technique(&self, technique: usize) -> Option<&TechniqueAccumulator<F>> {
        self.techniques.get(technique)
    }

    /// The estimated moments of one technique, `None` out of range or below two samples.
    pub fn moments(&self, technique: usize) -> Option<TechniqueMoments<F>> {
        self.techniques.get(technique)?.moments()
    }

    /// The number of samples each technique has learned from.
    pub fn samples(&self) -> [u64; N] {
        self.techniques.map(|t| t.count())
    }

    /// One-sample model: records a sample that technique `technique` drew from
    /// the current mixture, with `f(x)` and every technique's pdf at `x`, and
    /// returns its balance-heuristic contribution `f(x) / q_α(x)` (paper eq. 27),
    /// which is also added to [`SampleAllocator::estimate`].
    ///
    /// Errors, with nothing changed: [`Error::TechniqueOutOfRange`],
    /// [`Error::NonFiniteValue`], [`Error::NonFinitePdf`], [`Error::NegativePdf`],
    /// [`Error::AllPdfsZero`], [`Error::ZeroPdf`] (own pdf zero),
    /// [`Error::ZeroMixtureDensity`] and [`Error::Overflow`] (a ratio whose
    /// square, or a running sum of squares, would overflow; this is where
    /// subnormal pdfs end). Negative `f` is valid. Time linear in `N`.
    pub fn record(&mut self, technique: usize, f: F, pdfs: &[F; N]) -> Result<F, Error> {
        let sample = check(technique, f, pdfs)?;
        let learned = self.learned(&sample)?;
        let (ratio, window) = if self.config.get_rule() == Rule::Optimal {
            self.optimal_record(f, pdfs)?
        } else {
            (weighted_ratio(f, self.mixture.as_array(), pdfs)?, None)
        };
        let one_sample = self.one_sample.pushed(ratio)?;
        self.commit(learned);
        self.one_sample = one_sample;
        self.commit_window(window);
        Ok(ratio)
    }

    /// Learns from a sample without adding it to the one-sample estimate: for
    /// samples evaluated by another estimator (a multi-sample batch, say). Same
    /// errors as [`SampleAllocator::record`] except [`Error::ZeroMixtureDensity`].
    pub fn learn(&mut self, technique: usize, f: F, pdfs: &[F; N]) -> Result<(), Error> {
        let learned = self.learned(&check(technique, f, pdfs)?)?;
        let window = self.windowed(f, pdfs);
        self.commit(learned);
        self.commit_window(window);
        Ok(())
    }

    /// Multi-sample model: learns from a sample and records it in `batch`, both
    /// or neither (errors of [`Batch::record`]).
    pub fn record_batch(
        &mut self,
        batch: &mut Batch<N, F>,
        technique: usize,
        f: F,
        pdfs: &[F; N],
    ) -> Result<(), Error> {
        let sample = check(technique, f, pdfs)?;
        let learned = self.learned(&sample)?;
        let staged = batch.staged(&sample, f, pdfs)?;
        let window = self.windowed(f, pdfs);
        self.commit(learned);
        self.commit_window(window);
        batch.commit(staged);
        Ok(())
    }

    /// The checked sample's technique and its accumulator with the sample
    /// added, computed aside so that a later error can still leave `self` as it was.
    fn learned(&self, sample: &CheckedSample<F>) -> Result<(usize, TechniqueAccumulator<F>), Error> {
        let technique = sample.technique;
        let current = self
            .techniques
            .get(technique)
            .ok_or(Error::TechniqueOutOfRange { technique, count: N })?;
        Ok((technique, current.pushed(sample.f_over_sum, sample.f_over_own)?))
    }

    /// The gradient window of [`Rule::Optimal`] with a checked sample added;
    /// `None` under every other rule (nothing to stage or copy on their hot
    /// path), or where `q_α(x) = 0` or `f/q_α` is beyond the float range (the
    /// sample then carries no usable gradient term; it is still learned from).
    #[inline]
    fn windowed(&self, f: F, pdfs: &[F; N]) -> Window<N, F> {
        if self.config.get_rule() != Rule::Optimal {
            return None;
        }
        self.gradient_window_with(f, pdfs)
    }

    /// `f/q_α` and the gradient window with the sample added, for `record`
    /// under [`Rule::Optimal`]: one weighted sum serves both. Out of line, so
    /// that the other rules' `record` carries none of its code.
    #[inline(never)]
    fn optimal_record(&self, f: F, pdfs: &[F; N]) -> Result<(F, Window<N, F>), Error> {
        let density = weighted_density(f, self.mixture.as_array(), pdfs)?;
        let window = push_gradient(&self.gradient, self.gradient_count, &density, pdfs);
        Ok((density.ratio, Some(window)))
    }

    /// The window part of [`SampleAllocator::windowed`], out of line so that
    /// the other rules' `learn` carries none of its code.
    #[inline(never)]
    fn gradient_window_with(&self, f: F, pdfs: &[F; N]) -> Window<N, F> {
        let density = weighted_density(f, self.mixture.as_array(), pdfs).ok()?;
        Some(push_gradient(&self.gradient, self.gradient_count, &density, pdfs))
    }

    fn commit_window(&mut self, window: Window<N, F>) {
        if let Some((gradient, count)) = window {
            self.gradient = gradient;
            self.gradient_count = count;
        }
    }

    fn commit(&mut self, (technique, accumulator): (usize, TechniqueAccumulator<F>)) {
        if let Some(slot) = self.techniques.get_mut(technique) {
            *slot = accumulator;
        }
    }

    /// Recomputes `α` from the moments learned so far, unless frozen, warming up
    /// or without information (see [`Update`]); then `α` is kept. Time bounded
    /// by `N` (and [`crate::MEQ_EFFICIENT_ITERATIONS`]).
    pub fn update(&mut self) -> Update {
        if self.frozen {
            return Update::Frozen;
        }
        let warm = self.config.get_warmup();
        let mut moments = [TechniqueMoments::<F>::default(); N];
        for (m, t) in moments.iter_mut().zip(&self.techniques) {
            match t.moments() {
                Some(found) if t.count() >= warm => *m = found,
                _ => return Update::WarmingUp,
            }
        }
        let (costs, floor) = (self.config.get_costs(), self.config.get_floor());
        let next = match self.config.get_rule() {
            Rule::Optimal => {
                if self.gradient_count == 0 {
                    return Update::NoInformation;
                }
                // μ = Σ_i μ_i,eq, from every technique's own samples (unbiased
                // under any α, unlike the window).
                let mu = moments.iter().fold(F::ZERO, |s, m| s + m.mu_eq);
                optimal_step(&self.mixture, &self.gradient, mu, costs, floor)
            }
            rule => allocate(rule, &moments, costs, floor),
        };
        match next {
            Ok(mixture) => {
                self.mixture = mixture;
                (self.gradient, self.gradient_count) = ([F::ZERO; N], 0);
                Update::Updated
            }
            // The configuration was validated and accumulated moments are finite
            // and non-negative, so no other error can occur.
            Err(_) => Update::NoInformation,
        }
    }

    /// Stops adaptation: [`SampleAllocator::update`] keeps `α` until
    /// [`SampleAllocator::unfreeze`]. Learning and estimating go on.
    pub fn freeze(&mut self) {
        self.frozen = true;
    }

    /// Resumes adaptation.
    pub fn unfreeze(&mut self) {
        self.frozen = false;
    }

    /// Whether adaptation is frozen.
    pub const fn is_frozen(&self) -> bool {
        self.frozen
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
    pub fn cost_budget(&self, budget: F) -> Result<[u32; N], Error> {
        cost_budget(&self.mixture, self.config.get_costs(), budget)
    }

    /// A batch planned for a sample budget: `Batch::new(self.sample_budget(..))`.
    pub fn plan_batch(&self, budget: u32, min_per_technique: u32) -> Batch<N, F> {
        Batch::with_plan(self.sample_budget(budget, min_per_technique))
    }

    /// The running one-sample estimate over every sample passed to
    /// [`SampleAllocator::record`], `None` before the first. Each contribution
    /// is unbiased given the `α` it was drawn with, so the mean is unbiased
    /// under adaptation too; the standard error `s/√n` pools all contributions.
    pub fn estimate(&self) -> Option<Estimate<F>> {
        let n = self.one_sample.count();
        if n == 0 {
            return None;
        }
        Some(Estimate {
            value: self.one_sample.mean(),
            standard_error: self.one_sample.standard_error().unwrap_or(F::INFINITY),
            samples: n,
        })
    }

    /// Combines the samples another state learned and estimated (another
    /// thread's, say) into this one, as if they had been recorded here after
    /// this state's own. `α`, the configuration and the frozen flag stay this
    /// state's; call [`SampleAllocator::update`] afterwards. The gradient windows
    /// of [`Rule::Optimal`] combine too, weighted by their counts, which is
    /// right when both states sampled with the same `α` (a
    /// [`SampleAllocator::fork`]). [`Error::Overflow`] leaves this state unchanged.
    pub fn merge(&mut self, other: &Self) -> Result<(), Error> {
        let mut techniques = self.techniques;
        for (t, o) in techniques.iter_mut().zip(&other.techniques) {
            *t = t.merged(o)?;
        }
        let one_sample = self.one_sample.merged(&other.one_sample)?;
        self.techniques = techniques;
        self.one_sample = one_sample;
        (self.gradient, self.gradient_count) = merge_gradient(
            (self.gradient, self.gradient_count),
            (other.gradient, other.gradient_count),
        );
        Ok(())
    }
}
