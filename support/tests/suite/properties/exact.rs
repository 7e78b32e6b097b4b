//! Exact comparisons: bit-for-bit equality, and `|n − a·t| < 1` in exact
//! arithmetic.

use std::fmt::Debug;

use misalloc::{Estimate, SampleAllocator};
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

/// Whether `|n − a·t| < 1` holds in exact real arithmetic, for `0 ≤ a ≤ 1`
/// finite and `t < 2^64`.
///
/// `a = m · 2^-k` with `m < 2^53` and `k ≥ 52`, so `a·t = m·t / 2^k` with
/// `m·t < 2^117` (exact in `u128`), and the test is
/// `(n − 1)·2^k < m·t < (n + 1)·2^k`.
pub(super) fn within_one(n: u64, a: f64, t: u64) -> bool {
    assert!((0.0..=1.0).contains(&a), "{a}");
    let raw = a.to_bits();
    let exponent = ((raw >> 52) & 0x7ff) as i64;
    let fraction = raw & ((1u64 << 52) - 1);
    let (m, k) = if exponent == 0 {
        (fraction, 1074)
    } else {
        (fraction | (1u64 << 52), 1075 - exponent)
    };
    let mt = u128::from(m) * u128::from(t);
    // `x · 2^k`, or `None` when it exceeds `u128` (and so exceeds `mt`).
    let shifted = |x: u64| -> Option<u128> {
        if x == 0 {
            return Some(0);
        }
        if k >= 128 {
            return None;
        }
        u128::from(x).checked_mul(1u128 << k)
    };
    let below_upper = n.checked_add(1).is_none_or(|n1| shifted(n1).is_none_or(|hi| mt < hi));
    let above_lower = n == 0 || shifted(n - 1).is_some_and(|lo| lo < mt);
    below_upper && above_lower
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
