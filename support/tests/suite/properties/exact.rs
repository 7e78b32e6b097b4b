//! Exact comparisons: bit-for-bit equality, and `|n − a·t| < 1` in exact
//! arithmetic.

use std::fmt::Debug;

use misalloc::{Estimate, SampleAllocator};
use misalloc_support::oracle::within_one;
use proptest::prelude::*;

use super::float::TestFloat;

/// Bit-for-bit equality of two values whose floats are all reachable by `Debug`.
///
/// `==` alone treats `-0.0 == 0.0`; Rust's `Debug` for `f64` and `f32` prints
/// the shortest string that parses back to the same value and keeps the sign
/// of zero, so equal `Debug` strings plus `==` (which also fails on NaN, which
/// must never be stored) mean equal bits in every field, private ones included.
pub(super) fn same_bits<T: PartialEq + Debug>(a: &T, b: &T) -> bool {
    a == b && format!("{a:?}") == format!("{b:?}")
}

pub(super) fn bits<const N: usize, F: TestFloat>(a: &[F; N]) -> [u64; N] {
    a.map(F::to_bits64)
}

pub(super) fn estimate_bits<F: TestFloat>(e: Option<Estimate<F>>) -> Option<(u64, u64, u64)> {
    e.map(|e| (e.value.to_bits64(), e.standard_error.to_bits64(), e.samples))
}

/// The whole state unchanged: `==`, `Debug` (every private float), and
/// explicitly the bits of α and of the running estimate.
pub(super) fn assert_same_state<const N: usize, F: TestFloat>(
    before: &SampleAllocator<N, F>,
    after: &SampleAllocator<N, F>,
    what: &str,
) -> Result<(), TestCaseError> {
    prop_assert!(same_bits(before, after), "{what}: state changed\n{before:?}\n{after:?}");
    prop_assert_eq!(bits(before.alpha()), bits(after.alpha()), "{}: alpha bits", what);
    prop_assert_eq!(
        estimate_bits(before.estimate()),
        estimate_bits(after.estimate()),
        "{}: estimate bits",
        what
    );
    Ok(())
}

#[test]
fn within_one_is_exact() {
    assert!(within_one(1, 0.5, 1));
    assert!(within_one(0, 0.5, 1));
    assert!(!within_one(2, 0.5, 2)); // |2 − 1| = 1 is not < 1
    assert!(!within_one(0, 0.5, 2));
    assert!(within_one(1, 0.5, 2));
    assert!(within_one(0, 0.0, 10));
    assert!(!within_one(1, 0.0, 10));
    assert!(within_one(1, 5e-324, 1)); // 1 − 4.9e-324 < 1
    assert!(within_one(0, 5e-324, u64::MAX));
    assert!(!within_one(u64::MAX, 1.0, 0));
    // 1/3 rounds down, so 3 · fl(1/3) < 1 and |0 − 3 fl(1/3)| < 1.
    assert!(within_one(0, 1.0 / 3.0, 3));
    // ... and |2 − 3 fl(1/3)| is just above 1.
    assert!(!within_one(2, 1.0 / 3.0, 3));
    assert!(within_one(1, 1.0 / 3.0, 3));
    assert!(!within_one(4, 1.0, 3));
}
