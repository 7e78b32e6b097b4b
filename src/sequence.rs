//! A deterministic technique sequence that needs no random numbers ([mathematics §5](crate::mathematics)).

use crate::float::Float;
use crate::mixture::Mixture;

/// An endless sequence of techniques whose prefix counts track `α t`: after `t`
/// steps technique `i` has been chosen `n_i(t)` times with `|n_i(t) − α_i t| < 1`.
///
/// Each step chooses, among the techniques still below their quota
/// (`n_i < α_i (t + 1)`), the one with the earliest deadline `(n_i + 1) / α_i`
/// (ties to the lower index); this is the earliest-deadline-first solution of
/// Tijdeman's chairman assignment problem. The upper bound `n_i − α_i t < 1`
/// follows from the eligibility test; the lower bound is what the deadline
/// order buys, and the property tests check both. A technique with `α_i = 0` is
/// never chosen. Each step takes time linear in `N`.
///
/// ```
/// use misalloc::{Mixture, TechniqueSequence};
/// let mut seq = TechniqueSequence::new(Mixture::from_weights([2.0, 1.0])?);
/// let first: Vec<usize> = (0..6).map(|_| seq.next_technique()).collect();
/// assert_eq!(first, [0, 0, 1, 0, 0, 1]);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TechniqueSequence<const N: usize, F: Float = f64> {
    mixture: Mixture<N, F>,
    counts: [u64; N],
    steps: u64,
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
        let horizon = F::from_u64(self.steps.saturating_add(1));
        let alpha = self.mixture.as_array();
        let mut best: Option<(usize, F)> = None;
        let mut fallback: Option<(usize, F)> = None;
        for (i, (&a, &n)) in alpha.iter().zip(&self.counts).enumerate() {
            if a <= F::ZERO {
                continue;
            }
            let deadline = (F::from_u64(n) + F::ONE) / a;
            let earlier = |slot: &Option<(usize, F)>| slot.is_none_or(|(_, d)| deadline < d);
            if earlier(&fallback) {
                fallback = Some((i, deadline));
            }
            if F::from_u64(n) < a * horizon && earlier(&best) {
                best = Some((i, deadline));
            }
        }
        // Rounding can leave no technique strictly below its quota; the earliest
        // deadline overall is then the right choice.
        let chosen = best.or(fallback).map_or(0, |(i, _)| i);
        if let Some(n) = self.counts.get_mut(chosen) {
            *n = n.saturating_add(1);
        }
        self.steps = self.steps.saturating_add(1);
        chosen
    }
}

impl<const N: usize, F: Float> Iterator for TechniqueSequence<N, F> {
    type Item = usize;

    fn next(&mut self) -> Option<usize> {
        Some(self.next_technique())
    }
}
