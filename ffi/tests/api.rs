//! The C API against the Rust API, and its checks of bad input.
//!
//! * Every `misalloc::Error` variant has its own code, in declaration order,
//!   and every code its name; the strategy codes are `Strategy::ALL`'s indices.
//! * For every state type of the header, a seeded random sequence of calls
//!   (valid and invalid inputs, NaNs, out-of-range techniques) through the
//!   extern functions gives the same status codes and the same bits as the
//!   same calls on a `SampleAllocator`, and a call that fails leaves every
//!   byte of the block as it was.
//! * Null pointers, misaligned, zeroed, garbage, released and wrong-type
//!   blocks get their codes from every function.

use std::fmt::Debug;
use std::mem::MaybeUninit;

use misalloc::{Config, ControlVariates, Error, Estimator, Float, RunningMoments, SampleAllocator, Strategy, Warmup};
use misalloc_ffi::testing::Functions;
use misalloc_ffi::*;

#[test]
fn error_codes_are_one_to_one_in_declaration_order() {
    let all = [
        Error::TechniqueOutOfRange { technique: 3, count: 2 },
        Error::NonFiniteValue,
        Error::NonFinitePdf { technique: 0 },
        Error::NegativePdf { technique: 0 },
        Error::AllPdfsZero,
        Error::ZeroPdf { technique: 0 },
        Error::ZeroMixtureDensity,
        Error::Overflow,
        Error::InvalidCost { technique: 0 },
        Error::InvalidFloor,
        Error::InvalidWarmup,
        Error::InvalidMoments { technique: 0 },
        Error::InvalidMixture,
        Error::NoInformation,
        Error::InvalidBudget,
        Error::BudgetTooLarge,
        Error::BatchFull { technique: 0 },
        Error::BatchIncomplete,
        Error::MissingTechnique { technique: 0 },
        Error::InvalidEstimate,
        Error::InvalidHalfLife,
    ];
    let mut names = std::collections::BTreeSet::new();
    for (k, e) in all.iter().enumerate() {
        let code = status_of(*e);
        assert_eq!(code, i32::try_from(k + 1).unwrap(), "{e:?}");
        let name = status_name(code).to_str().unwrap();
        assert!(
            name.starts_with("MISALLOC_ERROR_") && names.insert(name),
            "{e:?}: {name}"
        );
    }
    // Every code of the header names itself.
    let codes = [
        (MISALLOC_OK, "MISALLOC_OK"),
        (
            MISALLOC_ERROR_TECHNIQUE_OUT_OF_RANGE,
            "MISALLOC_ERROR_TECHNIQUE_OUT_OF_RANGE",
        ),
        (MISALLOC_ERROR_INVALID_HALF_LIFE, "MISALLOC_ERROR_INVALID_HALF_LIFE"),
        (MISALLOC_ERROR_UNKNOWN, "MISALLOC_ERROR_UNKNOWN"),
        (MISALLOC_ERROR_NULL_POINTER, "MISALLOC_ERROR_NULL_POINTER"),
        (MISALLOC_ERROR_MISALIGNED_STATE, "MISALLOC_ERROR_MISALIGNED_STATE"),
        (MISALLOC_ERROR_NOT_A_STATE, "MISALLOC_ERROR_NOT_A_STATE"),
        (MISALLOC_ERROR_WRONG_STATE_TYPE, "MISALLOC_ERROR_WRONG_STATE_TYPE"),
        (MISALLOC_ERROR_RELEASED_STATE, "MISALLOC_ERROR_RELEASED_STATE"),
        (MISALLOC_ERROR_INVALID_STRATEGY, "MISALLOC_ERROR_INVALID_STRATEGY"),
        (MISALLOC_ERROR_NO_ESTIMATE, "MISALLOC_ERROR_NO_ESTIMATE"),
        (MISALLOC_ERROR_NOT_A_CONFIG, "MISALLOC_ERROR_NOT_A_CONFIG"),
        (MISALLOC_ERROR_WRONG_CONFIG_TYPE, "MISALLOC_ERROR_WRONG_CONFIG_TYPE"),
        (MISALLOC_ERROR_CORRUPT_STATE, "MISALLOC_ERROR_CORRUPT_STATE"),
    ];
    for (code, name) in codes {
        assert_eq!(status_name(code).to_str().unwrap(), name);
    }
    for code in [-1, 22, 98, 110, i32::MIN, i32::MAX] {
        assert_eq!(status_name(code).to_str().unwrap(), "MISALLOC_UNKNOWN_STATUS");
    }
    // The C function hands out the same static strings.
    assert_eq!(misalloc_status_name(MISALLOC_OK), status_name(MISALLOC_OK).as_ptr());
}

#[test]
fn strategy_codes_are_strategy_all_indices() {
    use misalloc::Rule;
    let codes = [
        (MISALLOC_STRATEGY_EQUAL, Strategy::Rule(Rule::Equal)),
        (
            MISALLOC_STRATEGY_INVERSE_VARIANCE,
            Strategy::Rule(Rule::InverseVariance),
        ),
        (MISALLOC_STRATEGY_SIGMA_EQ, Strategy::Rule(Rule::SigmaEq)),
        (MISALLOC_STRATEGY_MEQ, Strategy::Rule(Rule::MEq)),
        (
            MISALLOC_STRATEGY_INVERSE_SECOND_MOMENT,
            Strategy::Rule(Rule::InverseSecondMoment),
        ),
        (MISALLOC_STRATEGY_MEQ_EFFICIENT, Strategy::Rule(Rule::MEqEfficient)),
        (MISALLOC_STRATEGY_OPTIMAL, Strategy::Optimal),
        (MISALLOC_STRATEGY_KLEISS_PITTAU, Strategy::KleissPittau),
    ];
    assert_eq!(codes.len(), Strategy::ALL.len());
    for (code, strategy) in codes {
        assert_eq!(Strategy::ALL[code as usize], strategy);
    }
}

#[test]
fn unit_interval_f32_is_select_rngs() {
    // select_u64 goes through select_rng; the exported uniform must be the one
    // select_rng makes, or a C caller mixing the two would drift. At α = (½, ½)
    // the boundary is u = ½: bits just below and at it.
    let f = misalloc_state2_f32_functions();
    let mut block = MaybeUninit::<misalloc_state2_f32>::uninit();
    let mut config = MaybeUninit::uninit();
    let mut seed = 5u64;
    // SAFETY: our own memory.
    unsafe {
        assert_eq!(
            (f.config_default)(MISALLOC_STRATEGY_MEQ, config.as_mut_ptr()),
            MISALLOC_OK
        );
        assert_eq!((f.init)(block.as_mut_ptr(), config.as_ptr()), MISALLOC_OK);
    }
    let mut bits: Vec<u64> = vec![(1 << 63) - 1, 1 << 63, (1 << 63) - (1 << 40), 0, u64::MAX];
    bits.extend((0..10_000).map(|_| next(&mut seed)));
    for b in bits {
        let (mut a, mut c) = (9, 9);
        // SAFETY: a live block, our own outputs.
        unsafe {
            assert_eq!((f.select_u64)(block.as_ptr(), b, &mut a), MISALLOC_OK);
            assert_eq!(
                (f.select)(block.as_ptr(), misalloc_unit_interval_f32(b), &mut c),
                MISALLOC_OK
            );
        }
        assert_eq!(a, c, "{b:#x}");
        assert_eq!(misalloc_unit_interval_f64(b), misalloc::unit_interval(b));
    }
}

fn next(s: &mut u64) -> u64 {
    *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// What the tests need of the float types and the C estimates.
trait TestFloat: Float + Debug {
    fn of(x: f64) -> Self;
    fn bits(self) -> u64;
}
impl TestFloat for f64 {
    fn of(x: f64) -> Self {
        x
    }
    fn bits(self) -> u64 {
        self.to_bits()
    }
}
impl TestFloat for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }
}
trait CEstimate: Copy + Default {
    fn parts(&self) -> (u64, u64, u64);
}
impl CEstimate for misalloc_estimate_f64 {
    fn parts(&self) -> (u64, u64, u64) {
        (self.value.to_bits(), self.standard_error.to_bits(), self.samples)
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
}
fn rust_parts<F: TestFloat>(e: misalloc::Estimate<F>) -> (u64, u64, u64) {
    (e.value.bits(), e.standard_error.bits(), e.samples)
}

/// A C configuration's fields, generic: (tag, strategy, warmup, floor, costs).
#[repr(C)]
#[derive(Clone, Copy)]
struct CConfig<const N: usize, F> {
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

/// A random value: usually a plausible one, sometimes NaN, ±∞, negative, zero, huge.
fn value<F: TestFloat>(s: &mut u64) -> F {
    let r = next(s);
    F::of(match r % 16 {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => -1.0,
        3 => 0.0,
        4 => 1e300,
        _ => (r >> 11) as f64 / (1u64 << 53) as f64 * 4.0,
    })
}

/// The block's bytes.
fn bytes<B>(b: &MaybeUninit<B>) -> Vec<u8> {
    // SAFETY: blocks written by the library are fully initialised byte arrays
    // (the struct's padding included: `ptr::write` of a Slot may leave padding
    // as it was, and the blocks start zeroed here).
    unsafe { std::slice::from_raw_parts(b.as_ptr().cast::<u8>(), std::mem::size_of::<B>()).to_vec() }
}

/// One type: a random sequence of calls through C and through Rust, compared.
fn against_rust<const N: usize, F: TestFloat, E: Estimator<N, F>, B, Est: CEstimate>(
    f: Functions<B, CConfig<N, F>, F, Est>,
    seed: u64,
) {
    assert_eq!(f.n, N);
    assert_eq!(f.size, std::mem::size_of::<B>());
    let mut s = seed;
    for strategy in 0..8u32 {
        let mut config = MaybeUninit::<CConfig<N, F>>::uninit();
        // SAFETY: our own memory.
        assert_eq!(
            unsafe { (f.config_default)(strategy, config.as_mut_ptr()) },
            MISALLOC_OK
        );
        // SAFETY: written by config_default.
        let mut config = unsafe { config.assume_init() };
        config.warmup = 2 + (next(&mut s) % 8) as u32;
        let rust_config = Config::<N, F>::new(Strategy::ALL[strategy as usize])
            .with_costs(config.costs)
            .with_floor(config.floor)
            .with_warmup(Warmup::try_from(u64::from(config.warmup)).unwrap());
        let mut rust = SampleAllocator::<N, F, E>::with_estimator(rust_config).unwrap();
        let mut block = MaybeUninit::<B>::zeroed();
        let mut worker = MaybeUninit::<B>::zeroed();
        // SAFETY: our own memory.
        assert_eq!(unsafe { (f.init)(block.as_mut_ptr(), &config) }, MISALLOC_OK);
        let mut rust_worker = rust.fork();
        // SAFETY: a live block and our own memory.
        assert_eq!(unsafe { (f.fork)(block.as_ptr(), worker.as_mut_ptr()) }, MISALLOC_OK);
        for _ in 0..600 {
            let before = bytes(&block);
            let op = next(&mut s) % 16;
            let status = match op {
                0..=7 => {
                    let technique = (next(&mut s) % (N as u64 + 1)) as u32;
                    let fx = value::<F>(&mut s);
                    let mut pdfs = [F::ZERO; N];
                    for p in &mut pdfs {
                        *p = if next(&mut s).is_multiple_of(8) {
                            value(&mut s)
                        } else {
                            F::of(0.5 + (next(&mut s) % 7) as f64)
                        };
                    }
                    let learn = op == 7;
                    let to_worker = op == 6;
                    let (b, r) = if to_worker {
                        (&mut worker, &mut rust_worker)
                    } else {
                        (&mut block, &mut rust)
                    };
                    if learn {
                        let want = code(&r.learn(technique as usize, fx, &pdfs));
                        // SAFETY: a live block, `N` pdfs.
                        let got = unsafe { (f.learn)(b.as_mut_ptr(), technique, fx, pdfs.as_ptr()) };
                        assert_eq!(got, want);
                        got
                    } else {
                        let want = r.record(technique as usize, fx, &pdfs);
                        let mut c = F::of(-7.0);
                        // SAFETY: a live block, `N` pdfs, our output.
                        let got = unsafe { (f.record)(b.as_mut_ptr(), technique, fx, pdfs.as_ptr(), &mut c) };
                        assert_eq!(got, code(&want));
                        match want {
                            Ok(w) => assert_eq!(c.bits(), w.bits()),
                            Err(_) => assert_eq!(c.bits(), F::of(-7.0).bits(), "written on error"),
                        }
                        if to_worker {
                            continue;
                        }
                        got
                    }
                }
                8 => {
                    let want = rust.update();
                    let mut u = 99;
                    // SAFETY: a live block, our output.
                    let got = unsafe { (f.update)(block.as_mut_ptr(), &mut u) };
                    assert_eq!(got, MISALLOC_OK);
                    assert_eq!(u, want as u32);
                    got
                }
                9 => {
                    let u = value::<F>(&mut s);
                    let bits = next(&mut s);
                    let (mut a, mut b) = (99, 99);
                    // SAFETY: a live block, our outputs.
                    unsafe {
                        assert_eq!((f.select)(block.as_ptr(), u, &mut a), MISALLOC_OK);
                        assert_eq!((f.select_u64)(block.as_ptr(), bits, &mut b), MISALLOC_OK);
                    }
                    assert_eq!(a as usize, rust.select(u));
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
                    assert_eq!(b as usize, rust.select_rng(&mut One(bits)));
                    MISALLOC_OK
                }
                10 => {
                    let budget = (next(&mut s) % 5000) as u32;
                    let min = (next(&mut s) % 10) as u32;
                    let mut counts = [0u32; N];
                    // SAFETY: a live block, `N` outputs.
                    let got = unsafe { (f.sample_budget)(block.as_ptr(), budget, min, counts.as_mut_ptr()) };
                    assert_eq!(got, MISALLOC_OK);
                    assert_eq!(counts, rust.sample_budget(budget, min));
                    let budget = if next(&mut s).is_multiple_of(4) {
                        value::<F>(&mut s)
                    } else {
                        F::of((next(&mut s) % 1000) as f64)
                    };
                    let mut counts = [7u32; N];
                    let want = rust.cost_budget(budget);
                    // SAFETY: a live block, `N` outputs.
                    let got = unsafe { (f.cost_budget)(block.as_ptr(), budget, counts.as_mut_ptr()) };
                    assert_eq!(got, code(&want));
                    assert_eq!(counts, want.unwrap_or([7; N]));
                    got
                }
                11 | 12 => {
                    let take = op == 12 && next(&mut s).is_multiple_of(4);
                    let mut e = Est::default();
                    // SAFETY: a live block, our output.
                    let got = unsafe {
                        if take {
                            (f.take_estimate)(block.as_mut_ptr(), &mut e)
                        } else {
                            (f.estimate)(block.as_ptr(), &mut e)
                        }
                    };
                    match rust.estimate() {
                        Some(want) => {
                            assert_eq!(got, MISALLOC_OK);
                            assert_eq!(e.parts(), rust_parts(want));
                            if take {
                                rust.take_estimate();
                            }
                        }
                        None => {
                            assert_eq!(got, MISALLOC_ERROR_NO_ESTIMATE);
                            assert_eq!(e.parts(), Est::default().parts());
                        }
                    }
                    got
                }
                13 => {
                    let want = code(&rust.merge(&rust_worker));
                    // SAFETY: two live blocks.
                    let got = unsafe { (f.merge)(block.as_mut_ptr(), worker.as_ptr()) };
                    assert_eq!(got, want);
                    got
                }
                14 => {
                    rust_worker = rust.fork();
                    // SAFETY: live blocks.
                    let got = unsafe { (f.fork)(block.as_ptr(), worker.as_mut_ptr()) };
                    assert_eq!(got, MISALLOC_OK);
                    got
                }
                _ => {
                    // Merging a state into itself: allowed, as `merge(&x.clone())`.
                    let copy = rust.clone();
                    let want = code(&rust.merge(&copy));
                    let p = block.as_mut_ptr();
                    // SAFETY: a live block, twice.
                    let got = unsafe { (f.merge)(p, p) };
                    assert_eq!(got, want);
                    got
                }
            };
            if status != MISALLOC_OK {
                assert_eq!(
                    before,
                    bytes(&block),
                    "op {op} failed with {status} and changed the block"
                );
            }
            let mut alpha = [F::ZERO; N];
            let mut samples = [0u64; N];
            // SAFETY: a live block, `N` outputs.
            unsafe {
                assert_eq!((f.alpha)(block.as_ptr(), alpha.as_mut_ptr()), MISALLOC_OK);
                assert_eq!((f.samples)(block.as_ptr(), samples.as_mut_ptr()), MISALLOC_OK);
            }
            assert_eq!(alpha.map(TestFloat::bits), rust.alpha().map(TestFloat::bits));
            assert_eq!(samples, rust.samples());
        }
    }
}

/// Every function on bad blocks and null pointers: the documented code, nothing written.
fn bad_input<const N: usize, F: TestFloat, B, Est: CEstimate>(f: Functions<B, CConfig<N, F>, F, Est>) {
    let mut config = MaybeUninit::<CConfig<N, F>>::uninit();
    // SAFETY: our own memory.
    assert_eq!(
        unsafe { (f.config_default)(MISALLOC_STRATEGY_OPTIMAL, config.as_mut_ptr()) },
        MISALLOC_OK
    );
    // SAFETY: written by config_default.
    let config = unsafe { config.assume_init() };
    // SAFETY: null output.
    assert_eq!(
        unsafe { (f.config_default)(0, std::ptr::null_mut()) },
        MISALLOC_ERROR_NULL_POINTER
    );
    let mut c = config;
    // SAFETY: our own memory.
    assert_eq!(
        unsafe { (f.config_default)(8, &mut c) },
        MISALLOC_ERROR_INVALID_STRATEGY
    );

    // A buffer twice the block, aligned, for misaligned and garbage blocks.
    let mut buffer = vec![0u64; 2 * f.size / 8 + 2];
    let base = buffer.as_mut_ptr().cast::<u8>();
    let check = |block: *mut B, want: i32| {
        let pdfs = [F::ONE; N];
        let mut out_f = [F::ZERO; N];
        let mut out_u = [0u32; N];
        let mut out_n = [0u64; N];
        let mut e = Est::default();
        let mut u = 0;
        let mut fork = MaybeUninit::<B>::zeroed();
        // SAFETY: `block` is null or points to at least `f.size` bytes of the buffer.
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
        assert_eq!(out_u, [0; N]);
        assert_eq!(out_n, [0; N]);
        assert_eq!(e.parts(), Est::default().parts());
        assert!(bytes(&fork).iter().all(|&b| b == 0), "fork written on error");
    };
    check(std::ptr::null_mut(), MISALLOC_ERROR_NULL_POINTER);
    check(base.cast(), MISALLOC_ERROR_NOT_A_STATE); // zeroed
    let mut s = 17u64;
    for _ in 0..64 {
        // SAFETY: within the buffer.
        for k in 0..f.size {
            unsafe { *base.add(k) = next(&mut s) as u8 };
        }
        check(base.cast(), MISALLOC_ERROR_NOT_A_STATE); // garbage
    }
    for offset in 1..8 {
        // SAFETY: within the buffer.
        check(unsafe { base.add(offset) }.cast(), MISALLOC_ERROR_MISALIGNED_STATE);
    }
    // SAFETY: the buffer is aligned and big enough.
    unsafe {
        assert_eq!((f.init)(std::ptr::null_mut(), &config), MISALLOC_ERROR_NULL_POINTER);
        assert_eq!((f.init)(base.add(4).cast(), &config), MISALLOC_ERROR_MISALIGNED_STATE);
        assert_eq!((f.init)(base.cast(), std::ptr::null()), MISALLOC_ERROR_NULL_POINTER);
        assert_eq!((f.init)(base.cast(), &config), MISALLOC_OK);
    }
    let live = base.cast::<B>();
    // Null outputs and inputs on a live block: the code, the block unchanged.
    let snapshot = |p: *mut B| {
        // SAFETY: within the buffer.
        unsafe { std::slice::from_raw_parts(p.cast::<u8>(), f.size).to_vec() }
    };
    let before = snapshot(live);
    let pdfs = [F::ONE; N];
    // SAFETY: a live block; the nulls are what is tested.
    unsafe {
        let null = MISALLOC_ERROR_NULL_POINTER;
        assert_eq!(
            (f.record)(live, 0, F::ONE, std::ptr::null(), std::ptr::null_mut()),
            null
        );
        assert_eq!((f.learn)(live, 0, F::ONE, std::ptr::null()), null);
        assert_eq!((f.select)(live, F::ZERO, std::ptr::null_mut()), null);
        assert_eq!((f.select_u64)(live, 0, std::ptr::null_mut()), null);
        assert_eq!((f.sample_budget)(live, 1, 0, std::ptr::null_mut()), null);
        assert_eq!((f.cost_budget)(live, F::ONE, std::ptr::null_mut()), null);
        assert_eq!((f.estimate)(live, std::ptr::null_mut()), null);
        assert_eq!((f.take_estimate)(live, std::ptr::null_mut()), null);
        assert_eq!((f.merge)(live, std::ptr::null()), null);
        assert_eq!((f.merge)(std::ptr::null_mut(), live), null);
        assert_eq!((f.fork)(live, std::ptr::null_mut()), null);
        assert_eq!((f.alpha)(live, std::ptr::null_mut()), null);
        assert_eq!((f.samples)(live, std::ptr::null_mut()), null);
        // NaN and out of range, through every input.
        let nan = F::of(f64::NAN);
        assert_eq!(
            (f.record)(live, 0, nan, pdfs.as_ptr(), std::ptr::null_mut()),
            MISALLOC_ERROR_NON_FINITE_VALUE
        );
        for k in 0..N {
            let mut p = pdfs;
            p[k] = nan;
            assert_eq!(
                (f.record)(live, 0, F::ONE, p.as_ptr(), std::ptr::null_mut()),
                MISALLOC_ERROR_NON_FINITE_PDF
            );
        }
        for t in [N as u32, N as u32 + 1, u32::MAX] {
            assert_eq!(
                (f.record)(live, t, F::ONE, pdfs.as_ptr(), std::ptr::null_mut()),
                MISALLOC_ERROR_TECHNIQUE_OUT_OF_RANGE
            );
        }
        let mut counts = [0u32; N];
        assert_eq!(
            (f.cost_budget)(live, nan, counts.as_mut_ptr()),
            MISALLOC_ERROR_INVALID_BUDGET
        );
        let mut e = Est::default();
        assert_eq!((f.estimate)(live, &mut e), MISALLOC_ERROR_NO_ESTIMATE);
        assert_eq!((f.take_estimate)(live, &mut e), MISALLOC_ERROR_NO_ESTIMATE);
        let mut bad = config;
        bad.floor = nan;
        assert_eq!((f.init)(live, &bad), MISALLOC_ERROR_INVALID_FLOOR);
        bad = config;
        bad.costs[N - 1] = nan;
        assert_eq!((f.init)(live, &bad), MISALLOC_ERROR_INVALID_COST);
        bad = config;
        bad.warmup = 1;
        assert_eq!((f.init)(live, &bad), MISALLOC_ERROR_INVALID_WARMUP);
        bad.warmup = 65_536;
        assert_eq!((f.init)(live, &bad), MISALLOC_ERROR_INVALID_WARMUP);
        bad = config;
        bad.strategy = u32::MAX;
        assert_eq!((f.init)(live, &bad), MISALLOC_ERROR_INVALID_STRATEGY);
        // A configuration that `_default` did not fill in, or whose kind was changed.
        bad = config;
        bad.magic = 0;
        assert_eq!((f.init)(live, &bad), MISALLOC_ERROR_NOT_A_CONFIG);
        bad = config;
        bad.kind ^= 1 << 24;
        assert_eq!((f.init)(live, &bad), MISALLOC_ERROR_WRONG_CONFIG_TYPE);
        let zeroed = MaybeUninit::<CConfig<N, F>>::zeroed();
        assert_eq!((f.init)(live, zeroed.as_ptr()), MISALLOC_ERROR_NOT_A_CONFIG);
        // A misaligned config and pdfs are fine (read unaligned).
        let mut unaligned = vec![0u8; std::mem::size_of::<CConfig<N, F>>() + 1];
        std::ptr::write_unaligned(unaligned.as_mut_ptr().add(1).cast::<CConfig<N, F>>(), config);
        let mut other = MaybeUninit::<B>::zeroed();
        assert_eq!(
            (f.init)(other.as_mut_ptr(), unaligned.as_ptr().add(1).cast()),
            MISALLOC_OK
        );
    }
    assert_eq!(before, snapshot(live), "a failed call changed the block");
    // Released: every function says so; init revives it.
    // SAFETY: a live block.
    unsafe {
        assert_eq!((f.release)(live), MISALLOC_OK);
    }
    check(live, MISALLOC_ERROR_RELEASED_STATE);
    // SAFETY: the buffer.
    unsafe {
        assert_eq!((f.init)(live, &config), MISALLOC_OK);
    }
    drop(buffer);
}

/// A state of one type passed to the functions of another: `WRONG_STATE_TYPE`.
fn wrong_type<const N: usize, F: TestFloat, B, Est: CEstimate, B2, C2, F2, Est2>(
    f: Functions<B, CConfig<N, F>, F, Est>,
    other: Functions<B2, C2, F2, Est2>,
    other_config: unsafe extern "C" fn(u32, *mut C2) -> i32,
) {
    if f.select as usize == other.select as usize {
        return; // the same type
    }
    let mut buffer = vec![0u64; 2 * f.size.max(other.size) / 8 + 2];
    let base = buffer.as_mut_ptr().cast::<u8>();
    let mut c2 = MaybeUninit::<C2>::uninit();
    // SAFETY: our own memory, big and aligned enough for either.
    unsafe {
        assert_eq!(other_config(MISALLOC_STRATEGY_MEQ, c2.as_mut_ptr()), MISALLOC_OK);
        assert_eq!((other.init)(base.cast(), c2.as_ptr()), MISALLOC_OK);
        let mut u = 0;
        let mut e = Est::default();
        let mut alpha = [F::ZERO; N];
        assert_eq!(
            (f.select)(base.cast(), F::ZERO, &mut u),
            MISALLOC_ERROR_WRONG_STATE_TYPE
        );
        assert_eq!((f.update)(base.cast(), &mut u), MISALLOC_ERROR_WRONG_STATE_TYPE);
        assert_eq!((f.estimate)(base.cast(), &mut e), MISALLOC_ERROR_WRONG_STATE_TYPE);
        assert_eq!(
            (f.alpha)(base.cast(), alpha.as_mut_ptr()),
            MISALLOC_ERROR_WRONG_STATE_TYPE
        );
        assert_eq!((f.release)(base.cast()), MISALLOC_ERROR_WRONG_STATE_TYPE);
    }
}

macro_rules! each_type {
    ($( $module:ident: $name:ident, $functions:ident, $n:literal, $f:ty, $e:ty; )*) => {
        $(
            mod $module {
                use super::*;
                fn functions() -> Functions<$name, CConfig<$n, $f>, $f, <$f as Est>::E> {
                    // SAFETY of the transmute: `CConfig<N, F>` has the layout of
                    // the generated configuration (asserted in generated.rs).
                    unsafe { std::mem::transmute($functions()) }
                }
                #[test]
                fn c_api_equals_rust_api() {
                    for seed in 0..4 {
                        against_rust::<$n, $f, $e, _, _>(functions(), seed);
                    }
                }
                #[test]
                fn bad_input_gets_its_code() {
                    bad_input::<$n, $f, _, _>(functions());
                }
                #[test]
                fn other_types_are_refused() {
                    wrong_type::<$n, $f, _, _, _, _, _, _>(functions(), misalloc_state8_f64_functions(), misalloc_config8_f64_default);
                    wrong_type::<$n, $f, _, _, _, _, _, _>(functions(), misalloc_cv_state2_f32_functions(), misalloc_config2_f32_default);
                }
            }
        )*
    };
}

trait Est {
    type E: CEstimate;
}
impl Est for f64 {
    type E = misalloc_estimate_f64;
}
impl Est for f32 {
    type E = misalloc_estimate_f32;
}

each_type! {
    state2_f64: misalloc_state2_f64, misalloc_state2_f64_functions, 2, f64, RunningMoments<f64>;
    state3_f64: misalloc_state3_f64, misalloc_state3_f64_functions, 3, f64, RunningMoments<f64>;
    state4_f64: misalloc_state4_f64, misalloc_state4_f64_functions, 4, f64, RunningMoments<f64>;
    state8_f64: misalloc_state8_f64, misalloc_state8_f64_functions, 8, f64, RunningMoments<f64>;
    cv_state2_f64: misalloc_cv_state2_f64, misalloc_cv_state2_f64_functions, 2, f64, ControlVariates<2, f64>;
    cv_state3_f64: misalloc_cv_state3_f64, misalloc_cv_state3_f64_functions, 3, f64, ControlVariates<3, f64>;
    cv_state4_f64: misalloc_cv_state4_f64, misalloc_cv_state4_f64_functions, 4, f64, ControlVariates<4, f64>;
    cv_state8_f64: misalloc_cv_state8_f64, misalloc_cv_state8_f64_functions, 8, f64, ControlVariates<8, f64>;
    state2_f32: misalloc_state2_f32, misalloc_state2_f32_functions, 2, f32, RunningMoments<f32>;
    state3_f32: misalloc_state3_f32, misalloc_state3_f32_functions, 3, f32, RunningMoments<f32>;
    state4_f32: misalloc_state4_f32, misalloc_state4_f32_functions, 4, f32, RunningMoments<f32>;
    state8_f32: misalloc_state8_f32, misalloc_state8_f32_functions, 8, f32, RunningMoments<f32>;
    cv_state2_f32: misalloc_cv_state2_f32, misalloc_cv_state2_f32_functions, 2, f32, ControlVariates<2, f32>;
    cv_state3_f32: misalloc_cv_state3_f32, misalloc_cv_state3_f32_functions, 3, f32, ControlVariates<3, f32>;
    cv_state4_f32: misalloc_cv_state4_f32, misalloc_cv_state4_f32_functions, 4, f32, ControlVariates<4, f32>;
    cv_state8_f32: misalloc_cv_state8_f32, misalloc_cv_state8_f32_functions, 8, f32, ControlVariates<8, f32>;
}
