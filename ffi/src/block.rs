//! The state block: a tag, then the Rust state, in caller-owned memory.
//!
//! All the crate's pointer work on blocks is here: checking a block before
//! any of it is read as a Rust state, and writing a fresh one.

use core::mem::{align_of, size_of};
use core::ptr;

use misalloc::{ControlVariates, Estimator, Float, RunningMoments, SampleAllocator};

use crate::{
    misalloc_status, MISALLOC_ABI_VERSION, MISALLOC_ERROR_MISALIGNED_STATE, MISALLOC_ERROR_NOT_A_STATE,
    MISALLOC_ERROR_NULL_POINTER, MISALLOC_ERROR_RELEASED_STATE, MISALLOC_ERROR_WRONG_STATE_TYPE, MISALLOC_STATE_ALIGN,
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

/// The float types of the C API.
pub trait FfiFloat: Float {
    /// Its code in a block's kind.
    const CODE: u32;
    /// Its C estimate type.
    type CEstimate: Copy;
    /// The C form of an estimate.
    fn c_estimate(estimate: misalloc::Estimate<Self>) -> Self::CEstimate;
}

impl FfiFloat for f64 {
    const CODE: u32 = 1;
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
    type CEstimate = crate::misalloc_estimate_f32;
    fn c_estimate(e: misalloc::Estimate<f32>) -> Self::CEstimate {
        crate::misalloc_estimate_f32 {
            value: e.value,
            standard_error: e.standard_error,
            samples: e.samples,
        }
    }
}

/// The estimators of the C API.
pub trait FfiEstimator<const N: usize, F: Float>: Estimator<N, F> {
    /// Its code in a block's kind.
    const CODE: u32;
}

impl<const N: usize, F: Float> FfiEstimator<N, F> for RunningMoments<F> {
    const CODE: u32 = 1;
}

impl<const N: usize, F: Float> FfiEstimator<N, F> for ControlVariates<N, F> {
    const CODE: u32 = 2;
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

/// The state in a checked block, shared.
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
    Ok(unsafe { &(*slot).state })
}

/// The state in a checked block, exclusive.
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
    Ok(unsafe { &mut (*slot).state })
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
