//! The unit a state keeps its statistics in: a power of two fixed by the
//! first sample, so that results do not depend on the scale of `f` or of the
//! pdfs.
//!
//! A state's streams are sums of squares (and, in the moments, of fourth
//! powers) of the ratios `f/S`, `f/p_i` and `f/q_α`. Stored as they come,
//! `f = 10⁻²⁰⁰ x` would square to zero and every variance would vanish; `f =
//! 10²⁰⁰ x` would be refused as an overflow. The state instead stores `f ·
//! 2^−e`, with `e` fixed by its first sample with `f ≠ 0` so that that sample's
//! `f/S` is near 1, and multiplies by `2^e` (or `2^2e`) what it reports in the
//! user's units. Multiplying by a power of two is exact unless a result is
//! subnormal, and every computation of the state is homogeneous in `f`, so the
//! results are equivariant: `f → 2^k f` gives the same `α`, bit for bit, and
//! estimates and standard errors multiplied by `2^k`, wherever the scaled
//! values stay normal numbers.
//!
//! Where the first sample's `f/S` is within `2^±SCALE_FREE_EXPONENT` of 1
//! (`2^±64` for `f64`, `2^±16` for `f32`), `e = 0`: the state's statistics
//! are then in the user's units, as they come. The unit is what a state and
//! its [`crate::SampleAllocator::fork`]s share; a merge of states with other
//! units rescales the other's statistics into this one's.

use crate::float::Float;

/// The exponent `e` of a state's unit `2^e`, or not yet fixed (no sample with
/// `f ≠ 0` yet).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Scale<F: Float> {
    exponent: F::Exponent,
}

impl<F: Float> Scale<F> {
    /// Not fixed yet.
    pub(crate) const UNSET: Self = Scale {
        exponent: F::UNSET_EXPONENT,
    };

    /// The unit `2^0`: values as they come (what a [`crate::Batch`], which
    /// has no unit of its own, checks its samples in).
    pub(crate) const ONE: Self = Scale {
        exponent: F::ZERO_EXPONENT,
    };

    /// The unit `2^exponent`; `None` for an exponent beyond
    /// `±MAX_SCALE_EXPONENT` (`1022` for `f64`, `126` for `f32`).
    pub(crate) fn fixed(exponent: i32) -> Option<Self> {
        if exponent.abs() > F::MAX_SCALE_EXPONENT {
            return None;
        }
        F::Exponent::try_from(exponent).ok().map(|exponent| Scale { exponent })
    }

    /// Whether a sample has fixed the unit.
    pub(crate) fn is_set(self) -> bool {
        self.exponent != F::UNSET_EXPONENT
    }

    /// `e` of the unit `2^e`, `None` before it is fixed.
    pub(crate) fn exponent(self) -> Option<i32> {
        self.is_set().then(|| self.exponent.into())
    }

    /// `e`, or `0` before it is fixed (when every stored value is zero).
    pub(crate) fn exponent_or_zero(self) -> i32 {
        self.exponent().unwrap_or(0)
    }

    /// This unit, or, before it is fixed, the one a sample of `f` over a pdf
    /// sum `sum` (finite, positive) fixes: `e = ⌊log₂|f|⌋ − ⌊log₂ sum⌋` (within
    /// one of `⌊log₂|f/S|⌋`, and shifted by exactly `k` when `f` or the pdfs
    /// are scaled by `2^k`), `0` where that is at most `SCALE_FREE_EXPONENT`
    /// in magnitude, clamped to `±MAX_SCALE_EXPONENT`. Unfixed while `f` is
    /// zero or not finite.
    #[inline]
    pub(crate) fn or_fixed_by(self, f: F, sum: F) -> Self {
        if self.is_set() || f == F::ZERO || !f.is_finite() {
            return self;
        }
        let e = f.abs().binary_exponent().saturating_sub(sum.binary_exponent());
        let e = if e.abs() <= F::SCALE_FREE_EXPONENT {
            0
        } else {
            e.clamp(F::MAX_SCALE_EXPONENT.saturating_neg(), F::MAX_SCALE_EXPONENT)
        };
        Scale::fixed(e).unwrap_or(self)
    }

    /// `x` in this unit: `x · 2^−e` (one multiplication by a normal power of
    /// two; none at `e = 0`).
    #[inline]
    pub(crate) fn stored(self, x: F) -> F {
        match self.exponent_or_zero() {
            0 => x,
            e => x * F::power_of_two(e.saturating_neg()),
        }
    }

    /// A value of degree `degree` in `f` (a mean: 1, a second moment: 2),
    /// stored in this unit, in the user's units: `x · 2^(degree·e)`.
    #[inline]
    pub(crate) fn reported(self, x: F, degree: i32) -> F {
        match (self.exponent_or_zero(), degree) {
            (0, _) => x,
            // `2^e` is a normal number: one correctly rounded multiplication,
            // the same bits as `scalbn` and fewer instructions.
            (e, 1) => x * F::power_of_two(e),
            (e, _) => x.times_power_of_two(degree.saturating_mul(e)),
        }
    }
}

/// A value of degree `degree` in `f` multiplied by `2^(degree·shift)`: one
/// stored in a unit `2^shift` times this one's, in this one's. Exact unless
/// the result is subnormal; `±∞` past the range, which the caller refuses.
#[inline]
pub(crate) fn rescaled<F: Float>(x: F, degree: i32, shift: i32) -> F {
    if shift == 0 {
        x
    } else {
        x.times_power_of_two(degree.saturating_mul(shift))
    }
}

#[cfg(test)]
mod tests {
    use super::Scale;

    #[test]
    fn the_first_sample_fixes_a_unit_that_follows_powers_of_two() {
        let unset = Scale::<f64>::UNSET;
        assert_eq!(unset.or_fixed_by(0.0, 1.0), unset);
        assert_eq!(unset.or_fixed_by(1e10, 1.0).exponent(), Some(0));
        let tiny = unset.or_fixed_by(1e-200, 3.0);
        assert_eq!(tiny.exponent(), Some(libm::ilogb(1e-200) - 1));
        for k in [-300, -1, 1, 300] {
            let shifted = unset.or_fixed_by(libm::scalbn(1e-200, k), 3.0);
            assert_eq!(shifted.exponent(), tiny.exponent().map(|e| e + k));
            let pdf_shifted = unset.or_fixed_by(1e-200, libm::scalbn(3.0, k));
            assert_eq!(pdf_shifted.exponent(), tiny.exponent().map(|e| e - k));
        }
        assert_eq!(unset.or_fixed_by(f64::MAX, f64::MIN_POSITIVE).exponent(), Some(1022));
        assert_eq!(tiny.or_fixed_by(1.0, 1.0), tiny);
        let small = Scale::<f32>::UNSET.or_fixed_by(1e-23, 2.0);
        assert_eq!(small.exponent(), Some(libm::ilogbf(1e-23) - 1));
        assert_eq!(small.reported(small.stored(1e-23_f32), 1), 1e-23);
    }
}
