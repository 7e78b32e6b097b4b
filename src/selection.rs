//! One-sample selection: which technique draws the next sample ([mathematics §5](crate::mathematics)).

use crate::float::Float;
use crate::mixture::Mixture;

/// The technique for a uniform number `u ∈ [0, 1)`: the smallest `i` with
/// `u < Σ_{k≤i} α_k`.
///
/// Total: a technique with `α_i = 0` is never returned, and `u` at or above the
/// top of the cumulative sum (rounding can leave it a few ulps below 1) returns
/// the last technique with positive weight. `u < 0` and NaN act as `0`, `u ≥ 1`
/// as the top of the range. Time is linear in `N`.
///
/// ```
/// use misalloc::{select, Mixture};
/// let m = Mixture::from_weights([0.5, 0.0, 0.5])?;
/// assert_eq!(select(&m, 0.25), 0);
/// assert_eq!(select(&m, 0.5), 2);
/// assert_eq!(select(&m, 1.0), 2);
/// # Ok::<(), misalloc::Error>(())
/// ```
pub fn select<const N: usize, F: Float>(mixture: &Mixture<N, F>, u: F) -> usize {
    let mut cumulative = F::ZERO;
    let mut last_positive = 0;
    for (i, &a) in mixture.as_array().iter().enumerate() {
        if a > F::ZERO {
            cumulative += a;
            last_positive = i;
            if u < cumulative || u.is_nan() {
                return i;
            }
        }
    }
    last_positive
}

/// The technique for the next number of `rng`: [`select`] with `u` made of the
/// top bits of one `next_u64`: for `f64`, the top 53 ([`unit_interval`]),
/// so `u = k / 2^53` for a uniform `k`; for `f32`, the top 24.
///
/// Any [`rand_core::Rng`] works (`RngCore` in `rand_core` before 0.10).
pub fn select_rng<const N: usize, F: Float, R: rand_core::Rng + ?Sized>(mixture: &Mixture<N, F>, rng: &mut R) -> usize {
    select(mixture, F::unit_interval(rng.next_u64()))
}

/// `u ∈ [0, 1)` from the top 53 bits of `bits`: exactly `(bits >> 11) / 2^53`.
#[must_use]
pub fn unit_interval(bits: u64) -> f64 {
    <f64 as UniformBits>::unit_interval(bits)
}

/// The conversion of 64 random bits to a uniform `u ∈ [0, 1)` in each float type.
pub trait UniformBits: Sized {
    /// `u ∈ [0, 1)` from the top bits of `bits`: `(bits >> 11) / 2^53` for
    /// `f64` (as [`crate::unit_interval`]), `(bits >> 40) / 2^24` for `f32`.
    fn unit_interval(bits: u64) -> Self;
}

impl UniformBits for f64 {
    fn unit_interval(bits: u64) -> Self {
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        (bits >> 11) as f64 * SCALE
    }
}

impl UniformBits for f32 {
    fn unit_interval(bits: u64) -> Self {
        const SCALE: f32 = 1.0 / (1u32 << 24) as f32;
        (bits >> 40) as f32 * SCALE
    }
}
