//! The part of a [`crate::SampleAllocator`] that turns what the samples taught
//! into the next `α`: the strategy's own state and the frozen flag.

use crate::allocator::Update;
use crate::config::Config;
use crate::density::{weighted_density, weighted_ratio};
use crate::error::Error;
use crate::estimator::sealed::Residual;
use crate::float::Float;
use crate::memory::Memory;
use crate::mixture::Mixture;
use crate::moments::TechniqueMoments;
use crate::multichannel::multichannel_step;
use crate::optimal::{damped_optimal_step, merge_gradient, push_gradient};
use crate::rules::allocate;
use crate::scale::{rescaled, Scale};
use crate::strategy::Strategy;

/// How `α` adapts: whether adaptation is frozen, and the state a
/// sample-driven [`Strategy`] keeps between updates.
///
/// Under a [`crate::Rule`], `α` is a function of the techniques' moments
/// alone, and the adapter keeps nothing but the frozen flag. Under
/// [`Strategy::Optimal`] it keeps the gradient window: the running means of the
/// terms `(f/q_α)² p_i / q_α` ([mathematics §7](crate::mathematics)), from
/// which each update takes one step. An update halves the window's count and
/// keeps its means, so the next window starts with half the weight of the
/// last: the gradient is averaged over a horizon that grows with the updates.
/// The step's exponent is [`crate::optimal_step`]'s 2 while the samples
/// learned are at most three times the window's count, and halves with each
/// doubling beyond (a stochastic-approximation schedule), so `α` settles
/// instead of jittering around the optimum. With [`crate::ControlVariates`]
/// the terms are those of the residual `f − β·p`, the window starts empty
/// after each update (`β` moves between windows) and the steps stay full. Both schedules were
/// chosen by measurement (BENCHMARKS.md); none of it is tuned by the user.
/// An update without a sample since the last one does not step. The window's
/// count saturates at `u16::MAX`; past it the means become exponential moving
/// averages with weight `1/65 535`.
///
/// ```
/// use misalloc::{Config, SampleAllocator, Strategy};
/// let mut mis = SampleAllocator::<2>::new(Config::new(Strategy::Optimal))?;
/// mis.record(0, 1.0, &[1.0, 0.5])?;
/// assert_eq!(mis.adapter().window_count(), 1);
/// assert!(mis.adapter().window()[0] > 0.0);
/// # Ok::<(), misalloc::Error>(())
/// ```
///
/// It also holds the unit of the state's statistics (a power of two fixed by
/// the first sample: [`crate::SampleAllocator::scale_exponent`]), beside the
/// flags, where the `f32` state has a spare byte. The window is in that unit
/// squared.
#[derive(Clone, Debug, PartialEq)]
pub struct Adapter<const N: usize, F: Float = f64> {
    pub(crate) window: [F; N],
    pub(crate) window_count: u16,
    pub(crate) flags: u8,
    pub(crate) scale: Scale<F>,
}

/// [`Adapter::flags`]: the window holds terms not yet stepped on.
pub(crate) const FRESH: u8 = 1;
/// [`Adapter::flags`]: adaptation is frozen.
pub(crate) const FROZEN: u8 = 2;

impl<const N: usize, F: Float> Adapter<N, F> {
    /// An empty window, frozen or not, in the unit `scale`.
    pub(crate) const fn new(frozen: bool, scale: Scale<F>) -> Self {
        Adapter {
            window: [F::ZERO; N],
            window_count: 0,
            flags: if frozen { FROZEN } else { 0 },
            scale,
        }
    }

    /// Whether the window holds terms not yet stepped on.
    pub(crate) const fn is_fresh(&self) -> bool {
        self.flags & FRESH != 0
    }

    /// The unit of the state's statistics.
    pub(crate) const fn scale(&self) -> Scale<F> {
        self.scale
    }

    /// This adapter in the unit `scale` (the window unchanged: the caller
    /// fixes a unit only while every statistic is zero, or rescales them).
    pub(crate) fn with_scale(&self, scale: Scale<F>) -> Self {
        Adapter { scale, ..self.clone() }
    }

    /// This adapter with its window stored in a unit `2^shift` times this
    /// one's, moved into this one's (values of degree 2 in `f`).
    ///
    /// # Errors
    ///
    /// [`Error::Overflow`] where a rescaled mean is not finite.
    pub(crate) fn window_rescaled(&self, shift: i32) -> Result<Self, Error> {
        if shift == 0 {
            return Ok(self.clone());
        }
        let window = self.window.map(|w| rescaled(w, 2, shift));
        if window.iter().all(|w| w.is_finite()) {
            Ok(Adapter { window, ..self.clone() })
        } else {
            Err(Error::Overflow)
        }
    }

    /// The gradient window's means `Ĝ_i` (all zero outside [`Strategy::Optimal`]).
    #[must_use]
    pub const fn window(&self) -> &[F; N] {
        &self.window
    }

    /// The number of samples in the gradient window (saturating at `u16::MAX`).
    #[must_use]
    pub const fn window_count(&self) -> u16 {
        self.window_count
    }

    /// Whether adaptation is frozen.
    #[must_use]
    pub const fn is_frozen(&self) -> bool {
        self.flags & FROZEN != 0
    }

    pub(crate) fn set_frozen(&mut self, frozen: bool) {
        self.flags = if frozen {
            self.flags | FROZEN
        } else {
            self.flags & !FROZEN
        };
    }

    /// `f/q_α(x)` of a checked sample drawn from `mixture`, and this adapter
    /// with the sample observed (`None` where the strategy learns nothing from
    /// single samples).
    ///
    /// # Errors
    ///
    /// [`Error::ZeroMixtureDensity`], [`Error::Overflow`] of `f/q_α`.
    #[inline]
    pub(crate) fn observe_recorded(
        &self,
        strategy: Strategy,
        mixture: &Mixture<N, F>,
        f: F,
        pdfs: &[F; N],
        estimator: impl Residual<N, F>,
    ) -> Result<(F, Option<Self>), Error> {
        match strategy {
            Strategy::Rule(_) => Ok((weighted_ratio(f, mixture.as_array(), pdfs)?, None)),
            Strategy::Optimal | Strategy::KleissPittau => self.observe_optimal(mixture, f, pdfs, estimator),
        }
    }

    /// This adapter with a checked sample observed that is not added to the
    /// one-sample estimate (`learn`, `record_batch`): `None` where the strategy
    /// learns nothing from it, or where `q_α(x) = 0` or `f/q_α` is beyond the
    /// float range (the sample then carries no usable gradient term).
    #[inline]
    pub(crate) fn observe_learned(
        &self,
        strategy: Strategy,
        mixture: &Mixture<N, F>,
        f: F,
        pdfs: &[F; N],
        estimator: impl Residual<N, F>,
    ) -> Option<Self> {
        match strategy {
            Strategy::Rule(_) => None,
            Strategy::Optimal | Strategy::KleissPittau => self.observe_optimal(mixture, f, pdfs, estimator).ok()?.1,
        }
    }

    /// Under [`Strategy::Optimal`]: one weighted sum serves the ratio and the
    /// gradient terms. Out of line, so that the rules' `record` carries none of
    /// its code. With control variates the gradient terms are those of the
    /// residual `r = f − β·p`, `(r/q)² p_i/q`, whose mean is what the
    /// control-variate estimator's variance falls with.
    #[inline(never)]
    fn observe_optimal(
        &self,
        mixture: &Mixture<N, F>,
        f: F,
        pdfs: &[F; N],
        estimator: impl Residual<N, F>,
    ) -> Result<(F, Option<Self>), Error> {
        let density = weighted_density(f, mixture.as_array(), pdfs)?;
        let terms = match estimator.residual(f, pdfs) {
            Some(residual) => density.with_ratio(residual),
            None => density,
        };
        let (window, window_count) = push_gradient(&self.window, self.window_count, &terms, pdfs);
        Ok((
            density.ratio,
            Some(Adapter {
                window,
                window_count,
                flags: self.flags | FRESH,
                scale: self.scale,
            }),
        ))
    }

    /// Recomputes `mixture` from the techniques' moments (and, under
    /// [`Strategy::Optimal`], the gradient window, which then starts again),
    /// unless frozen, warming up or without information (see [`Update`]).
    pub(crate) fn update<R: Residual<N, F>, M: Memory<N, F>>(
        &mut self,
        config: &Config<N, F>,
        techniques: &M,
        mixture: &mut Mixture<N, F>,
        estimator: R,
    ) -> Update {
        if self.is_frozen() {
            return Update::Frozen;
        }
        let warm = u64::from(config.warmup().samples());
        let mut moments = [TechniqueMoments::<F>::default(); N];
        for (i, m) in moments.iter_mut().enumerate() {
            match techniques.moments(i) {
                Some(found) if techniques.count(i) >= warm => *m = found,
                _ => return Update::WarmingUp,
            }
        }
        let (costs, floor) = (config.costs(), config.floor());
        let next = match config.strategy() {
            Strategy::Rule(rule) => allocate(rule, &moments, costs, floor),
            Strategy::Optimal => {
                if !self.is_fresh() {
                    return Update::NoInformation;
                }
                // μ = Σ_i μ_i,eq, from every technique's own samples (unbiased
                // under any α, unlike the window).
                // With control variates the objective's mean is that of the
                // residual, μ − Σ β_k.
                let mu = moments.iter().fold(F::ZERO, |s, m| s + m.mu_eq) - estimator.shift();
                // With forgetting, the weight remembered: the schedule's
                // horizon is what the moments still hold.
                let total = techniques.remembered();
                // With control variates the steps stay full (measured: the
                // schedule slows the approach to the joint optimum there).
                let halvings = if R::REFITS {
                    0
                } else {
                    halvings(total, self.window_count)
                };
                damped_optimal_step(mixture, &self.window, mu, costs, floor, halvings)
            }
            Strategy::KleissPittau => {
                if !self.is_fresh() {
                    return Update::NoInformation;
                }
                multichannel_step(mixture, &self.window, floor)
            }
        };
        let carry = !R::REFITS && config.strategy() == Strategy::Optimal;
        match next {
            Ok(next) => {
                *mixture = next;
                if !carry {
                    // Control variates: the terms were taken with the β of their
                    // moment, which the next samples move. Kleiss–Pittau: each
                    // window is its own, as the classic update has it.
                    (self.window, self.window_count) = ([F::ZERO; N], 0);
                } else {
                    // Half the weight of the window goes on into the next one:
                    // an average over a horizon that grows with the updates,
                    // whose old terms were taken at a nearby α.
                    self.window_count /= 2;
                }
                self.flags &= !FRESH;
                Update::Updated
            }
            // The configuration was validated and accumulated moments are finite
            // and non-negative, so no other error can occur.
            Err(_) => Update::NoInformation,
        }
    }

    /// Combines another state's window into this one, weighted by their
    /// counts: right when both were gathered at the same `α` (a
    /// [`crate::SampleAllocator::fork`] and its parent). The frozen flag stays
    /// this adapter's.
    pub(crate) fn merge(&mut self, other: &Self) {
        (self.window, self.window_count) =
            merge_gradient((self.window, self.window_count), (other.window, other.window_count));
        self.flags |= other.flags & FRESH;
    }
}

/// How many samples, as a multiple of the window's count, the steps of
/// [`Strategy::Optimal`] stay full for: while the samples learned are at most
/// this multiple, the step is [`crate::optimal_step`]'s; each doubling of the
/// samples beyond halves its exponent. Chosen by measurement with the
/// half-weight carry of the window (BENCHMARKS.md).
pub(crate) const FULL_STEP_WINDOWS: u64 = 3;

/// `⌊log2(total / (FULL_STEP_WINDOWS · window))⌋`, 0 when the ratio is below 2.
/// From the operands' bit lengths, without a 64-bit division (which a
/// Cortex-M4 links as a library routine): `⌊log2(a/b)⌋` is
/// `⌊log2 a⌋ − ⌊log2 b⌋`, or one less when `b` shifted by that is above `a`.
fn halvings(total: u64, window: u16) -> u32 {
    let horizon = FULL_STEP_WINDOWS.saturating_mul(u64::from(window)).max(1);
    if total < horizon.saturating_mul(2) {
        return 0;
    }
    let d = total.ilog2().saturating_sub(horizon.ilog2());
    match horizon.checked_shl(d) {
        Some(shifted) if shifted <= total => d,
        _ => d.saturating_sub(1),
    }
}

#[cfg(test)]
mod tests {
    use super::{halvings, FULL_STEP_WINDOWS};

    #[test]
    fn halvings_is_the_floor_of_the_log_of_the_quotient() {
        for window in [0u16, 1, 2, 3, 127, 128, 1000, u16::MAX] {
            let horizon = (FULL_STEP_WINDOWS * u64::from(window)).max(1);
            for total in (0..5000u64).chain([1 << 20, (1 << 20) + 7, u64::MAX / 3, u64::MAX]) {
                let ratio = total / horizon;
                let want = if ratio < 2 { 0 } else { ratio.ilog2() };
                assert_eq!(halvings(total, window), want, "{total} {window}");
            }
        }
    }
}
