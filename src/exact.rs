//! Exact integer arithmetic on stored floats, for the budgets and the technique
//! sequence (SPEC §5).
//!
//! Every finite float is a dyadic rational: `x · 2^SUBNORMAL_SHIFT` is an
//! integer `m · 2^s` with `m < 2^53`. Sums of such values, and of their products
//! with counts or with other floats, are held exactly as fixed-width unsigned
//! integers of 32-bit limbs (little-endian; 32 bits keep the code small on
//! 32-bit targets) on the stack, sized by [`ExactLayout::QuotaLimbs`] and
//! [`ExactLayout::CostLimbs`] so that nothing a valid mixture produces reaches the
//! top limbs. Quotients are known to be below `2^32` (or reported as not), so
//! a division is a fixed number of shift-and-subtract steps over the limbs
//! that are not zero.

use core::cmp::Ordering;

use crate::float::Float;

/// `(m, s)` with `x · 2^SUBNORMAL_SHIFT = m · 2^s` exactly, for a finite `x`
/// (the sign is ignored).
pub(crate) fn fixed<F: Float>(x: F) -> (u64, u32) {
    let bits = x.raw_bits();
    let fraction = bits & low_mask(F::FRACTION_BITS);
    let field = bits.checked_shr(F::FRACTION_BITS).unwrap_or(0) & exponent_mask::<F>();
    match u32::try_from(field) {
        Ok(0) | Err(_) => (fraction, 0),
        Ok(field) => (fraction | bit(F::FRACTION_BITS), field.saturating_sub(1)),
    }
}

/// `⌊α · 2^62⌋` for `0 ≤ α < 2` (`α ≤ 1` gives at most `2^62`).
pub(crate) fn weight62<F: Float>(alpha: F) -> u64 {
    let (m, s) = fixed(alpha);
    let up = s.saturating_add(62);
    // `m < 2^53` and `α < 2`: a left shift keeps every bit below 2^63.
    match up.checked_sub(F::SUBNORMAL_SHIFT) {
        Some(left) => m.checked_shl(left).unwrap_or(0),
        None => m.checked_shr(F::SUBNORMAL_SHIFT.saturating_sub(up)).unwrap_or(0),
    }
}

/// `w += x · k · 2^SUBNORMAL_SHIFT · 2^extra`.
pub(crate) fn add_scaled<F: Float>(w: &mut [u32], x: F, k: u64, extra: u32) {
    scaled(w, x, k, extra, false);
}

/// `w += x · y · 2^(2 SUBNORMAL_SHIFT)`.
pub(crate) fn add_product<F: Float>(w: &mut [u32], x: F, y: F) {
    let (m, s) = fixed(y);
    scaled(w, x, m, s, false);
}

/// `w −= x · k · 2^SUBNORMAL_SHIFT · 2^extra`; true if that went below zero
/// (then `w` holds the difference modulo the width, and adding the same value
/// back restores it).
pub(crate) fn sub_scaled<F: Float>(w: &mut [u32], x: F, k: u64, extra: u32) -> bool {
    scaled(w, x, k, extra, true)
}

/// `w ± x · k · 2^SUBNORMAL_SHIFT · 2^extra`, as [`accumulate`].
#[inline(never)]
fn scaled<F: Float>(w: &mut [u32], x: F, k: u64, extra: u32, subtract: bool) -> bool {
    let (m, s) = fixed(x);
    accumulate(
        w,
        u128::from(m).wrapping_mul(u128::from(k)),
        s.saturating_add(extra),
        subtract,
    )
}

/// A quotient `q = x / d` below `2^32`: its integer part and, unless `q` is an
/// integer, the first 64 bits of its fractional part, `⌊2^64 (q − ⌊q⌋)⌋`.
pub(crate) type Share = (u32, Option<u64>);

/// `x / d` as a [`Share`], or `None` when `d = 0` or `x / d ≥ 2^32`.
///
/// Without `fraction` the key is 0 (and `Some` unless `q` is an integer).
/// `x` is left holding a remainder. The width must reach three limbs above
/// the highest non-zero limb of `x` and `d`.
pub(crate) fn divide(x: &mut [u32], d: &[u32], fraction: bool) -> Option<Share> {
    // Every value below is a multiple of 2^(32 lo) and below 2^(32 hi).
    let set = |(a, b): (&u32, &u32)| a | b != 0;
    let lo = x.iter().zip(d).position(set).unwrap_or(0);
    let hi = x
        .iter()
        .zip(d)
        .rposition(set)
        .map_or(0, |top| top.saturating_add(3))
        .min(x.len())
        .min(d.len());
    // Long division of x · 2^steps by D = d · 2^32 (d one limb up), one
    // quotient bit per step: x < D holds before each doubling, so one
    // subtraction suffices.
    let x = x.get_mut(lo..hi)?;
    let d = d.get(lo..hi.checked_sub(1)?)?;
    if !below(x, d) {
        return None;
    }
    let mut quotient = 0u128;
    for _ in 0..if fraction { 96 } else { 32 } {
        double(x);
        quotient = quotient.wrapping_shl(1);
        if !below(x, d) {
            subtract_above(x, d);
            quotient |= 1;
        }
    }
    let (whole, key) = if fraction {
        (quotient.wrapping_shr(64), quotient as u64)
    } else {
        (quotient, 0)
    };
    let exact = key == 0 && x.iter().all(|&limb| limb == 0);
    Some((whole as u32, (!exact).then_some(key)))
}

/// The float nearest to `w · 2^-scale` (ties to even), `+∞` beyond the largest.
/// `scale` must be at least `SUBNORMAL_SHIFT`.
pub(crate) fn to_float<F: Float>(w: &[u32], scale: u32) -> F {
    let Some(high) = w.iter().rposition(|&limb| limb != 0) else {
        return F::ZERO;
    };
    // The number of significant bits.
    let top = u32::try_from(high)
        .unwrap_or(u32::MAX)
        .wrapping_add(1)
        .wrapping_mul(32)
        .wrapping_sub(w.get(high).map_or(0, |limb| limb.leading_zeros()));
    let precision = F::FRACTION_BITS.wrapping_add(1);
    // The result's ulp is 2^(cut − scale): `precision` bits below the top bit,
    // or the subnormal ulp 2^-SUBNORMAL_SHIFT, whichever is coarser. Nothing
    // is set above bit `cut + precision`.
    let mut cut = top
        .saturating_sub(precision)
        .max(scale.saturating_sub(F::SUBNORMAL_SHIFT));
    // The result's bits and, below them, the rounding bit (if any).
    let v = bits_at(w, cut.saturating_sub(1));
    let (mut m, half) = match cut {
        0 => (v, false),
        _ => (v >> 1, v & 1 == 1),
    };
    if half && (any_below(w, cut.wrapping_sub(1)) || m & 1 == 1) {
        m = m.wrapping_add(1);
        if m == bit(precision) {
            m = bit(F::FRACTION_BITS);
            cut = cut.wrapping_add(1);
        }
    }
    let field = if m >= bit(F::FRACTION_BITS) {
        u64::from(cut.wrapping_add(F::SUBNORMAL_SHIFT).wrapping_add(1).wrapping_sub(scale))
    } else {
        0
    };
    if field >= exponent_mask::<F>() {
        return F::INFINITY;
    }
    F::from_raw_bits(field.checked_shl(F::FRACTION_BITS).unwrap_or(0) | (m & low_mask(F::FRACTION_BITS)))
}

/// The exponent field's mask, `2^(bits) − 1` (2047 for `f64`, 255 for `f32`):
/// twice the bias plus one, the bias being `SUBNORMAL_SHIFT − FRACTION_BITS + 1`.
fn exponent_mask<F: Float>() -> u64 {
    let bias = F::SUBNORMAL_SHIFT.wrapping_sub(F::FRACTION_BITS).wrapping_add(1);
    u64::from(bias.wrapping_mul(2).wrapping_add(1))
}

fn bit(k: u32) -> u64 {
    1u64.checked_shl(k).unwrap_or(0)
}

/// `2^k − 1`.
fn low_mask(k: u32) -> u64 {
    bit(k).wrapping_sub(1)
}

/// `(limb index, bit within the limb)` of bit position `pos`.
fn position(pos: u32) -> (usize, u32) {
    (usize::try_from(pos / 32).unwrap_or(usize::MAX), pos % 32)
}

/// The 64 bits of `w` from bit position `pos` up (zeros beyond the top).
fn bits_at(w: &[u32], pos: u32) -> u64 {
    let (i, b) = position(pos);
    let limb = |k: usize| u64::from(w.get(i.wrapping_add(k)).copied().unwrap_or(0));
    (limb(0) | limb(1) << 32).wrapping_shr(b) | limb(2).checked_shl(64u32.wrapping_sub(b)).unwrap_or(0)
}

/// Whether any bit below position `pos` is set.
fn any_below(w: &[u32], pos: u32) -> bool {
    let (i, b) = position(pos);
    w.iter().take(i).any(|&limb| limb != 0) || w.get(i).is_some_and(|&limb| u64::from(limb) & low_mask(b) != 0)
}

/// `w ± v · 2^shift`, modulo the width; true on a carry or borrow out of the top.
fn accumulate(w: &mut [u32], v: u128, shift: u32, subtract: bool) -> bool {
    let (start, b) = position(shift);
    // v · 2^b spans five limbs: v's four, each shifted by b, and the spill.
    let limbs = [v as u32, (v >> 32) as u32, (v >> 64) as u32, (v >> 96) as u32, 0];
    let mut parts = [0u32; 5];
    let mut below = 0u32;
    for (part, &limb) in parts.iter_mut().zip(&limbs) {
        *part = limb.wrapping_shl(b) | below.checked_shr(32u32.wrapping_sub(b)).unwrap_or(0);
        below = limb;
    }
    let mut carry = false;
    for (k, limb) in w.iter_mut().skip(start).enumerate() {
        let part = parts.get(k).copied();
        if part.is_none() && !carry {
            return false;
        }
        let (part, carried) = (part.unwrap_or(0), u32::from(carry));
        let (r, c1, c2) = if subtract {
            let (r, c1) = limb.overflowing_sub(part);
            let (r, c2) = r.overflowing_sub(carried);
            (r, c1, c2)
        } else {
            let (r, c1) = limb.overflowing_add(part);
            let (r, c2) = r.overflowing_add(carried);
            (r, c1, c2)
        };
        *limb = r;
        carry = c1 || c2;
    }
    // Past the top: a carry, or a part that did not fit.
    carry || parts.iter().skip(w.len().saturating_sub(start)).any(|&p| p != 0)
}

/// `x < d · 2^32`, with `x` one limb longer than `d`.
fn below(x: &[u32], d: &[u32]) -> bool {
    x.split_first()
        .is_some_and(|(_, high)| high.iter().rev().cmp(d.iter().rev()) == Ordering::Less)
}

/// `x −= d · 2^32` for `x ≥ d · 2^32`, `x` one limb longer than `d`.
fn subtract_above(x: &mut [u32], d: &[u32]) {
    let mut borrow = false;
    for (a, &b) in x.iter_mut().skip(1).zip(d) {
        let (r, b1) = a.overflowing_sub(b);
        let (r, b2) = r.overflowing_sub(u32::from(borrow));
        *a = r;
        borrow = b1 || b2;
    }
}

/// `w <<= 1`, dropping the top bit.
fn double(w: &mut [u32]) {
    let mut carry = 0u32;
    for limb in w.iter_mut() {
        let next = limb.wrapping_shr(31);
        *limb = limb.wrapping_shl(1) | carry;
        carry = next;
    }
}

/// What the exact arithmetic needs of each float type: its bit layout and the
/// sizes of the fixed-width integers that hold its sums exactly.
pub trait ExactLayout: Sized {
    /// The bits of the stored fraction: 52 for `f64`, 23 for `f32`.
    const FRACTION_BITS: u32;
    /// `−log2` of the smallest subnormal: 1074 for `f64`, 149 for `f32`, so
    /// that `x · 2^SUBNORMAL_SHIFT` is an integer for every finite `x`.
    const SUBNORMAL_SHIFT: u32;
    /// Room for an exact `Σ_k α_k · 2^SUBNORMAL_SHIFT` times a `u32`, and for
    /// the three limbs above it that a division works in: 38 limbs for `f64`,
    /// 8 for `f32` (little-endian `u32`s).
    type QuotaLimbs: Copy + AsRef<[u32]> + AsMut<[u32]>;
    /// Zero [`ExactLayout::QuotaLimbs`].
    const QUOTA_ZERO: Self::QuotaLimbs;
    /// Room for an exact `Σ_k α_k c_k · 2^(2 SUBNORMAL_SHIFT)` and the three
    /// limbs above it that a division works in, or for an exact
    /// `Σ_k N_k c_k · 2^SUBNORMAL_SHIFT`: 104 limbs for `f64`, 18 for `f32`.
    type CostLimbs: Copy + AsRef<[u32]> + AsMut<[u32]>;
    /// Zero [`ExactLayout::CostLimbs`].
    const COST_ZERO: Self::CostLimbs;
    /// The bit pattern, in the low bits of a `u64`.
    fn raw_bits(self) -> u64;
    /// The float of a bit pattern in the low bits of a `u64` (the rest ignored).
    fn from_raw_bits(bits: u64) -> Self;
}

impl ExactLayout for f64 {
    const FRACTION_BITS: u32 = 52;
    const SUBNORMAL_SHIFT: u32 = 1074;
    type QuotaLimbs = [u32; 38];
    const QUOTA_ZERO: [u32; 38] = [0; 38];
    type CostLimbs = [u32; 104];
    const COST_ZERO: [u32; 104] = [0; 104];
    fn raw_bits(self) -> u64 {
        self.to_bits()
    }
    fn from_raw_bits(bits: u64) -> Self {
        f64::from_bits(bits)
    }
}

impl ExactLayout for f32 {
    const FRACTION_BITS: u32 = 23;
    const SUBNORMAL_SHIFT: u32 = 149;
    type QuotaLimbs = [u32; 8];
    const QUOTA_ZERO: [u32; 8] = [0; 8];
    type CostLimbs = [u32; 18];
    const COST_ZERO: [u32; 18] = [0; 18];
    fn raw_bits(self) -> u64 {
        u64::from(self.to_bits())
    }
    fn from_raw_bits(bits: u64) -> Self {
        f32::from_bits(bits as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn add_shifted(w: &mut [u32], v: u128, shift: u32) {
        accumulate(w, v, shift, false);
    }

    fn sub_shifted(w: &mut [u32], v: u128, shift: u32) -> bool {
        accumulate(w, v, shift, true)
    }

    #[test]
    fn fixed_is_exact() {
        assert_eq!(fixed(1.0f64), (1 << 52, 1022));
        assert_eq!(fixed(f64::from_bits(1)), (1, 0));
        assert_eq!(fixed(1.0f32), (1 << 23, 126));
        assert_eq!(fixed(f32::from_bits(3)), (3, 0));
        assert_eq!(fixed(0.0f32), (0, 0));
        assert_eq!(fixed(-2.0f32), (1 << 23, 127));
        assert_eq!(weight62(1.0f64), 1 << 62);
        assert_eq!(weight62(0.5f32), 1 << 61);
        assert_eq!(weight62(1e-30f64), 0);
        assert_eq!(weight62(libm::ldexp(1.0, -62)), 1);
        assert_eq!(weight62(libm::ldexpf(1.0, -62) * 3.0), 3);
        assert_eq!(weight62(1.0f64 / 3.0), 1_537_228_672_809_129_216);
    }

    #[test]
    fn accumulate_carries_borrows_and_spills() {
        let mut w = [u32::MAX, u32::MAX, 0, 0, 0, 0, 0];
        add_shifted(&mut w, 1, 0);
        assert_eq!(w, [0, 0, 1, 0, 0, 0, 0]);
        add_shifted(&mut w, u128::MAX, 31); // + 2^159 − 2^31: five limbs, carrying
        assert_eq!(w, [1 << 31, u32::MAX, 0, 0, 1 << 31, 0, 0]);
        assert!(!sub_shifted(&mut w, u128::MAX, 31));
        assert_eq!(w, [0, 0, 1, 0, 0, 0, 0]);
        assert!(sub_shifted(&mut w, 1, 65));
        add_shifted(&mut w, 1, 65);
        assert_eq!(w, [0, 0, 1, 0, 0, 0, 0]);
        let mut w = [0u32; 2];
        assert!(!sub_shifted(&mut w, 0, 0));
        assert!(sub_shifted(&mut w, 1, 64)); // entirely beyond the width
    }

    #[test]
    fn divide_gives_floor_key_and_exactness() {
        let share = |x: &mut [u32], d: &[u32], fraction| divide(x, d, fraction);
        let mut x = [0u32; 8];
        let mut d = [0u32; 8];
        add_shifted(&mut x, 7, 100);
        add_shifted(&mut d, 2, 100);
        assert_eq!(share(&mut x, &d, true), Some((3, Some(1 << 63))));
        assert_eq!(
            share(&mut [0, 0, 1 << 8, 0, 0, 0], &[0, 0, 1, 0, 0, 0], false),
            Some((256, None))
        );
        assert_eq!(share(&mut [0, 0, 0, 1, 0, 0], &[0, 0, 1, 0, 0, 0], false), None); // 2^32
        assert_eq!(share(&mut [0, 0, 6, 0, 0], &[0, 0, 3, 0, 0], true), Some((2, None)));
        assert_eq!(
            share(&mut [u32::MAX, 0, 0, 0], &[0, 1, 0, 0], true),
            Some((0, Some(u64::MAX << 32)))
        );
        assert_eq!(share(&mut [5, 0, 0], &[0, 0, 0], true), None);
        assert_eq!(share(&mut [0, 0, 0], &[0, 0, 0], true), None);
        assert_eq!(share(&mut [0, 0, 0], &[7, 0, 0], true), Some((0, None)));
        // 1/3: the key is the first 64 bits of 0.0101…
        assert_eq!(
            share(&mut [1, 0, 0], &[3, 0, 0], true),
            Some((0, Some(0x5555_5555_5555_5555)))
        );
    }

    #[test]
    fn to_float_rounds_to_nearest_even() {
        let mut w = [0u32; 104];
        add_shifted(&mut w, 3, 1074);
        assert_eq!(to_float::<f64>(&w, 1074), 3.0);
        let mut w = [0u32; 104];
        add_shifted(&mut w, (1 << 53) + 1, 1074); // 2^53 + 1: a tie, to even
        assert_eq!(to_float::<f64>(&w, 1074), 9_007_199_254_740_992.0);
        add_shifted(&mut w, 1, 0); // just above the tie
        assert_eq!(to_float::<f64>(&w, 1074), 9_007_199_254_740_994.0);
        let mut w = [0u32; 104];
        add_shifted(&mut w, 3, 0);
        assert_eq!(to_float::<f64>(&w, 1074), f64::from_bits(3));
        let mut w = [0u32; 18];
        add_shifted(&mut w, 1, 0);
        assert_eq!(to_float::<f32>(&w, 149), f32::from_bits(1));
        let mut w = [0u32; 18];
        add_shifted(&mut w, u128::MAX, 300);
        assert_eq!(to_float::<f32>(&w, 149), f32::INFINITY);
        let mut w = [0u32; 18];
        add_shifted(&mut w, (1 << 24) - 1, 149 + 104); // 2^128 − 2^104 = f32::MAX
        assert_eq!(to_float::<f32>(&w, 149), f32::MAX);
        let mut w = [0u32; 8];
        add_shifted(&mut w, 1, 0);
        assert_eq!(to_float::<f32>(&w, 150), 0.0); // half the smallest subnormal: to even
        add_shifted(&mut w, 2, 0);
        assert_eq!(to_float::<f32>(&w, 150), f32::from_bits(2)); // 1.5 ulp: to even
        let mut w = [0u32; 8];
        add_shifted(&mut w, (1 << 24) - 1, 1); // just below 2^-125: rounds up to a power of two
        assert_eq!(to_float::<f32>(&w, 151), libm::ldexpf(1.0, -126));
    }
}
