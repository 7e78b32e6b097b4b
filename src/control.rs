//! The technique pdfs as control variates: the streaming co-moments of
//! `Y = f/q` and `Z_k = p_k/q − 1`, from which [`fit_control_variates`] gives
//! the estimate `ȳ − β·z̄` ([mathematics §9](crate::mathematics)).

use crate::accumulator::RunningMoments;
use crate::density::weighted_density;
use crate::error::Error;
use crate::estimators::Estimate;
use crate::float::Float;
use crate::regression::{fit_control_variates, CoMoments, ControlVariateFit};
use crate::sample::bounded;
use crate::scale::rescaled;

/// The control-variate estimator's state: the running mean and sum of squares
/// of `Y = f/q` (compensated in `f32`, as in [`RunningMoments`]), the means of
/// the `Z_k = p_k/q − 1` and the co-moments of `(Y, Z)`, updated by Welford's
/// recurrence and merged by the pairwise formula of Chan, Golub & LeVeque.
///
/// Every `Z_k` has mean zero under the density `q` its sample was drawn from,
/// whatever `α` was at that moment, so `Y − β·Z` is unbiased for any fixed
/// `β`; [`ControlVariates::fit`] solves for the `β` of least variance.
/// With that `β` the estimator is never worse than the plain mean of `Y` in
/// the limit, and exact when `f` is a combination of the pdfs.
///
/// The means of the `Z_k` need no compensation in `f32`: they stay near zero,
/// so no increment falls below their rounding. The co-moments are plain
/// Welford sums; in `f32` they stop following new samples past about
/// `2^24` samples, after which `β` keeps its value from then.
///
/// As the estimator of a [`crate::SampleAllocator`]:
///
/// ```
/// use misalloc::{Config, ControlVariates, Rule, SampleAllocator};
/// // f = 0.5 p_1 + 0.5 p_2 lies in the span of the pdfs: the control-variate
/// // estimate is exact however few samples there are.
/// let mut mis = SampleAllocator::<2, f64, ControlVariates<2>>::with_estimator(Config::new(Rule::Equal))?;
/// for k in 0..16 {
///     let u = (k as f64 + 0.5) / 16.0;
///     let i = mis.select(u);
///     let x = if i == 0 { u } else { u.sqrt() };
///     mis.record(i, 0.5 + x, &[1.0, 2.0 * x])?;
/// }
/// let est = mis.estimate().unwrap();
/// assert!((est.value - 1.0).abs() < 1e-12 && est.standard_error < 1e-12);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ControlVariates<const N: usize, F: Float = f64> {
    pub(crate) y: RunningMoments<F>,
    pub(crate) z_mean: [F; N],
    pub(crate) z_sum_sq_dev: [[F; N]; N],
    pub(crate) zy_sum_dev: [F; N],
}

impl<const N: usize, F: Float> Default for ControlVariates<N, F> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, F: Float> ControlVariates<N, F> {
    /// No sample yet.
    #[must_use]
    pub const fn new() -> Self {
        ControlVariates {
            y: RunningMoments::new(),
            z_mean: [F::ZERO; N],
            z_sum_sq_dev: [[F::ZERO; N]; N],
            zy_sum_dev: [F::ZERO; N],
        }
    }

    /// The number of samples.
    pub fn count(&self) -> u64 {
        self.y.count()
    }

    /// The stream of `Y = f/q` alone: its mean is the plain balance-heuristic estimate.
    pub const fn ratio_stream(&self) -> &RunningMoments<F> {
        &self.y
    }

    /// The co-moments, for [`fit_control_variates`]. `Y`'s mean and sum of
    /// squared deviations are the ratio stream's as it reports them
    /// ([`RunningMoments::mean`], [`RunningMoments::sum_sq_dev`]), so that a
    /// fit that keeps no control variate is the plain estimate bit for bit,
    /// in `f32` too (whose stream also carries the compensation of its sums).
    pub fn co_moments(&self) -> CoMoments<N, F> {
        CoMoments {
            count: self.y.count(),
            y_mean: self.y.mean(),
            y_sum_sq_dev: self.y.sum_sq_dev(),
            z_mean: self.z_mean,
            z_sum_sq_dev: self.z_sum_sq_dev,
            zy_sum_dev: self.zy_sum_dev,
        }
    }

    /// The fitted coefficients and estimate; `None` before the first sample.
    pub fn fit(&self) -> Option<ControlVariateFit<N, F>> {
        fit_control_variates(&self.co_moments()).ok()
    }

    /// Adds a sample drawn from `q = Σ_k w_k p_k` (weights `w` on the
    /// simplex: the mixture `α`, or the counts' shares `N_k / Σ N` of a
    /// batch), with `f(x)` and every pdf at `x`; returns `Y = f/q`.
    ///
    /// # Errors
    ///
    /// [`Error::NonFiniteValue`] for a non-finite `f` (checked first);
    /// [`Error::ZeroMixtureDensity`] when `q(x) = 0`; [`Error::Overflow`] when
    /// `Y` or a `p_k/q` exceeds [`Float::MAX_ABS`] or a running sum would
    /// overflow. Nothing changes on error. The pdfs are not otherwise checked:
    /// a [`crate::SampleAllocator`] checks them before.
    pub fn push(&mut self, f: F, weights: &[F; N], pdfs: &[F; N]) -> Result<F, Error> {
        if !f.is_finite() {
            return Err(Error::NonFiniteValue);
        }
        let density = weighted_density(f, weights, pdfs)?;
        let ratio = density.ratio;
        *self = self.pushed(ratio, &pdfs.map(|p| density.pdf_share(p)))?;
        Ok(ratio)
    }

    /// The state with one more sample of ratio `y = f/q` and shares
    /// `p_k/q`, without changing `self`.
    pub(crate) fn pushed(&self, y: F, shares: &[F; N]) -> Result<Self, Error> {
        let mut z = [F::ZERO; N];
        for (z, &share) in z.iter_mut().zip(shares) {
            *z = bounded(share)? - F::ONE;
        }
        let y_before = self.y.mean();
        let y_stream = self.y.pushed(y)?;
        let n = F::from_u64(y_stream.count());
        let mut next = ControlVariates {
            y: y_stream,
            ..self.clone()
        };
        let dy = y - y_before;
        let mut dz = [F::ZERO; N];
        for ((d, mean), &z) in dz.iter_mut().zip(next.z_mean.iter_mut()).zip(&z) {
            *d = z - *mean;
            *mean += *d / n;
        }
        // Σ (z_j − z̄_j)(z_k − z̄_k) grows by dz_j (z_k − z̄_k'), with z̄' the
        // updated mean; the same for Y.
        for (j, row) in next.z_sum_sq_dev.iter_mut().enumerate() {
            let dj = dz.get(j).copied().unwrap_or(F::ZERO);
            for (k, entry) in row.iter_mut().enumerate().skip(j) {
                let after = z.get(k).copied().unwrap_or(F::ZERO) - next.z_mean.get(k).copied().unwrap_or(F::ZERO);
                *entry += dj * after;
            }
        }
        for ((entry, &zk), &mean) in next.zy_sum_dev.iter_mut().zip(&z).zip(&next.z_mean) {
            *entry += dy * (zk - mean);
        }
        next.checked()
    }

    /// The combination of two states, as if `other`'s samples had been
    /// added here (Chan, Golub & LeVeque).
    ///
    /// # Errors
    ///
    /// [`Error::Overflow`] if a combined sum would overflow; nothing changes then.
    pub fn merged(&self, other: &Self) -> Result<Self, Error> {
        if other.count() == 0 {
            return Ok(self.clone());
        }
        if self.count() == 0 {
            return Ok(other.clone());
        }
        let y = self.y.merged(&other.y)?;
        let n = F::from_u64(y.count());
        let (na, nb) = (F::from_u64(self.count()), F::from_u64(other.count()));
        let weight = na * (nb / n);
        let share = nb / n;
        let dy = other.y.mean() - self.y.mean();
        let mut dz = [F::ZERO; N];
        for ((d, a), b) in dz.iter_mut().zip(&self.z_mean).zip(&other.z_mean) {
            *d = *b - *a;
        }
        let mut next = ControlVariates { y, ..self.clone() };
        for (mean, &d) in next.z_mean.iter_mut().zip(&dz) {
            *mean += d * share;
        }
        for (j, (row, other_row)) in next.z_sum_sq_dev.iter_mut().zip(&other.z_sum_sq_dev).enumerate() {
            let dj = dz.get(j).copied().unwrap_or(F::ZERO);
            for (k, (entry, &o)) in row.iter_mut().zip(other_row).enumerate().skip(j) {
                *entry += o + dj * dz.get(k).copied().unwrap_or(F::ZERO) * weight;
            }
        }
        for ((entry, &o), &d) in next.zy_sum_dev.iter_mut().zip(&other.zy_sum_dev).zip(&dz) {
            *entry += o + d * dy * weight;
        }
        next.checked()
    }

    /// The control-variate estimate ([`fit_control_variates`]), `None` before
    /// the first sample.
    pub fn estimate(&self) -> Option<Estimate<F>> {
        self.fit().map(|fit| fit.estimate)
    }

    /// `f − β·p` and `Σ β_k` for the current fit: the residual integrand whose
    /// `∫ r²/q` the control-variate estimator's variance is, and the shift
    /// `μ − ∫ r`.
    pub(crate) fn residual(&self, f: F, pdfs: &[F; N]) -> (F, F) {
        let Some(fit) = self.fit().filter(|fit| fit.retained > 0) else {
            return (f, F::ZERO);
        };
        let (mut r, mut shift) = (f, F::ZERO);
        for (&beta, &p) in fit.coefficients.iter().zip(pdfs) {
            r = r - beta * p;
            shift += beta;
        }
        if r.is_finite() && shift.is_finite() {
            (r, shift)
        } else {
            (f, F::ZERO)
        }
    }

    /// The co-moments of the same samples with `f` times `2^shift`: `Y`'s
    /// stream and the cross moments times `2^shift`, the controls' moments
    /// (ratios of pdfs) unchanged; exact unless a result is subnormal. What
    /// [`crate::SampleAllocator::merge`] does to the other state's co-moments
    /// when the two keep their statistics in different units
    /// ([`crate::SampleAllocator::scale_exponent`]).
    ///
    /// ```
    /// use misalloc::ControlVariates;
    /// let (mut a, mut b) = (ControlVariates::<2>::new(), ControlVariates::<2>::new());
    /// for (f, x) in [(1.0, 0.25), (2.0, 0.5), (0.5, 0.75)] {
    ///     a.push(f, &[0.5, 0.5], &[1.0, 2.0 * x])?;
    ///     b.push(f * 8.0, &[0.5, 0.5], &[1.0, 2.0 * x])?;
    /// }
    /// assert_eq!(a.rescaled(3)?, b);
    /// # Ok::<(), misalloc::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`Error::Overflow`] where a rescaled value leaves the range the
    /// co-moments keep; `self` is not changed.
    pub fn rescaled(&self, shift: i32) -> Result<Self, Error> {
        if shift == 0 {
            return Ok(self.clone());
        }
        ControlVariates {
            y: self.y.rescaled(shift)?,
            zy_sum_dev: self.zy_sum_dev.map(|c| rescaled(c, 1, shift)),
            ..self.clone()
        }
        .checked()
    }

    fn checked(self) -> Result<Self, Error> {
        let limit = F::MAX / (F::ONE + F::ONE);
        let fine = |x: &F| x.is_finite() && x.abs() <= limit;
        if self.z_mean.iter().all(fine)
            && self.zy_sum_dev.iter().all(fine)
            && self.z_sum_sq_dev.iter().flatten().all(fine)
        {
            Ok(self)
        } else {
            Err(Error::Overflow)
        }
    }
}
