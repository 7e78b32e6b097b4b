//! What a [`crate::SampleAllocator`] remembers of its samples to learn each
//! technique's moments: every sample with equal weight ([`Cumulative`], the
//! default), or the recent ones more than the old ([`crate::Forgetting`]). One
//! type parameter picks it, so the default state carries nothing for forgetting.

use crate::accumulator::TechniqueAccumulator;
use crate::error::Error;
use crate::float::Float;
use crate::moments::TechniqueMoments;

/// The memory of a [`crate::SampleAllocator`]: how the techniques' samples
/// become the moments the rules read. Sealed; the crate provides
///
/// * [`Cumulative`] (the default): every sample since the start, with equal
///   weight ([`TechniqueAccumulator`]);
/// * [`crate::Forgetting`]: exponentially weighted moments with a half-life in
///   samples, for integrands that change while they are sampled.
///
/// ```
/// use misalloc::{Config, Forgetting, HalfLife, Memory, Rule, RunningMoments, SampleAllocator};
/// fn learned<M: Memory<2, f64>>(mis: &SampleAllocator<2, f64, RunningMoments, M>) -> [u64; 2] {
///     mis.samples()
/// }
/// let plain = SampleAllocator::<2>::new(Config::new(Rule::MEq))?;
/// let tracking = SampleAllocator::with_memory(Config::new(Rule::MEq), Forgetting::new(HalfLife::new(10_000)?))?;
/// assert_eq!(learned(&plain), learned(&tracking));
/// # Ok::<(), misalloc::Error>(())
/// ```
pub trait Memory<const N: usize, F: Float>: sealed::Remember<N, F> + Clone + core::fmt::Debug + PartialEq {
    /// What it keeps of one technique.
    type Technique;
    /// What it keeps of technique `technique`, `None` out of range.
    fn technique(&self, technique: usize) -> Option<&Self::Technique>;
}

pub(crate) mod sealed {
    use crate::error::Error;
    use crate::float::Float;
    use crate::moments::TechniqueMoments;

    /// The memory's streaming part, inside the crate.
    pub trait Remember<const N: usize, F: Float>: Sized {
        /// The part of the memory a sample changes, computed aside so that a
        /// later error leaves the state as it was.
        type Staged;
        /// The same settings, no sample.
        fn forked(&self) -> Self;
        /// The memory with a sample of `technique` learned, staged: its
        /// ratios `f/S` and `f/p_i`, which `sample::check` has bounded.
        fn staged(&self, technique: usize, f_over_sum: F, f_over_own: F) -> Result<Self::Staged, Error>;
        /// Writes a staged sample back.
        fn commit(&mut self, staged: Self::Staged);
        /// The estimated moments of a technique, `None` out of range or
        /// without enough (effective) samples for a variance.
        fn moments(&self, technique: usize) -> Option<TechniqueMoments<F>>;
        /// The samples a technique has learned from (all of them, old or not).
        fn count(&self, technique: usize) -> u64;
        /// The weight of what is remembered, in samples, over all techniques:
        /// the sample count without forgetting, the effective weight with it.
        /// [`crate::Strategy::Optimal`]'s step schedule reads it.
        fn remembered(&self) -> u64;
        /// The combination with another state's samples.
        fn merged(&self, other: &Self) -> Result<Self, Error>;
        /// This memory's statistics, stored in a unit `2^shift` times
        /// another's, in the other's ([`crate::scale`]); [`Error::Overflow`]
        /// where one leaves its range.
        fn rescaled(&self, shift: i32) -> Result<Self, Error>;
    }
}

/// Every sample since the start, with equal weight: one
/// [`TechniqueAccumulator`] per technique. The default memory of a
/// [`crate::SampleAllocator`].
///
/// ```
/// use misalloc::{Config, Memory, Rule, SampleAllocator};
/// let mut mis = SampleAllocator::<2>::new(Config::new(Rule::MEq))?;
/// mis.record(1, 1.0, &[1.0, 0.5])?;
/// assert_eq!(mis.memory().technique(1).map(|t| t.count()), Some(1));
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Debug, PartialEq)]
pub struct Cumulative<const N: usize, F: Float = f64> {
    pub(crate) techniques: [TechniqueAccumulator<F>; N],
}

/// A copy of the array, not an element-wise clone: the generic array clone
/// goes through an iterator whose length assertion the optimiser does not
/// always remove, and a panic path must not be linked.
impl<const N: usize, F: Float> Clone for Cumulative<N, F> {
    fn clone(&self) -> Self {
        Cumulative {
            techniques: self.techniques,
        }
    }
}

impl<const N: usize, F: Float> Cumulative<N, F> {
    /// No sample yet.
    #[must_use]
    pub fn new() -> Self {
        Cumulative {
            techniques: core::array::from_fn(|_| TechniqueAccumulator::new()),
        }
    }
}

impl<const N: usize, F: Float> Default for Cumulative<N, F> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, F: Float> Memory<N, F> for Cumulative<N, F> {
    type Technique = TechniqueAccumulator<F>;
    fn technique(&self, technique: usize) -> Option<&TechniqueAccumulator<F>> {
        self.techniques.get(technique)
    }
}

impl<const N: usize, F: Float> sealed::Remember<N, F> for Cumulative<N, F> {
    /// Only the accumulator that changes, with its index.
    type Staged = (usize, TechniqueAccumulator<F>);

    fn forked(&self) -> Self {
        Self::new()
    }

    #[inline]
    fn staged(&self, technique: usize, f_over_sum: F, f_over_own: F) -> Result<Self::Staged, Error> {
        let current = self
            .techniques
            .get(technique)
            .ok_or(Error::TechniqueOutOfRange { technique, count: N })?;
        // The ratios are a checked sample's: the accumulator skips the checks
        // `sample::check` has made.
        Ok((technique, current.pushed_checked(f_over_sum, f_over_own)?))
    }

    #[inline]
    fn commit(&mut self, (technique, accumulator): Self::Staged) {
        if let Some(slot) = self.techniques.get_mut(technique) {
            *slot = accumulator;
        }
    }

    fn moments(&self, technique: usize) -> Option<TechniqueMoments<F>> {
        self.techniques.get(technique)?.moments()
    }

    fn count(&self, technique: usize) -> u64 {
        self.techniques.get(technique).map_or(0, TechniqueAccumulator::count)
    }

    fn remembered(&self) -> u64 {
        self.techniques.iter().fold(0u64, |s, t| s.saturating_add(t.count()))
    }

    fn merged(&self, other: &Self) -> Result<Self, Error> {
        let mut techniques = self.techniques;
        for (t, o) in techniques.iter_mut().zip(&other.techniques) {
            *t = t.merged(o)?;
        }
        Ok(Cumulative { techniques })
    }

    fn rescaled(&self, shift: i32) -> Result<Self, Error> {
        if shift == 0 {
            return Ok(self.clone());
        }
        let mut techniques = self.techniques;
        for t in &mut techniques {
            *t = t.rescaled(shift)?;
        }
        Ok(Cumulative { techniques })
    }
}
