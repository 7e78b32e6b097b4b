//! The precision-weighted estimate: the one-sample contributions in epochs
//! of doubling length, each epoch's mean weighted by the precision measured
//! in it and in the epoch before it.

use crate::accumulator::RunningMoments;
use crate::error::Error;
use crate::estimator::{sealed::Observe, Estimator};
use crate::estimators::Estimate;
use crate::float::Float;
use crate::scale::rescaled;

/// The length of the first epoch, in samples; each later epoch closes when it
/// has as many samples as all the epochs before it together.
pub const FIRST_EPOCH: u64 = 128;

/// An estimator for runs whose mixture improves by orders of magnitude (a
/// near zero-variance optimum under [`crate::Strategy::Optimal`]): the plain
/// mean gives the first samples, drawn at equal `α`, as much weight as the
/// last, and so never does better than their variance allows.
///
/// The contributions are grouped in epochs: the first has [`FIRST_EPOCH`]
/// samples, and each later one closes when it has as many samples as all
/// before it, so a run of `n` samples has about `log2(n / 128)` of them in
/// fixed memory. Epoch `e` enters the estimate with weight
/// `n_e / max(s²_e, s²_{e−1})`, its length over the larger of the per-sample
/// variances measured in it and in the epoch before it (the first epoch: its
/// own). The previous epoch's variance keeps the weight from resting on the
/// epoch's own samples alone, which would favour an epoch whose variance came
/// out low by chance (and, through the correlation of a sample mean with its
/// variance, bias the estimate); the epoch's own variance keeps one
/// underestimated lag from handing the run to an epoch that is worse. The
/// standard error is `√(Σ w_e² s_e²/n_e) / Σ w_e`, from each epoch's own
/// variance. The epoch still open enters the estimate the same way.
///
/// What is proven: with weights proportional to the true precisions this is
/// the minimum-variance combination of the epochs, and no combination has
/// less variance than the best mixture allows (`N·Var ≥ min_α V1`); with
/// weights fixed in advance it would be unbiased, as the plain mean is (each
/// contribution is unbiased given the `α` it was drawn with). What is not:
/// the measured variances stand in for the true ones, and an epoch's weight
/// uses its own variance, which is correlated with its mean, so the estimate
/// is **biased**. No bound on that bias is proven; it is measured. On the
/// reference Example 3 (`f` in the span of the three pdfs, `p = (x, x² −
/// x/π, sin x)` normalised on `[3/(2π), π]`) under
/// [`crate::Strategy::Optimal`], `N = 10⁴` samples, an update every 128,
/// floor 0.005, over 20 000 seeded runs: the mean error is `+0.073` of one
/// run's standard deviation (`+10.3` standard errors of that mean; the
/// plain mean on the same seeds: `−0.22`), so the squared bias is `0.5 %` of
/// the mean squared error (`N·MSE` 0.029, against the plain mean's 0.246).
/// On Examples 1 and 2 it is within 2 standard errors over the same runs
/// (`+0.80`, `+1.53`): below about 0.025 of a run's deviation. For one
/// estimate that is small beside its standard error (about 14 times the
/// bias there), but it does not average out: a combination of `R` such
/// estimates is off by about `0.073·√R` of its own standard error, 2 of
/// them from about `R = 750`. To combine many estimates, combine plain ones.
/// Reproduce: `cargo run --release -p misalloc-support --example
/// precision_bias 20000 3000`. Efficiency: BENCHMARKS.md.
///
/// ```
/// use misalloc::{unit_interval, Config, PrecisionWeighted, SampleAllocator, Strategy};
/// use rand_core::{Rng, SeedableRng};
/// // p_1 = 1, p_2 = 2x on [0, 1]; f = x, ∫ f = 1/2.
/// let mut rng = rand_xorshift::XorShiftRng::seed_from_u64(3);
/// let mut mis = SampleAllocator::<2, f64, PrecisionWeighted>::with_estimator(Config::new(Strategy::Optimal))?;
/// for k in 0..1000 {
///     let i = mis.select_rng(&mut rng);
///     let u = unit_interval(rng.next_u64());
///     let x = if i == 0 { u } else { u.sqrt() };
///     mis.record(i, x, &[1.0, 2.0 * x])?;
///     if k % 100 == 99 { mis.update(); }
/// }
/// let est = mis.estimate().unwrap();
/// assert_eq!(est.samples, 1000);
/// assert!((est.value - 0.5).abs() < 4.0 * est.standard_error);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PrecisionWeighted<F: Float = f64> {
    pub(crate) open: RunningMoments<F>,
    pub(crate) closed: F::Count,
    pub(crate) mean: F,
    pub(crate) variance: F,
    pub(crate) weight: F,
    pub(crate) lag: F,
}

impl<F: Float> Default for PrecisionWeighted<F> {
    fn default() -> Self {
        Self::new()
    }
}

impl<F: Float> PrecisionWeighted<F> {
    /// No sample yet.
    #[must_use]
    pub const fn new() -> Self {
        PrecisionWeighted {
            open: RunningMoments::new(),
            closed: F::NO_COUNT,
            mean: F::ZERO,
            variance: F::ZERO,
            weight: F::ZERO,
            lag: F::ZERO,
        }
    }

    /// The number of samples.
    pub fn count(&self) -> u64 {
        self.closed.into().saturating_add(self.open.count())
    }

    /// The samples of the epoch still open.
    pub const fn open_epoch(&self) -> &RunningMoments<F> {
        &self.open
    }

    /// The state with one more contribution, without changing `self`.
    ///
    /// # Errors
    ///
    /// Those of [`RunningMoments::push`]; nothing changes on error.
    pub fn pushed(&self, ratio: F) -> Result<Self, Error> {
        let open = self.open.pushed(ratio)?;
        // The total must stay countable.
        F::Count::try_from(self.closed.into().saturating_add(open.count())).map_err(|_| Error::Overflow)?;
        let next = PrecisionWeighted { open, ..self.clone() };
        if next.open.count() >= FIRST_EPOCH.max(next.closed.into()) {
            Ok(next.closed_epoch())
        } else {
            Ok(next)
        }
    }

    /// The open epoch folded into the closed ones (unchanged below two samples).
    fn closed_epoch(&self) -> Self {
        let Some(own) = self.open.variance() else {
            return self.clone();
        };
        let n = self.open.count();
        let count = F::from_u64(n);
        let used = own.max(self.lag);
        let weight = count / used.max(F::MIN_NORMAL);
        let weight = if weight.is_finite() { weight } else { F::MAX };
        let (mean, variance, weight) = combine(
            (self.mean, self.variance, self.weight),
            (self.open.mean(), own / count, weight),
        );
        let closed = self.closed.into().saturating_add(n);
        PrecisionWeighted {
            open: RunningMoments::new(),
            closed: F::Count::try_from(closed).unwrap_or(self.closed),
            mean,
            variance,
            weight,
            lag: own,
        }
    }
}

/// Two weighted means `(mean, variance of the mean, weight)` combined.
fn combine<F: Float>(a: (F, F, F), b: (F, F, F)) -> (F, F, F) {
    let ((ma, va, wa), (mb, vb, wb)) = (a, b);
    if wa <= F::ZERO {
        return b;
    }
    if wb <= F::ZERO {
        return a;
    }
    // Halving both keeps their ratio and makes the sum finite.
    let (wa, wb) = if (wa + wb).is_finite() {
        (wa, wb)
    } else {
        (wa / (F::ONE + F::ONE), wb / (F::ONE + F::ONE))
    };
    let total = wa + wb;
    let (sa, sb) = (wa / total, wb / total);
    (ma + (mb - ma) * sb, sa * sa * va + sb * sb * vb, total)
}

impl<const N: usize, F: Float> Observe<N, F> for PrecisionWeighted<F> {
    fn empty() -> Self {
        PrecisionWeighted::new()
    }
    #[inline]
    fn observed(&self, _f: F, ratio: F, _alpha: &[F; N], _pdfs: &[F; N]) -> Result<Self, Error> {
        self.pushed(ratio)
    }
    fn merged(&self, other: &Self) -> Result<Self, Error> {
        let open = self.open.merged(&other.open)?;
        let closed = self.closed.into().saturating_add(other.closed.into());
        let closed = F::Count::try_from(closed).map_err(|_| Error::Overflow)?;
        // The total must stay countable, as in `pushed`.
        F::Count::try_from(closed.into().saturating_add(open.count())).map_err(|_| Error::Overflow)?;
        let (mean, variance, weight) = combine(
            (self.mean, self.variance, self.weight),
            (other.mean, other.variance, other.weight),
        );
        let lag = if self.lag > F::ZERO { self.lag } else { other.lag };
        Ok(PrecisionWeighted {
            open,
            closed,
            mean,
            variance,
            weight,
            lag,
        })
    }
    fn rescaled(&self, shift: i32) -> Result<Self, Error> {
        if shift == 0 {
            return Ok(self.clone());
        }
        let open = self.open.rescaled(shift)?;
        let (mean, variance, lag) = (
            rescaled(self.mean, 1, shift),
            rescaled(self.variance, 2, shift),
            rescaled(self.lag, 2, shift),
        );
        // The weights are precisions, of degree −2; only their ratios
        // matter, and a positive one must stay positive.
        let weight = rescaled(self.weight, -2, shift);
        let weight = if weight.is_finite() { weight } else { F::MAX };
        let kept = |x: F, was: F| x.is_finite() && (x > F::ZERO || was <= F::ZERO);
        if mean.is_finite()
            && mean.abs() <= F::MAX_ABS
            && kept(variance, F::ZERO)
            && kept(lag, self.lag)
            && kept(weight, self.weight)
        {
            Ok(PrecisionWeighted {
                open,
                mean,
                variance,
                weight,
                lag,
                ..self.clone()
            })
        } else {
            Err(Error::Overflow)
        }
    }
    type Residual<'a> = crate::estimator::sealed::Plain;
    fn residual_source(&self) -> Self::Residual<'_> {
        crate::estimator::sealed::Plain
    }
}

/// The precision-weighted combination of the epochs, the open one included.
impl<const N: usize, F: Float> Estimator<N, F> for PrecisionWeighted<F> {
    fn estimate(&self) -> Option<Estimate<F>> {
        let samples = self.count();
        if samples == 0 {
            return None;
        }
        let whole = match self.open.count() {
            0 => self.clone(),
            1 if self.weight > F::ZERO && self.lag <= F::ZERO => self.clone(),
            1 if self.weight > F::ZERO => {
                // One sample: its variance is the lag's.
                let weight = F::ONE / self.lag;
                let weight = if weight.is_finite() { weight } else { F::MAX };
                let (mean, variance, weight) = combine(
                    (self.mean, self.variance, self.weight),
                    (self.open.mean(), self.lag, weight),
                );
                PrecisionWeighted {
                    mean,
                    variance,
                    weight,
                    ..self.clone()
                }
            }
            1 => {
                return Some(Estimate {
                    value: self.open.mean(),
                    standard_error: F::INFINITY,
                    samples,
                })
            }
            _ => self.closed_epoch(),
        };
        Some(Estimate {
            value: whole.mean,
            standard_error: whole.variance.sqrt(),
            samples,
        })
    }
}
