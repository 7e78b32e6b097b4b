//! The oracle's exact comparison `|n − a·t| < 1`, on the cases where a float
//! tolerance would get it wrong.

use misalloc_support::oracle::within_one;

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
