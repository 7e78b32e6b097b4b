//! # misalloc-ffi
//!
//! The C API of [`misalloc`]: the adaptive sample allocator for C and C++
//! renderers and for C firmware, with the crate's promises kept across the
//! boundary. The header is `ffi/include/misalloc.h`, generated from this crate
//! by cbindgen (`bash ffi/run.sh --bless`) and checked in CI to be current.
//!
//! * **No heap.** A state is an opaque block of documented size and alignment
//!   (`misalloc_state3_f64`, `MISALLOC_STATE3_F64_SIZE` bytes, aligned to
//!   `MISALLOC_STATE_ALIGN`), allocated by the caller: on the stack, in a
//!   static, inside a struct. The library never allocates.
//! * **Typed errors.** Every function returns a `misalloc_status`: `MISALLOC_OK`,
//!   one code per [`misalloc::Error`] variant (1:1, in declaration order), or
//!   a code of the boundary itself (null pointer, misaligned block, a block
//!   that is no state, a state of another type, a released state, an unknown
//!   strategy, no estimate yet). [`misalloc_status_name`] names each code.
//!   On any error nothing is written: the state is left bit for bit as it was.
//! * **No panics.** Nothing here unwraps or indexes; the core is panic-free.
//!   A `no_std` build (`--no-default-features`) has a panic handler that no
//!   path reaches; with the `panic-never` feature the handler calls an
//!   undefined symbol, so a link that succeeds proves it.
//! * **The same bits as Rust.** Each function is the Rust method it is named
//!   after, on the same `SampleAllocator<N, F, E>`.
//!
//! Types are provided for `N ∈ {2, 3, 4, 8}` techniques, `f32` and `f64`, with
//! the plain one-sample estimator (`misalloc_stateN_F`) or with the pdfs as
//! control variates (`misalloc_cv_stateN_F`, [`misalloc::ControlVariates`]).
//!
//! ## What the state block checks, and what it cannot
//!
//! A block starts with a 16-byte tag: a magic number, the kind (`N`, float
//! type, estimator, ABI version), a live marker and a check word. Every
//! function that reads a state checks, before any byte of the Rust state is
//! looked at: the pointer is not null, it is aligned to
//! `MISALLOC_STATE_ALIGN`, the magic number and check word are there (else
//! `MISALLOC_ERROR_NOT_A_STATE`: an uninitialised or garbage block), the kind is
//! this function's (else `MISALLOC_ERROR_WRONG_STATE_TYPE`: a state of
//! another `N`, float type or estimator), and the state is live (else
//! `MISALLOC_ERROR_RELEASED_STATE`, after `..._release`).
//!
//! Then, on every call but `..._release`, before the state is used or
//! changed, the fields that a corrupt body would spoil first and that are
//! cheap to check (time linear in `N`; the `N²` co-moments of control
//! variates): the configuration is valid (costs finite and positive, floor
//! in `[0, 1/N]`, warm-up at least 2); `α` is finite, at least the floor, and
//! on the simplex within `4Nε` (`|Σ α − 1| ≤ 4Nε`, `ε` the float type's
//! machine epsilon, the sum in index order: the bound a decoded checkpoint is
//! held to, and every `α` a run reaches is within it); every mean is finite
//! and at most `MAX_ABS` in magnitude and every sum of squared deviations in
//! `[0, MAX/2]` (all `+0` in an empty stream); and the estimator holds no
//! more samples than the techniques do. A state that fails is
//! `MISALLOC_ERROR_CORRUPT_STATE`, nothing is written and nothing changes.
//! `..._estimate` and `..._take_estimate` also refuse, with the same code, an
//! estimate whose value is not finite or whose standard error is NaN. The
//! cost per call is measured in BENCHMARKS.md ("C API state check").
//!
//! A configuration (`misalloc_configN_F`) starts with an 8-byte tag, a
//! magic number and its kind (`N`, float type, ABI version), that
//! `..._default` writes. `..._init` checks it before it reads any other byte
//! of the configuration: `MISALLOC_ERROR_NOT_A_CONFIG` for one that
//! `..._default` did not fill in, `MISALLOC_ERROR_WRONG_CONFIG_TYPE` for one
//! of another `N` or float type (so a smaller configuration is never read
//! past its end).
//!
//! What it cannot catch, and what stays undefined behaviour:
//! * a pointer to memory that is not the caller's, or a block smaller than
//!   its type's size (a pointer into the middle of some buffer, say);
//! * a block whose tag is intact but whose other bytes were overwritten by the
//!   caller after `..._init`, beyond what the check above sees: values that
//!   pass it but no run reaches (a mean that does not match its count, say:
//!   then results are wrong but finite, and `α` stays on the simplex), and
//!   enum and flag fields holding invalid values (the Rust state's layout is
//!   not stable, so those bytes cannot be located and checked). A block
//!   that was only ever written by this library and copied whole (`memcpy`,
//!   struct assignment: a copy is an independent state) is always valid;
//! * uninitialised memory that happens to hold a valid tag (16 bytes of it:
//!   about one chance in 2^96 for random bytes; freed memory that held a
//!   state and was not `..._release`d still holds one);
//! * a configuration shorter than 8 bytes, arrays (`pdfs`, `alpha`,
//!   `counts`, ...) shorter than `N` elements, and output pointers into
//!   memory that is not writable;
//! * two threads using one state at once (a state is not synchronised; use
//!   `..._fork` and `..._merge` for parallel workers).
//!
//! Arrays and scalar outputs may have any alignment (they are read and
//! written unaligned); only the state block must be aligned, because the
//! library works on it in place.

#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
#![deny(
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::unreachable,
    clippy::todo,
    clippy::unimplemented,
    clippy::arithmetic_side_effects,
    clippy::undocumented_unsafe_blocks,
    unsafe_op_in_unsafe_fn
)]
// The C names of the header: `misalloc_state3_f64`, `misalloc_status`, ...
#![allow(non_camel_case_types)]

use core::ffi::c_char;

mod block;
// Written by tests/generated.rs, not by hand (nor by rustfmt).
#[rustfmt::skip]
mod generated;
mod ops;

pub use generated::*;

/// The alignment of every state block, in bytes. A block declared with its
/// type (`misalloc_state3_f64 s;`) has it; memory of another origin (a byte
/// buffer, an arena) must be aligned to it, or every call on it returns
/// `MISALLOC_ERROR_MISALIGNED_STATE`.
pub const MISALLOC_STATE_ALIGN: usize = 8;

/// The version of the block and configuration layouts and of their tags;
/// part of every block's and configuration's kind, so that one written by a
/// library of another layout version is `MISALLOC_ERROR_WRONG_STATE_TYPE`
/// (`MISALLOC_ERROR_WRONG_CONFIG_TYPE`), never reinterpreted.
pub const MISALLOC_ABI_VERSION: u32 = 2;

/// The result of every function: `MISALLOC_OK` (0), a `MISALLOC_ERROR_*` code
/// of `misalloc::Error` (1 to 21, one per variant), or a code of the C
/// boundary (100 and up). `misalloc_status_name` names it.
pub type misalloc_status = i32;

/// Success.
pub const MISALLOC_OK: misalloc_status = 0;
/// `Error::TechniqueOutOfRange`: a technique index was not below `N`.
pub const MISALLOC_ERROR_TECHNIQUE_OUT_OF_RANGE: misalloc_status = 1;
/// `Error::NonFiniteValue`: the integrand value `f(x)` was NaN or infinite.
pub const MISALLOC_ERROR_NON_FINITE_VALUE: misalloc_status = 2;
/// `Error::NonFinitePdf`: a pdf value was NaN or infinite.
pub const MISALLOC_ERROR_NON_FINITE_PDF: misalloc_status = 3;
/// `Error::NegativePdf`: a pdf value was negative.
pub const MISALLOC_ERROR_NEGATIVE_PDF: misalloc_status = 4;
/// `Error::AllPdfsZero`: every pdf was zero at the sample.
pub const MISALLOC_ERROR_ALL_PDFS_ZERO: misalloc_status = 5;
/// `Error::ZeroPdf`: the pdf of the technique that drew the sample was zero there.
pub const MISALLOC_ERROR_ZERO_PDF: misalloc_status = 6;
/// `Error::ZeroMixtureDensity`: the mixture density `Σ α_k p_k(x)` was zero.
pub const MISALLOC_ERROR_ZERO_MIXTURE_DENSITY: misalloc_status = 7;
/// `Error::Overflow`: a derived value (a ratio, a square, a sum) would overflow.
pub const MISALLOC_ERROR_OVERFLOW: misalloc_status = 8;
/// `Error::InvalidCost`: a cost was zero, negative, NaN or infinite.
pub const MISALLOC_ERROR_INVALID_COST: misalloc_status = 9;
/// `Error::InvalidFloor`: the floor was negative, NaN, or `N · floor > 1`.
pub const MISALLOC_ERROR_INVALID_FLOOR: misalloc_status = 10;
/// `Error::InvalidWarmup`: the warm-up was below 2 or above 65 535 samples.
pub const MISALLOC_ERROR_INVALID_WARMUP: misalloc_status = 11;
/// `Error::InvalidMoments` (not returned by this API; there for the 1:1 mapping).
pub const MISALLOC_ERROR_INVALID_MOMENTS: misalloc_status = 12;
/// `Error::InvalidMixture` (not returned by this API; there for the 1:1 mapping).
pub const MISALLOC_ERROR_INVALID_MIXTURE: misalloc_status = 13;
/// `Error::NoInformation` (not returned by this API: `update` reports it as
/// `MISALLOC_UPDATE_NO_INFORMATION`; there for the 1:1 mapping).
pub const MISALLOC_ERROR_NO_INFORMATION: misalloc_status = 14;
/// `Error::InvalidBudget`: a budget was NaN, infinite or negative.
pub const MISALLOC_ERROR_INVALID_BUDGET: misalloc_status = 15;
/// `Error::BudgetTooLarge`: a budget needs more samples than a `uint32_t` holds.
pub const MISALLOC_ERROR_BUDGET_TOO_LARGE: misalloc_status = 16;
/// `Error::BatchFull` (not returned by this API; there for the 1:1 mapping).
pub const MISALLOC_ERROR_BATCH_FULL: misalloc_status = 17;
/// `Error::BatchIncomplete` (not returned by this API; there for the 1:1 mapping).
pub const MISALLOC_ERROR_BATCH_INCOMPLETE: misalloc_status = 18;
/// `Error::MissingTechnique` (not returned by this API; there for the 1:1 mapping).
pub const MISALLOC_ERROR_MISSING_TECHNIQUE: misalloc_status = 19;
/// `Error::InvalidEstimate` (not returned by this API; there for the 1:1 mapping).
pub const MISALLOC_ERROR_INVALID_ESTIMATE: misalloc_status = 20;
/// `Error::InvalidHalfLife` (not returned by this API; there for the 1:1 mapping).
pub const MISALLOC_ERROR_INVALID_HALF_LIFE: misalloc_status = 21;
/// A `misalloc::Error` variant newer than this header (the Rust enum is
/// `non_exhaustive`); a test keeps every current variant mapped to its own code.
pub const MISALLOC_ERROR_UNKNOWN: misalloc_status = 99;
/// A pointer argument that must not be null was null.
pub const MISALLOC_ERROR_NULL_POINTER: misalloc_status = 100;
/// A state block was not aligned to `MISALLOC_STATE_ALIGN`.
pub const MISALLOC_ERROR_MISALIGNED_STATE: misalloc_status = 101;
/// A state block does not hold a state: uninitialised, zeroed, or garbage
/// (its tag's magic number or check word is wrong).
pub const MISALLOC_ERROR_NOT_A_STATE: misalloc_status = 102;
/// A state block holds a state of another type: another `N`, float type or
/// estimator (a `misalloc_state2_f64` passed to a `misalloc_state3_f64_`
/// function through a cast, say), or another ABI version.
pub const MISALLOC_ERROR_WRONG_STATE_TYPE: misalloc_status = 103;
/// A state block was released (`..._release`) and not initialised again.
pub const MISALLOC_ERROR_RELEASED_STATE: misalloc_status = 104;
/// A strategy code was not one of the `MISALLOC_STRATEGY_*` values.
pub const MISALLOC_ERROR_INVALID_STRATEGY: misalloc_status = 105;
/// `..._estimate` or `..._take_estimate` before there is an estimate (Rust's
/// `None`): no sample yet, or (control variates) too few for a fit.
pub const MISALLOC_ERROR_NO_ESTIMATE: misalloc_status = 106;
/// A configuration passed to `..._init` that `..._default` did not fill in:
/// uninitialised, zeroed or built field by field (its `magic` word is wrong).
pub const MISALLOC_ERROR_NOT_A_CONFIG: misalloc_status = 107;
/// A configuration of another type passed to `..._init`: another `N` or float
/// type (a `misalloc_config3_f64` passed to `misalloc_state2_f64_init`
/// through a cast, say), or another ABI version. Checked on the first 8
/// bytes, before the rest is read, so a smaller configuration is not read past.
pub const MISALLOC_ERROR_WRONG_CONFIG_TYPE: misalloc_status = 108;
/// A block whose tag is intact but whose state fails the check every call
/// makes before it uses a state: `α` not finite, below the floor or off the
/// simplex (`|Σ α − 1| > 4Nε`), a mean or sum of squares no state holds
/// (non-finite, out of its bounds), more estimator samples than technique
/// samples, or an invalid configuration (costs, floor, warm-up). Its bytes
/// were overwritten behind the tag; nothing is written, nothing changes.
pub const MISALLOC_ERROR_CORRUPT_STATE: misalloc_status = 109;

/// The code of a `misalloc::Error`: one code per variant, in declaration order.
#[must_use]
pub fn status_of(error: misalloc::Error) -> misalloc_status {
    use misalloc::Error as E;
    match error {
        E::TechniqueOutOfRange { .. } => MISALLOC_ERROR_TECHNIQUE_OUT_OF_RANGE,
        E::NonFiniteValue => MISALLOC_ERROR_NON_FINITE_VALUE,
        E::NonFinitePdf { .. } => MISALLOC_ERROR_NON_FINITE_PDF,
        E::NegativePdf { .. } => MISALLOC_ERROR_NEGATIVE_PDF,
        E::AllPdfsZero => MISALLOC_ERROR_ALL_PDFS_ZERO,
        E::ZeroPdf { .. } => MISALLOC_ERROR_ZERO_PDF,
        E::ZeroMixtureDensity => MISALLOC_ERROR_ZERO_MIXTURE_DENSITY,
        E::Overflow => MISALLOC_ERROR_OVERFLOW,
        E::InvalidCost { .. } => MISALLOC_ERROR_INVALID_COST,
        E::InvalidFloor => MISALLOC_ERROR_INVALID_FLOOR,
        E::InvalidWarmup => MISALLOC_ERROR_INVALID_WARMUP,
        E::InvalidMoments { .. } => MISALLOC_ERROR_INVALID_MOMENTS,
        E::InvalidMixture => MISALLOC_ERROR_INVALID_MIXTURE,
        E::NoInformation => MISALLOC_ERROR_NO_INFORMATION,
        E::InvalidBudget => MISALLOC_ERROR_INVALID_BUDGET,
        E::BudgetTooLarge => MISALLOC_ERROR_BUDGET_TOO_LARGE,
        E::BatchFull { .. } => MISALLOC_ERROR_BATCH_FULL,
        E::BatchIncomplete => MISALLOC_ERROR_BATCH_INCOMPLETE,
        E::MissingTechnique { .. } => MISALLOC_ERROR_MISSING_TECHNIQUE,
        E::InvalidEstimate => MISALLOC_ERROR_INVALID_ESTIMATE,
        E::InvalidHalfLife => MISALLOC_ERROR_INVALID_HALF_LIFE,
        _ => MISALLOC_ERROR_UNKNOWN,
    }
}

/// The name of a status code as a static NUL-terminated string: the macro's
/// name (`"MISALLOC_ERROR_NON_FINITE_PDF"`), or `"MISALLOC_UNKNOWN_STATUS"`
/// for a value that is no code. Never null; the string must not be freed.
#[no_mangle]
pub extern "C" fn misalloc_status_name(status: misalloc_status) -> *const c_char {
    status_name(status).as_ptr()
}

/// The name of a status code, as [`misalloc_status_name`] gives it to C.
#[must_use]
pub fn status_name(status: misalloc_status) -> &'static core::ffi::CStr {
    match status {
        MISALLOC_OK => c"MISALLOC_OK",
        MISALLOC_ERROR_TECHNIQUE_OUT_OF_RANGE => c"MISALLOC_ERROR_TECHNIQUE_OUT_OF_RANGE",
        MISALLOC_ERROR_NON_FINITE_VALUE => c"MISALLOC_ERROR_NON_FINITE_VALUE",
        MISALLOC_ERROR_NON_FINITE_PDF => c"MISALLOC_ERROR_NON_FINITE_PDF",
        MISALLOC_ERROR_NEGATIVE_PDF => c"MISALLOC_ERROR_NEGATIVE_PDF",
        MISALLOC_ERROR_ALL_PDFS_ZERO => c"MISALLOC_ERROR_ALL_PDFS_ZERO",
        MISALLOC_ERROR_ZERO_PDF => c"MISALLOC_ERROR_ZERO_PDF",
        MISALLOC_ERROR_ZERO_MIXTURE_DENSITY => c"MISALLOC_ERROR_ZERO_MIXTURE_DENSITY",
        MISALLOC_ERROR_OVERFLOW => c"MISALLOC_ERROR_OVERFLOW",
        MISALLOC_ERROR_INVALID_COST => c"MISALLOC_ERROR_INVALID_COST",
        MISALLOC_ERROR_INVALID_FLOOR => c"MISALLOC_ERROR_INVALID_FLOOR",
        MISALLOC_ERROR_INVALID_WARMUP => c"MISALLOC_ERROR_INVALID_WARMUP",
        MISALLOC_ERROR_INVALID_MOMENTS => c"MISALLOC_ERROR_INVALID_MOMENTS",
        MISALLOC_ERROR_INVALID_MIXTURE => c"MISALLOC_ERROR_INVALID_MIXTURE",
        MISALLOC_ERROR_NO_INFORMATION => c"MISALLOC_ERROR_NO_INFORMATION",
        MISALLOC_ERROR_INVALID_BUDGET => c"MISALLOC_ERROR_INVALID_BUDGET",
        MISALLOC_ERROR_BUDGET_TOO_LARGE => c"MISALLOC_ERROR_BUDGET_TOO_LARGE",
        MISALLOC_ERROR_BATCH_FULL => c"MISALLOC_ERROR_BATCH_FULL",
        MISALLOC_ERROR_BATCH_INCOMPLETE => c"MISALLOC_ERROR_BATCH_INCOMPLETE",
        MISALLOC_ERROR_MISSING_TECHNIQUE => c"MISALLOC_ERROR_MISSING_TECHNIQUE",
        MISALLOC_ERROR_INVALID_ESTIMATE => c"MISALLOC_ERROR_INVALID_ESTIMATE",
        MISALLOC_ERROR_INVALID_HALF_LIFE => c"MISALLOC_ERROR_INVALID_HALF_LIFE",
        MISALLOC_ERROR_UNKNOWN => c"MISALLOC_ERROR_UNKNOWN",
        MISALLOC_ERROR_NULL_POINTER => c"MISALLOC_ERROR_NULL_POINTER",
        MISALLOC_ERROR_MISALIGNED_STATE => c"MISALLOC_ERROR_MISALIGNED_STATE",
        MISALLOC_ERROR_NOT_A_STATE => c"MISALLOC_ERROR_NOT_A_STATE",
        MISALLOC_ERROR_WRONG_STATE_TYPE => c"MISALLOC_ERROR_WRONG_STATE_TYPE",
        MISALLOC_ERROR_RELEASED_STATE => c"MISALLOC_ERROR_RELEASED_STATE",
        MISALLOC_ERROR_INVALID_STRATEGY => c"MISALLOC_ERROR_INVALID_STRATEGY",
        MISALLOC_ERROR_NO_ESTIMATE => c"MISALLOC_ERROR_NO_ESTIMATE",
        MISALLOC_ERROR_NOT_A_CONFIG => c"MISALLOC_ERROR_NOT_A_CONFIG",
        MISALLOC_ERROR_WRONG_CONFIG_TYPE => c"MISALLOC_ERROR_WRONG_CONFIG_TYPE",
        MISALLOC_ERROR_CORRUPT_STATE => c"MISALLOC_ERROR_CORRUPT_STATE",
        _ => c"MISALLOC_UNKNOWN_STATUS",
    }
}

/// A strategy code of a configuration: one of `MISALLOC_STRATEGY_*`, the
/// index of the strategy in `misalloc::Strategy::ALL`.
pub type misalloc_strategy = u32;

/// `Rule::Equal`: equal weights.
pub const MISALLOC_STRATEGY_EQUAL: misalloc_strategy = 0;
/// `Rule::InverseVariance`.
pub const MISALLOC_STRATEGY_INVERSE_VARIANCE: misalloc_strategy = 1;
/// `Rule::SigmaEq`.
pub const MISALLOC_STRATEGY_SIGMA_EQ: misalloc_strategy = 2;
/// `Rule::MEq`.
pub const MISALLOC_STRATEGY_MEQ: misalloc_strategy = 3;
/// `Rule::InverseSecondMoment`.
pub const MISALLOC_STRATEGY_INVERSE_SECOND_MOMENT: misalloc_strategy = 4;
/// `Rule::MEqEfficient`.
pub const MISALLOC_STRATEGY_MEQ_EFFICIENT: misalloc_strategy = 5;
/// `Strategy::Optimal`: steps towards the minimum-variance mixture.
pub const MISALLOC_STRATEGY_OPTIMAL: misalloc_strategy = 6;
/// `Strategy::KleissPittau`: the multichannel update.
pub const MISALLOC_STRATEGY_KLEISS_PITTAU: misalloc_strategy = 7;

/// What `..._update` did (`misalloc::Update`), written to its `update` output.
pub type misalloc_update = u32;

/// `Update::Updated`: `α` was recomputed (it may come out unchanged).
pub const MISALLOC_UPDATE_UPDATED: misalloc_update = 0;
/// `Update::Frozen`: adaptation is frozen; `α` kept.
pub const MISALLOC_UPDATE_FROZEN: misalloc_update = 1;
/// `Update::WarmingUp`: a technique has fewer samples than the warm-up; `α` kept.
pub const MISALLOC_UPDATE_WARMING_UP: misalloc_update = 2;
/// `Update::NoInformation`: every rule weight was zero; `α` kept.
pub const MISALLOC_UPDATE_NO_INFORMATION: misalloc_update = 3;

/// An estimate of `μ = ∫ f` with its standard error (`misalloc::Estimate<f64>`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct misalloc_estimate_f64 {
    /// The estimate of `μ`.
    pub value: f64,
    /// Its standard error; `+∞` with too few samples to estimate one. Never NaN.
    pub standard_error: f64,
    /// The number of samples behind it.
    pub samples: u64,
}

/// An estimate of `μ = ∫ f` with its standard error (`misalloc::Estimate<f32>`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct misalloc_estimate_f32 {
    /// The estimate of `μ`.
    pub value: f32,
    /// Its standard error; `+∞` with too few samples to estimate one. Never NaN.
    pub standard_error: f32,
    /// The number of samples behind it.
    pub samples: u64,
}

/// `misalloc::unit_interval`: `u ∈ [0, 1)` from the top 53 bits of `bits`,
/// exactly `(bits >> 11) / 2^53`, the `u` that `..._f64_select_u64` uses.
#[no_mangle]
pub extern "C" fn misalloc_unit_interval_f64(bits: u64) -> f64 {
    misalloc::unit_interval(bits)
}

/// `u ∈ [0, 1)` from the top 24 bits of `bits`, exactly `(bits >> 40) / 2^24`,
/// the `u` that `..._f32_select_u64` uses.
#[no_mangle]
pub extern "C" fn misalloc_unit_interval_f32(bits: u64) -> f32 {
    ops::unit_interval_f32(bits)
}

/// The extern functions of one state type as a table, so that the tests and
/// the fuzz target can drive every type with one generic function. Not part
/// of the C API (`..._functions()` are Rust functions, not in the header).
#[doc(hidden)]
pub mod testing {
    use crate::misalloc_status;

    /// The functions of state type `B` (configuration `C`, float `F`,
    /// estimate `Est`), as in the header.
    #[allow(missing_docs, clippy::type_complexity)]
    pub struct Functions<B, C, F, Est> {
        pub n: usize,
        pub size: usize,
        pub config_default: unsafe extern "C" fn(u32, *mut C) -> misalloc_status,
        pub init: unsafe extern "C" fn(*mut B, *const C) -> misalloc_status,
        pub release: unsafe extern "C" fn(*mut B) -> misalloc_status,
        pub record: unsafe extern "C" fn(*mut B, u32, F, *const F, *mut F) -> misalloc_status,
        pub learn: unsafe extern "C" fn(*mut B, u32, F, *const F) -> misalloc_status,
        pub update: unsafe extern "C" fn(*mut B, *mut u32) -> misalloc_status,
        pub select: unsafe extern "C" fn(*const B, F, *mut u32) -> misalloc_status,
        pub select_u64: unsafe extern "C" fn(*const B, u64, *mut u32) -> misalloc_status,
        pub sample_budget: unsafe extern "C" fn(*const B, u32, u32, *mut u32) -> misalloc_status,
        pub cost_budget: unsafe extern "C" fn(*const B, F, *mut u32) -> misalloc_status,
        pub estimate: unsafe extern "C" fn(*const B, *mut Est) -> misalloc_status,
        pub take_estimate: unsafe extern "C" fn(*mut B, *mut Est) -> misalloc_status,
        pub merge: unsafe extern "C" fn(*mut B, *const B) -> misalloc_status,
        pub fork: unsafe extern "C" fn(*const B, *mut B) -> misalloc_status,
        pub alpha: unsafe extern "C" fn(*const B, *mut F) -> misalloc_status,
        pub samples: unsafe extern "C" fn(*const B, *mut u64) -> misalloc_status,
    }
}

#[cfg(all(not(feature = "std"), not(test)))]
mod panic_handler {
    /// No path of this crate or of misalloc panics; a no_std staticlib still
    /// needs a handler. With `panic-never` it calls a symbol that no library
    /// defines, so that a firmware link succeeds only if the linker removed it.
    #[panic_handler]
    fn panic(_: &core::panic::PanicInfo) -> ! {
        #[cfg(feature = "panic-never")]
        {
            extern "C" {
                fn misalloc_ffi_panic_is_reachable() -> !;
            }
            // SAFETY: never runs: the symbol is undefined, so a program in
            // which this call survives dead-code elimination does not link.
            unsafe { misalloc_ffi_panic_is_reachable() }
        }
        #[cfg(not(feature = "panic-never"))]
        loop {
            core::hint::spin_loop();
        }
    }
}
