//! The byte format of every fuzz input, decoded with [`arbitrary::Unstructured`],
//! and the matching encoder used to write the hand-picked seeds.
//!
//! The format is defined here, not by `#[derive(Arbitrary)]`, so that seeds can
//! be written as plain Rust values (see `examples/gen_seeds.rs`) and stay valid
//! across `arbitrary` versions. Every primitive is read with
//! `<u8 | u16 | u32 | u64>::arbitrary`, i.e. little endian, and reads past the
//! end of the input give zeros, so every byte string decodes to something.
//!
//! # Numbers
//!
//! A fuzzer that mutates raw `f64` bits almost never produces `0`, `±∞`, NaN, a
//! subnormal or `MAX_ABS`, and a sample with N random pdfs is almost never
//! valid. So numbers are read through small codes that make both the edge
//! cases and the ordinary values one byte away:
//!
//! * [`Num`] (any float): one tag byte `t`; `t >> 6` picks the kind and
//!   `k = t & 63` its parameter:
//!   * `0`: small value `(k − 16) / 4` (−4 … 11.75, no more bytes);
//!   * `1`: `SPECIAL[k % SPECIAL.len()]` (edge cases, no more bytes);
//!   * `2`: `m · 2^e` with `m: i8`, `e = (i16) % 1100` (3 more bytes): powers of
//!     two from subnormal to overflow;
//!   * `3`: the raw bits of the next 8 bytes.
//! * [`Pos`] (pdfs, costs): byte `b`: `0 → 0.0`, `1..=191 → b / 32`, else a [`Num`].
//! * [`Val`] (integrand values): byte `b`: `0..=191 → (b − 64) / 16`, else a [`Num`].
//! * [`Frac`] (floors, with the technique count `n`): byte `b`:
//!   `0..=191 → b / (192 n)` (a valid floor), else a [`Num`].
//!
//! Every code is generic over the float type ([`FuzzFloat`]) and computed in
//! it. For `f64` the format is the one above, unchanged. For `f32` (the
//! `*_f32` targets) the same bytes mean the same small values, and the
//! differences are where `f32`'s own edge cases live: `SPECIAL` is `f32`'s
//! table ([`crate::float::SPECIAL_F32`]: `f32::MAX`, `2^62 = MAX_ABS`, the
//! subnormals, `fl(1/3)` and its neighbours, `2^24`, ...), the exponent of kind
//! `2` is `(i16) % 170` (so `2^−149 … 2^128` and a little beyond), kind `3`
//! reads 4 bytes, and the count codes name a few counts around `2^24` and
//! `u32::MAX` with one byte ([`special_count`]).

use crate::float::{lit, FuzzFloat};
use arbitrary::{Arbitrary, Result, Unstructured};

/// The edge cases a `f64` [`Num`] can name with one byte
/// ([`FuzzFloat::SPECIAL`] of each type).
pub const SPECIAL: [f64; 48] = crate::float::SPECIAL_F64;

/// Reads one byte (0 past the end).
pub fn byte(u: &mut Unstructured) -> Result<u8> {
    u8::arbitrary(u)
}

/// `m · 2^e` in `f64`, computed in exact steps so nothing overflows on the way.
pub fn scaled(m: i8, e: i32) -> f64 {
    <f64 as FuzzFloat>::scaled(m, e)
}

/// A [`Num`]-coded float of type `F`.
pub fn num<F: FuzzFloat>(u: &mut Unstructured) -> Result<F> {
    let t = byte(u)?;
    let k = t & 63;
    Ok(match t >> 6 {
        0 => (F::from_u32(u32::from(k)) - lit(16.0)) / lit(4.0),
        1 => F::SPECIAL[usize::from(k) % F::SPECIAL.len()],
        2 => {
            let m = byte(u)? as i8;
            let e = i32::from(i16::arbitrary(u)?) % F::EXP_SPAN;
            F::scaled(m, e)
        }
        _ => F::raw(u)?,
    })
}

/// A [`Pos`]-coded float (pdfs, costs).
pub fn pos<F: FuzzFloat>(u: &mut Unstructured) -> Result<F> {
    Ok(match byte(u)? {
        0 => F::ZERO,
        b @ 1..=191 => F::from_u32(u32::from(b)) / lit(32.0),
        _ => num(u)?,
    })
}

/// A [`Val`]-coded float (integrand values).
pub fn val<F: FuzzFloat>(u: &mut Unstructured) -> Result<F> {
    Ok(match byte(u)? {
        b @ 0..=191 => (F::from_u32(u32::from(b)) - lit(64.0)) / lit(16.0),
        _ => num(u)?,
    })
}

/// A [`Frac`]-coded float (floors) for `n` techniques: `b / (192 n)` rounded
/// once in `F`, which is at most `fl(1/n)` since `b < 192`.
pub fn frac<F: FuzzFloat>(u: &mut Unstructured, n: usize) -> Result<F> {
    Ok(match byte(u)? {
        b @ 0..=191 => F::from_u32(u32::from(b)) / (lit::<F>(192.0) * F::from_usize(n)),
        _ => num(u)?,
    })
}

/// The count a count-code byte `b` names among `F`'s
/// [`FuzzFloat::SPECIAL_COUNTS`], which take the bytes from `first` on;
/// `None` for other bytes (and always for `f64`, which has none).
pub fn special_count<F: FuzzFloat>(b: u8, first: u8) -> Option<u32> {
    let k = usize::from(b.checked_sub(first)?);
    F::SPECIAL_COUNTS.get(k).copied()
}

/// A strategy (a rule, or the optimal mixture): byte modulo 7.
pub fn rule(u: &mut Unstructured) -> Result<misalloc::Strategy> {
    Ok(misalloc::Strategy::ALL[usize::from(byte(u)?) % misalloc::Strategy::ALL.len()])
}

/// A technique index for `n` techniques: bytes below 128 are taken modulo `n`
/// (in range), 255 is `usize::MAX`, others are used as they are (out of range).
pub fn technique(u: &mut Unstructured, n: usize) -> Result<usize> {
    Ok(match byte(u)? {
        b @ 0..=127 => usize::from(b) % n,
        255 => usize::MAX,
        b => usize::from(b),
    })
}

/// The technique count of an input: byte modulo 4 picks 1, 2, 3 or 8.
pub fn technique_count(u: &mut Unstructured) -> Result<usize> {
    Ok(COUNTS[usize::from(byte(u)?) % COUNTS.len()])
}

/// The technique counts every target is instantiated for.
pub const COUNTS: [usize; 4] = [1, 2, 3, 8];

/// `n` values of a coder, in an array of 8 (the rest 0).
pub fn array8<F: FuzzFloat>(
    u: &mut Unstructured,
    n: usize,
    mut coder: impl FnMut(&mut Unstructured) -> Result<F>,
) -> Result<[F; 8]> {
    let mut out = [F::ZERO; 8];
    for slot in out.iter_mut().take(n) {
        *slot = coder(u)?;
    }
    Ok(out)
}

/// The first `N` entries of an array of 8.
pub fn first<T: Copy, const N: usize>(a: &[T; 8]) -> [T; N] {
    core::array::from_fn(|i| a[i])
}

/// Writes inputs in the format above (for seeds and tests).
#[derive(Clone, Debug, Default)]
pub struct Encoder {
    /// The bytes written so far.
    pub bytes: Vec<u8>,
}

impl Encoder {
    /// An empty encoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// One byte.
    pub fn u8(&mut self, b: u8) -> &mut Self {
        self.bytes.push(b);
        self
    }

    /// A little-endian `u16`.
    pub fn u16(&mut self, x: u16) -> &mut Self {
        self.bytes.extend_from_slice(&x.to_le_bytes());
        self
    }

    /// A little-endian `u32`.
    pub fn u32(&mut self, x: u32) -> &mut Self {
        self.bytes.extend_from_slice(&x.to_le_bytes());
        self
    }

    /// A little-endian `u64`.
    pub fn u64(&mut self, x: u64) -> &mut Self {
        self.bytes.extend_from_slice(&x.to_le_bytes());
        self
    }

    /// A [`Num`]: the shortest code that decodes to exactly these bits.
    pub fn num<F: FuzzFloat>(&mut self, x: F) -> &mut Self {
        if let Some(k) = F::SPECIAL.iter().position(|s| s.to_bits64() == x.to_bits64()) {
            return self.u8(0x40 | k as u8);
        }
        let k = x.to_f64() * 4.0 + 16.0;
        if (0.0..64.0).contains(&k)
            && k.fract() == 0.0
            && ((F::from_u32(k as u32) - lit(16.0)) / lit(4.0)).to_bits64() == x.to_bits64()
        {
            return self.u8(k as u8);
        }
        self.u8(0xc0);
        x.write_raw(self);
        self
    }

    /// A [`Pos`].
    pub fn pos<F: FuzzFloat>(&mut self, x: F) -> &mut Self {
        let b = x.to_f64() * 32.0;
        if x.to_bits64() == 0 {
            self.u8(0)
        } else if (1.0..192.0).contains(&b) && b.fract() == 0.0 {
            self.u8(b as u8)
        } else {
            self.u8(0xff).num(x)
        }
    }

    /// A [`Val`].
    pub fn val<F: FuzzFloat>(&mut self, x: F) -> &mut Self {
        let b = x.to_f64() * 16.0 + 64.0;
        if (0.0..192.0).contains(&b)
            && b.fract() == 0.0
            && ((F::from_u32(b as u32) - lit(64.0)) / lit(16.0)).to_bits64() == x.to_bits64()
        {
            self.u8(b as u8)
        } else {
            self.u8(0xff).num(x)
        }
    }

    /// A [`Frac`] for `n` techniques.
    pub fn frac<F: FuzzFloat>(&mut self, x: F, n: usize) -> &mut Self {
        let b = x.to_f64() * 192.0 * n as f64;
        if (0.0..192.0).contains(&b)
            && b.fract() == 0.0
            && (F::from_u32(b as u32) / (lit::<F>(192.0) * F::from_usize(n))).to_bits64() == x.to_bits64()
        {
            self.u8(b as u8)
        } else {
            self.u8(0xff).num(x)
        }
    }

    /// A count of a count code: a byte below `small_below` as it is, a special
    /// count of `F` (bytes from `small_below` on) as its byte, else `escape`
    /// followed by the little-endian `u32`.
    pub fn count<F: FuzzFloat>(&mut self, x: u32, small_below: u8, escape: u8) -> &mut Self {
        if x < u32::from(small_below) {
            self.u8(x as u8)
        } else if let Some(k) = F::SPECIAL_COUNTS.iter().position(|&c| c == x) {
            self.u8(small_below + k as u8)
        } else {
            self.u8(escape).u32(x)
        }
    }

    /// A rule.
    pub fn rule(&mut self, r: misalloc::Strategy) -> &mut Self {
        let k = misalloc::Strategy::ALL.iter().position(|x| *x == r).unwrap_or(0);
        self.u8(k as u8)
    }

    /// A technique index (in range as given, out of range as 128..=255).
    pub fn technique(&mut self, t: usize) -> &mut Self {
        if t < 128 {
            self.u8(t as u8)
        } else if t == usize::MAX {
            self.u8(255)
        } else {
            self.u8(t.min(254) as u8)
        }
    }

    /// A technique count (1, 2, 3 or 8).
    pub fn technique_count(&mut self, n: usize) -> &mut Self {
        let k = COUNTS.iter().position(|c| *c == n).unwrap_or(0);
        self.u8(k as u8)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<F: FuzzFloat>(
        x: F,
        enc: fn(&mut Encoder, F) -> &mut Encoder,
        dec: fn(&mut Unstructured) -> Result<F>,
    ) {
        let mut e = Encoder::new();
        enc(&mut e, x);
        let mut u = Unstructured::new(&e.bytes);
        let y = dec(&mut u).unwrap();
        assert_eq!(x.to_bits64(), y.to_bits64(), "{x:e} -> {:?} -> {y:e}", e.bytes);
        assert!(u.is_empty());
    }

    fn codes_round_trip_for<F: FuzzFloat>() {
        let mut xs: Vec<F> = F::SPECIAL.to_vec();
        xs.extend([0.75, -3.5, 1.0 / 7.0, 123.456, 1e-30, -1e30, 3.0 / 32.0, 5.9].map(lit::<F>));
        xs.push(F::MIN_SUBNORMAL * lit(3.0));
        for x in xs {
            round_trip(x, Encoder::num, num);
            round_trip(x, Encoder::pos, pos);
            round_trip(x, Encoder::val, val);
            round_trip(x, |e, x| e.frac(x, 3), |u| frac(u, 3));
        }
    }

    #[test]
    fn codes_round_trip() {
        codes_round_trip_for::<f64>();
        codes_round_trip_for::<f32>();
        for x in [1e-200, -1e200] {
            round_trip(x, Encoder::num, num::<f64>);
        }
    }

    #[test]
    fn f64_specials_are_the_original_table() {
        assert!(SPECIAL.len() <= 64);
        // The documented neighbours really are neighbours.
        assert_eq!(SPECIAL[22].to_bits(), misalloc::MAX_ABS.to_bits() + 1);
        assert_eq!(SPECIAL[33].to_bits(), (1.0f64 / 3.0).to_bits() + 1);
        assert_eq!(SPECIAL[35].to_bits(), 0.125f64.to_bits() + 1);
        assert_eq!(SPECIAL[36].to_bits(), 0.5f64.to_bits() + 1);
        assert_eq!(SPECIAL[14].to_bits(), 0x000f_ffff_ffff_ffff);
        assert_eq!(SPECIAL[23], f64::MAX.sqrt());
    }

    #[test]
    fn scaled_reaches_both_ends() {
        assert_eq!(scaled(1, -1074), 5e-324);
        assert_eq!(scaled(1, 1023), 8.98846567431158e307);
        assert_eq!(scaled(2, 1023), f64::INFINITY);
        assert_eq!(scaled(-3, 2), -12.0);
    }

    #[test]
    fn counts_round_trip() {
        fn check<F: FuzzFloat>(x: u32) {
            let mut e = Encoder::new();
            e.count::<F>(x, 192, 0xff);
            let mut u = Unstructured::new(&e.bytes);
            let b = byte(&mut u).unwrap();
            let y = match b {
                0..=191 => u32::from(b),
                _ => special_count::<F>(b, 192).unwrap_or_else(|| u32::arbitrary(&mut u).unwrap()),
            };
            assert_eq!(x, y, "{}: {:?}", F::NAME, e.bytes);
            assert!(u.is_empty());
        }
        for x in [0, 5, 191, 192, 255, 1 << 24, u32::MAX, u32::MAX - 1, 12345678] {
            check::<f64>(x);
            check::<f32>(x);
        }
        assert_eq!(special_count::<f64>(192, 192), None);
        assert_eq!(special_count::<f32>(192, 192), Some(u32::MAX));
        assert_eq!(special_count::<f32>(191, 192), None);
    }

    // The special counts leave the escape byte 255 free in both count codes
    // (from 192 in `ops`, from 240 in `mixture`).
    const _: () = assert!(240 + crate::float::SPECIAL_COUNTS_F32.len() < 255);
}
