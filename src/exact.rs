//! Exact integer arithmetic on stored floats, for the budgets and the technique
//! sequence (SPEC §5).
//!
//! Every finite float is a dyadic rational: `x · 2^SUBNORMAL_SHIFT` is an
//! integer `m · 2^s` with `m < 2^53`. Sums of such values, and of their products
//! with counts or with other floats, are held exactly as fixed-width unsigned
//! integers of `u64` limbs (little-endian) on the stack, sized by
//! [`Float::QuotaLimbs`] so that nothing a valid mixture produces reaches the
//! top limb. Quotients are known to be below
//! `2^32` (or reported as not), so a division is a fixed number of
//! shift-and-subtract steps over the limbs that are not zero.

use core::cmp::Ordering;

use crate::float::Float;

/// `(m, s)` with `x · 2^SUBNORMAL_SHIFT = m · 2^s` exactly, for a finite `x`
/// (the sign is ignored).
pub(crate) fn fixed<F: Float>(x: F) -> (u64, u32) {
    let bits = x.to_bits64();
    let fraction = bits & low_mask(F::FRACTION_BITS);
    let field = bits.checked_shr(F::FRACTION_BITS).unwrap_or(0) & exponent_mask::<F>();
    match u32::try_from(field) {
        Ok(0) | Err(_) => (fraction, 0),
        Ok(field) => (fraction | bit(F::FRACTION_BITS), field.saturating_sub(1)),
    }
}

/// `w += x · k · 2^SUBNORMAL_SHIFT · 2^extra`.
pub(crate) fn add_scaled<F: Float>(w: &mut [u64], x: F, k: u64, extra: u32) {
    let (m, s) = fixed(x);
    add_shifted(w, u128::from(m).wrapping_mul(u128::from(k)), s.saturating_add(extra));
}

/// A quotient `q = a / d` below `2^32`: its integer part, the first 64 bits of
/// its fractional part (`⌊2^64 (q − ⌊q⌋)⌋`) and whether `q` is an integer.
#[derive(Clone, Copy)]
pub(crate) struct Share {
    pub(crate) whole: u32,
    pub(crate) key: u64,
    pub(crate) exact: bool,
}

/// `x / d` as a [`Share`], or `None` when `d = 0` or `x / d ≥ 2^32`.
///
/// `x` is left holding a remainder; `d` is restored before returning. Without
/// `fraction` the key is 0. The width must hold `2 · d · 2^32`.
pub(crate) fn divide(x: &mut [u64], d: &mut [u64], fraction: bool) -> Option<Share> {
    // Every value below is a multiple of 2^(64 lo) and below 2^(64 hi).
    let lo = lowest(x).min(lowest(d));
    let hi = highest(x).max(highest(d)).saturating_add(1).min(d.len()).min(x.len());
    if lo >= hi {
        return None;
    }
    let x = x.get_mut(lo..hi)?;
    let d = d.get_mut(lo..hi)?;
    shl(d, 32);
    if compare(x, d) != Ordering::Less {
        shr(d, 32);
        return None;
    }
    let mut whole = 0u32;
    for k in (0..32).rev() {
        shr(d, 1);
        if compare(x, d) != Ordering::Less {
            subtract(x, d);
            whole |= bit32(k);
        }
    }
    let exact = x.iter().all(|&limb| limb == 0);
    let mut key = 0u64;
    if fraction && !exact {
        for _ in 0..64 {
            shl(x, 1);
            key = key.wrapping_shl(1);
            if compare(x, d) != Ordering::Less {
                subtract(x, d);
                key |= 1;
            }
        }
    }
    Some(Share { whole, key, exact })
}

/// The exponent field's mask, `2^(bits) − 1` (2047 for `f64`, 255 for `f32`):
/// twice the bias plus one, the bias being `SUBNORMAL_SHIFT − FRACTION_BITS + 1`.
fn exponent_mask<F: Float>() -> u64 {
    let bias = F::SUBNORMAL_SHIFT.saturating_sub(F::FRACTION_BITS).saturating_add(1);
    u64::from(bias.saturating_mul(2).saturating_add(1))
}

fn bit(k: u32) -> u64 {
    1u64.checked_shl(k).unwrap_or(0)
}

fn bit32(k: u32) -> u32 {
    1u32.checked_shl(k).unwrap_or(0)
}

/// `2^k − 1`.
fn low_mask(k: u32) -> u64 {
    bit(k).wrapping_sub(1)
}

/// The index of the lowest non-zero limb (the length if all are zero).
fn lowest(w: &[u64]) -> usize {
    w.iter().position(|&limb| limb != 0).unwrap_or(w.len())
}

/// One past the index of the highest non-zero limb (0 if all are zero).
fn highest(w: &[u64]) -> usize {
    w.iter().rposition(|&limb| limb != 0).map_or(0, |i| i.saturating_add(1))
}

/// `(limb index, bit within the limb)` of bit position `pos`.
fn position(pos: u32) -> (usize, u32) {
    (usize::try_from(pos / 64).unwrap_or(usize::MAX), pos % 64)
}

/// `w += v · 2^shift`, modulo the width.
fn add_shifted(w: &mut [u64], v: u128, shift: u32) {
    let (start, b) = position(shift);
    let parts = spread(v, b);
    let mut carry = false;
    for (k, limb) in w.iter_mut().skip(start).enumerate() {
        let part = parts.get(k).copied();
        if part.is_none() && !carry {
            break;
        }
        let (sum, c1) = limb.overflowing_add(part.unwrap_or(0));
        let (sum, c2) = sum.overflowing_add(u64::from(carry));
        *limb = sum;
        carry = c1 || c2;
    }
}

/// `v · 2^b` (`b < 64`) as three limbs.
fn spread(v: u128, b: u32) -> [u64; 3] {
    let low = v.checked_shl(b).unwrap_or(0);
    let high = match b {
        0 => 0,
        _ => v.checked_shr(128u32.saturating_sub(b)).unwrap_or(0),
    };
    [low as u64, low.checked_shr(64).unwrap_or(0) as u64, high as u64]
}

/// Compares equal-length numbers.
fn compare(a: &[u64], b: &[u64]) -> Ordering {
    a.iter().rev().cmp(b.iter().rev())
}

/// `a −= b` for `a ≥ b`, equal lengths.
fn subtract(a: &mut [u64], b: &[u64]) {
    let mut borrow = false;
    for (x, &y) in a.iter_mut().zip(b) {
        let (diff, b1) = x.overflowing_sub(y);
        let (diff, b2) = diff.overflowing_sub(u64::from(borrow));
        *x = diff;
        borrow = b1 || b2;
    }
}

/// `w <<= k` for `0 < k < 64`, dropping bits beyond the top.
fn shl(w: &mut [u64], k: u32) {
    let back = 64u32.saturating_sub(k);
    let mut carry = 0u64;
    for limb in w.iter_mut() {
        let next = limb.checked_shr(back).unwrap_or(0);
        *limb = limb.checked_shl(k).unwrap_or(0) | carry;
        carry = next;
    }
}

/// `w >>= k` for `0 < k < 64`.
fn shr(w: &mut [u64], k: u32) {
    let back = 64u32.saturating_sub(k);
    let mut carry = 0u64;
    for limb in w.iter_mut().rev() {
        let next = limb.checked_shl(back).unwrap_or(0);
        *limb = limb.checked_shr(k).unwrap_or(0) | carry;
        carry = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_is_exact() {
        assert_eq!(fixed(1.0f64), (1 << 52, 1022));
        assert_eq!(fixed(f64::from_bits(1)), (1, 0));
        assert_eq!(fixed(1.0f32), (1 << 23, 126));
        assert_eq!(fixed(f32::from_bits(3)), (3, 0));
        assert_eq!(fixed(0.0f32), (0, 0));
    }

    #[test]
    fn divide_gives_floor_key_and_exactness() {
        let mut x = [0u64; 4];
        let mut d = [0u64; 4];
        add_shifted(&mut x, 7, 100);
        add_shifted(&mut d, 2, 100);
        let share = divide(&mut x, &mut d, true).map(|s| (s.whole, s.key, s.exact));
        assert_eq!(share, Some((3, 1 << 63, false)));
        assert_eq!(d, [0, 2 << 36, 0, 0]);
        let mut x = [0, 0, 1 << 40, 0];
        assert!(divide(&mut x, &mut [0, 0, 1, 0], false).is_none());
        let mut x = [0, 0, 6, 0];
        let share = divide(&mut x, &mut [0, 0, 3, 0], true).map(|s| (s.whole, s.key, s.exact));
        assert_eq!(share, Some((2, 0, true)));
        let mut x = [u64::MAX, 0];
        let share = divide(&mut x, &mut [0, 1], false).map(|s| (s.whole, s.exact));
        assert_eq!(share, Some((0, false)));
    }
}
