//! A deterministic technique sequence that needs no random numbers ([mathematics §5](crate::mathematics)).

use crate::exact;
use crate::float::Float;
use crate::mixture::Mixture;

/// An endless sequence of techniques whose prefix counts track the mixture:
/// after `t` steps technique `i` has been chosen `n_i(t)` times with
/// `|n_i(t) − β_i t| < 1`, exactly, for every `t` the `u64` step counter
/// reaches before it saturates, in `f32` as in `f64`.
///
/// `β` is the mixture quantised to 62 bits: `β_i = w_i / W` with
/// `w_i = ⌊α_i · 2^62⌋` (exact: the stored `α_i` times a power of two,
/// truncated) and `W = Σ_k w_k` (about `2^62`). It is within `N / W` of the
/// normalised weights, `|β_i − α_i / Σ_k α_k| < N / W ≈ N · 2^-62`, so
/// `|n_i(t) − α_i t / Σ_k α_k| < 1 + N t / W`, the extra term below one sample
/// for `t` up to about `2^62 / N`. (The stored `α` sums to 1 only within a few
/// ulps of the float type, about `N · 2^-24` in `f32`, which is why the bound
/// is stated for `β`, normalised exactly, rather than for the raw `α_i t`.)
/// A technique with `α_i < 2^-62` (so `w_i = 0`), in particular one with
/// `α_i = 0`, is never chosen.
///
/// Each step chooses, among the techniques still below their quota
/// (`n_i W < w_i (t + 1)`), the one with the earliest deadline
/// `(n_i + 1) / w_i` (`(n_i + 1) w_j < (n_j + 1) w_i`; ties to the lower index),
/// in exact `u128` integer arithmetic; this is the earliest-deadline-first
/// solution of Tijdeman's chairman assignment problem. The upper bound
/// `n_i − β_i t < 1` follows from the eligibility test; the lower bound is what
/// the deadline order buys, and the tests check both exactly at every step
/// (for 10^8 steps in `f32` and in `f64`). Each step takes time linear in `N`.
///
/// ```
/// use misalloc::{Mixture, TechniqueSequence};
/// let mut seq = TechniqueSequence::new(Mixture::from_weights([2.0, 1.0])?);
/// let first: Vec<usize> = (0..6).map(|_| seq.next_technique()).collect();
/// assert_eq!(first, [0, 0, 1, 0, 0, 1]);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TechniqueSequence<const N: usize, F: Float = f64> {
    pub(crate) mixture: Mixture<N, F>,
    pub(crate) counts: [u64; N],
    pub(crate) steps: u64,
}

impl<const N: usize, F: Float> TechniqueSequence<N, F> {
    /// A sequence for `mixture`, starting at step 0.
    pub fn new(mixture: Mixture<N, F>) -> Self {
        TechniqueSequence {
            mixture,
            counts: [0; N],
            steps: 0,
        }
    }

    /// The mixture the sequence follows.
    pub const fn mixture(&self) -> &Mixture<N, F> {
        &self.mixture
    }

    /// How often each technique has been chosen so far.
    pub const fn counts(&self) -> &[u64; N] {
        &self.counts
    }

    /// The number of steps taken.
    pub const fn steps(&self) -> u64 {
        self.steps
    }

    /// Follow a new mixture from now on, starting again from step 0 (the bound
    /// is relative to the mixture in force since the last restart).
    pub fn restart(&mut self, mixture: Mixture<N, F>) {
        *self = Self::new(mixture);
    }

    /// The next technique.
    pub fn next_technique(&mut self) -> usize {
        let weights = self.mixture.as_array().map(exact::weight62);
        // W ≤ 2^62 Σ α_k < 2^64 for a valid mixture, and n_i ≤ t < 2^64 − 1
        // before the step counter saturates: every factor below fits a u64.
        let total = weights.iter().fold(0u64, |s, &w| s.saturating_add(w));
        let horizon = self.steps.saturating_add(1);
        let mut best: Option<(usize, u64, u64)> = None;
        for (i, (&w, &n)) in weights.iter().zip(&self.counts).enumerate() {
            // Below its quota: n_i < β_i (t + 1). Never true for w_i = 0.
            if !below(n, total, w, horizon) {
                continue;
            }
            // Deadline (n_i + 1) / w_i earlier than the best so far.
            let next = n.saturating_add(1);
            if best.is_none_or(|(_, bn, bw)| below(next, bw, bn, w)) {
                best = Some((i, next, w));
            }
        }
        // Some technique is always below its quota: Σ n_i = t (one count per
        // step), so Σ n_i W = t W < (t + 1) W = Σ w_i (t + 1), and some i has
        // n_i W < w_i (t + 1). The fallback is never taken.
        let chosen = best.map_or(0, |(i, _, _)| i);
        if let Some(n) = self.counts.get_mut(chosen) {
            *n = n.saturating_add(1);
        }
        self.steps = self.steps.saturating_add(1);
        chosen
    }
}

/// `a b < c d`, exactly. Out of line: one copy of the 128-bit products keeps
/// the code small on 32-bit targets.
#[inline(never)]
fn below(a: u64, b: u64, c: u64, d: u64) -> bool {
    let wide = |x: u64, y: u64| u128::from(x).wrapping_mul(u128::from(y));
    wide(a, b) < wide(c, d)
}

impl<const N: usize, F: Float> Iterator for TechniqueSequence<N, F> {
    type Item = usize;

    fn next(&mut self) -> Option<usize> {
        Some(self.next_technique())
    }
}
