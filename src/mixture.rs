//! Mixture weights `α`: a point of the simplex, the one thing every rule produces
//! and every selection or budget consumes.

use crate::error::Error;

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
pub struct Mixture<const N: usize> {
    alpha: [f64; N],
}

impl<const N: usize> Mixture<N> {
    const NONEMPTY: () = assert!(N > 0, "a mixture needs at least one technique");

    /// Equal weights `1/N`.
    pub fn equal() -> Self {
        let () = Self::NONEMPTY;
        Mixture {
            alpha: [1.0 / N as f64; N],
        }
    }

    /// Normalises non-negative finite weights, not all zero, to the simplex.
    ///
    /// Weights are first divided by their maximum, so that no sum overflows
    /// however large they are.
    pub fn from_weights(weights: [f64; N]) -> Result<Self, Error> {
        let () = Self::NONEMPTY;
        if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(Error::InvalidMixture);
        }
        normalise(weights).ok_or(Error::InvalidMixture)
    }

    /// The weights.
    pub const fn as_array(&self) -> &[f64; N] {
        &self.alpha
    }

    /// The weight of one technique, `None` out of range.
    pub fn get(&self, technique: usize) -> Option<f64> {
        self.alpha.get(technique).copied()
    }

    /// The mixture density `q_α(x) = Σ α_k p_k(x)`, summed in index order.
    pub fn density(&self, pdfs: &[f64; N]) -> f64 {
        self.alpha.iter().zip(pdfs).fold(0.0, |q, (a, p)| q + a * p)
    }

    /// The defensive mixture `α_min + (1 − N α_min) · α`: every weight is at
    /// least `floor`. [`Error::InvalidFloor`] unless `0 ≤ floor` and `N · floor ≤ 1`
    /// (checked as `floor ≤ 1/N` in `f64`, so that `1/N` is never below the floor).
    pub fn with_floor(&self, floor: f64) -> Result<Self, Error> {
        let spare = spare_mass::<N>(floor)?;
        Ok(self.floored(floor, spare))
    }

    /// [`Mixture::with_floor`] for a floor already checked, `spare = 1 − N · floor`.
    pub(crate) fn floored(&self, floor: f64, spare: f64) -> Self {
        Mixture {
            alpha: self.alpha.map(|a| floor + spare * a),
        }
    }
}

/// `1 − N · floor`, the mass the rule distributes above the floor.
///
/// `N · floor ≤ 1` is checked as `floor ≤ 1/N` (both rounded to `f64`): the
/// rounded product alone accepts floors up to an ulp above `1/N` (for N = 3,
/// `3 · next_up(1/3)` rounds to 1), and the equal weights `1/N` every
/// allocator starts from would then be below the floor.
pub(crate) fn spare_mass<const N: usize>(floor: f64) -> Result<f64, Error> {
    let reserved = N as f64 * floor;
    if (0.0..=1.0 / N as f64).contains(&floor) && reserved <= 1.0 {
        Ok(1.0 - reserved)
    } else {
        Err(Error::InvalidFloor)
    }
}

/// Normalises weights that are non-negative and not NaN (`+∞` allowed).
///
/// Infinite weights share all the mass equally; otherwise weights are scaled by
/// their maximum before summing. `None` when every weight is zero.
pub(crate) fn normalise<const N: usize>(weights: [f64; N]) -> Option<Mixture<N>> {
    let infinite = weights.iter().filter(|w| w.is_infinite()).count();
    if infinite > 0 {
        let share = 1.0 / infinite as f64;
        return Some(Mixture {
            alpha: weights.map(|w| if w.is_infinite() { share } else { 0.0 }),
        });
    }
    let max = weights.iter().fold(0.0_f64, |m, &w| m.max(w));
    if max <= 0.0 {
        return None;
    }
    let scaled = weights.map(|w| w / max);
    let total = scaled.iter().fold(0.0, |s, w| s + w);
    Some(Mixture {
        alpha: scaled.map(|w| w / total),
    })
}
