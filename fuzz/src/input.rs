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

use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{Rule, MAX_ABS};

/// The edge cases a [`Num`] can name with one byte.
pub const SPECIAL: [f64; 48] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    -f64::NAN,
    f64::MIN_POSITIVE,
    -f64::MIN_POSITIVE,
    5e-324,                                // smallest subnormal
    -5e-324,                               // negative subnormal
    f64::from_bits(0x000f_ffff_ffff_ffff), // largest subnormal
    f64::MAX,
    f64::MIN,
    f64::EPSILON,
    1.0 - f64::EPSILON / 2.0, // largest below 1
    1.0 + f64::EPSILON,
    MAX_ABS,
    -MAX_ABS,
    f64::from_bits(MAX_ABS.to_bits() + 1), // next above MAX_ABS
    1.340_780_792_994_259_6e154,           // sqrt(MAX), rounded
    f64::MAX / 2.0,
    1e-300,
    1e300,
    1e-160,
    1e160,
    1e-10,
    1e10,
    0.1,
    1.0 / 3.0,
    f64::from_bits((1.0f64 / 3.0).to_bits() + 1), // next above 1/3
    0.125,
    f64::from_bits(0.125f64.to_bits() + 1), // next above 1/8
    f64::from_bits(0.5f64.to_bits() + 1),   // next above 1/2
    0.25,
    0.0125, // default floor for N = 8
    4_294_967_295.0,
    4_294_967_296.0,
    9_007_199_254_740_992.0,      // 2^53
    18_446_744_073_709_551_616.0, // 2^64
    -2.0,
    3.0,
    1e-5,
    1e5,
    f64::from_bits(0x7ff0_0000_0000_0001), // signalling NaN
];

/// Reads one byte (0 past the end).
pub fn byte(u: &mut Unstructured) -> Result<u8> {
    u8::arbitrary(u)
}

/// `m · 2^e`, computed in exact steps so nothing overflows on the way.
pub fn scaled(m: i8, e: i32) -> f64 {
    let mut x = f64::from(m);
    let mut e = e;
    while e > 0 {
        let step = e.min(1000);
        x *= f64::from_bits(((1023 + step) as u64) << 52);
        e -= step;
    }
    while e < 0 {
        let step = (-e).min(1000);
        x /= f64::from_bits(((1023 + step) as u64) << 52);
        e += step;
    }
    x
}

/// A [`Num`]-coded float.
pub fn num(u: &mut Unstructured) -> Result<f64> {
    let t = byte(u)?;
    let k = t & 63;
    Ok(match t >> 6 {
        0 => (f64::from(k) - 16.0) / 4.0,
        1 => SPECIAL[usize::from(k) % SPECIAL.len()],
        2 => {
            let m = byte(u)? as i8;
            let e = i32::from(i16::arbitrary(u)?) % 1100;
            scaled(m, e)
        }
        _ => f64::from_bits(u64::arbitrary(u)?),
    })
}

/// A [`Pos`]-coded float (pdfs, costs).
pub fn pos(u: &mut Unstructured) -> Result<f64> {
    Ok(match byte(u)? {
        0 => 0.0,
        b @ 1..=191 => f64::from(b) / 32.0,
        _ => num(u)?,
    })
}

/// A [`Val`]-coded float (integrand values).
pub fn val(u: &mut Unstructured) -> Result<f64> {
    Ok(match byte(u)? {
        b @ 0..=191 => (f64::from(b) - 64.0) / 16.0,
        _ => num(u)?,
    })
}

/// A [`Frac`]-coded float (floors) for `n` techniques.
pub fn frac(u: &mut Unstructured, n: usize) -> Result<f64> {
    Ok(match byte(u)? {
        b @ 0..=191 => f64::from(b) / (192.0 * n as f64),
        _ => num(u)?,
    })
}

/// A rule: byte modulo 6.
pub fn rule(u: &mut Unstructured) -> Result<Rule> {
    Ok(Rule::ALL[usize::from(byte(u)?) % Rule::ALL.len()])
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
pub fn array8(
    u: &mut Unstructured,
    n: usize,
    mut coder: impl FnMut(&mut Unstructured) -> Result<f64>,
) -> Result<[f64; 8]> {
    let mut out = [0.0; 8];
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
    pub fn num(&mut self, x: f64) -> &mut Self {
        if let Some(k) = SPECIAL.iter().position(|s| s.to_bits() == x.to_bits()) {
            return self.u8(0x40 | k as u8);
        }
        let k = x * 4.0 + 16.0;
        if (0.0..64.0).contains(&k) && k.fract() == 0.0 && ((f64::from(k as u8) - 16.0) / 4.0).to_bits() == x.to_bits()
        {
            return self.u8(k as u8);
        }
        self.u8(0xc0).u64(x.to_bits())
    }

    /// A [`Pos`].
    pub fn pos(&mut self, x: f64) -> &mut Self {
        let b = x * 32.0;
        if x.to_bits() == 0 {
            self.u8(0)
        } else if (1.0..192.0).contains(&b) && b.fract() == 0.0 {
            self.u8(b as u8)
        } else {
            self.u8(0xff).num(x)
        }
    }

    /// A [`Val`].
    pub fn val(&mut self, x: f64) -> &mut Self {
        let b = x * 16.0 + 64.0;
        if (0.0..192.0).contains(&b)
            && b.fract() == 0.0
            && ((f64::from(b as u8) - 64.0) / 16.0).to_bits() == x.to_bits()
        {
            self.u8(b as u8)
        } else {
            self.u8(0xff).num(x)
        }
    }

    /// A [`Frac`] for `n` techniques.
    pub fn frac(&mut self, x: f64, n: usize) -> &mut Self {
        let b = x * 192.0 * n as f64;
        if (0.0..192.0).contains(&b)
            && b.fract() == 0.0
            && (f64::from(b as u8) / (192.0 * n as f64)).to_bits() == x.to_bits()
        {
            self.u8(b as u8)
        } else {
            self.u8(0xff).num(x)
        }
    }

    /// A rule.
    pub fn rule(&mut self, r: Rule) -> &mut Self {
        let k = Rule::ALL.iter().position(|x| *x == r).unwrap_or(0);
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

    fn round_trip(x: f64, enc: fn(&mut Encoder, f64) -> &mut Encoder, dec: fn(&mut Unstructured) -> Result<f64>) {
        let mut e = Encoder::new();
        enc(&mut e, x);
        let mut u = Unstructured::new(&e.bytes);
        let y = dec(&mut u).unwrap();
        assert_eq!(x.to_bits(), y.to_bits(), "{x:e} -> {:?} -> {y:e}", e.bytes);
        assert!(u.is_empty());
    }

    #[test]
    fn codes_round_trip() {
        let mut xs: Vec<f64> = SPECIAL.to_vec();
        xs.extend([0.75, -3.5, 1.0 / 7.0, 123.456, 1e-200, -1e200, 3.0 / 32.0, 5.9]);
        for x in xs {
            round_trip(x, Encoder::num, num);
            round_trip(x, Encoder::pos, pos);
            round_trip(x, Encoder::val, val);
            round_trip(x, |e, x| e.frac(x, 3), |u| frac(u, 3));
        }
    }

    #[test]
    fn specials_are_distinct() {
        for (i, a) in SPECIAL.iter().enumerate() {
            for b in &SPECIAL[..i] {
                assert_ne!(a.to_bits(), b.to_bits(), "{a:e}");
            }
        }
        assert!(SPECIAL.len() <= 64);
        // The documented neighbours really are neighbours.
        assert_eq!(SPECIAL[22].to_bits(), MAX_ABS.to_bits() + 1);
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
}
