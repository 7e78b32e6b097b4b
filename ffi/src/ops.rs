//! The operations behind the generated extern functions, generic over `N`,
//! the float type and the estimator. Each checks every pointer and the block
//! before it touches anything, computes the result, and writes outputs only
//! on success: on error nothing is written.

use core::ptr;

use misalloc::{Config, SampleAllocator, Strategy, Update, Warmup};

use crate::block::{self, FfiEstimator, FfiFloat};
use crate::{
    misalloc_status, status_of, MISALLOC_ERROR_CORRUPT_STATE, MISALLOC_ERROR_INVALID_STRATEGY,
    MISALLOC_ERROR_NO_ESTIMATE, MISALLOC_ERROR_NULL_POINTER, MISALLOC_OK, MISALLOC_UPDATE_FROZEN,
    MISALLOC_UPDATE_NO_INFORMATION, MISALLOC_UPDATE_UPDATED, MISALLOC_UPDATE_WARMING_UP,
};

/// `(bits >> 40) / 2^24`: the `f32` uniform of `select_rng`.
/// The formula of misalloc's private `UniformBits for f32`; the tests check
/// that `..._select_u64` (which goes through `select_rng`) agrees with it.
pub fn unit_interval_f32(bits: u64) -> f32 {
    #[allow(clippy::cast_precision_loss)] // bits >> 40 < 2^24: exact.
    let top = (bits >> 40) as f32;
    top * (1.0 / 16_777_216.0)
}

/// A generator that returns one number, for `select_rng` from a `uint64_t`.
pub struct Once(pub u64);

impl rand_core::TryRng for Once {
    type Error = core::convert::Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        #[allow(clippy::cast_possible_truncation)] // the low half, on purpose.
        Ok(self.0 as u32)
    }
    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        Ok(self.0)
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        for (d, s) in dst.iter_mut().zip(self.0.to_le_bytes().iter().cycle()) {
            *d = *s;
        }
        Ok(())
    }
}

/// The configuration as C passes it; the generated `misalloc_configN_F` has
/// this layout (asserted there).
#[repr(C)]
pub struct CConfig<const N: usize, F> {
    /// `CONFIG_MAGIC`, written by `..._default`.
    pub magic: u32,
    /// `N`, the float type and the ABI version, written by `..._default`.
    pub kind: u32,
    /// A `MISALLOC_STRATEGY_*` code.
    pub strategy: u32,
    /// Warm-up samples per technique, 2 to 65 535.
    pub warmup: u32,
    /// The defensive floor per technique.
    pub floor: F,
    /// The cost per sample of each technique.
    pub costs: [F; N],
}

type S<const N: usize, F, E> = SampleAllocator<N, F, E>;

fn code(result: Result<(), misalloc_status>) -> misalloc_status {
    match result {
        Ok(()) => MISALLOC_OK,
        Err(status) => status,
    }
}

/// Reads `N` values from a C array of any alignment.
///
/// # Safety
///
/// `array`, if not null, points to `N` readable values.
unsafe fn read_array<const N: usize, T: Copy>(array: *const T) -> Result<[T; N], misalloc_status> {
    if array.is_null() {
        return Err(MISALLOC_ERROR_NULL_POINTER);
    }
    // SAFETY: by the contract; `[T; N]` has no invalid bit patterns for the
    // `f32`, `f64`, `u32`, `u64` this is used with.
    Ok(unsafe { ptr::read_unaligned(array.cast::<[T; N]>()) })
}

/// Checks that an output pointer is not null.
fn out<T>(p: *mut T) -> Result<(), misalloc_status> {
    if p.is_null() {
        Err(MISALLOC_ERROR_NULL_POINTER)
    } else {
        Ok(())
    }
}

/// Writes a value to a checked output of any alignment.
///
/// # Safety
///
/// `p` is not null and points to writable memory for a `T`.
unsafe fn put<T>(p: *mut T, value: T) {
    // SAFETY: by the contract.
    unsafe { ptr::write_unaligned(p, value) }
}

fn index(technique: usize) -> u32 {
    u32::try_from(technique).unwrap_or(u32::MAX)
}

fn rust_config<const N: usize, F: FfiFloat>(c: &CConfig<N, F>) -> Result<Config<N, F>, misalloc_status> {
    let strategy = usize::try_from(c.strategy)
        .ok()
        .and_then(|i| Strategy::ALL.get(i).copied())
        .ok_or(MISALLOC_ERROR_INVALID_STRATEGY)?;
    let warmup = Warmup::try_from(u64::from(c.warmup)).map_err(status_of)?;
    let config = Config::new(strategy)
        .with_costs(c.costs)
        .with_floor(c.floor)
        .with_warmup(warmup);
    config.validate().map_err(status_of)?;
    Ok(config)
}

/// `Config::new(strategy)` as a C configuration.
///
/// # Safety
///
/// `config`, if not null, is writable.
pub unsafe fn config_default<const N: usize, F: FfiFloat>(
    strategy: u32,
    config: *mut CConfig<N, F>,
) -> misalloc_status {
    code((|| {
        out(config)?;
        let s = usize::try_from(strategy)
            .ok()
            .and_then(|i| Strategy::ALL.get(i).copied())
            .ok_or(MISALLOC_ERROR_INVALID_STRATEGY)?;
        let c = Config::<N, F>::new(s);
        let [magic, kind] = block::config_tag::<N, F>();
        let value = CConfig {
            magic,
            kind,
            strategy,
            warmup: u32::from(c.warmup().samples()),
            floor: c.floor(),
            costs: *c.costs(),
        };
        // SAFETY: checked not null; writable by the contract.
        unsafe { put(config, value) };
        Ok(())
    })())
}

/// `SampleAllocator::with_estimator(config)` into `block`.
///
/// # Safety
///
/// `block`, if not null, is writable for the block size; `config`, if not
/// null, readable.
pub unsafe fn init<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *mut u8,
    config: *const CConfig<N, F>,
) -> misalloc_status {
    code((|| {
        block::writable(block)?;
        if config.is_null() {
            return Err(MISALLOC_ERROR_NULL_POINTER);
        }
        // SAFETY: not null; every configuration type starts with its 8-byte
        // tag, readable by the contract. Checked before the rest is read, so
        // a smaller configuration of another type is not read past.
        unsafe { block::config_tag_check::<N, F>(config.cast())? };
        // SAFETY: not null, readable by the contract, of this type (its tag);
        // all fields are plain numbers (any bits valid); read unaligned.
        let c = unsafe { ptr::read_unaligned(config) };
        let state = S::<N, F, E>::with_estimator(rust_config(&c)?).map_err(status_of)?;
        // SAFETY: checked writable (not null, aligned); no reference to it lives.
        unsafe { block::put(block, state) };
        Ok(())
    })())
}

/// Marks `block` released.
///
/// # Safety
///
/// `block`, if not null, is a writable block.
pub unsafe fn release<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(block: *mut u8) -> misalloc_status {
    // SAFETY: forwarded contract.
    code(unsafe { block::release::<N, F, E>(block) })
}

/// `record` (or `learn` when `learn_only`).
///
/// # Safety
///
/// `block` a block or null; `pdfs` `N` readable values or null;
/// `contribution` writable or null; none inside the block.
pub unsafe fn record<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *mut u8,
    technique: u32,
    f: F,
    pdfs: *const F,
    contribution: *mut F,
    learn_only: bool,
) -> misalloc_status {
    code((|| {
        // SAFETY: forwarded contract.
        let pdfs = unsafe { read_array::<N, F>(pdfs)? };
        // SAFETY: forwarded contract; the only reference to the block.
        let state = unsafe { block::state_mut::<N, F, E>(block)? };
        let technique = usize::try_from(technique).unwrap_or(usize::MAX);
        if learn_only {
            state.learn(technique, f, &pdfs).map_err(status_of)?;
        } else {
            let c = state.record(technique, f, &pdfs).map_err(status_of)?;
            if !contribution.is_null() {
                // SAFETY: not null, writable by the contract.
                unsafe { put(contribution, c) };
            }
        }
        Ok(())
    })())
}

/// `update`.
///
/// # Safety
///
/// `block` a block or null; `update` writable or null.
pub unsafe fn update<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *mut u8,
    update: *mut u32,
) -> misalloc_status {
    code((|| {
        // SAFETY: forwarded contract.
        let state = unsafe { block::state_mut::<N, F, E>(block)? };
        let what = match state.update() {
            Update::Updated => MISALLOC_UPDATE_UPDATED,
            Update::Frozen => MISALLOC_UPDATE_FROZEN,
            Update::WarmingUp => MISALLOC_UPDATE_WARMING_UP,
            Update::NoInformation => MISALLOC_UPDATE_NO_INFORMATION,
        };
        if !update.is_null() {
            // SAFETY: not null, writable by the contract.
            unsafe { put(update, what) };
        }
        Ok(())
    })())
}

/// `select(u)`, or `select_rng` with a generator that returns `bits`.
///
/// # Safety
///
/// `block` a block or null; `technique` writable or null.
pub unsafe fn select<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *const u8,
    u: Option<F>,
    bits: u64,
    technique: *mut u32,
) -> misalloc_status {
    code((|| {
        out(technique)?;
        // SAFETY: forwarded contract.
        let state = unsafe { block::state_ref::<N, F, E>(block)? };
        let i = match u {
            Some(u) => state.select(u),
            None => state.select_rng(&mut Once(bits)),
        };
        // SAFETY: checked not null; writable by the contract.
        unsafe { put(technique, index(i)) };
        Ok(())
    })())
}

/// `sample_budget`.
///
/// # Safety
///
/// `block` a block or null; `counts` `N` writable values or null.
pub unsafe fn sample_budget<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *const u8,
    budget: u32,
    min_per_technique: u32,
    counts: *mut u32,
) -> misalloc_status {
    code((|| {
        out(counts)?;
        // SAFETY: forwarded contract.
        let state = unsafe { block::state_ref::<N, F, E>(block)? };
        let c = state.sample_budget(budget, min_per_technique);
        // SAFETY: checked not null; `N` writable values by the contract.
        unsafe { put(counts.cast::<[u32; N]>(), c) };
        Ok(())
    })())
}

/// `cost_budget`.
///
/// # Safety
///
/// `block` a block or null; `counts` `N` writable values or null.
pub unsafe fn cost_budget<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *const u8,
    budget: F,
    counts: *mut u32,
) -> misalloc_status {
    code((|| {
        out(counts)?;
        // SAFETY: forwarded contract.
        let state = unsafe { block::state_ref::<N, F, E>(block)? };
        let c = state.cost_budget(budget).map_err(status_of)?;
        // SAFETY: checked not null; `N` writable values by the contract.
        unsafe { put(counts.cast::<[u32; N]>(), c) };
        Ok(())
    })())
}

/// `estimate`, or `take_estimate` when `take` (which, unlike Rust's, leaves
/// the state unchanged when there is no estimate). An estimate whose value
/// is not finite or whose standard error is NaN (a control-variate fit of
/// co-moments that passed the state check but no run holds) is
/// `MISALLOC_ERROR_CORRUPT_STATE`, checked before `take` empties anything.
///
/// # Safety
///
/// `block` a block or null; `estimate` writable or null.
pub unsafe fn estimate<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *mut u8,
    estimate: *mut F::CEstimate,
    take: bool,
) -> misalloc_status {
    code((|| {
        out(estimate)?;
        let value = if take {
            // SAFETY: forwarded contract.
            let state = unsafe { block::state_mut::<N, F, E>(block)? };
            finite(state.estimate().ok_or(MISALLOC_ERROR_NO_ESTIMATE)?)?;
            state.take_estimate().ok_or(MISALLOC_ERROR_NO_ESTIMATE)?
        } else {
            // SAFETY: forwarded contract.
            let state = unsafe { block::state_ref::<N, F, E>(block)? };
            finite(state.estimate().ok_or(MISALLOC_ERROR_NO_ESTIMATE)?)?
        };
        // SAFETY: checked not null; writable by the contract.
        unsafe { put(estimate, F::c_estimate(value)) };
        Ok(())
    })())
}

/// The estimate, if its value is finite and its standard error not NaN.
fn finite<F: FfiFloat>(e: misalloc::Estimate<F>) -> Result<misalloc::Estimate<F>, misalloc_status> {
    let se = e.standard_error.wide();
    if e.value.wide().is_finite() && !se.is_nan() {
        Ok(e)
    } else {
        Err(MISALLOC_ERROR_CORRUPT_STATE)
    }
}

/// `merge(other)`; `other` may be `block` itself (it is copied first).
///
/// # Safety
///
/// `block` and `other` blocks or null.
pub unsafe fn merge<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *mut u8,
    other: *const u8,
) -> misalloc_status {
    code((|| {
        // A copy, whose borrow of `other` ends before `block` is borrowed.
        // SAFETY: forwarded contract; no `&mut` to `other` lives.
        let other = unsafe { block::state_ref::<N, F, E>(other)? }.clone();
        // SAFETY: forwarded contract; the only reference to the block.
        let state = unsafe { block::state_mut::<N, F, E>(block)? };
        state.merge(&other).map_err(status_of)
    })())
}

/// `fork()` into `fork`, which may be `block` itself.
///
/// # Safety
///
/// `block` a block or null; `fork` a writable block or null.
pub unsafe fn fork<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *const u8,
    fork: *mut u8,
) -> misalloc_status {
    code((|| {
        block::writable(fork)?;
        // SAFETY: forwarded contract; the borrow ends with this statement.
        let forked = unsafe { block::state_ref::<N, F, E>(block)? }.fork();
        // SAFETY: checked writable; no reference to either block lives.
        unsafe { block::put(fork, forked) };
        Ok(())
    })())
}

/// `alpha()` into `alpha`.
///
/// # Safety
///
/// `block` a block or null; `alpha` `N` writable values or null.
pub unsafe fn alpha<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *const u8,
    alpha: *mut F,
) -> misalloc_status {
    code((|| {
        out(alpha)?;
        // SAFETY: forwarded contract.
        let a = *unsafe { block::state_ref::<N, F, E>(block)? }.alpha();
        // SAFETY: checked not null; `N` writable values by the contract.
        unsafe { put(alpha.cast::<[F; N]>(), a) };
        Ok(())
    })())
}

/// `samples()` into `samples`.
///
/// # Safety
///
/// `block` a block or null; `samples` `N` writable values or null.
pub unsafe fn samples<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *const u8,
    samples: *mut u64,
) -> misalloc_status {
    code((|| {
        out(samples)?;
        // SAFETY: forwarded contract.
        let s = unsafe { block::state_ref::<N, F, E>(block)? }.samples();
        // SAFETY: checked not null; `N` writable values by the contract.
        unsafe { put(samples.cast::<[u64; N]>(), s) };
        Ok(())
    })())
}
