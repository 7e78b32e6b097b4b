//! Target `c_api`: the C API of `misalloc-ffi`, through its extern functions,
//! on every state type of the header.
//!
//! The input is raw bytes: the first picks one of the 16 state types, the
//! rest is a stream of operations with their arguments (a missing byte reads
//! as 0). Floats come as a tag byte and either raw bits (NaN, ±∞, subnormals,
//! anything) or a plausible value. The operations: `init` from an arbitrary
//! configuration (bad strategy codes, warm-ups, floors and costs), `record`
//! and `learn` (any technique index, any floats), `update`, `select` and
//! `select_u64`, both budgets, `estimate` and `take_estimate`, `fork`,
//! `merge` (a fork into the main state, the main state into itself),
//! `release`; and calls with null pointers, with the state block misaligned,
//! with garbage blocks from the input, with a block of another type, with a
//! released block, `init` with a broken configuration tag or a configuration
//! of another type (`f32`, `f64`, another `N`), and every function on a copy
//! of the state whose body bytes (behind the intact tag) the input overwrote.
//!
//! Asserted: no crash; every status code is the documented one; a live state
//! gives the same codes and the same bits as a `SampleAllocator` fed the same
//! calls (the Rust API is the oracle); a call that fails writes nothing and
//! leaves every byte of the block as it was. A garbage block whose first 16
//! bytes happen to form a valid tag is the case the C API documents it
//! cannot catch: the harness breaks its magic number before the call. A
//! corrupted body: every call that returns `OK` gives a valid result (`α`
//! on the simplex, finite estimates), every refusal leaves the bytes as
//! they were.

use std::mem::{size_of, MaybeUninit};

use misalloc::{Config, ControlVariates, Error, Estimator, Float, RunningMoments, SampleAllocator, Strategy, Warmup};
use misalloc_ffi::testing::Functions;
use misalloc_ffi::*;

/// The input: raw bytes (libFuzzer's own).
#[derive(Debug, Clone, PartialEq)]
pub struct CApiInput(pub Vec<u8>);

impl<'a> arbitrary::Arbitrary<'a> for CApiInput {
    fn arbitrary(u: &mut arbitrary::Unstructured<'a>) -> arbitrary::Result<Self> {
        Ok(CApiInput(u.bytes(u.len())?.to_vec()))
    }
    fn arbitrary_take_rest(u: arbitrary::Unstructured<'a>) -> arbitrary::Result<Self> {
        Ok(CApiInput(u.take_rest().to_vec()))
    }
}

impl CApiInput {
    /// Its bytes (the seeds' encoding).
    pub fn encode(&self) -> Vec<u8> {
        self.0.clone()
    }
}

/// Reads the input; past its end, zeros.
pub struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    fn u64(&mut self) -> u64 {
        u64::from(self.u32()) | (u64::from(self.u32()) << 32)
    }
    fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// The float types, for the harness.
pub trait CFloat: Float + core::fmt::Debug {
    /// Raw bits from the input.
    fn raw(r: &mut Reader<'_>) -> Self;
    /// `k / 4096`.
    fn small(k: u16) -> Self;
    /// The bits, widened.
    fn bits(self) -> u64;
    /// The value as an `f64` (exact).
    fn wide(self) -> f64;
    /// Its machine epsilon.
    const EPS: f64;
}

impl CFloat for f64 {
    fn raw(r: &mut Reader<'_>) -> Self {
        f64::from_bits(r.u64())
    }
    fn small(k: u16) -> Self {
        f64::from(k) / 4096.0
    }
    fn bits(self) -> u64 {
        self.to_bits()
    }
    fn wide(self) -> f64 {
        self
    }
    const EPS: f64 = f64::EPSILON;
}

impl CFloat for f32 {
    fn raw(r: &mut Reader<'_>) -> Self {
        f32::from_bits(r.u32())
    }
    fn small(k: u16) -> Self {
        f32::from(k) / 4096.0
    }
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }
    fn wide(self) -> f64 {
        f64::from(self)
    }
    const EPS: f64 = f32::EPSILON as f64;
}

/// A float: raw bits one time in four, else a value in `[0, 16)`.
fn float<F: CFloat>(r: &mut Reader<'_>) -> F {
    if r.u8().is_multiple_of(4) {
        F::raw(r)
    } else {
        F::small(r.u16())
    }
}

/// The C estimates, for the harness.
pub trait CEstimate: Copy + Default {
    /// Value, standard error (bits) and samples.
    fn parts(&self) -> (u64, u64, u64);
    /// Value and standard error.
    fn values(&self) -> (f64, f64);
}

impl CEstimate for misalloc_estimate_f64 {
    fn parts(&self) -> (u64, u64, u64) {
        (self.value.to_bits(), self.standard_error.to_bits(), self.samples)
    }
    fn values(&self) -> (f64, f64) {
        (self.value, self.standard_error)
    }
}

impl CEstimate for misalloc_estimate_f32 {
    fn parts(&self) -> (u64, u64, u64) {
        (
            u64::from(self.value.to_bits()),
            u64::from(self.standard_error.to_bits()),
            self.samples,
        )
    }
    fn values(&self) -> (f64, f64) {
        (f64::from(self.value), f64::from(self.standard_error))
    }
}

/// The layout of every generated `misalloc_configN_F` (asserted there).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct CConfig<const N: usize, F> {
    magic: u32,
    kind: u32,
    strategy: u32,
    warmup: u32,
    floor: F,
    costs: [F; N],
}

fn code<T>(r: &Result<T, Error>) -> i32 {
    match r {
        Ok(_) => MISALLOC_OK,
        Err(e) => status_of(*e),
    }
}

/// A block-sized buffer aligned to 8 with room for a misaligned copy.
struct Buffer(Vec<u64>);

impl Buffer {
    fn new(size: usize) -> Self {
        Buffer(vec![0; size / 8 + 2])
    }
    fn at<B>(&mut self, offset: usize) -> *mut B {
        self.0.as_mut_ptr().cast::<u8>().wrapping_add(offset).cast()
    }
    fn bytes(&mut self, size: usize) -> Vec<u8> {
        // SAFETY: the buffer holds `size + 16` initialised bytes.
        unsafe { std::slice::from_raw_parts(self.at::<u8>(0), size).to_vec() }
    }
}

/// A generator that returns one number.
struct One(u64);

impl rand_core::TryRng for One {
    type Error = core::convert::Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        Ok(self.0 as u32)
    }
    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        Ok(self.0)
    }
    fn try_fill_bytes(&mut self, _: &mut [u8]) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// Whether bytes could be a tag the library accepts (magic "MISA" and a
/// check word that fits): such garbage is the documented blind spot.
fn looks_tagged(bytes: &[u8]) -> bool {
    bytes.get(..4) == Some(&0x4D49_5341u32.to_le_bytes()[..])
}

/// Every pointer-taking function on `block`, expecting `want` from each and
/// no output written.
fn all_refuse<const N: usize, F: CFloat, B, Est: CEstimate>(
    f: &Functions<B, CConfig<N, F>, F, Est>,
    block: *mut B,
    want: i32,
) {
    let pdfs = [F::ONE; N];
    let mut out_f = [F::ZERO; N];
    let mut out_u = [0u32; N];
    let mut out_n = [0u64; N];
    let mut e = Est::default();
    let mut u = 0;
    let mut fork = MaybeUninit::<B>::zeroed();
    // SAFETY: `block` is null or points to at least the block's size of
    // readable and writable bytes (a buffer of the harness's).
    unsafe {
        assert_eq!((f.record)(block, 0, F::ONE, pdfs.as_ptr(), std::ptr::null_mut()), want);
        assert_eq!((f.learn)(block, 0, F::ONE, pdfs.as_ptr()), want);
        assert_eq!((f.update)(block, &mut u), want);
        assert_eq!((f.select)(block, F::ZERO, &mut u), want);
        assert_eq!((f.select_u64)(block, 0, &mut u), want);
        assert_eq!((f.sample_budget)(block, 10, 0, out_u.as_mut_ptr()), want);
        assert_eq!((f.cost_budget)(block, F::ONE, out_u.as_mut_ptr()), want);
        assert_eq!((f.estimate)(block, &mut e), want);
        assert_eq!((f.take_estimate)(block, &mut e), want);
        assert_eq!((f.merge)(block, block), want);
        assert_eq!((f.fork)(block, fork.as_mut_ptr()), want);
        assert_eq!((f.alpha)(block, out_f.as_mut_ptr()), want);
        assert_eq!((f.samples)(block, out_n.as_mut_ptr()), want);
        assert_eq!((f.release)(block), want);
    }
    assert_eq!(u, 0);
    assert_eq!(out_u, [0; N]);
    assert_eq!(out_n, [0; N]);
    assert_eq!(e.parts(), Est::default().parts());
    // SAFETY: zeroed bytes.
    let fork_bytes = unsafe { std::slice::from_raw_parts(fork.as_ptr().cast::<u8>(), size_of::<B>()) };
    assert!(fork_bytes.iter().all(|&b| b == 0), "fork written on error");
}

/// Every function on a block whose body may be corrupt: a call that returns
/// `OK` gives valid results (`α` finite, non-negative and on the simplex; a
/// finite contribution and estimate), one that fails changes no byte.
fn corrupt_calls<const N: usize, F: CFloat, B, Est: CEstimate>(
    f: &Functions<B, CConfig<N, F>, F, Est>,
    block: *mut B,
    r: &mut Reader<'_>,
) {
    let size = f.size;
    // SAFETY: `block` points to `size` bytes of the harness's scratch buffer.
    let snapshot = || unsafe { std::slice::from_raw_parts(block.cast::<u8>(), size).to_vec() };
    let alpha_ok = || {
        let mut alpha = [F::ZERO; N];
        // SAFETY: as above; `N` outputs.
        if unsafe { (f.alpha)(block, alpha.as_mut_ptr()) } == MISALLOC_OK {
            let sum: f64 = alpha.iter().map(|a| a.wide()).sum();
            assert!(
                alpha.iter().all(|a| a.wide().is_finite() && a.wide() >= 0.0)
                    && (sum - 1.0).abs() <= 8.0 * N as f64 * F::EPS,
                "OK with α = {alpha:?}"
            );
        }
    };
    for _ in 0..4 {
        let before = snapshot();
        alpha_ok();
        let pdfs: [F; N] = core::array::from_fn(|_| F::ONE + F::small(u16::from(r.u8())));
        let mut contribution = F::ZERO;
        let mut e = Est::default();
        let mut u = 0;
        let op = r.u8() % 6;
        // SAFETY: as above; our own outputs.
        let status = unsafe {
            match op {
                0 => (f.record)(
                    block,
                    u32::from(r.u8()) % N as u32,
                    F::ONE,
                    pdfs.as_ptr(),
                    &mut contribution,
                ),
                1 => (f.update)(block, &mut u),
                2 => (f.estimate)(block, &mut e),
                3 => (f.take_estimate)(block, &mut e),
                4 => (f.merge)(block, block),
                _ => (f.select)(block, F::small(u16::from(r.u8()) * 16), &mut u),
            }
        };
        if status == MISALLOC_OK {
            let (value, se) = e.values();
            assert!(contribution.wide().is_finite(), "record OK with {contribution:?}");
            assert!(value.is_finite() && !se.is_nan(), "estimate OK with ({value}, {se})");
            assert!(op != 5 || (u as usize) < N, "select OK with {u}");
        } else {
            assert_eq!(before, snapshot(), "a refused call ({status}) changed the block");
        }
        alpha_ok();
    }
}

/// One state type driven by the input, against its Rust twin.
#[allow(clippy::too_many_lines)]
fn drive<const N: usize, F: CFloat, E: Estimator<N, F>, B, Est: CEstimate>(
    f: Functions<B, CConfig<N, F>, F, Est>,
    wrong: (*mut u8, i32),
    r: &mut Reader<'_>,
) {
    let size = f.size;
    let mut main = Buffer::new(size);
    let mut worker = Buffer::new(size);
    let mut scratch = Buffer::new(size);
    let block = main.at::<B>(0);
    let wblock = worker.at::<B>(0);
    let mut rust: Option<SampleAllocator<N, F, E>> = None;
    let mut rust_worker: Option<SampleAllocator<N, F, E>> = None;
    // This type's configuration tag, as `_default` writes it.
    let tag = {
        let mut c = MaybeUninit::<CConfig<N, F>>::uninit();
        // SAFETY: our own memory.
        assert_eq!(unsafe { (f.config_default)(0, c.as_mut_ptr()) }, MISALLOC_OK);
        // SAFETY: written by `config_default`.
        let c = unsafe { c.assume_init() };
        [c.magic, c.kind]
    };
    let mut ops = 0;
    while !r.is_empty() && ops < 512 {
        ops += 1;
        let before = main.bytes(size);
        let op = r.u8() % 17;
        let status = match op {
            0 => {
                // init from an arbitrary configuration (the oracle: Rust's checks, in the C API's order)
                let mut config = CConfig::<N, F> {
                    magic: tag[0],
                    kind: tag[1],
                    strategy: u32::from(r.u8() % 10),
                    warmup: u32::from(r.u8()),
                    floor: float(r),
                    costs: [F::ONE; N],
                };
                for c in &mut config.costs {
                    if r.u8().is_multiple_of(8) {
                        *c = float(r);
                    }
                }
                if r.u8().is_multiple_of(16) {
                    config.warmup = r.u32();
                }
                // Now and then a broken tag: checked before anything else.
                match r.u8() % 32 {
                    0 => config.magic ^= 1 << (r.u8() % 32),
                    1 => config.kind ^= 1 << (r.u8() % 32),
                    _ => {}
                }
                let want = match Strategy::ALL.get(config.strategy as usize) {
                    _ if config.magic != tag[0] => Err(MISALLOC_ERROR_NOT_A_CONFIG),
                    _ if config.kind != tag[1] => Err(MISALLOC_ERROR_WRONG_CONFIG_TYPE),
                    None => Err(MISALLOC_ERROR_INVALID_STRATEGY),
                    Some(&s) => match Warmup::try_from(u64::from(config.warmup)) {
                        Err(e) => Err(status_of(e)),
                        Ok(w) => SampleAllocator::<N, F, E>::with_estimator(
                            Config::new(s)
                                .with_costs(config.costs)
                                .with_floor(config.floor)
                                .with_warmup(w),
                        )
                        .map_err(status_of),
                    },
                };
                // SAFETY: our buffer, our configuration.
                let got = unsafe { (f.init)(block, &config) };
                match want {
                    Ok(s) => {
                        assert_eq!(got, MISALLOC_OK);
                        rust_worker = Some(s.fork());
                        rust = Some(s);
                        // SAFETY: a live block, our buffer.
                        assert_eq!(unsafe { (f.fork)(block, wblock) }, MISALLOC_OK);
                    }
                    Err(w) => assert_eq!(got, w),
                }
                got
            }
            1..=4 => {
                let technique = match r.u8() % 8 {
                    0 => r.u32(),
                    k => u32::from(k - 1) % (N as u32 + 1),
                };
                let fx: F = float(r);
                let mut pdfs = [F::ZERO; N];
                for p in &mut pdfs {
                    *p = float(r);
                }
                let to_worker = op == 4;
                let (b, model) = if to_worker {
                    (wblock, &mut rust_worker)
                } else {
                    (block, &mut rust)
                };
                let mut c = sentinel::<F>();
                let got = if op == 3 {
                    // SAFETY: our buffer, `N` pdfs.
                    unsafe { (f.learn)(b, technique, fx, pdfs.as_ptr()) }
                } else {
                    // SAFETY: our buffer, `N` pdfs, our output.
                    unsafe { (f.record)(b, technique, fx, pdfs.as_ptr(), &mut c) }
                };
                match model {
                    // never initialised, or (the worker) released
                    None => assert!(got == MISALLOC_ERROR_NOT_A_STATE || got == MISALLOC_ERROR_RELEASED_STATE),
                    Some(m) => {
                        let t = technique as usize;
                        if op == 3 {
                            assert_eq!(got, code(&m.learn(t, fx, &pdfs)));
                        } else {
                            let want = m.record(t, fx, &pdfs);
                            assert_eq!(got, code(&want));
                            let written = want.map_or(sentinel::<F>(), |w| w);
                            assert_eq!(c.bits(), written.bits());
                        }
                    }
                }
                if to_worker {
                    continue;
                }
                got
            }
            5 => {
                let mut u = 99;
                // SAFETY: our buffer, our output.
                let got = unsafe { (f.update)(block, &mut u) };
                match &mut rust {
                    None => assert_eq!(got, MISALLOC_ERROR_NOT_A_STATE),
                    Some(m) => {
                        assert_eq!(got, MISALLOC_OK);
                        assert_eq!(u, m.update() as u32);
                    }
                }
                got
            }
            6 => {
                let u: F = float(r);
                let bits = r.u64();
                let (mut a, mut b) = (99, 99);
                // SAFETY: our buffer, our outputs.
                let (ga, gb) = unsafe { ((f.select)(block, u, &mut a), (f.select_u64)(block, bits, &mut b)) };
                match &rust {
                    None => assert_eq!((ga, gb), (MISALLOC_ERROR_NOT_A_STATE, MISALLOC_ERROR_NOT_A_STATE)),
                    Some(m) => {
                        assert_eq!((ga, gb), (MISALLOC_OK, MISALLOC_OK));
                        assert_eq!(a as usize, m.select(u));
                        assert_eq!(b as usize, m.select_rng(&mut One(bits)));
                    }
                }
                ga
            }
            7 => {
                let (budget, min) = (r.u32(), r.u32() % 64);
                let cost: F = float(r);
                let mut counts = [7u32; N];
                let mut cost_counts = [7u32; N];
                // SAFETY: our buffer, `N` outputs each.
                let (gs, gc) = unsafe {
                    (
                        (f.sample_budget)(block, budget % 100_000, min, counts.as_mut_ptr()),
                        (f.cost_budget)(block, cost, cost_counts.as_mut_ptr()),
                    )
                };
                match &rust {
                    None => assert_eq!((gs, gc), (MISALLOC_ERROR_NOT_A_STATE, MISALLOC_ERROR_NOT_A_STATE)),
                    Some(m) => {
                        assert_eq!(gs, MISALLOC_OK);
                        assert_eq!(counts, m.sample_budget(budget % 100_000, min));
                        let want = m.cost_budget(cost);
                        assert_eq!(gc, code(&want));
                        assert_eq!(cost_counts, want.unwrap_or([7; N]));
                    }
                }
                gc
            }
            8 => {
                let take = r.u8().is_multiple_of(4);
                let mut e = Est::default();
                // SAFETY: our buffer, our output.
                let got = unsafe {
                    if take {
                        (f.take_estimate)(block, &mut e)
                    } else {
                        (f.estimate)(block, &mut e)
                    }
                };
                match &mut rust {
                    None => assert_eq!(got, MISALLOC_ERROR_NOT_A_STATE),
                    Some(m) => match m.estimate() {
                        None => {
                            assert_eq!(got, MISALLOC_ERROR_NO_ESTIMATE);
                            assert_eq!(e.parts(), Est::default().parts());
                        }
                        Some(want) => {
                            assert_eq!(got, MISALLOC_OK);
                            assert_eq!(e.parts(), (want.value.bits(), want.standard_error.bits(), want.samples));
                            if take {
                                m.take_estimate();
                            }
                        }
                    },
                }
                got
            }
            9 => {
                // merge: the worker into main, or main into itself
                let itself = r.u8().is_multiple_of(4);
                let other = if itself {
                    block.cast_const()
                } else {
                    wblock.cast_const()
                };
                // SAFETY: our buffers.
                let got = unsafe { (f.merge)(block, other) };
                let other_model = if itself { rust.clone() } else { rust_worker.clone() };
                match (&mut rust, other_model) {
                    (Some(m), Some(o)) => assert_eq!(got, code(&m.merge(&o))),
                    (None, _) => assert_eq!(got, MISALLOC_ERROR_NOT_A_STATE),
                    (Some(_), None) => {
                        assert!(got == MISALLOC_ERROR_NOT_A_STATE || got == MISALLOC_ERROR_RELEASED_STATE)
                    }
                }
                got
            }
            10 => {
                // fork main into the worker (or release the worker)
                if r.u8().is_multiple_of(2) {
                    // SAFETY: our buffers.
                    let got = unsafe { (f.fork)(block, wblock) };
                    match &rust {
                        None => assert_eq!(got, MISALLOC_ERROR_NOT_A_STATE),
                        Some(m) => {
                            assert_eq!(got, MISALLOC_OK);
                            rust_worker = Some(m.fork());
                        }
                    }
                } else if rust_worker.is_some() {
                    // SAFETY: our buffer.
                    assert_eq!(unsafe { (f.release)(wblock) }, MISALLOC_OK);
                    all_refuse(&f, wblock, MISALLOC_ERROR_RELEASED_STATE);
                    rust_worker = None;
                }
                MISALLOC_OK
            }
            11 => {
                // null pointers, everywhere
                all_refuse(&f, std::ptr::null_mut(), MISALLOC_ERROR_NULL_POINTER);
                // SAFETY: our buffer; null outputs and inputs.
                unsafe {
                    let n = MISALLOC_ERROR_NULL_POINTER;
                    assert_eq!((f.select)(block, F::ZERO, std::ptr::null_mut()), n);
                    assert_eq!((f.alpha)(block, std::ptr::null_mut()), n);
                    assert_eq!((f.estimate)(block, std::ptr::null_mut()), n);
                    assert_eq!((f.record)(block, 0, F::ONE, std::ptr::null(), std::ptr::null_mut()), n);
                    assert_eq!((f.merge)(block, std::ptr::null()), n);
                    assert_eq!((f.init)(block, std::ptr::null()), n);
                    assert_eq!((f.config_default)(0, std::ptr::null_mut()), n);
                }
                MISALLOC_NULL_CHECKED
            }
            12 => {
                // the main block, misaligned: a copy at an odd offset
                let offset = 1 + usize::from(r.u8() % 7);
                let bytes = main.bytes(size);
                let p = scratch.at::<u8>(offset);
                // SAFETY: the scratch buffer holds size + 16 bytes.
                unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), p, size) };
                all_refuse(&f, p.cast(), MISALLOC_ERROR_MISALIGNED_STATE);
                MISALLOC_NULL_CHECKED
            }
            13 => {
                // a garbage block from the input
                let p = scratch.at::<u8>(0);
                for k in 0..size {
                    // SAFETY: within the scratch buffer.
                    unsafe { *p.add(k) = r.u8() };
                }
                let head = scratch.bytes(16);
                if looks_tagged(&head) {
                    // SAFETY: within the scratch buffer: the documented blind spot, avoided.
                    unsafe { *p ^= 0xFF };
                }
                all_refuse(&f, p.cast(), MISALLOC_ERROR_NOT_A_STATE);
                MISALLOC_NULL_CHECKED
            }
            15 => {
                // a configuration of another type (through a cast), in a
                // buffer big enough for any: refused on its tag
                let mut buffer = [0u64; 16];
                let which = r.u8() % 4;
                let c = buffer.as_mut_ptr();
                // SAFETY: our buffer, big enough for every configuration type.
                let other_n = unsafe {
                    match which {
                        0 => (misalloc_config2_f64_default(0, c.cast()), 2, 64),
                        1 => (misalloc_config3_f64_default(0, c.cast()), 3, 64),
                        2 => (misalloc_config2_f32_default(0, c.cast()), 2, 32),
                        _ => (misalloc_config8_f32_default(0, c.cast()), 8, 32),
                    }
                };
                assert_eq!(other_n.0, MISALLOC_OK);
                let same = other_n.1 == N && other_n.2 == 8 * size_of::<F>();
                let p = scratch.at::<B>(0);
                // SAFETY: our scratch buffer and configuration buffer.
                let got = unsafe { (f.init)(p, c.cast()) };
                assert_eq!(
                    got,
                    if same {
                        MISALLOC_OK
                    } else {
                        MISALLOC_ERROR_WRONG_CONFIG_TYPE
                    }
                );
                MISALLOC_NULL_CHECKED
            }
            16 => {
                // the main block with its body corrupted behind the intact
                // tag: only bytes of 8 and up (never an enum or flag byte of
                // a valid state, all below 8: another value there is an
                // invalid Rust value, which no check can see)
                let bytes = main.bytes(size);
                let p = scratch.at::<u8>(0);
                // SAFETY: the scratch buffer holds size + 16 bytes.
                unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), p, size) };
                for _ in 0..1 + r.u8() % 8 {
                    let at = 16 + usize::from(r.u16()) % (size - 16);
                    let width = size_of::<F>();
                    let at = at - at % width;
                    let value = float::<F>(r).bits().to_le_bytes();
                    for (k, &v) in value.iter().enumerate().take(width) {
                        // SAFETY: within the scratch buffer (`at + width ≤ size`).
                        unsafe {
                            if *p.add(at + k) >= 8 {
                                *p.add(at + k) = v;
                            }
                        }
                    }
                }
                corrupt_calls(&f, p.cast(), r);
                MISALLOC_NULL_CHECKED
            }
            _ => {
                // a block of another type
                let (other, want) = wrong;
                all_refuse(&f, other.cast(), want);
                MISALLOC_NULL_CHECKED
            }
        };
        if status != MISALLOC_OK {
            assert_eq!(
                before,
                main.bytes(size),
                "op {op} failed ({status}) and changed the block"
            );
        }
        if let Some(m) = &rust {
            let mut alpha = [F::ZERO; N];
            let mut samples = [0u64; N];
            // SAFETY: a live block, `N` outputs.
            unsafe {
                assert_eq!((f.alpha)(block, alpha.as_mut_ptr()), MISALLOC_OK);
                assert_eq!((f.samples)(block, samples.as_mut_ptr()), MISALLOC_OK);
            }
            assert_eq!(alpha.map(CFloat::bits), m.alpha().map(CFloat::bits));
            assert_eq!(samples, m.samples());
        }
    }
}

/// Not a status: the operation checked its own codes.
const MISALLOC_NULL_CHECKED: i32 = -1_000;

/// −7, the value an output holds until a call writes it.
fn sentinel<F: CFloat>() -> F {
    F::ZERO - F::small(7 * 4096)
}

macro_rules! dispatch {
    ($r:expr, $wrong:expr, $pick:expr; $( $k:literal => $block:ident, $functions:ident, $n:literal, $f:ty, $e:ty; )*) => {
        match $pick {
            $(
                $k => {
                    // SAFETY of the transmute: `CConfig<N, F>` has the layout of
                    // the generated configuration (asserted in misalloc-ffi's
                    // generated.rs); the tables differ only in that pointee type.
                    let f: Functions<$block, CConfig<$n, $f>, $f, <$f as Estimates>::Estimate> = unsafe { std::mem::transmute($functions()) };
                    drive::<$n, $f, $e, _, _>(f, $wrong($k), $r)
                }
            )*
            _ => unreachable!(),
        }
    };
}

/// The C estimate type of each float type.
trait Estimates {
    type Estimate: CEstimate;
}
impl Estimates for f64 {
    type Estimate = misalloc_estimate_f64;
}
impl Estimates for f32 {
    type Estimate = misalloc_estimate_f32;
}

/// The target's body.
pub fn run(input: &CApiInput) {
    let mut r = Reader(&input.0);
    let pick = r.u8() % 16;
    // A block of another type for the wrong-type calls: a live
    // `misalloc_state8_f64` (for the type itself, a `misalloc_cv_state2_f32`).
    let mut other = Buffer::new(MISALLOC_STATE8_F64_SIZE);
    let mut c8 = MaybeUninit::<misalloc_config8_f64>::uninit();
    let mut c2 = MaybeUninit::<misalloc_config2_f32>::uninit();
    // SAFETY: our buffers, big and aligned enough for either type.
    unsafe {
        if pick == 3 {
            assert_eq!(
                misalloc_config2_f32_default(MISALLOC_STRATEGY_MEQ, c2.as_mut_ptr()),
                MISALLOC_OK
            );
            assert_eq!(misalloc_cv_state2_f32_init(other.at(0), c2.as_ptr()), MISALLOC_OK);
        } else {
            assert_eq!(
                misalloc_config8_f64_default(MISALLOC_STRATEGY_MEQ, c8.as_mut_ptr()),
                MISALLOC_OK
            );
            assert_eq!(misalloc_state8_f64_init(other.at(0), c8.as_ptr()), MISALLOC_OK);
        }
    }
    let other_ptr = other.at::<u8>(0);
    let wrong = |_k: u8| (other_ptr, MISALLOC_ERROR_WRONG_STATE_TYPE);
    dispatch!(&mut r, wrong, pick;
        0 => misalloc_state2_f64, misalloc_state2_f64_functions, 2, f64, RunningMoments<f64>;
        1 => misalloc_state3_f64, misalloc_state3_f64_functions, 3, f64, RunningMoments<f64>;
        2 => misalloc_state4_f64, misalloc_state4_f64_functions, 4, f64, RunningMoments<f64>;
        3 => misalloc_state8_f64, misalloc_state8_f64_functions, 8, f64, RunningMoments<f64>;
        4 => misalloc_cv_state2_f64, misalloc_cv_state2_f64_functions, 2, f64, ControlVariates<2, f64>;
        5 => misalloc_cv_state3_f64, misalloc_cv_state3_f64_functions, 3, f64, ControlVariates<3, f64>;
        6 => misalloc_cv_state4_f64, misalloc_cv_state4_f64_functions, 4, f64, ControlVariates<4, f64>;
        7 => misalloc_cv_state8_f64, misalloc_cv_state8_f64_functions, 8, f64, ControlVariates<8, f64>;
        8 => misalloc_state2_f32, misalloc_state2_f32_functions, 2, f32, RunningMoments<f32>;
        9 => misalloc_state3_f32, misalloc_state3_f32_functions, 3, f32, RunningMoments<f32>;
        10 => misalloc_state4_f32, misalloc_state4_f32_functions, 4, f32, RunningMoments<f32>;
        11 => misalloc_state8_f32, misalloc_state8_f32_functions, 8, f32, RunningMoments<f32>;
        12 => misalloc_cv_state2_f32, misalloc_cv_state2_f32_functions, 2, f32, ControlVariates<2, f32>;
        13 => misalloc_cv_state3_f32, misalloc_cv_state3_f32_functions, 3, f32, ControlVariates<3, f32>;
        14 => misalloc_cv_state4_f32, misalloc_cv_state4_f32_functions, 4, f32, ControlVariates<4, f32>;
        15 => misalloc_cv_state8_f32, misalloc_cv_state8_f32_functions, 8, f32, ControlVariates<8, f32>;
    );
}
