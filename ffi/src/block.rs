//! The state block: a tag, then the Rust state, in caller-owned memory.
//!
//! All the crate's pointer work on blocks is here: checking a block before
//! any of it is read as a Rust state, and writing a fresh one.

use core::mem::{align_of, size_of};
use core::ptr;

use misalloc::{ControlVariates, Estimator, Float, RunningMoments, SampleAllocator};

use crate::{
    misalloc_status, MISALLOC_ABI_VERSION, MISALLOC_ERROR_CORRUPT_STATE, MISALLOC_ERROR_MISALIGNED_STATE,
    MISALLOC_ERROR_NOT_A_CONFIG, MISALLOC_ERROR_NOT_A_STATE, MISALLOC_ERROR_NULL_POINTER,
    MISALLOC_ERROR_RELEASED_STATE, MISALLOC_ERROR_WRONG_CONFIG_TYPE, MISALLOC_ERROR_WRONG_STATE_TYPE,
    MISALLOC_STATE_ALIGN,
};

/// "MISA": the first word of every block that holds or held a state.
const MAGIC: u32 = 0x4D49_5341;
/// "LIVE": the state may be used.
const LIVE: u32 = 0x4C49_5645;
/// "DEAD": the state was released.
const RELEASED: u32 = 0x4445_4144;

/// The first 16 bytes of a block. Plain `u32`s: any bytes are a valid tag to
/// read, so reading the tag of garbage is defined.
#[repr(C)]
#[derive(Clone, Copy)]
struct Tag {
    magic: u32,
    kind: u32,
    live: u32,
    check: u32,
}

/// The check word of a kind: a second, independent copy of it.
const fn check_word(kind: u32) -> u32 {
    !kind ^ MAGIC.rotate_left(13)
}

/// A block's contents: the tag, then the state.
#[repr(C)]
pub struct Slot<S> {
    tag: Tag,
    state: S,
}

/// "MCFG": the first word of every configuration that `..._default` filled in.
pub const CONFIG_MAGIC: u32 = 0x4D43_4647;

/// The float types of the C API.
pub trait FfiFloat: Float {
    /// Its code in a block's kind.
    const CODE: u32;
    /// The machine epsilon, as an `f64`.
    const EPSILON: f64;
    /// Half the largest finite value (the bound of every running sum), as an `f64`.
    const HALF_MAX: f64;
    /// The value as an `f64` (exact).
    fn wide(self) -> f64;
    /// Its C estimate type.
    type CEstimate: Copy;
    /// The C form of an estimate.
    fn c_estimate(estimate: misalloc::Estimate<Self>) -> Self::CEstimate;
}

impl FfiFloat for f64 {
    const CODE: u32 = 1;
    const EPSILON: f64 = f64::EPSILON;
    const HALF_MAX: f64 = f64::MAX / 2.0;
    fn wide(self) -> f64 {
        self
    }
    type CEstimate = crate::misalloc_estimate_f64;
    fn c_estimate(e: misalloc::Estimate<f64>) -> Self::CEstimate {
        crate::misalloc_estimate_f64 {
            value: e.value,
            standard_error: e.standard_error,
            samples: e.samples,
        }
    }
}

impl FfiFloat for f32 {
    const CODE: u32 = 2;
    const EPSILON: f64 = f32::EPSILON as f64;
    const HALF_MAX: f64 = (f32::MAX / 2.0) as f64;
    fn wide(self) -> f64 {
        f64::from(self)
    }
    type CEstimate = crate::misalloc_estimate_f32;
    fn c_estimate(e: misalloc::Estimate<f32>) -> Self::CEstimate {
        crate::misalloc_estimate_f32 {
            value: e.value,
            standard_error: e.standard_error,
            samples: e.samples,
        }
    }
}

/// Finite and at most `MAX / 2` in magnitude: the bound of every running sum.
fn half_bounded<F: FfiFloat>(x: F) -> bool {
    x.wide().abs() <= F::HALF_MAX
}

/// `+0.0`, the value of every field of an empty stream.
fn positive_zero<F: FfiFloat>(x: F) -> bool {
    x.wide().to_bits() == 0
}

/// A stream a state can hold: the mean finite and at most `MAX_ABS` in
/// magnitude, the sum of squared deviations in `[0, MAX / 2]`, both `+0`
/// when empty (the checks of a decoded checkpoint, but the `f32` carry's).
fn stream_valid<F: FfiFloat>(count: u64, mean: F, sum_sq_dev: F) -> bool {
    let s = sum_sq_dev.wide();
    mean.wide().abs() <= F::MAX_ABS.wide()
        && (0.0..=F::HALF_MAX).contains(&s)
        && (count > 0 || (positive_zero(mean) && positive_zero(sum_sq_dev)))
}

/// The estimators of the C API.
pub trait FfiEstimator<const N: usize, F: FfiFloat>: Estimator<N, F> {
    /// Its code in a block's kind.
    const CODE: u32;
    /// Whether its fields are ones a state can hold, checked in time linear
    /// in its size, for a state whose techniques hold `samples` samples in
    /// all (an estimator never holds more: `learn` feeds the techniques
    /// alone, `take_estimate` empties the estimator alone).
    fn consistent(&self, samples: u64) -> bool;
}

impl<const N: usize, F: FfiFloat> FfiEstimator<N, F> for RunningMoments<F> {
    const CODE: u32 = 1;
    fn consistent(&self, samples: u64) -> bool {
        self.count() <= samples && stream_valid(self.count(), self.mean(), self.sum_sq_dev())
    }
}

impl<const N: usize, F: FfiFloat> FfiEstimator<N, F> for ControlVariates<N, F> {
    const CODE: u32 = 2;
    fn consistent(&self, samples: u64) -> bool {
        let y = self.ratio_stream();
        if self.count() > samples || !stream_valid(y.count(), y.mean(), y.sum_sq_dev()) {
            return false;
        }
        let c = self.co_moments();
        let mut fine = c.z_mean.iter().chain(&c.zy_sum_dev).all(|&z| half_bounded(z));
        for (j, row) in c.z_sum_sq_dev.iter().enumerate() {
            for (k, &x) in row.iter().enumerate() {
                fine &= match k.cmp(&j) {
                    core::cmp::Ordering::Less => true, // never read
                    core::cmp::Ordering::Equal => half_bounded(x) && x.wide() >= 0.0,
                    core::cmp::Ordering::Greater => half_bounded(x),
                };
            }
        }
        fine
    }
}

/// The checks every call makes of a state after its tag's, in time linear
/// in `N` (plus the `N²` co-moments of control variates): a valid
/// configuration (`Config::validate`, a warm-up of at least 2); `α` finite,
/// at least the floor, at most `1 + 4Nε` each and `|Σ α − 1| ≤ 4Nε` (the sum
/// in index order, as a decoded checkpoint is checked: every `α` a run
/// reaches is within it); every technique's streams ones a state can hold;
/// the estimator's too, with no more samples than the techniques'.
/// `MISALLOC_ERROR_CORRUPT_STATE` otherwise.
fn consistent<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    state: &SampleAllocator<N, F, E>,
) -> Result<(), misalloc_status> {
    let config = state.config();
    let mut fine = config.validate().is_ok() && config.warmup().samples() >= 2;
    #[allow(clippy::cast_precision_loss)] // N ≤ 255.
    let tolerance = 4.0 * N as f64 * F::EPSILON;
    let floor = config.floor();
    let mut sum = F::default();
    for &a in state.alpha() {
        // `a ≥ floor ≥ 0` is false for NaN; `≤ 1 + tolerance` for `+∞`.
        fine &= a >= floor && a.wide() <= 1.0 + tolerance;
        sum += a;
    }
    fine &= (sum.wide() - 1.0).abs() <= tolerance;
    let mut samples = 0_u64;
    for i in 0..N {
        match state.technique(i) {
            Some(t) => {
                let count = t.count();
                samples = samples.saturating_add(count);
                let (eq, own) = (t.balance_stream(), t.own_stream());
                fine &= stream_valid(count, eq.mean(), eq.sum_sq_dev())
                    && stream_valid(count, own.mean(), own.sum_sq_dev());
            }
            None => fine = false,
        }
    }
    fine &= state.estimator().consistent(samples);
    if fine {
        Ok(())
    } else {
        Err(MISALLOC_ERROR_CORRUPT_STATE)
    }
}

/// The state type of a block, and its tag's kind.
pub struct Kind<const N: usize, F, E>(core::marker::PhantomData<(F, E)>);

impl<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>> Kind<N, F, E> {
    /// `N`, float, estimator and ABI version in one word. `N ≤ 255` (the
    /// header has `N ≤ 8`), asserted at compile time.
    #[allow(clippy::cast_possible_truncation)] // N ≤ 255: asserted below.
    pub const KIND: u32 = {
        assert!(N <= 255);
        (MISALLOC_ABI_VERSION << 24) | (E::CODE << 16) | (F::CODE << 8) | (N as u32)
    };

    /// Whether a block of `size` bytes aligned to [`MISALLOC_STATE_ALIGN`]
    /// holds this kind's [`Slot`]: the generated code asserts it at compile time.
    pub const fn fits(size: usize) -> bool {
        size_of::<Slot<SampleAllocator<N, F, E>>>() <= size
            && align_of::<Slot<SampleAllocator<N, F, E>>>() <= MISALLOC_STATE_ALIGN
            && !core::mem::needs_drop::<SampleAllocator<N, F, E>>()
    }
}

/// The tag of a block, after the null and alignment checks.
///
/// # Safety
///
/// `block`, if not null, points to at least 16 readable bytes.
unsafe fn tag_of<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(block: *const u8) -> Result<(), misalloc_status> {
    if block.is_null() {
        return Err(MISALLOC_ERROR_NULL_POINTER);
    }
    if !(block as usize).is_multiple_of(MISALLOC_STATE_ALIGN) {
        return Err(MISALLOC_ERROR_MISALIGNED_STATE);
    }
    // SAFETY: not null, aligned (to 8 ≥ align_of::<Tag>()), 16 readable bytes
    // by the caller's contract; every bit pattern is a valid `Tag`. Volatile:
    // the bytes are whatever the C side left there, uninitialised included.
    let tag = unsafe { ptr::read_volatile(block.cast::<Tag>()) };
    if tag.magic != MAGIC || tag.check != check_word(tag.kind) {
        return Err(MISALLOC_ERROR_NOT_A_STATE);
    }
    if tag.kind != Kind::<N, F, E>::KIND {
        return Err(MISALLOC_ERROR_WRONG_STATE_TYPE);
    }
    match tag.live {
        LIVE => Ok(()),
        RELEASED => Err(MISALLOC_ERROR_RELEASED_STATE),
        _ => Err(MISALLOC_ERROR_NOT_A_STATE),
    }
}

/// The state in a checked block, shared: the tag checked, then the state
/// (`MISALLOC_ERROR_CORRUPT_STATE` for one that fails [`consistent`]).
///
/// # Safety
///
/// `block`, if not null, points to a block of this kind's size (readable),
/// and no `&mut` to it lives while the result does.
pub unsafe fn state_ref<'a, const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *const u8,
) -> Result<&'a SampleAllocator<N, F, E>, misalloc_status> {
    // SAFETY: forwarded contract.
    unsafe { tag_of::<N, F, E>(block)? };
    let slot = block.cast::<Slot<SampleAllocator<N, F, E>>>();
    // SAFETY: aligned and big enough (`fits`, asserted for every block type);
    // the tag says `..._init` or `..._fork` wrote a state of this type there
    // (what this cannot rule out is the crate documentation's list).
    let state = unsafe { &(*slot).state };
    consistent(state)?;
    Ok(state)
}

/// The state in a checked block, exclusive (checked as by [`state_ref`]).
///
/// # Safety
///
/// `block`, if not null, points to a writable block of this kind's size, and
/// no other reference to it lives while the result does.
pub unsafe fn state_mut<'a, const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *mut u8,
) -> Result<&'a mut SampleAllocator<N, F, E>, misalloc_status> {
    // SAFETY: forwarded contract.
    unsafe { tag_of::<N, F, E>(block)? };
    let slot = block.cast::<Slot<SampleAllocator<N, F, E>>>();
    // SAFETY: as in `state_ref`, and exclusive by the caller's contract.
    let state = unsafe { &mut (*slot).state };
    consistent(state)?;
    Ok(state)
}

/// Checks that `block` may receive a new state (not null, aligned); its
/// contents are not read.
pub fn writable(block: *mut u8) -> Result<(), misalloc_status> {
    if block.is_null() {
        return Err(MISALLOC_ERROR_NULL_POINTER);
    }
    if !(block as usize).is_multiple_of(MISALLOC_STATE_ALIGN) {
        return Err(MISALLOC_ERROR_MISALIGNED_STATE);
    }
    Ok(())
}

/// Writes a live state into a block that passed [`writable`].
///
/// # Safety
///
/// `block` points to a writable block of this kind's size, not null and
/// aligned, with no reference to it alive.
pub unsafe fn put<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(block: *mut u8, state: SampleAllocator<N, F, E>) {
    let kind = Kind::<N, F, E>::KIND;
    let slot = Slot {
        tag: Tag {
            magic: MAGIC,
            kind,
            live: LIVE,
            check: check_word(kind),
        },
        state,
    };
    // SAFETY: by the contract; `fits` makes the block big and aligned enough.
    unsafe { ptr::write(block.cast::<Slot<SampleAllocator<N, F, E>>>(), slot) };
}

/// Marks a checked block released: every later call but `..._init` on it
/// returns `MISALLOC_ERROR_RELEASED_STATE`.
///
/// # Safety
///
/// As [`state_mut`].
pub unsafe fn release<const N: usize, F: FfiFloat, E: FfiEstimator<N, F>>(
    block: *mut u8,
) -> Result<(), misalloc_status> {
    // SAFETY: forwarded contract.
    unsafe { tag_of::<N, F, E>(block)? };
    // SAFETY: checked above: not null, aligned, a live block of this kind. The
    // state needs no drop (`fits`).
    unsafe {
        ptr::write_volatile(
            ptr::addr_of_mut!((*block.cast::<Slot<SampleAllocator<N, F, E>>>()).tag.live),
            RELEASED,
        )
    };
    Ok(())
}

/// The tag of a configuration of `N` techniques in `F`: its magic number and kind.
pub const fn config_tag<const N: usize, F: FfiFloat>() -> [u32; 2] {
    #[allow(clippy::cast_possible_truncation)] // N ≤ 255: asserted below.
    let kind = {
        assert!(N <= 255);
        (MISALLOC_ABI_VERSION << 24) | (F::CODE << 8) | (N as u32)
    };
    [CONFIG_MAGIC, kind]
}

/// Checks the tag (the first 8 bytes) of a configuration, before any other
/// byte of it is read.
///
/// # Safety
///
/// `config` is not null and points to at least 8 readable bytes.
pub unsafe fn config_tag_check<const N: usize, F: FfiFloat>(config: *const u8) -> Result<(), misalloc_status> {
    // SAFETY: by the contract; any bits are valid `u32`s; read unaligned.
    let [magic, kind] = unsafe { ptr::read_unaligned(config.cast::<[u32; 2]>()) };
    let [want_magic, want_kind] = config_tag::<N, F>();
    if magic != want_magic {
        Err(MISALLOC_ERROR_NOT_A_CONFIG)
    } else if kind != want_kind {
        Err(MISALLOC_ERROR_WRONG_CONFIG_TYPE)
    } else {
        Ok(())
    }
}
