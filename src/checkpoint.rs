//! Checkpoints (the `serde` feature): every state type serialises, and
//! deserialises only to a state that a run of the crate could have reached.
//!
//! A checkpoint is a [`Header`] (the format [`VERSION`], the state type, the
//! float type and the technique count `N`) followed by the state's fields as
//! stored ([`Checkpointed::Stored`], opaque), in a format of the caller's
//! choice: `postcard` on a microcontroller or over MPI, JSON for a person.
//! Floats are stored as they are, so in a format that reads every float back
//! as it was written a checkpoint restores the state bit for bit, and a run
//! resumed from one gives the bits of the run that was never interrupted.
//! Nothing is stored that could be recomputed (the retention `λ` of
//! [`Forgetting`] follows from its half-life on decoding).
//!
//! Which formats give bit-exact resume: binary ones that store the float's
//! bits (`postcard`, `bincode`, CBOR, MessagePack), and `serde_json` with
//! its `float_roundtrip` feature. `serde_json` with its default features
//! reads some `f64` floats back an ulp off (7 % of the floats of the test
//! suite's allocator checkpoints; none of their `f32` ones): such a
//! checkpoint still decodes, to a valid state whose floats are each within
//! an ulp of the checkpointed ones, and the run resumes, but not with the
//! uninterrupted run's bits. A [`TechniqueSequence`] is the exception in
//! principle: its counts are checked exactly against its `α`
//! (`|n_i − β_i t| < 1`), so an `α` an ulp off can be refused (`"counts"`;
//! none of 432 such round trips was); checkpoint it in a bit-exact format.
//!
//! Every state the public calls reach (samples recorded and learned,
//! updates, forks, merges of states of other configurations, strategies or
//! half-lives, a state merged with itself until its counts reach the count
//! type) checkpoints and restores to an equal state. The checks are the
//! invariants those calls keep, no stricter: under a [`crate::Rule`] the
//! adapter's window is empty because [`SampleAllocator::merge`] does not
//! take another strategy's window there, and a technique's weight is at
//! most its count because a merge beyond the count type is
//! [`Error::Overflow`] instead of a saturated count.
//!
//! Decoding validates: a corrupted or hand-edited checkpoint (a NaN or
//! infinite moment, a negative sum of squares, counts that disagree, `α` off
//! the simplex or below the floor, an invalid configuration, another `N`,
//! another state or float type, an unknown version) is an [`Error`], never a
//! state that breaks later. What is checked is each type's invariants, as its
//! documentation states them and the test suite's oracle asserts them.
//!
//! Two paths:
//!
//! * **Direct**: `Serialize` and `Deserialize` on the state types themselves.
//!   A refused checkpoint is the format's error, made by
//!   `serde::de::Error::custom` from the [`Error`]. Whether the [`Error`]'s
//!   text reaches the caller is the format's: `serde_json` keeps it (its
//!   message reads `checkpoint holds an invalid state (alpha off the
//!   simplex)`, with the position); `postcard` drops every custom message
//!   and reports `postcard::Error::SerdeDeCustom` ("Serde Deserialization
//!   Error") whatever the reason. For the reason in any format, take the
//!   typed path.
//! * **Typed**: decode a [`Checkpoint<T>`] (the same bytes), then
//!   [`Checkpoint::restore`] it, whose error is the [`Error`] itself
//!   ([`Error::InvalidCheckpoint`], [`Error::UnsupportedVersion`],
//!   [`Error::TechniqueCountMismatch`]). A state of another `N` usually fails
//!   to decode at all in a format without field names (its arrays have
//!   another length); decode the [`Header`] alone first (it is a prefix of
//!   every checkpoint: `postcard::take_from_bytes`) and [`Header::check`] it
//!   for the typed error.
//!
//! ```
//! use misalloc::checkpoint::{Checkpoint, Header};
//! use misalloc::{Config, Error, Rule, SampleAllocator};
//!
//! let mut mis = SampleAllocator::<2>::new(Config::new(Rule::MEq))?;
//! mis.record(0, 1.0, &[1.0, 0.5])?;
//! // Any serde format; here a `Checkpoint` kept as a value.
//! let stored = Checkpoint::of(&mis);
//! assert_eq!(stored.header(), Header::of::<SampleAllocator<2>>());
//! assert_eq!(stored.restore()?, mis);
//! // A header of another N is refused with a typed error.
//! assert_eq!(
//!     Header::of::<SampleAllocator<3>>().check::<SampleAllocator<2>>(),
//!     Err(Error::TechniqueCountMismatch { found: 3, expected: 2 })
//! );
//! # Ok::<(), misalloc::Error>(())
//! ```

use core::fmt;
use core::marker::PhantomData;

use serde::de::{self, DeserializeOwned, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeTuple, Serializer};
use serde::{Deserialize, Serialize};

use crate::accumulator::{RunningMoments, TechniqueAccumulator};
use crate::adapter::{Adapter, FRESH, FROZEN};
use crate::allocator::SampleAllocator;
use crate::config::{Config, Warmup};
use crate::control::ControlVariates;
use crate::epochs::PrecisionWeighted;
use crate::error::Error;
use crate::estimator::Estimator;
use crate::estimators::{Batch, BatchControls, NoControlVariates, RunningEstimate};
use crate::exact::weight62;
use crate::float::Float;
use crate::forgetting::{DecayingAccumulator, Forgetting, HalfLife};
use crate::memory::{Cumulative, Memory};
use crate::mixture::Mixture;
use crate::moments::TechniqueMoments;
use crate::regression::fit_control_variates;
use crate::scale::Scale;
use crate::sequence::TechniqueSequence;
use crate::strategy::Strategy;

/// The checkpoint format version this build writes and reads.
pub const VERSION: u32 = 2;

pub(crate) mod sealed {
    use crate::accumulator::Compensated;

    /// What a checkpoint needs of a float type: serde, its width, and its
    /// accumulator carry as two floats.
    pub trait StoredFloat: serde::Serialize + serde::de::DeserializeOwned + Compensated {
        /// 32 or 64.
        const BITS: u8;
        /// The carry as two floats (zeros for `f64`, which carries nothing).
        fn carry_parts(carry: Self::Carry) -> [Self; 2];
        /// The carry of two stored floats, `None` if no state holds it: for
        /// `f64` anything but two positive zeros; for `f32` a NaN or
        /// infinite part, or one beyond the bounds of the sums it corrects.
        fn carry_from_parts(parts: [Self; 2]) -> Option<Self::Carry>;
    }

    /// The types a checkpoint can be made of; sealed.
    pub trait Sealed {}
}

pub use sealed::StoredFloat;

impl StoredFloat for f64 {
    const BITS: u8 = 64;
    fn carry_parts((): ()) -> [f64; 2] {
        [0.0; 2]
    }
    fn carry_from_parts(parts: [f64; 2]) -> Option<()> {
        (parts.iter().all(|p| p.to_bits() == 0)).then_some(())
    }
}

impl StoredFloat for f32 {
    const BITS: u8 = 32;
    fn carry_parts(carry: [f32; 2]) -> [f32; 2] {
        carry
    }
    fn carry_from_parts([mean_error, sum_error]: [f32; 2]) -> Option<[f32; 2]> {
        let fine = mean_error.is_finite()
            && sum_error.is_finite()
            && mean_error.abs() <= <f32 as Float>::MAX_ABS
            && sum_error.abs() <= f32::MAX / 2.0;
        fine.then_some([mean_error, sum_error])
    }
}

/// A state type that checkpoints: what it stores, and the validating way back.
/// Sealed; implemented by every state type of the crate.
pub trait Checkpointed: Sized + sealed::Sealed {
    /// The fields as stored (opaque: decoded, then checked by
    /// [`Checkpointed::restore`]).
    type Stored: Serialize + DeserializeOwned + Clone + fmt::Debug + PartialEq;
    /// Which state type (and, for generic states, which estimator, memory or
    /// controls) the checkpoint holds.
    const KIND: u16;
    /// The technique count `N` (0 for types without one).
    const TECHNIQUES: u32;
    /// The float type's width, 32 or 64.
    const FLOAT_BITS: u8;
    /// The fields as stored.
    fn store(&self) -> Self::Stored;
    /// The state of stored fields, if it holds every invariant of the type.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidCheckpoint`] naming the first field or check that fails.
    fn restore(stored: Self::Stored) -> Result<Self, Error>;
    /// The samples recorded, for a batch's controls (`None` without).
    #[doc(hidden)]
    fn recorded(&self) -> Option<u64> {
        None
    }
}

/// What every checkpoint starts with: the format version, the state type,
/// the float type and the technique count.
///
/// ```
/// use misalloc::checkpoint::{Header, VERSION};
/// use misalloc::{Error, Mixture};
/// let header = Header::of::<Mixture<3, f32>>();
/// assert_eq!((header.version, header.techniques, header.float_bits), (VERSION, 3, 32));
/// assert!(header.check::<Mixture<3, f32>>().is_ok());
/// assert_eq!(
///     Header { version: 7, ..header }.check::<Mixture<3, f32>>(),
///     Err(Error::UnsupportedVersion { found: 7 })
/// );
/// assert_eq!(header.check::<Mixture<3>>(), Err(Error::InvalidCheckpoint { what: "float type" }));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Header {
    /// The format version ([`VERSION`] when written by this build).
    pub version: u32,
    /// The state type ([`Checkpointed::KIND`]).
    pub kind: u16,
    /// The technique count `N` (0 for types without one).
    pub techniques: u32,
    /// The float type's width, 32 or 64.
    pub float_bits: u8,
}

impl Header {
    /// The header of a checkpoint of `T` written by this build.
    #[must_use]
    pub const fn of<T: Checkpointed>() -> Self {
        Header {
            version: VERSION,
            kind: T::KIND,
            techniques: T::TECHNIQUES,
            float_bits: T::FLOAT_BITS,
        }
    }

    /// Whether a checkpoint with this header can be restored as a `T`.
    ///
    /// # Errors
    ///
    /// Checked in this order: [`Error::UnsupportedVersion`] for another
    /// version; [`Error::InvalidCheckpoint`] for another state type
    /// (`"state type"`) or float type (`"float type"`);
    /// [`Error::TechniqueCountMismatch`] for another `N`.
    pub const fn check<T: Checkpointed>(&self) -> Result<(), Error> {
        if self.version != VERSION {
            return Err(Error::UnsupportedVersion { found: self.version });
        }
        if self.kind != T::KIND {
            return Err(invalid("state type"));
        }
        if self.float_bits != T::FLOAT_BITS {
            return Err(invalid("float type"));
        }
        if self.techniques != T::TECHNIQUES {
            return Err(Error::TechniqueCountMismatch {
                found: self.techniques,
                expected: T::TECHNIQUES,
            });
        }
        Ok(())
    }
}

/// A checkpoint of a `T` as decoded, not yet checked: its [`Header`] and the
/// fields as stored. What the state types serialise as; decode one and
/// [`Checkpoint::restore`] it for the typed [`Error`].
///
/// ```
/// use misalloc::checkpoint::Checkpoint;
/// use misalloc::RunningMoments;
/// let mut r = RunningMoments::<f32>::new();
/// r.push(2.5)?;
/// assert_eq!(Checkpoint::of(&r).restore()?, r);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Checkpoint<T: Checkpointed> {
    header: Header,
    body: T::Stored,
}

impl<T: Checkpointed> Checkpoint<T> {
    /// The checkpoint of `state`.
    pub fn of(state: &T) -> Self {
        Checkpoint {
            header: Header::of::<T>(),
            body: state.store(),
        }
    }

    /// Its header.
    pub const fn header(&self) -> Header {
        self.header
    }

    /// The state, if the header is `T`'s and the fields hold every invariant
    /// of `T`.
    ///
    /// # Errors
    ///
    /// Those of [`Header::check`], then [`Error::InvalidCheckpoint`] naming
    /// the first field or check that fails.
    pub fn restore(self) -> Result<T, Error> {
        self.header.check::<T>()?;
        T::restore(self.body)
    }
}

impl<T: Checkpointed> Clone for Checkpoint<T> {
    fn clone(&self) -> Self {
        Checkpoint {
            header: self.header,
            body: self.body.clone(),
        }
    }
}

impl<T: Checkpointed> fmt::Debug for Checkpoint<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Checkpoint")
            .field("header", &self.header)
            .field("body", &self.body)
            .finish()
    }
}

impl<T: Checkpointed> PartialEq for Checkpoint<T> {
    fn eq(&self, other: &Self) -> bool {
        self.header == other.header && self.body == other.body
    }
}

/// `Error::InvalidCheckpoint { what }`.
const fn invalid(what: &'static str) -> Error {
    Error::InvalidCheckpoint { what }
}

/// `Ok(())` if `fine`, else [`invalid`]`(what)`.
fn require(fine: bool, what: &'static str) -> Result<(), Error> {
    if fine {
        Ok(())
    } else {
        Err(invalid(what))
    }
}

/// `+0.0` (not `−0.0`, not anything else): the value of every field of an
/// empty state.
fn positive_zero<F: Float>(x: F) -> bool {
    x == F::ZERO && F::ONE / x > F::ZERO
}

/// Finite and at most `MAX / 2` in magnitude: the bound of every running sum.
fn half_bounded<F: Float>(x: F) -> bool {
    x.is_finite() && x.abs() <= F::MAX / (F::ONE + F::ONE)
}

/// A mean of streamed values: finite and at most `MAX_ABS` in magnitude.
fn mean_bounded<F: Float>(x: F) -> bool {
    x.is_finite() && x.abs() <= F::MAX_ABS
}

/// A sum of squared deviations: in `[0, MAX / 2]` (NaN fails).
fn sum_bounded<F: Float>(x: F) -> bool {
    x >= F::ZERO && x <= F::MAX / (F::ONE + F::ONE)
}

/// The count as the float type counts, or [`invalid`]`("count")`.
fn count_of<F: Float>(count: u64) -> Result<F::Count, Error> {
    F::Count::try_from(count).map_err(|_| invalid("count"))
}

/// `N` as a `u32` (saturating; no state has more techniques).
const fn techniques(n: usize) -> u32 {
    if n > u32::MAX as usize {
        u32::MAX
    } else {
        // In range: checked above.
        #[allow(clippy::cast_possible_truncation)]
        {
            n as u32
        }
    }
}

/// Moments a rule may be fed: finite, all but the means non-negative.
fn moments_valid<F: Float>(m: &TechniqueMoments<F>) -> bool {
    m.mu_eq.is_finite()
        && m.mu.is_finite()
        && [m.sigma_eq, m.m_eq, m.second_moment, m.variance]
            .iter()
            .all(|x| x.is_finite() && *x >= F::ZERO)
}

/// An array of const-generic length, stored as a tuple of `N` elements (serde
/// derives arrays only up to 32 elements and not for a generic `N`). Opaque:
/// part of [`Checkpointed::Stored`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Array<T, const N: usize>([T; N]);

impl<T: Copy + Default, const N: usize> Default for Array<T, N> {
    fn default() -> Self {
        Array([T::default(); N])
    }
}

impl<T: Serialize, const N: usize> Serialize for Array<T, N> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut tuple = serializer.serialize_tuple(N)?;
        for element in &self.0 {
            tuple.serialize_element(element)?;
        }
        tuple.end()
    }
}

impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> Deserialize<'de> for Array<T, N> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ArrayVisitor<T, const N: usize>(PhantomData<T>);
        impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> Visitor<'de> for ArrayVisitor<T, N> {
            type Value = Array<T, N>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "an array of {N} elements")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Array<T, N>, A::Error> {
                let mut out = [T::default(); N];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                // A self-describing format may hold more: that is another N.
                if seq.next_element::<T>()?.is_some() {
                    return Err(de::Error::invalid_length(N.saturating_add(1), &self));
                }
                Ok(Array(out))
            }
        }
        deserializer.deserialize_tuple(N, ArrayVisitor::<T, N>(PhantomData))
    }
}

/// `Serialize` as the [`Checkpoint`], `Deserialize` through
/// [`Checkpoint::restore`] (its error as the format's, by its text).
macro_rules! serde_via_checkpoint {
    ([$($generics:tt)*] $ty:ty) => {
        impl<$($generics)*> Serialize for $ty {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                Checkpoint::of(self).serialize(serializer)
            }
        }
        impl<'de, $($generics)*> Deserialize<'de> for $ty {
            fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                Checkpoint::<Self>::deserialize(deserializer)?
                    .restore()
                    .map_err(de::Error::custom)
            }
        }
        impl<$($generics)*> TryFrom<Checkpoint<$ty>> for $ty {
            type Error = Error;
            fn try_from(checkpoint: Checkpoint<$ty>) -> Result<Self, Error> {
                checkpoint.restore()
            }
        }
        impl<$($generics)*> sealed::Sealed for $ty {}
    };
}

// ---------------------------------------------------------------- moments

/// A [`RunningMoments`] as stored.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct MomentsStored<F: Float> {
    count: u64,
    mean: F,
    sum_sq_dev: F,
    carry: [F; 2],
}

impl<F: Float> Checkpointed for RunningMoments<F> {
    type Stored = MomentsStored<F>;
    const KIND: u16 = 1;
    const TECHNIQUES: u32 = 0;
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> MomentsStored<F> {
        MomentsStored {
            count: self.count(),
            mean: self.mean,
            sum_sq_dev: self.sum_sq_dev,
            carry: F::carry_parts(self.carry),
        }
    }
    /// A count the float type counts; the mean finite and at most
    /// `MAX_ABS`; the sum of squared deviations in `[0, MAX / 2]`; the carry
    /// one of the type ([`StoredFloat::carry_from_parts`]); and all of them
    /// `+0` when empty.
    fn restore(s: MomentsStored<F>) -> Result<Self, Error> {
        let count = count_of::<F>(s.count)?;
        require(mean_bounded(s.mean), "mean")?;
        require(sum_bounded(s.sum_sq_dev), "sum_sq_dev")?;
        let carry = F::carry_from_parts(s.carry).ok_or(invalid("carry"))?;
        let empty = positive_zero(s.mean) && positive_zero(s.sum_sq_dev) && s.carry.iter().all(|&c| positive_zero(c));
        require(s.count > 0 || empty, "empty stream")?;
        Ok(RunningMoments {
            count,
            mean: s.mean,
            sum_sq_dev: s.sum_sq_dev,
            carry,
        })
    }
}
serde_via_checkpoint!([F: Float] RunningMoments<F>);

/// A [`TechniqueAccumulator`] as stored.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct TechniqueStored<F: Float> {
    count: u64,
    balance: [F; 2],
    own: [F; 2],
}

impl<F: Float> Checkpointed for TechniqueAccumulator<F> {
    type Stored = TechniqueStored<F>;
    const KIND: u16 = 2;
    const TECHNIQUES: u32 = 0;
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> TechniqueStored<F> {
        let (eq, own) = (self.balance_stream(), self.own_stream());
        TechniqueStored {
            count: self.count(),
            balance: [eq.mean(), eq.sum_sq_dev()],
            own: [own.mean(), own.sum_sq_dev()],
        }
    }
    /// Each stream a valid [`RunningMoments`] of the shared count.
    fn restore(s: TechniqueStored<F>) -> Result<Self, Error> {
        let stream = |[mean, sum_sq_dev]: [F; 2]| {
            RunningMoments::<F>::restore(MomentsStored {
                count: s.count,
                mean,
                sum_sq_dev,
                carry: F::carry_parts(F::NO_CARRY),
            })
        };
        stream(s.balance)?;
        stream(s.own)?;
        let ([balance_mean, balance_sum], [own_mean, own_sum]) = (s.balance, s.own);
        Ok(TechniqueAccumulator::from_parts(
            count_of::<F>(s.count)?,
            (balance_mean, balance_sum),
            (own_mean, own_sum),
        ))
    }
}
serde_via_checkpoint!([F: Float] TechniqueAccumulator<F>);

/// A [`Cumulative`] memory as stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct CumulativeStored<const N: usize, F: Float> {
    techniques: Array<TechniqueStored<F>, N>,
}

impl<const N: usize, F: Float> Checkpointed for Cumulative<N, F> {
    type Stored = CumulativeStored<N, F>;
    const KIND: u16 = 4;
    const TECHNIQUES: u32 = techniques(N);
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> CumulativeStored<N, F> {
        CumulativeStored {
            techniques: Array(self.techniques.map(|t| t.store())),
        }
    }
    fn restore(s: CumulativeStored<N, F>) -> Result<Self, Error> {
        let mut techniques = core::array::from_fn(|_| TechniqueAccumulator::new());
        for (t, stored) in techniques.iter_mut().zip(s.techniques.0) {
            *t = TechniqueAccumulator::restore(stored)?;
        }
        Ok(Cumulative { techniques })
    }
}
serde_via_checkpoint!([const N: usize, F: Float] Cumulative<N, F>);

// ---------------------------------------------------------------- forgetting

/// A [`DecayingAccumulator`] as stored.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct DecayingStored<F: Float> {
    count: u64,
    weight: F,
    square_weight: F,
    balance: [F; 2],
    own: [F; 2],
}

impl<F: Float> DecayingAccumulator<F> {
    /// The accumulator of stored fields, checked as one in a stream of
    /// `steps` samples (every technique's): weights finite and non-negative,
    /// the total weight at most the count, `W₂ ≤ W`, the effective count `W²/W₂`
    /// between the weight and the count (within `4(1 + steps) ε`, the
    /// rounding of `steps` decays), means finite and at most `MAX_ABS`, sums
    /// of squared deviations in `[0, MAX / 2]`, every field `+0` when empty,
    /// and the moments, where defined, valid.
    fn restored(s: DecayingStored<F>, steps: u64) -> Result<Self, Error> {
        let count = count_of::<F>(s.count)?;
        require(s.weight.is_finite() && s.weight >= F::ZERO, "weight")?;
        require(
            s.square_weight.is_finite() && s.square_weight >= F::ZERO,
            "square_weight",
        )?;
        for [mean, sum] in [s.balance, s.own] {
            require(mean_bounded(mean), "mean")?;
            require(sum_bounded(sum), "sum_sq_dev")?;
        }
        let ([mean_eq, sum_sq_dev_eq], [mean_own, sum_sq_dev_own]) = (s.balance, s.own);
        let fields = [
            s.weight,
            s.square_weight,
            mean_eq,
            sum_sq_dev_eq,
            mean_own,
            sum_sq_dev_own,
        ];
        require(s.count > 0 || fields.iter().all(|&x| positive_zero(x)), "empty stream")?;
        let t = DecayingAccumulator {
            count,
            weight: s.weight,
            square_weight: s.square_weight,
            mean_eq,
            sum_sq_dev_eq,
            mean_own,
            sum_sq_dev_own,
        };
        // In f64, as the suite's oracle checks them.
        #[allow(clippy::cast_precision_loss)]
        let (n, margin) = (
            s.count as f64,
            1.0 + 4.0 * F::MACHINE_EPSILON.into_f64() * (1.0 + steps as f64),
        );
        let (w, ess) = (s.weight.into_f64(), t.effective_samples().into_f64());
        require(w <= n * margin, "weight")?;
        // Every weight is at most 1, so W₂ ≤ W (which the effective count's
        // bounds below do not say when W = 0).
        require(s.square_weight.into_f64() <= w * margin, "square_weight")?;
        require(
            ess.is_finite() && ess * margin >= w && ess <= n * margin,
            "square_weight",
        )?;
        if let Some(m) = t.moments() {
            require(moments_valid(&m), "moments")?;
        }
        Ok(t)
    }
}

impl<F: Float> Checkpointed for DecayingAccumulator<F> {
    type Stored = DecayingStored<F>;
    const KIND: u16 = 3;
    const TECHNIQUES: u32 = 0;
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> DecayingStored<F> {
        DecayingStored {
            count: self.count(),
            weight: self.weight,
            square_weight: self.square_weight,
            balance: [self.mean_eq, self.sum_sq_dev_eq],
            own: [self.mean_own, self.sum_sq_dev_own],
        }
    }
    /// Alone, the stream's length is unknown: the rounding margin of the
    /// weights is that of the longest stream a count can reach. Inside a
    /// [`Forgetting`] memory it is the memory's own.
    fn restore(s: DecayingStored<F>) -> Result<Self, Error> {
        Self::restored(s, u64::MAX)
    }
}
serde_via_checkpoint!([F: Float] DecayingAccumulator<F>);

/// A [`Forgetting`] memory as stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ForgettingStored<const N: usize, F: Float> {
    half_life: u64,
    techniques: Array<DecayingStored<F>, N>,
}

impl<const N: usize, F: Float> Checkpointed for Forgetting<N, F> {
    type Stored = ForgettingStored<N, F>;
    const KIND: u16 = 5;
    const TECHNIQUES: u32 = techniques(N);
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> ForgettingStored<N, F> {
        ForgettingStored {
            half_life: self.half_life.samples(),
            techniques: Array(self.techniques.map(|t| t.store())),
        }
    }
    /// A valid half-life, and every technique's accumulator valid in a
    /// stream of the memory's total sample count. The retention `λ` is not
    /// stored: it is the half-life's ([`HalfLife::retention`]), recomputed,
    /// so a format that reads a float back an ulp off cannot make it
    /// disagree with the half-life.
    fn restore(s: ForgettingStored<N, F>) -> Result<Self, Error> {
        let half_life = HalfLife::new(s.half_life).map_err(|_| invalid("half_life"))?;
        let steps = s.techniques.0.iter().fold(0u64, |a, t| a.saturating_add(t.count));
        let mut techniques = [DecayingAccumulator::new(); N];
        for (t, stored) in techniques.iter_mut().zip(s.techniques.0) {
            *t = DecayingAccumulator::restored(stored, steps)?;
        }
        Ok(Forgetting {
            techniques,
            half_life,
            retention: half_life.retention(),
        })
    }
}
serde_via_checkpoint!([const N: usize, F: Float] Forgetting<N, F>);

// ---------------------------------------------------------------- mixture, config

/// `α` on the simplex and at least `floor`, as the suite's oracle checks it:
/// every weight finite, non-negative, at least `floor` and at most `1 + 4Nε`,
/// and `|Σ α − 1| ≤ 4Nε` with the sum in index order in `F`.
fn restore_mixture<const N: usize, F: Float>(alpha: [F; N], floor: F) -> Result<Mixture<N, F>, Error> {
    #[allow(clippy::cast_precision_loss)]
    let tolerance = 4.0 * N as f64 * F::MACHINE_EPSILON.into_f64();
    let mut sum = F::ZERO;
    for &a in &alpha {
        require(a.is_finite() && a >= F::ZERO, "alpha")?;
        require(a >= floor, "alpha below the floor")?;
        require(a.into_f64() <= 1.0 + tolerance, "alpha")?;
        sum += a;
    }
    require((sum.into_f64() - 1.0).abs() <= tolerance, "alpha off the simplex")?;
    Ok(Mixture { alpha })
}

/// A [`Mixture`] as stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct MixtureStored<const N: usize, F: Float> {
    alpha: Array<F, N>,
}

impl<const N: usize, F: Float> Checkpointed for Mixture<N, F> {
    type Stored = MixtureStored<N, F>;
    const KIND: u16 = 6;
    const TECHNIQUES: u32 = techniques(N);
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> MixtureStored<N, F> {
        MixtureStored {
            alpha: Array(self.alpha),
        }
    }
    /// On the simplex (`α_i ≥ 0`, `|Σ α − 1| ≤ 4Nε`).
    fn restore(s: MixtureStored<N, F>) -> Result<Self, Error> {
        restore_mixture(s.alpha.0, F::ZERO)
    }
}
serde_via_checkpoint!([const N: usize, F: Float] Mixture<N, F>);

/// A [`Config`] as stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ConfigStored<const N: usize, F: Float> {
    strategy: Strategy,
    costs: Array<F, N>,
    floor: F,
    warmup: u16,
}

impl<const N: usize, F: Float> Checkpointed for Config<N, F> {
    type Stored = ConfigStored<N, F>;
    const KIND: u16 = 7;
    const TECHNIQUES: u32 = techniques(N);
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> ConfigStored<N, F> {
        ConfigStored {
            strategy: self.strategy,
            costs: Array(self.costs),
            floor: self.floor,
            warmup: self.warmup.samples(),
        }
    }
    /// A valid warm-up, and costs and floor that [`Config::validate`] accepts.
    fn restore(s: ConfigStored<N, F>) -> Result<Self, Error> {
        let warmup = Warmup::new(s.warmup).map_err(|_| invalid("warmup"))?;
        let config = Config::new(s.strategy)
            .with_costs(s.costs.0)
            .with_floor(s.floor)
            .with_warmup(warmup);
        config.validate().map_err(|e| match e {
            Error::InvalidCost { .. } => invalid("costs"),
            _ => invalid("floor"),
        })?;
        Ok(config)
    }
}
serde_via_checkpoint!([const N: usize, F: Float] Config<N, F>);

/// A [`Warmup`] as its sample count; decoding checks it ([`Warmup::new`]).
impl Serialize for Warmup {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.samples().serialize(serializer)
    }
}
impl<'de> Deserialize<'de> for Warmup {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Warmup::new(u16::deserialize(deserializer)?).map_err(de::Error::custom)
    }
}

/// A [`HalfLife`] as its sample count; decoding checks it ([`HalfLife::new`]).
impl Serialize for HalfLife {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.samples().serialize(serializer)
    }
}
impl<'de> Deserialize<'de> for HalfLife {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        HalfLife::new(u64::deserialize(deserializer)?).map_err(de::Error::custom)
    }
}

// ---------------------------------------------------------------- adapter

/// An [`Adapter`] as stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct AdapterStored<const N: usize, F: Float> {
    window: Array<F, N>,
    window_count: u16,
    fresh: bool,
    frozen: bool,
    /// The exponent of the state's unit, `None` while not fixed.
    scale: Option<i32>,
}

impl<const N: usize, F: Float> Adapter<N, F> {
    /// The adapter of stored fields: the window's means finite and
    /// non-negative, a window with news in it (`fresh`) not empty, the unit's
    /// exponent within `±MAX_SCALE_EXPONENT`. Under
    /// a [`crate::Rule`] (`strategy`), whose adapter keeps nothing but the
    /// frozen flag, the window empty.
    fn restored(s: AdapterStored<N, F>, strategy: Option<Strategy>) -> Result<Self, Error> {
        require(s.window.0.iter().all(|w| w.is_finite() && *w >= F::ZERO), "window")?;
        require(!s.fresh || s.window_count > 0, "window_count")?;
        if let Some(Strategy::Rule(_)) = strategy {
            let empty = s.window.0.iter().all(|&w| positive_zero(w)) && s.window_count == 0 && !s.fresh;
            require(empty, "window under a rule")?;
        }
        let scale = match s.scale {
            None => Scale::UNSET,
            Some(e) => Scale::fixed(e).ok_or_else(|| invalid("scale"))?,
        };
        let flags = if s.fresh { FRESH } else { 0 } | if s.frozen { FROZEN } else { 0 };
        Ok(Adapter {
            window: s.window.0,
            window_count: s.window_count,
            flags,
            scale,
        })
    }
}

impl<const N: usize, F: Float> Checkpointed for Adapter<N, F> {
    type Stored = AdapterStored<N, F>;
    const KIND: u16 = 8;
    const TECHNIQUES: u32 = techniques(N);
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> AdapterStored<N, F> {
        AdapterStored {
            window: Array(self.window),
            window_count: self.window_count,
            fresh: self.is_fresh(),
            frozen: self.is_frozen(),
            scale: self.scale().exponent(),
        }
    }
    fn restore(s: AdapterStored<N, F>) -> Result<Self, Error> {
        Self::restored(s, None)
    }
}
serde_via_checkpoint!([const N: usize, F: Float] Adapter<N, F>);

// ---------------------------------------------------------------- estimators

/// A [`ControlVariates`] state as stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ControlVariatesStored<const N: usize, F: Float> {
    y: MomentsStored<F>,
    z_mean: Array<F, N>,
    z_sum_sq_dev: Array<Array<F, N>, N>,
    zy_sum_dev: Array<F, N>,
}

impl<const N: usize, F: Float> Checkpointed for ControlVariates<N, F> {
    type Stored = ControlVariatesStored<N, F>;
    const KIND: u16 = 9;
    const TECHNIQUES: u32 = techniques(N);
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> ControlVariatesStored<N, F> {
        ControlVariatesStored {
            y: self.y.store(),
            z_mean: Array(self.z_mean),
            z_sum_sq_dev: Array(self.z_sum_sq_dev.map(Array)),
            zy_sum_dev: Array(self.zy_sum_dev),
        }
    }
    /// The ratio stream a valid [`RunningMoments`]; the means of the `Z_k`,
    /// the sums `S_ZY` and the upper triangle of `S_ZZ` finite and at most
    /// `MAX / 2`, its diagonal non-negative, its lower triangle (never
    /// written) `+0`; every field `+0` when empty; and, from one sample on, a
    /// fit with finite coefficients, a finite value and (from two samples) a
    /// finite standard error.
    fn restore(s: ControlVariatesStored<N, F>) -> Result<Self, Error> {
        let y = RunningMoments::restore(s.y)?;
        let z_sum_sq_dev = s.z_sum_sq_dev.0.map(|row| row.0);
        require(s.z_mean.0.iter().all(|&z| half_bounded(z)), "z_mean")?;
        require(s.zy_sum_dev.0.iter().all(|&z| half_bounded(z)), "zy_sum_dev")?;
        for (j, row) in z_sum_sq_dev.iter().enumerate() {
            for (k, &x) in row.iter().enumerate() {
                let fine = match k.cmp(&j) {
                    core::cmp::Ordering::Less => positive_zero(x),
                    core::cmp::Ordering::Equal => half_bounded(x) && x >= F::ZERO,
                    core::cmp::Ordering::Greater => half_bounded(x),
                };
                require(fine, "z_sum_sq_dev")?;
            }
        }
        let cv = ControlVariates {
            y,
            z_mean: s.z_mean.0,
            z_sum_sq_dev,
            zy_sum_dev: s.zy_sum_dev.0,
        };
        if cv.count() == 0 {
            let all = s
                .z_mean
                .0
                .iter()
                .chain(&s.zy_sum_dev.0)
                .chain(z_sum_sq_dev.iter().flatten());
            require(all.clone().all(|&x| positive_zero(x)), "empty co-moments")?;
            return Ok(cv);
        }
        let fit = fit_control_variates(&cv.co_moments()).map_err(|_| invalid("co-moments"))?;
        let fine = fit.estimate.value.is_finite()
            && fit.coefficients.iter().all(|b| b.is_finite())
            && (cv.count() < 2 || fit.estimate.standard_error.is_finite());
        require(fine, "co-moments")?;
        Ok(cv)
    }
    fn recorded(&self) -> Option<u64> {
        Some(self.count())
    }
}
serde_via_checkpoint!([const N: usize, F: Float] ControlVariates<N, F>);

/// A [`PrecisionWeighted`] state as stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct PrecisionWeightedStored<F: Float> {
    open: MomentsStored<F>,
    closed: u64,
    mean: F,
    variance: F,
    weight: F,
    lag: F,
}

impl<F: Float> Checkpointed for PrecisionWeighted<F> {
    type Stored = PrecisionWeightedStored<F>;
    const KIND: u16 = 10;
    const TECHNIQUES: u32 = 0;
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> PrecisionWeightedStored<F> {
        PrecisionWeightedStored {
            open: self.open.store(),
            closed: self.closed.into(),
            mean: self.mean,
            variance: self.variance,
            weight: self.weight,
            lag: self.lag,
        }
    }
    /// The open epoch a valid [`RunningMoments`]; the samples of all epochs
    /// countable; no closed epoch of fewer than two samples (an epoch closes
    /// with a variance); the closed epochs' mean finite and at most
    /// `MAX_ABS`, their variance and the lag in `[0, MAX / 2]`, their weight
    /// finite and positive (all `+0` without a closed epoch); and the
    /// estimate's value finite, its standard error never NaN, finite exactly
    /// from two samples.
    fn restore(s: PrecisionWeightedStored<F>) -> Result<Self, Error> {
        let open = RunningMoments::restore(s.open)?;
        let closed = count_of::<F>(s.closed)?;
        count_of::<F>(s.closed.saturating_add(open.count()))?;
        require(s.closed != 1, "closed")?;
        if s.closed == 0 {
            let empty = [s.mean, s.variance, s.weight, s.lag].iter().all(|&x| positive_zero(x));
            require(empty, "no closed epoch")?;
        } else {
            require(mean_bounded(s.mean), "mean")?;
            require(sum_bounded(s.variance), "variance")?;
            require(sum_bounded(s.lag), "lag")?;
            require(s.weight.is_finite() && s.weight > F::ZERO, "weight")?;
        }
        let pw = PrecisionWeighted {
            open,
            closed,
            mean: s.mean,
            variance: s.variance,
            weight: s.weight,
            lag: s.lag,
        };
        if let Some(e) = <PrecisionWeighted<F> as Estimator<1, F>>::estimate(&pw) {
            let fine =
                e.value.is_finite() && e.standard_error >= F::ZERO && e.standard_error.is_finite() == (pw.count() >= 2);
            require(fine, "estimate")?;
        }
        Ok(pw)
    }
}
serde_via_checkpoint!([F: Float] PrecisionWeighted<F>);

/// A [`RunningEstimate`] as stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct RunningEstimateStored<F: Float> {
    samples: u64,
    weighted_sum: F,
    weighted_variance: F,
    batches: u64,
}

impl<F: Float> Checkpointed for RunningEstimate<F> {
    type Stored = RunningEstimateStored<F>;
    const KIND: u16 = 12;
    const TECHNIQUES: u32 = 0;
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> RunningEstimateStored<F> {
        RunningEstimateStored {
            samples: self.samples,
            weighted_sum: self.weighted_sum,
            weighted_variance: self.weighted_variance,
            batches: self.batches,
        }
    }
    /// The weighted sum finite, the weighted variance non-negative (`+∞`
    /// after an estimate without a standard error), at most one batch per
    /// sample, and all `+0` before the first batch.
    fn restore(s: RunningEstimateStored<F>) -> Result<Self, Error> {
        require(s.weighted_sum.is_finite(), "weighted_sum")?;
        require(s.weighted_variance >= F::ZERO, "weighted_variance")?;
        require(s.batches <= s.samples, "batches")?;
        let empty = s.batches == 0 && positive_zero(s.weighted_sum) && positive_zero(s.weighted_variance);
        require(s.samples > 0 || empty, "no batch")?;
        require(s.samples == 0 || s.batches > 0, "batches")?;
        Ok(RunningEstimate {
            samples: s.samples,
            weighted_sum: s.weighted_sum,
            weighted_variance: s.weighted_variance,
            batches: s.batches,
        })
    }
}
serde_via_checkpoint!([F: Float] RunningEstimate<F>);

/// [`NoControlVariates`] stores nothing.
impl Checkpointed for NoControlVariates {
    type Stored = ();
    const KIND: u16 = 14;
    const TECHNIQUES: u32 = 0;
    const FLOAT_BITS: u8 = 0;
    fn store(&self) {}
    fn restore((): ()) -> Result<Self, Error> {
        Ok(NoControlVariates)
    }
}
serde_via_checkpoint!([] NoControlVariates);

/// A [`Batch`] as stored.
#[derive(Serialize, Deserialize)]
#[serde(bound = "")]
pub struct BatchStored<const N: usize, F: Float, C: Checkpointed> {
    planned: Array<u32, N>,
    balance: Array<MomentsStored<F>, N>,
    equal_weights: Array<MomentsStored<F>, N>,
    controls: C::Stored,
}

impl<const N: usize, F: Float, C: Checkpointed> Clone for BatchStored<N, F, C> {
    fn clone(&self) -> Self {
        BatchStored {
            planned: self.planned,
            balance: self.balance,
            equal_weights: self.equal_weights,
            controls: self.controls.clone(),
        }
    }
}
impl<const N: usize, F: Float, C: Checkpointed> fmt::Debug for BatchStored<N, F, C> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BatchStored")
            .field("planned", &self.planned)
            .field("balance", &self.balance)
            .field("equal_weights", &self.equal_weights)
            .field("controls", &self.controls)
            .finish()
    }
}
impl<const N: usize, F: Float, C: Checkpointed> PartialEq for BatchStored<N, F, C> {
    fn eq(&self, other: &Self) -> bool {
        self.planned == other.planned
            && self.balance == other.balance
            && self.equal_weights == other.equal_weights
            && self.controls == other.controls
    }
}

impl<const N: usize, F: Float, C: BatchControls<N, F> + Checkpointed> Checkpointed for Batch<N, F, C> {
    type Stored = BatchStored<N, F, C>;
    const KIND: u16 = 0x2000 | C::KIND;
    const TECHNIQUES: u32 = techniques(N);
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> BatchStored<N, F, C> {
        BatchStored {
            planned: Array(self.planned),
            balance: Array(self.balance.clone().map(|b| b.store())),
            equal_weights: Array(self.equal_weights.clone().map(|e| e.store())),
            controls: self.controls.store(),
        }
    }
    /// Every stream a valid [`RunningMoments`], both streams of a technique
    /// of the same count and at most its planned count, and the controls
    /// valid with one sample per recorded sample.
    fn restore(s: BatchStored<N, F, C>) -> Result<Self, Error> {
        let mut batch = Batch::<N, F, C>::with_controls(s.planned.0);
        let mut recorded = 0u64;
        for (i, (b, e)) in s.balance.0.into_iter().zip(s.equal_weights.0).enumerate() {
            let planned = s.planned.0.get(i).copied().unwrap_or(0);
            require(b.count == e.count && b.count <= u64::from(planned), "recorded")?;
            recorded = recorded.saturating_add(b.count);
            if let (Some(bs), Some(es)) = (batch.balance.get_mut(i), batch.equal_weights.get_mut(i)) {
                *bs = RunningMoments::restore(b)?;
                *es = RunningMoments::restore(e)?;
            }
        }
        let controls = C::restore(s.controls)?;
        require(controls.recorded().is_none_or(|n| n == recorded), "controls")?;
        batch.controls = controls;
        Ok(batch)
    }
}
serde_via_checkpoint!([const N: usize, F: Float, C: BatchControls<N, F> + Checkpointed] Batch<N, F, C>);

// ---------------------------------------------------------------- sequence

/// A [`TechniqueSequence`] as stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct SequenceStored<const N: usize, F: Float> {
    alpha: Array<F, N>,
    counts: Array<u64, N>,
    steps: u64,
}

impl<const N: usize, F: Float> Checkpointed for TechniqueSequence<N, F> {
    type Stored = SequenceStored<N, F>;
    const KIND: u16 = 13;
    const TECHNIQUES: u32 = techniques(N);
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> SequenceStored<N, F> {
        SequenceStored {
            alpha: Array(*self.mixture.as_array()),
            counts: Array(self.counts),
            steps: self.steps,
        }
    }
    /// The mixture on the simplex, one count per step, and the sequence's
    /// bound `|n_i − β_i t| < 1` at its step `t`, exactly.
    fn restore(s: SequenceStored<N, F>) -> Result<Self, Error> {
        let mixture = restore_mixture(s.alpha.0, F::ZERO)?;
        let total = s.counts.0.iter().try_fold(0u64, |a, &n| a.checked_add(n));
        require(total == Some(s.steps), "steps")?;
        let weights = s.alpha.0.map(weight62);
        let w = u128::from(weights.iter().fold(0u64, |a, &x| a.saturating_add(x)));
        let t = u128::from(s.steps);
        for (&n, &wi) in s.counts.0.iter().zip(&weights) {
            let (have, due) = (u128::from(n).saturating_mul(w), u128::from(wi).saturating_mul(t));
            require(have < due.saturating_add(w) && due < have.saturating_add(w), "counts")?;
        }
        Ok(TechniqueSequence {
            mixture,
            counts: s.counts.0,
            steps: s.steps,
        })
    }
}
serde_via_checkpoint!([const N: usize, F: Float] TechniqueSequence<N, F>);

// ---------------------------------------------------------------- allocator

/// A [`SampleAllocator`] as stored.
#[derive(Serialize, Deserialize)]
#[serde(bound = "")]
pub struct AllocatorStored<const N: usize, F: Float, E: Checkpointed, M: Checkpointed> {
    config: ConfigStored<N, F>,
    memory: M::Stored,
    alpha: Array<F, N>,
    estimator: E::Stored,
    adapter: AdapterStored<N, F>,
}

impl<const N: usize, F: Float, E: Checkpointed, M: Checkpointed> Clone for AllocatorStored<N, F, E, M> {
    fn clone(&self) -> Self {
        AllocatorStored {
            config: self.config,
            memory: self.memory.clone(),
            alpha: self.alpha,
            estimator: self.estimator.clone(),
            adapter: self.adapter,
        }
    }
}
impl<const N: usize, F: Float, E: Checkpointed, M: Checkpointed> fmt::Debug for AllocatorStored<N, F, E, M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("AllocatorStored")
            .field("config", &self.config)
            .field("memory", &self.memory)
            .field("alpha", &self.alpha)
            .field("estimator", &self.estimator)
            .field("adapter", &self.adapter)
            .finish()
    }
}
impl<const N: usize, F: Float, E: Checkpointed, M: Checkpointed> PartialEq for AllocatorStored<N, F, E, M> {
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config
            && self.memory == other.memory
            && self.alpha == other.alpha
            && self.estimator == other.estimator
            && self.adapter == other.adapter
    }
}

impl<const N: usize, F: Float, E: Estimator<N, F> + Checkpointed, M: Memory<N, F> + Checkpointed> Checkpointed
    for SampleAllocator<N, F, E, M>
{
    type Stored = AllocatorStored<N, F, E, M>;
    const KIND: u16 = 0x1000 | (E::KIND << 4) | M::KIND;
    const TECHNIQUES: u32 = techniques(N);
    const FLOAT_BITS: u8 = F::BITS;
    fn store(&self) -> AllocatorStored<N, F, E, M> {
        AllocatorStored {
            config: self.config.store(),
            memory: self.techniques.store(),
            alpha: Array(self.mixture.alpha),
            estimator: self.estimator.store(),
            adapter: self.adapter.store(),
        }
    }
    /// A valid configuration, memory, estimator and adapter (for the
    /// configured strategy), and `α` on the simplex and at least the floor.
    fn restore(s: AllocatorStored<N, F, E, M>) -> Result<Self, Error> {
        let config = Config::restore(s.config)?;
        let techniques = M::restore(s.memory)?;
        let mixture = restore_mixture(s.alpha.0, config.floor())?;
        let estimator = E::restore(s.estimator)?;
        let adapter = Adapter::restored(s.adapter, Some(config.strategy()))?;
        Ok(SampleAllocator {
            config,
            techniques,
            mixture,
            estimator,
            adapter,
        })
    }
}
serde_via_checkpoint!(
    [const N: usize, F: Float, E: Estimator<N, F> + Checkpointed, M: Memory<N, F> + Checkpointed]
    SampleAllocator<N, F, E, M>
);
