//! The deterministic technique sequence.

use misalloc::{Mixture, TechniqueSequence};
use misalloc_support::oracle::{self, within_one};
use proptest::prelude::*;

use super::config_persisting_to;
use super::values::floored_mixture;

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/sequence.txt"
    ))
}

/// The oracle's sequence law (range, zero weights, counts and steps, within
/// one of `α_i t` up to the rounding of the stored α, restart), and beyond it,
/// on these short `f64` prefixes, within one of `α_i t` itself, exactly.
fn check_sequence<const N: usize>(m: Mixture<N>, steps: u64) -> Result<(), TestCaseError> {
    oracle::sequence_checked(&m, u32::try_from(steps).expect("a few thousand steps"));
    let alpha = *m.as_array();
    let mut seq = TechniqueSequence::new(m);
    let mut counts = [0u64; N];
    for t in 1..=steps {
        counts[seq.next_technique()] += 1;
        for k in 0..N {
            prop_assert!(
                within_one(counts[k], alpha[k], t),
                "step {t}: technique {k} chosen {} times for quota {} (α {alpha:?})",
                counts[k],
                alpha[k] * t as f64
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(proptest_config())]

    /// Every prefix `t` of the sequence has `|n_i(t) − α_i t| < 1` exactly, and
    /// a technique with `α_i = 0` is never chosen (one technique: 100 steps).
    #[test]
    fn sequence_tracks_alpha_at_every_prefix_1(m in floored_mixture::<1>(), steps in 0u64..100) {
        check_sequence(m, steps)?;
    }
}

proptest_variants! {
    /// Every prefix `t` of the sequence has `|n_i(t) − α_i t| < 1` exactly, and
    /// a technique with `α_i = 0` is never chosen.
    fn <N, F>(m in floored_mixture::<N>(), steps in 0u64..2000) {
        check_sequence(m, steps)?;
    }
    sequence_tracks_alpha_at_every_prefix_2 = <2, f64>;
    sequence_tracks_alpha_at_every_prefix_3 = <3, f64>;
    sequence_tracks_alpha_at_every_prefix_8 = <8, f64>;
}
