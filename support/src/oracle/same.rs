//! Unchanged, bit for bit: what a refused call must leave behind, and what the
//! same inputs must give twice.

use super::float::OracleFloat;
use misalloc::{Estimate, Estimator, Memory, SampleAllocator};
use std::fmt::Debug;

/// Bit-for-bit equality of two values whose floats are all reachable by `Debug`.
///
/// `==` alone treats `-0.0 == 0.0`; Rust's `Debug` for `f64` and `f32` prints
/// the shortest string that parses back to the same value and keeps the sign
/// of zero, so equal `Debug` strings plus `==` (which also fails on NaN, which
/// must never be stored) mean equal bits in every field, private ones included.
pub fn same_bits<T: PartialEq + Debug>(a: &T, b: &T) -> bool {
    a == b && format!("{a:?}") == format!("{b:?}")
}

/// [`same_bits`], asserted, with both values in the message.
#[track_caller]
pub fn assert_same<T: PartialEq + Debug>(before: &T, after: &T, what: &str) {
    assert!(before == after, "{what}: changed\n{before:?}\n{after:?}");
    assert_eq!(format!("{before:?}"), format!("{after:?}"), "{what}: bits changed");
}

/// The bit patterns of an array of floats.
pub fn bits<const N: usize, F: OracleFloat>(a: &[F; N]) -> [u64; N] {
    a.map(F::to_bits64)
}

/// The bit patterns of an estimate's value and standard error, and its count.
pub fn estimate_bits<F: OracleFloat>(e: Option<Estimate<F>>) -> Option<(u64, u64, u64)> {
    e.map(|e| (e.value.to_bits64(), e.standard_error.to_bits64(), e.samples))
}

/// The whole state unchanged, whatever its estimator: `==`, `Debug` (every
/// private float), and explicitly the bits of α and of the estimate.
#[track_caller]
pub fn assert_same_state<const N: usize, F: OracleFloat, E: Estimator<N, F>, M: Memory<N, F>>(
    before: &SampleAllocator<N, F, E, M>,
    after: &SampleAllocator<N, F, E, M>,
    what: &str,
) {
    assert_same(before, after, what);
    assert_eq!(bits(before.alpha()), bits(after.alpha()), "{what}: α bits");
    assert_eq!(
        estimate_bits(before.estimate()),
        estimate_bits(after.estimate()),
        "{what}: estimate bits"
    );
}
