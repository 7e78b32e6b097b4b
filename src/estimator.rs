//! What a [`crate::SampleAllocator`] reports as its estimate of `μ`: the
//! plain mean of the one-sample contributions, the control-variate
//! regression, or precision-weighted epochs. One type parameter picks it, so
//! a state carries only the one it uses.

use crate::accumulator::RunningMoments;
use crate::control::ControlVariates;
use crate::density::weighted_density;
use crate::error::Error;
use crate::estimators::Estimate;
use crate::float::Float;

/// The estimator of a [`crate::SampleAllocator`]: how the one-sample
/// contributions `f/q_α` of [`crate::SampleAllocator::record`] become the
/// estimate of `μ` with its standard error. Sealed; the crate provides
///
/// * [`RunningMoments`] (the default): the mean of the contributions, with
///   `s/√n`;
/// * [`ControlVariates`]: the mean corrected by the technique pdfs as control
///   variates ([`crate::fit_control_variates`]); under
///   [`crate::Strategy::Optimal`] the mixture then minimises this estimator's
///   variance, not the plain one's;
/// * [`crate::PrecisionWeighted`]: epochs of doubling length, each weighted by
///   the precision measured before it, for runs whose early samples are far
///   worse than their late ones.
///
/// ```
/// use misalloc::{Config, ControlVariates, Estimator, Rule, SampleAllocator};
/// fn report<E: Estimator<2, f64>>(mis: &SampleAllocator<2, f64, E>) -> Option<f64> {
///     mis.estimate().map(|e| e.value)
/// }
/// let plain = SampleAllocator::<2>::new(Config::new(Rule::MEq))?;
/// let cv = SampleAllocator::<2, f64, ControlVariates<2>>::with_estimator(Config::new(Rule::MEq))?;
/// assert_eq!((report(&plain), report(&cv)), (None, None));
/// # Ok::<(), misalloc::Error>(())
/// ```
pub trait Estimator<const N: usize, F: Float>: sealed::Observe<N, F> + Clone + core::fmt::Debug + PartialEq {
    /// The estimate of `μ` with its standard error, `None` before the first sample.
    fn estimate(&self) -> Option<Estimate<F>>;
}

pub(crate) mod sealed {
    use crate::error::Error;
    use crate::float::Float;

    /// The estimator's streaming part, inside the crate.
    pub trait Observe<const N: usize, F: Float>: Sized {
        /// No sample yet.
        fn empty() -> Self;
        /// With one more contribution `ratio = f/q` of a sample drawn from
        /// `q = Σ α_k p_k`.
        fn observed(&self, f: F, ratio: F, alpha: &[F; N], pdfs: &[F; N]) -> Result<Self, Error>;
        /// The combination with another state's samples.
        fn merged(&self, other: &Self) -> Result<Self, Error>;
        /// This estimator's statistics, stored in a unit `2^shift` times
        /// another's, in the other's ([`crate::scale`]); [`Error::Overflow`]
        /// where one leaves its range.
        fn rescaled(&self, shift: i32) -> Result<Self, Error>;
        /// What [`crate::Strategy::Optimal`] reads of this estimator.
        type Residual<'a>: Residual<N, F>
        where
            Self: 'a;
        /// [`Observe::Residual`] of this state.
        fn residual_source(&self) -> Self::Residual<'_>;
    }

    /// What [`crate::Strategy::Optimal`] reads of the estimator: nothing
    /// without control variates ([`Plain`], zero-sized, so that the default
    /// state's `record` passes nothing for it), the fit with them.
    pub trait Residual<const N: usize, F: Float>: Copy {
        /// Whether [`Residual::residual`] depends on a fit that moves from
        /// sample to sample (control variates): then the gradient terms of
        /// one window are not carried into the next, and the steps stay full.
        const REFITS: bool = false;
        /// `r = f − β·p`, the integrand whose `∫ r²/q` is this estimator's
        /// second moment, where it differs from `f`; `None` without control variates.
        fn residual(&self, _f: F, _pdfs: &[F; N]) -> Option<F> {
            None
        }
        /// `Σ β_k` of the current fit (0 without control variates).
        fn shift(&self) -> F {
            F::ZERO
        }
    }

    /// No control variates: the residual is `f` itself.
    #[derive(Clone, Copy, Debug)]
    pub struct Plain;

    impl<const N: usize, F: Float> Residual<N, F> for Plain {}

    /// What a batch keeps beside its per-technique streams, inside the crate.
    pub trait BatchObserve<const N: usize, F: Float>: Sized {
        /// Nothing recorded yet.
        fn empty() -> Self;
        /// With one more sample, drawn as part of a batch whose counts have
        /// the shares `shares`.
        fn observed(&self, f: F, shares: &[F; N], pdfs: &[F; N]) -> Result<Self, Error>;
    }
}

impl<const N: usize, F: Float> sealed::Observe<N, F> for RunningMoments<F> {
    fn empty() -> Self {
        RunningMoments::new()
    }
    #[inline]
    fn observed(&self, _f: F, ratio: F, _alpha: &[F; N], _pdfs: &[F; N]) -> Result<Self, Error> {
        // `ratio` is `f/q_α` of a checked sample, already bounded
        // (`weighted_ratio`, `weighted_density`).
        self.pushed_bounded(ratio)
    }
    fn merged(&self, other: &Self) -> Result<Self, Error> {
        RunningMoments::merged(self, other)
    }
    fn rescaled(&self, shift: i32) -> Result<Self, Error> {
        RunningMoments::rescaled(self, shift)
    }
    type Residual<'a> = sealed::Plain;
    fn residual_source(&self) -> sealed::Plain {
        sealed::Plain
    }
}

/// The mean of the contributions, with standard error `s/√n`. Each
/// contribution is unbiased given the `α` it was drawn with, so the mean is
/// unbiased under adaptation too.
impl<const N: usize, F: Float> Estimator<N, F> for RunningMoments<F> {
    fn estimate(&self) -> Option<Estimate<F>> {
        let n = self.count();
        if n == 0 {
            return None;
        }
        Some(Estimate {
            value: self.mean(),
            standard_error: self.standard_error().unwrap_or(F::INFINITY),
            samples: n,
        })
    }
}

impl<const N: usize, F: Float> sealed::Observe<N, F> for ControlVariates<N, F> {
    fn empty() -> Self {
        ControlVariates::new()
    }
    fn observed(&self, f: F, ratio: F, alpha: &[F; N], pdfs: &[F; N]) -> Result<Self, Error> {
        let density = weighted_density(f, alpha, pdfs)?;
        self.pushed(ratio, &pdfs.map(|p| density.pdf_share(p)))
    }
    fn merged(&self, other: &Self) -> Result<Self, Error> {
        ControlVariates::merged(self, other)
    }
    fn rescaled(&self, shift: i32) -> Result<Self, Error> {
        ControlVariates::rescaled(self, shift)
    }
    type Residual<'a> = &'a Self;
    fn residual_source(&self) -> &Self {
        self
    }
}

impl<const N: usize, F: Float> sealed::Residual<N, F> for &ControlVariates<N, F> {
    const REFITS: bool = true;
    fn residual(&self, f: F, pdfs: &[F; N]) -> Option<F> {
        let (residual, _) = ControlVariates::residual(self, f, pdfs);
        (residual != f).then_some(residual)
    }
    fn shift(&self) -> F {
        self.fit()
            .map_or(F::ZERO, |fit| fit.coefficients.iter().fold(F::ZERO, |s, &b| s + b))
    }
}

/// The control-variate estimate ([`crate::fit_control_variates`]).
impl<const N: usize, F: Float> Estimator<N, F> for ControlVariates<N, F> {
    fn estimate(&self) -> Option<Estimate<F>> {
        ControlVariates::estimate(self)
    }
}
