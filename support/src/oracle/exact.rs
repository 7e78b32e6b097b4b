//! Comparisons in exact real arithmetic, where a float tolerance would hide
//! the bound a count is documented to meet.

/// Whether `|n − a·t| < 1` holds in exact real arithmetic, for `0 ≤ a ≤ 1`
/// finite and `t < 2^64`.
///
/// `a = m · 2^-k` with `m < 2^53` and `k ≥ 52`, so `a·t = m·t / 2^k` with
/// `m·t < 2^117` (exact in `u128`), and the test is
/// `(n − 1)·2^k < m·t < (n + 1)·2^k`.
pub fn within_one(n: u64, a: f64, t: u64) -> bool {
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
