//! What the C API does with bytes a caller broke: a configuration of another
//! type passed to `_init` (through a cast), and a state block whose tag is
//! intact but whose body was overwritten.
//!
//! * `misalloc_config3_F` to `misalloc_state2_F_init` and `misalloc_config2_F`
//!   to `misalloc_state3_F_init`, `f32` and `f64`, plain and control
//!   variates: `MISALLOC_ERROR_WRONG_CONFIG_TYPE`, nothing written, and the
//!   smaller configuration is not read past (the bytes after it would make a
//!   valid configuration of the larger type).
//! * 600 seeded garbage bodies per type behind intact tags: no call returns
//!   `MISALLOC_OK` and leaves `α` off the simplex, non-finite or below the
//!   floor, or gives a non-finite contribution or estimate; a call that
//!   refuses a state changes none of its bytes.

use std::mem::{size_of, MaybeUninit};

use misalloc_ffi::testing::Functions;
use misalloc_ffi::*;

/// The float types, as the tests need them.
trait TestFloat: Copy + Default + PartialEq + std::fmt::Debug {
    /// The machine epsilon.
    const EPSILON: f64;
    fn of(x: f64) -> Self;
    fn wide(self) -> f64;
}

impl TestFloat for f64 {
    const EPSILON: f64 = f64::EPSILON;
    fn of(x: f64) -> Self {
        x
    }
    fn wide(self) -> f64 {
        self
    }
}

impl TestFloat for f32 {
    const EPSILON: f64 = f32::EPSILON as f64;
    #[allow(clippy::cast_possible_truncation)] // test values, rounded on purpose.
    fn of(x: f64) -> Self {
        x as f32
    }
    fn wide(self) -> f64 {
        f64::from(self)
    }
}

/// The C estimate types: value and standard error.
trait CEstimate: Copy + Default {
    fn parts(&self) -> (f64, f64);
}

impl CEstimate for misalloc_estimate_f64 {
    fn parts(&self) -> (f64, f64) {
        (self.value, self.standard_error)
    }
}

impl CEstimate for misalloc_estimate_f32 {
    fn parts(&self) -> (f64, f64) {
        (f64::from(self.value), f64::from(self.standard_error))
    }
}

/// SplitMix64.
fn next(s: &mut u64) -> u64 {
    *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform in `[0, 1)`.
#[allow(clippy::cast_precision_loss)] // 53 bits: exact.
fn uniform(s: &mut u64) -> f64 {
    (next(s) >> 11) as f64 / (1u64 << 53) as f64
}

/// A block's bytes.
fn bytes<B>(b: &MaybeUninit<B>) -> Vec<u8> {
    // SAFETY: the blocks of these tests start zeroed and are written only by
    // the library (a `ptr::write` of the state) and by the test (bytes).
    unsafe { std::slice::from_raw_parts(b.as_ptr().cast::<u8>(), size_of::<B>()).to_vec() }
}

/// Writes `bytes` over a block.
fn set_bytes<B>(b: &mut MaybeUninit<B>, bytes: &[u8]) {
    assert_eq!(bytes.len(), size_of::<B>());
    // SAFETY: our own block, of this size.
    unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), b.as_mut_ptr().cast::<u8>(), bytes.len()) };
}

// ------------------------------------------------------------ configurations

/// `small`'s configuration to `large`'s `_init` and back: `WRONG_CONFIG_TYPE`.
/// The small configuration sits at the start of a buffer whose following
/// bytes are a valid tail of the large one (unit costs), so a library that
/// read past it would initialise the state.
fn mismatched_configs<BS, CS, FS, ES, BL, CL, FL, EL>(
    small: Functions<BS, CS, FS, ES>,
    large: Functions<BL, CL, FL, EL>,
) where
    CS: Copy,
    CL: Copy,
{
    assert!(size_of::<CS>() < size_of::<CL>());
    let mut c_small = MaybeUninit::<CS>::uninit();
    let mut c_large = MaybeUninit::<CL>::uninit();
    // SAFETY: our own memory.
    unsafe {
        assert_eq!(
            (small.config_default)(MISALLOC_STRATEGY_MEQ, c_small.as_mut_ptr()),
            MISALLOC_OK
        );
        assert_eq!(
            (large.config_default)(MISALLOC_STRATEGY_MEQ, c_large.as_mut_ptr()),
            MISALLOC_OK
        );
    }
    let (c_small, c_large) = (bytes(&c_small), bytes(&c_large));
    // The large configuration's bytes with the small one's in front.
    let mut padded = c_large.clone();
    padded[..c_small.len()].copy_from_slice(&c_small);

    let mut block_large = MaybeUninit::<BL>::zeroed();
    let mut block_small = MaybeUninit::<BS>::zeroed();
    let (before_large, before_small) = (bytes(&block_large), bytes(&block_small));
    // SAFETY: our own memory; the buffers are at least as big as the
    // configuration each function reads (`padded` has the large size).
    unsafe {
        // N = 2 configuration to an N = 3 state.
        assert_eq!(
            (large.init)(block_large.as_mut_ptr(), padded.as_ptr().cast()),
            MISALLOC_ERROR_WRONG_CONFIG_TYPE
        );
        // N = 3 configuration to an N = 2 state.
        assert_eq!(
            (small.init)(block_small.as_mut_ptr(), c_large.as_ptr().cast()),
            MISALLOC_ERROR_WRONG_CONFIG_TYPE
        );
    }
    assert_eq!(bytes(&block_large), before_large, "a refused init wrote the block");
    assert_eq!(bytes(&block_small), before_small, "a refused init wrote the block");
    // Each configuration to its own type: fine.
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            (large.init)(block_large.as_mut_ptr(), c_large.as_ptr().cast()),
            MISALLOC_OK
        );
        assert_eq!(
            (small.init)(block_small.as_mut_ptr(), c_small.as_ptr().cast()),
            MISALLOC_OK
        );
    }
}

/// The same `N`, another float type: `WRONG_CONFIG_TYPE` both ways.
fn other_float_config<B1, C1, F1, E1, B2, C2, F2, E2>(a: Functions<B1, C1, F1, E1>, b: Functions<B2, C2, F2, E2>) {
    let mut ca = vec![0u64; size_of::<C1>().max(size_of::<C2>()) / 8 + 1];
    let mut cb = ca.clone();
    let mut block_a = MaybeUninit::<B1>::zeroed();
    let mut block_b = MaybeUninit::<B2>::zeroed();
    // SAFETY: our own memory, big enough for either configuration.
    unsafe {
        assert_eq!(
            (a.config_default)(MISALLOC_STRATEGY_MEQ, ca.as_mut_ptr().cast()),
            MISALLOC_OK
        );
        assert_eq!(
            (b.config_default)(MISALLOC_STRATEGY_MEQ, cb.as_mut_ptr().cast()),
            MISALLOC_OK
        );
        assert_eq!(
            (a.init)(block_a.as_mut_ptr(), cb.as_ptr().cast()),
            MISALLOC_ERROR_WRONG_CONFIG_TYPE
        );
        assert_eq!(
            (b.init)(block_b.as_mut_ptr(), ca.as_ptr().cast()),
            MISALLOC_ERROR_WRONG_CONFIG_TYPE
        );
    }
}

#[test]
fn mismatched_configs_f64() {
    mismatched_configs(misalloc_state2_f64_functions(), misalloc_state3_f64_functions());
    mismatched_configs(misalloc_cv_state2_f64_functions(), misalloc_cv_state3_f64_functions());
    mismatched_configs(misalloc_state2_f64_functions(), misalloc_state8_f64_functions());
    other_float_config(misalloc_state2_f64_functions(), misalloc_state2_f32_functions());
}

#[test]
fn mismatched_configs_f32() {
    mismatched_configs(misalloc_state2_f32_functions(), misalloc_state3_f32_functions());
    mismatched_configs(misalloc_cv_state2_f32_functions(), misalloc_cv_state3_f32_functions());
    mismatched_configs(misalloc_state2_f32_functions(), misalloc_state8_f32_functions());
    other_float_config(misalloc_cv_state3_f32_functions(), misalloc_cv_state3_f64_functions());
}

// ------------------------------------------------------------ garbage bodies

/// A valid state after a few random samples and updates, as bytes.
fn valid_state<const N: usize, F: TestFloat, B, C, E>(
    f: &Functions<B, C, F, E>,
    strategy: u32,
    s: &mut u64,
) -> Vec<u8> {
    let mut config = MaybeUninit::<C>::uninit();
    let mut block = MaybeUninit::<B>::zeroed();
    // SAFETY: our own memory.
    unsafe {
        assert_eq!((f.config_default)(strategy, config.as_mut_ptr()), MISALLOC_OK);
        assert_eq!((f.init)(block.as_mut_ptr(), config.as_ptr()), MISALLOC_OK);
    }
    let samples = next(s) % 64;
    for k in 0..samples {
        let x = uniform(s);
        let pdfs: [F; N] = std::array::from_fn(|i| F::of(1.0 + x * (i as f64)));
        let technique = u32::try_from(next(s) % N as u64).unwrap();
        // SAFETY: a live block, our own arrays.
        unsafe {
            assert_eq!(
                (f.record)(
                    block.as_mut_ptr(),
                    technique,
                    F::of(x * x + 0.1),
                    pdfs.as_ptr(),
                    std::ptr::null_mut()
                ),
                MISALLOC_OK
            );
            if k % 16 == 15 {
                let mut u = 0;
                assert_eq!((f.update)(block.as_mut_ptr(), &mut u), MISALLOC_OK);
            }
        }
    }
    bytes(&block)
}

/// The bytes of a block that may hold an enum discriminant or a flag (a
/// `bool`): those below 8 in every one of many valid states. The test keeps
/// them: another value there is an invalid Rust value (undefined behaviour
/// that no check can undo, and the crate docs say so), not a garbage state
/// the library could detect. The tag (16 bytes) is kept too. Every other
/// byte (floats, counts, padding) is garbage.
fn kept_bytes<const N: usize, F: TestFloat, B, C, E>(f: &Functions<B, C, F, E>, s: &mut u64) -> Vec<bool> {
    let mut kept = vec![true; size_of::<B>()];
    for round in 0..64 {
        let strategy = u32::try_from(round % 8).unwrap();
        for (k, b) in kept.iter_mut().zip(valid_state::<N, F, B, C, E>(f, strategy, s)) {
            *k &= b < 8;
        }
    }
    for k in kept.iter_mut().take(16) {
        *k = true;
    }
    kept
}

/// A float the garbage is likely to hold.
fn garbage_float(s: &mut u64) -> f64 {
    match next(s) % 10 {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => -1.0,
        4 => 1e300,
        5 => 0.75,
        6 => -0.0,
        7 => 1e-310,
        _ => f64::from_bits(next(s)),
    }
}

/// `state`'s bytes with garbage behind the tag: every byte but the kept ones
/// random, or a few float-sized words set to NaN, ±∞, a negative, a huge or
/// a plausible value, or one byte flipped.
fn garbage<F: TestFloat>(state: &[u8], kept: &[bool], s: &mut u64) -> Vec<u8> {
    let mut out = state.to_vec();
    let width = size_of::<F>();
    match next(s) % 3 {
        0 => {
            for (b, &k) in out.iter_mut().zip(kept) {
                if !k {
                    *b = next(s).to_le_bytes()[0];
                }
            }
        }
        1 => {
            for _ in 0..1 + next(s) % 4 {
                let words = (state.len() - 16) / width;
                let at = 16 + usize::try_from(next(s) % words as u64).unwrap() * width;
                let value = garbage_float(s);
                let raw = if width == 8 {
                    value.to_le_bytes().to_vec()
                } else {
                    #[allow(clippy::cast_possible_truncation)]
                    (value as f32).to_le_bytes().to_vec()
                };
                for (i, r) in raw.iter().enumerate() {
                    if !kept[at + i] {
                        out[at + i] = *r;
                    }
                }
            }
        }
        _ => {
            let free: Vec<usize> = (0..kept.len()).filter(|&i| !kept[i]).collect();
            let at = free[usize::try_from(next(s) % free.len() as u64).unwrap()];
            out[at] ^= 1 << (next(s) % 8);
        }
    }
    out
}

/// What the tests count over the trials.
#[derive(Debug, Default)]
struct Tally {
    /// Garbage states: some call was refused with `CORRUPT_STATE`.
    refused: usize,
    /// Garbage states every call accepted (with finite, valid results).
    accepted: usize,
}

/// `α` read through the C API: `OK` with a valid `α`, or a refusal. Panics
/// on `OK` with `α` non-finite, negative, below the floor or off the simplex.
fn checked_alpha<const N: usize, F: TestFloat, B, C, E>(f: &Functions<B, C, F, E>, block: *const B, floor: f64) -> i32 {
    let mut alpha = [F::default(); N];
    // SAFETY: a block of this type, our own output.
    let status = unsafe { (f.alpha)(block, alpha.as_mut_ptr()) };
    if status == MISALLOC_OK {
        let tolerance = 4.0 * N as f64 * F::EPSILON;
        let sum: f64 = alpha.iter().map(|a| a.wide()).sum();
        assert!(
            alpha.iter().all(|a| a.wide().is_finite() && a.wide() >= floor) && (sum - 1.0).abs() <= 2.0 * tolerance,
            "OK with α = {alpha:?}"
        );
    }
    status
}

/// One garbage state through every function: no `OK` with a bad result, no
/// byte changed by a refusal.
fn one_trial<const N: usize, F: TestFloat, B, C, E: CEstimate>(
    f: &Functions<B, C, F, E>,
    body: &[u8],
    floor: f64,
    s: &mut u64,
) -> bool {
    let mut block = MaybeUninit::<B>::zeroed();
    set_bytes(&mut block, body);
    let mut refused = false;
    let mut note = |status: i32, before: &[u8], after: &[u8]| {
        if status != MISALLOC_OK {
            assert_eq!(before, after, "a refused call (status {status}) changed the block");
        }
        if status == MISALLOC_ERROR_CORRUPT_STATE {
            refused = true;
        }
    };
    for _ in 0..4 {
        let p = block.as_mut_ptr();
        let before = bytes(&block);
        let status = checked_alpha::<N, F, B, C, E>(f, p, floor);
        note(status, &before, &bytes(&block));

        let x = uniform(s);
        let pdfs: [F; N] = std::array::from_fn(|i| F::of(1.0 + x * (i as f64)));
        let technique = u32::try_from(next(s) % N as u64).unwrap();
        let mut contribution = F::default();
        // SAFETY: a block of this type, our own arrays and outputs.
        let status = unsafe { (f.record)(p, technique, F::of(x + 0.1), pdfs.as_ptr(), &mut contribution) };
        assert!(
            status != MISALLOC_OK || contribution.wide().is_finite(),
            "record OK with contribution {contribution:?}"
        );
        note(status, &before, &bytes(&block));
        let status = checked_alpha::<N, F, B, C, E>(f, p, floor);
        note(status, &before, &bytes(&block));

        let before = bytes(&block);
        let mut e = E::default();
        // SAFETY: as above.
        let status = unsafe { (f.estimate)(p, &mut e) };
        let (value, se) = e.parts();
        assert!(
            status != MISALLOC_OK || (value.is_finite() && !se.is_nan()),
            "estimate OK with ({value}, {se})"
        );
        note(status, &before, &bytes(&block));

        let before = bytes(&block);
        let mut u = 0;
        // SAFETY: as above.
        let status = unsafe { (f.update)(p, &mut u) };
        note(status, &before, &bytes(&block));
        let status = checked_alpha::<N, F, B, C, E>(f, p, floor);
        note(status, &before, &bytes(&block));

        let before = bytes(&block);
        let mut i = 0;
        // SAFETY: as above.
        let status = unsafe { (f.select)(p, F::of(uniform(s)), &mut i) };
        assert!(status != MISALLOC_OK || (i as usize) < N, "select OK with {i}");
        note(status, &before, &bytes(&block));

        let before = bytes(&block);
        // SAFETY: as above; merging a state with itself is allowed.
        let status = unsafe { (f.merge)(p, p) };
        note(status, &before, &bytes(&block));

        let before = bytes(&block);
        let mut forked = MaybeUninit::<B>::zeroed();
        // SAFETY: as above.
        let status = unsafe { (f.fork)(p, forked.as_mut_ptr()) };
        note(status, &before, &bytes(&block));
        if status == MISALLOC_OK {
            checked_alpha::<N, F, B, C, E>(f, forked.as_ptr(), floor);
        }

        let before = bytes(&block);
        let mut e = E::default();
        // SAFETY: as above.
        let status = unsafe { (f.take_estimate)(p, &mut e) };
        let (value, se) = e.parts();
        assert!(
            status != MISALLOC_OK || (value.is_finite() && !se.is_nan()),
            "take_estimate OK with ({value}, {se})"
        );
        note(status, &before, &bytes(&block));
    }
    refused
}

/// 600 garbage bodies behind intact tags, for one state type of `N = 3`.
fn garbage_bodies<const N: usize, F: TestFloat, B, C, E: CEstimate>(f: Functions<B, C, F, E>, seed: u64) -> Tally {
    let mut s = seed;
    let kept = kept_bytes::<N, F, B, C, E>(&f, &mut s);
    assert!(
        kept.iter().filter(|&&k| !k).count() > size_of::<B>() / 2,
        "too few garbage bytes"
    );
    let mut tally = Tally::default();
    for trial in 0..600 {
        let strategy = u32::try_from(trial % 8).unwrap();
        let state = valid_state::<N, F, B, C, E>(&f, strategy, &mut s);
        let body = garbage::<F>(&state, &kept, &mut s);
        // α ≥ 0 (the garbage may hold another valid floor, which the library
        // checks α against).
        if one_trial::<N, F, B, C, E>(&f, &body, 0.0, &mut s) {
            tally.refused += 1;
        } else {
            tally.accepted += 1;
        }
    }
    println!("{tally:?}");
    // Most bodies are refused (a few flipped bits land where no check can tell).
    assert!(tally.refused > 300, "{tally:?}");
    tally
}

#[test]
fn garbage_bodies_are_refused_f64() {
    garbage_bodies::<3, f64, _, _, _>(misalloc_state3_f64_functions(), 1);
    garbage_bodies::<3, f64, _, _, _>(misalloc_cv_state3_f64_functions(), 2);
}

#[test]
fn garbage_bodies_are_refused_f32() {
    garbage_bodies::<3, f32, _, _, _>(misalloc_state3_f32_functions(), 3);
    garbage_bodies::<3, f32, _, _, _>(misalloc_cv_state3_f32_functions(), 4);
}
