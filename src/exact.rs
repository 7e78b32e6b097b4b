//! Exact integer arithmetic on stored floats, for the budgets and the technique
//! sequence (SPEC §5).
//!
//! Every finite float is a dyadic rational: `x · 2^SUBNORMAL_SHIFT` is an
//! integer `m · 2^s` with `m < 2^53`. Sums of such values, and of their products
//! with counts or with other floats, are held exactly as fixed-width unsigned
//! integers of `u64` limbs (little-endian) on the stack, sized by
//! [`Float::QuotaLimbs`] and [`Float::CostLimbs`] so that nothing a valid
//! mixture produces reaches the top limb. Quotients are known to be below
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

/// `⌊α · 2^62⌋`, saturated to `u64` (`α ≤ 1` gives at most `2^62`).
pub(crate) fn weight62<F: Float>(alpha: F) -> u64 {
    let (m, s) = fixed(alpha);
    let up = s.saturating_add(62);
    if up >= F::SUBNORMAL_SHIFT {
        let scaled = u128::from(m)
            .checked_shl(up.saturating_sub(F::SUBNORMAL_SHIFT))
            .unwrap_or(u128::MAX);
        u64::try_from(scaled).unwrap_or(u64::MAX)
    } else {
        m.checked_shr(F::SUBNORMAL_SHIFT.saturating_sub(up)).unwrap_or(0)
    }
}

/// `w += x · k · 2^SUBNORMAL_SHIFT · 2^extra`.
pub(crate) fn add_scaled<F: Float>(w: &mut [u64], x: F, k: u64, extra: u32) {
    let (m, s) = fixed(x);
    add_shifted(w, u128::from(m).wrapping_mul(u128::from(k)), s.saturating_add(extra));
}

/// `w += x · y · 2^(2 SUBNORMAL_SHIFT)`.
pub(crate) fn add_product<F: Float>(w: &mut [u64], x: F, y: F) {
    let (mx, sx) = fixed(x);
    let (my, sy) = fixed(y);
    add_shifted(w, u128::from(mx).wrapping_mul(u128::from(my)), sx.saturating_add(sy));
}

/// `w −= x · k · 2^SUBNORMAL_SHIFT · 2^extra`; true if that went below zero
/// (then `w` holds the difference modulo the width, and adding the same value
/// back restores it).
pub(crate) fn sub_scaled<F: Float>(w: &mut [u64], x: F, k: u64, extra: u32) -> bool {
    let (m, s) = fixed(x);
    sub_shifted(w, u128::from(m).wrapping_mul(u128::from(k)), s.saturating_add(extra))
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

/// The float nearest to `w · 2^-scale` (ties to even), `+∞` beyond the largest.
/// `scale` must be at least `SUBNORMAL_SHIFT`.
pub(crate) fn to_float<F: Float>(w: &[u64], scale: u32) -> F {
    let top = bit_length(w);
    if top == 0 {
        return F::ZERO;
    }
    let precision = F::FRACTION_BITS.saturating_add(1);
    // The result's ulp is 2^(cut − scale): `precision` bits below the top bit,
    // or the subnormal ulp 2^-SUBNORMAL_SHIFT, whichever is coarser.
    let mut cut = top
        .saturating_sub(precision)
        .max(scale.saturating_sub(F::SUBNORMAL_SHIFT));
    let mut m = bits_at(w, cut) & low_mask(precision);
    if cut > 0 {
        let below = cut.saturating_sub(1);
        let half = bits_at(w, below) & 1 == 1;
        if half && (any_below(w, below) || m & 1 == 1) {
            m = m.saturating_add(1);
            if m == bit(precision) {
                m = bit(F::FRACTION_BITS);
                cut = cut.saturating_add(1);
            }
        }
    }
    let field = if m >= bit(F::FRACTION_BITS) {
        u64::from(
            cut.saturating_add(F::SUBNORMAL_SHIFT)
                .saturating_add(1)
                .saturating_sub(scale),
        )
    } else {
        0
    };
    if field >= exponent_mask::<F>() {
        return F::INFINITY;
    }
    F::from_bits64(field.checked_shl(F::FRACTION_BITS).unwrap_or(0) | (m & low_mask(F::FRACTION_BITS)))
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

/// The number of significant bits.
fn bit_length(w: &[u64]) -> u32 {
    match w.iter().rposition(|&limb| limb != 0) {
        Some(i) => {
            let limbs = u32::try_from(i).unwrap_or(u32::MAX);
            let top = w.get(i).copied().unwrap_or(0);
            limbs
                .saturating_mul(64)
                .saturating_add(64u32.saturating_sub(top.leading_zeros()))
        }
        None => 0,
    }
}

/// `(limb index, bit within the limb)` of bit position `pos`.
fn position(pos: u32) -> (usize, u32) {
    (usize::try_from(pos / 64).unwrap_or(usize::MAX), pos % 64)
}

/// The 64 bits of `w` from bit position `pos` up (zeros beyond the top).
fn bits_at(w: &[u64], pos: u32) -> u64 {
    let (i, b) = position(pos);
    let low = w.get(i).copied().unwrap_or(0).checked_shr(b).unwrap_or(0);
    let high = match b {
        0 => 0,
        _ => w
            .get(i.saturating_add(1))
            .copied()
            .unwrap_or(0)
            .checked_shl(64u32.saturating_sub(b))
            .unwrap_or(0),
    };
    low | high
}

/// Whether any bit below position `pos` is set.
fn any_below(w: &[u64], pos: u32) -> bool {
    let (i, b) = position(pos);
    w.iter().take(i).any(|&limb| limb != 0) || w.get(i).is_some_and(|&limb| limb & low_mask(b) != 0)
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

/// `w −= v · 2^shift`, modulo the width; true on a borrow out of the top.
fn sub_shifted(w: &mut [u64], v: u128, shift: u32) -> bool {
    let (start, b) = position(shift);
    let parts = spread(v, b);
    let mut borrow = false;
    for (k, limb) in w.iter_mut().skip(start).enumerate() {
        let part = parts.get(k).copied();
        if part.is_none() && !borrow {
            return false;
        }
        let (diff, b1) = limb.overflowing_sub(part.unwrap_or(0));
        let (diff, b2) = diff.overflowing_sub(u64::from(borrow));
        *limb = diff;
        borrow = b1 || b2;
    }
    borrow || parts.iter().skip(w.len().saturating_sub(start)).any(|&p| p != 0)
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
        assert_eq!(weight62(1.0f64), 1 << 62);
        assert_eq!(weight62(0.5f32), 1 << 61);
        assert_eq!(weight62(1e-30f64), 0);
        assert_eq!(weight62(libm::ldexp(1.0, -62)), 1);
        assert_eq!(weight62(libm::ldexpf(1.0, -62) * 3.0), 3);
        assert_eq!(weight62(1.0f64 / 3.0), 1_537_228_672_809_129_216);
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

    #[test]
    fn to_float_rounds_to_nearest_even() {
        let mut w = [0u64; 51];
        add_shifted(&mut w, 3, 1074);
        assert_eq!(to_float::<f64>(&w, 1074), 3.0);
        let mut w = [0u64; 51];
        add_shifted(&mut w, (1 << 53) + 1, 1074); // 2^53 + 1: a tie, to even
        assert_eq!(to_float::<f64>(&w, 1074), 9_007_199_254_740_992.0);
        add_shifted(&mut w, 1, 0); // just above the tie
        assert_eq!(to_float::<f64>(&w, 1074), 9_007_199_254_740_994.0);
        let mut w = [0u64; 8];
        add_shifted(&mut w, 1, 0);
        assert_eq!(to_float::<f32>(&w, 149), f32::from_bits(1));
        let mut w = [0u64; 8];
        add_shifted(&mut w, u128::MAX, 300);
        assert_eq!(to_float::<f32>(&w, 149), f32::INFINITY);
        let mut w = [0u64; 4];
        add_shifted(&mut w, 1, 0);
        assert_eq!(to_float::<f32>(&w, 150), 0.0); // half the smallest subnormal: to even
        add_shifted(&mut w, 2, 0);
        assert_eq!(to_float::<f32>(&w, 150), f32::from_bits(2)); // 1.5 ulp: to even
    }

    #[test]
    fn subtraction_reports_a_borrow_and_can_be_undone() {
        let mut w = [5u64, 0];
        assert!(!sub_shifted(&mut w, 5, 0));
        assert_eq!(w, [0, 0]);
        assert!(sub_shifted(&mut w, 1, 64));
        add_shifted(&mut w, 1, 64);
        assert_eq!(w, [0, 0]);
    }
}
