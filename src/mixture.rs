//! Mixture weights `α`: a point of the simplex, the one thing every rule produces
//! and every selection or budget consumes.

use crate::error::Error;
use crate::float::Float;

/// Mixture weights `α_i ≥ 0` with `Σ α_i = 1` (within a few ulps), all finite.
///
/// A `Mixture` can only be built valid, so selection and budget functions that
/// take one need no error path for it. `N` must be at least 1: `Mixture<0>` does
/// not compile.
///
/// ```
/// use misalloc::Mixture;
/// let m = Mixture::from_weights([1.0, 3.0])?;
/// assert_eq!(m.as_array(), &[0.25, 0.75]);
/// let floored = m.with_floor(0.1)?;
/// assert_eq!(floored.as_array(), &[0.1 + 0.8 * 0.25, 0.1 + 0.8 * 0.75]);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mixture<const N: usize, F: Float = f64> {
    pub(crate) alpha: [F; N],
}

impl<const N: usize, F: Float> Mixture<N, F> {
    const NONEMPTY: () = assert!(N > 0, "a mixture needs at least one technique");

    /// Equal weights `1/N`.
    #[must_use]
    pub fn equal() -> Self {
        let () = Self::NONEMPTY;
        Mixture {
            alpha: [F::ONE / F::from_usize(N); N],
        }
    }

    /// Normalises non-negative finite weights, not all zero, to the simplex.
    ///
    /// Weights are first divided by their maximum, so that no sum overflows
    /// however large they are.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidMixture`] for a NaN, infinite or negative weight, or all
    /// weights zero.
    pub fn from_weights(weights: [F; N]) -> Result<Self, Error> {
        let () = Self::NONEMPTY;
        if weights.iter().any(|w| !(w.is_finite() && *w >= F::ZERO)) {
            return Err(Error::InvalidMixture);
        }
        normalise(weights).ok_or(Error::InvalidMixture)
    }

    /// The weights.
    pub const fn as_array(&self) -> &[F; N] {
        &self.alpha
    }

    /// The weight of one technique, `None` out of range.
    pub fn get(&self, technique: usize) -> Option<F> {
        self.alpha.get(technique).copied()
    }

    /// The mixture density `q_α(x) = Σ α_k p_k(x)`, summed in index order.
    pub fn density(&self, pdfs: &[F; N]) -> F {
        self.alpha.iter().zip(pdfs).fold(F::ZERO, |q, (&a, &p)| q + a * p)
    }

    /// The defensive mixture `α_min + (1 − N α_min) · α`: every weight is at
    /// least `floor`.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidFloor`] unless `0 ≤ floor` and `N · floor ≤ 1` (for
    /// `f64` checked as `floor ≤ 1/N` too, so that `1/N` is never below the
    /// floor; for `f32` exactly).
    pub fn with_floor(&self, floor: F) -> Result<Self, Error> {
        let spare = spare_mass::<N, F>(floor)?;
        Ok(self.floored(floor, spare))
    }

    /// [`Mixture::with_floor`] for a floor already checked, `spare = 1 − N · floor`.
    pub(crate) fn floored(&self, floor: F, spare: F) -> Self {
        Mixture {
            alpha: self.alpha.map(|a| floor + spare * a),
        }
    }
}

/// `1 − N · floor`, the mass the rule distributes above the floor.
///
/// For an `f64` floor the check is `floor ≤ 1/N` and `N · floor ≤ 1`, both
/// rounded: the rounded product alone accepts floors up to an ulp above `1/N`
/// (for N = 3, `3 · next_up(1/3)` rounds to 1), and the equal weights `1/N`
/// every allocator starts from would then be below the floor. For an `f32`
/// floor the check is exactly `N · floor ≤ 1`, in integer arithmetic (the
/// same answer the `f64` check gives for an `f32` value): `1.0f32 / 3.0`,
/// which is above 1/3, is refused for N = 3. The spare mass itself is computed
/// in `F` and is never negative.
pub(crate) fn spare_mass<const N: usize, F: Float>(floor: F) -> Result<F, Error> {
    if floor.is_share_of(N) {
        Ok((F::ONE - F::from_usize(N) * floor).max(F::ZERO))
    } else {
        Err(Error::InvalidFloor)
    }
}

/// Normalises weights that are non-negative and not NaN (`+∞` allowed).
///
/// Infinite weights share all the mass equally; otherwise weights are scaled by
/// their maximum before summing. `None` when every weight is zero.
pub(crate) fn normalise<const N: usize, F: Float>(weights: [F; N]) -> Option<Mixture<N, F>> {
    let infinite = weights.iter().filter(|w| w.is_infinite()).count();
    if infinite > 0 {
        let share = F::ONE / F::from_usize(infinite);
        return Some(Mixture {
            alpha: weights.map(|w| if w.is_infinite() { share } else { F::ZERO }),
        });
    }
    let max = weights.iter().fold(F::ZERO, |m, &w| m.max(w));
    if max <= F::ZERO {
        return None;
    }
    let scaled = weights.map(|w| w / max);
    let total = scaled.iter().fold(F::ZERO, |s, &w| s + w);
    Some(Mixture {
        alpha: scaled.map(|w| w / total),
    })
}
