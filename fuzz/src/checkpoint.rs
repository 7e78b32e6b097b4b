//! Targets `checkpoint` and `checkpoint_f32`: the checkpoint decoder
//! (`misalloc`'s `serde` feature) on arbitrary bytes, through `postcard`.
//!
//! Input: a selector byte, then the bytes to decode. The selector picks N ∈
//! {1, 2, 3, 8} (its low two bits) and the state type (the rest, modulo 9):
//! a `SampleAllocator` with each of the six estimator and memory pairs
//! (`RunningMoments`, `ControlVariates`, `PrecisionWeighted` with
//! `Cumulative`, then with `Forgetting`), a `TechniqueSequence`, a
//! `Batch` with control variates, a `RunningEstimate`.
//!
//! Asserted: decoding never panics; the direct path (`Deserialize` on the
//! type) and the typed one (`Checkpoint::restore`) agree; a decoded state
//! holds every invariant of the oracle, round-trips bit for bit through its
//! own encoding, and goes on holding
//! the invariants through 48 more samples, a fork merged back and updates
//! (for the other types: more steps, a full batch's estimate, an added
//! estimate). A decoded allocator is then merged both ways with a state of
//! another strategy (`Strategy::ALL` at the input's length) and merged with
//! itself (up to 95 times, the first byte; until a merge overflows): every
//! state reached on the way checkpoints and restores bit for bit, through
//! postcard and JSON (`serde_json` with `float_roundtrip`).

use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::checkpoint::{Checkpoint, Checkpointed};
use misalloc::{
    Batch, Config, ControlVariates, Cumulative, Estimate, Estimator, Forgetting, HalfLife, Memory, PrecisionWeighted,
    RunningEstimate, RunningMoments, SampleAllocator, Strategy, TechniqueSequence, Warmup,
};
use misalloc_support::oracle::{self, lit, ValidState};
use misalloc_support::resume::{run as samples, sample_of, uniform};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::float::FuzzFloat;

/// A whole `checkpoint` input (`checkpoint` in `f64`, `checkpoint_f32` in
/// `f32`): the selector and the bytes to decode.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckpointInput<F: FuzzFloat = f64> {
    /// Technique count (low two bits) and state type.
    pub selector: u8,
    /// The postcard bytes.
    pub bytes: Vec<u8>,
    /// The float type.
    pub float: core::marker::PhantomData<F>,
}

impl<'a, F: FuzzFloat> Arbitrary<'a> for CheckpointInput<F> {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        Ok(CheckpointInput {
            selector: u.arbitrary()?,
            bytes: u.bytes(u.len())?.to_vec(),
            float: core::marker::PhantomData,
        })
    }
    fn arbitrary_take_rest(mut u: Unstructured<'a>) -> Result<Self> {
        Self::arbitrary(&mut u)
    }
}

impl<F: FuzzFloat> CheckpointInput<F> {
    /// The bytes that decode to this input.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = vec![self.selector];
        out.extend_from_slice(&self.bytes);
        out
    }
}

/// The number of state types the selector picks from.
pub const KINDS: u8 = 9;

/// The technique counts of the low two bits.
pub const COUNTS: [usize; 4] = [1, 2, 3, 8];

fn encode<T: Serialize>(state: &T) -> Vec<u8> {
    postcard::to_allocvec(state).expect("a state encodes")
}

/// Decodes both ways, asserts they agree, and that a decoded state
/// re-encodes to the prefix it was decoded from.
fn decoded<T>(bytes: &[u8]) -> Option<T>
where
    T: Checkpointed + Serialize + DeserializeOwned + core::fmt::Debug,
{
    let direct = postcard::from_bytes::<T>(bytes);
    let typed = postcard::from_bytes::<Checkpoint<T>>(bytes).map(Checkpoint::restore);
    match (&direct, &typed) {
        (Ok(a), Ok(Ok(b))) => assert_eq!(encode(a), encode(b), "the paths decode differently"),
        (Err(_), Err(_) | Ok(Err(_))) => {}
        _ => panic!("the direct and typed paths disagree: {direct:?} against {typed:?}"),
    }
    let state = direct.ok()?;
    // The format accepts other spellings of a value (an overlong varint,
    // say), so the bytes need not be the ones it was decoded from; the
    // state's own encoding must decode to it bit for bit.
    let again = encode(&state);
    let back = postcard::from_bytes::<T>(&again).expect("a decoded state's encoding decodes");
    assert_eq!(encode(&back), again, "{state:?} does not round-trip");
    Some(state)
}

fn allocator<const N: usize, F: FuzzFloat, E, M>(bytes: &[u8])
where
    E: Estimator<N, F> + Checkpointed,
    M: Memory<N, F> + Checkpointed,
    SampleAllocator<N, F, E, M>: Checkpointed + Serialize + DeserializeOwned + ValidState,
{
    let Some(mut mis) = decoded::<SampleAllocator<N, F, E, M>>(bytes) else {
        return;
    };
    mis.check_invariants();
    restores(&mis, "decoded");
    samples(&mut mis, 7, 0, 32, 8);
    mis.check_invariants();
    restores(&mis, "sampled");
    let mut fork = mis.fork();
    samples(&mut fork, 8, 0, 16, 4);
    let _ = mis.merge(&fork);
    restores(&mis, "a fork merged back");
    mis.update();
    mis.check_invariants();
    restores(&mis, "updated");
    // A state of another strategy (and the default floor and warm-up), with
    // the same memory settings, merged both ways.
    let strategy = Strategy::ALL[bytes.len() % Strategy::ALL.len()];
    let Ok(mut other) =
        SampleAllocator::<N, F, E, M>::with_estimator_and_memory(Config::new(strategy), mis.memory().clone())
    else {
        return;
    };
    samples(&mut other, 9, 0, 24, 12);
    let _ = other.merge(&mis);
    other.check_invariants();
    restores(&other, "merged into another strategy's state");
    let _ = mis.merge(&other);
    mis.check_invariants();
    restores(&mis, "merged with another strategy's state");
    // Merged with itself until a merge overflows: the counts reach the count
    // type's maximum in 32 (`f32`) or 64 (`f64`) merges at most, and every
    // state on the way checkpoints.
    let _ = mis.take_estimate();
    let times = bytes.first().map_or(0, |&b| usize::from(b % 96));
    for _ in 0..times {
        let copy = mis.clone();
        if mis.merge(&copy).is_err() {
            assert_eq!(encode(&mis), encode(&copy), "a refused merge changed the state");
            break;
        }
        restores(&mis, "merged with itself");
    }
    mis.check_invariants();
    mis.update();
    restores(&mis, "merged with itself, updated");
}

/// A state the public calls reached: it checkpoints (postcard and JSON with
/// `float_roundtrip`) and restores to the same bits.
fn restores<T>(state: &T, what: &str)
where
    T: Checkpointed + Serialize + DeserializeOwned,
{
    let encoded = encode(state);
    let back: T = postcard::from_bytes(&encoded).unwrap_or_else(|e| panic!("{what}: a reached state is refused: {e}"));
    assert_eq!(encode(&back), encoded, "{what}: not bit for bit");
    let text = serde_json::to_string(state).expect("a state encodes");
    let back: T = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{what}: refused in JSON: {e}"));
    assert_eq!(encode(&back), encoded, "{what}: not bit for bit through JSON");
}

fn sequence<const N: usize, F: FuzzFloat>(bytes: &[u8]) {
    let Some(mut s) = decoded::<TechniqueSequence<N, F>>(bytes) else {
        return;
    };
    oracle::mixture(s.mixture(), F::ZERO);
    for _ in 0..64 {
        let i = s.next_technique();
        assert!(i < N);
        assert_eq!(s.counts().iter().sum::<u64>(), s.steps());
    }
}

fn batch<const N: usize, F: FuzzFloat>(bytes: &[u8]) {
    let Some(mut b) = decoded::<Batch<N, F, ControlVariates<N, F>>>(bytes) else {
        return;
    };
    for i in 0..N {
        assert!(b.recorded(i) <= u64::from(b.planned()[i]));
    }
    oracle::control_variates(b.control_variates());
    for i in 0..N {
        for j in 0..b.planned()[i].min(64) {
            let (f, pdfs) = sample_of::<N, F>(i, uniform(3, u64::from(j), i as u64));
            let _ = b.record(i, f, &pdfs);
        }
    }
    oracle::control_variates(b.control_variates());
    for e in [b.balance(), b.equal_weights(), b.controlled()].into_iter().flatten() {
        oracle::estimate(&e);
    }
}

fn running_estimate<F: FuzzFloat>(bytes: &[u8]) {
    let Some(mut r) = decoded::<RunningEstimate<F>>(bytes) else {
        return;
    };
    if let Some(e) = r.estimate() {
        assert!(e.value.is_finite() && !e.standard_error.is_nan() && e.standard_error >= F::ZERO);
    }
    let _ = r.add(&Estimate {
        value: F::ONE,
        standard_error: F::ONE,
        samples: 3,
    });
    if let Some(e) = r.estimate() {
        assert!(e.value.is_finite() && !e.standard_error.is_nan() && e.standard_error >= F::ZERO);
    }
}

fn of_count<const N: usize, F: FuzzFloat>(kind: u8, bytes: &[u8]) {
    match kind {
        0 => allocator::<N, F, RunningMoments<F>, Cumulative<N, F>>(bytes),
        1 => allocator::<N, F, ControlVariates<N, F>, Cumulative<N, F>>(bytes),
        2 => allocator::<N, F, PrecisionWeighted<F>, Cumulative<N, F>>(bytes),
        3 => allocator::<N, F, RunningMoments<F>, Forgetting<N, F>>(bytes),
        4 => allocator::<N, F, ControlVariates<N, F>, Forgetting<N, F>>(bytes),
        5 => allocator::<N, F, PrecisionWeighted<F>, Forgetting<N, F>>(bytes),
        6 => sequence::<N, F>(bytes),
        7 => batch::<N, F>(bytes),
        _ => running_estimate::<F>(bytes),
    }
}

/// The body of both targets.
pub fn run<F: FuzzFloat>(input: &CheckpointInput<F>) {
    let kind = (input.selector >> 2) % KINDS;
    let bytes = &input.bytes;
    match input.selector & 3 {
        0 => of_count::<1, F>(kind, bytes),
        1 => of_count::<2, F>(kind, bytes),
        2 => of_count::<3, F>(kind, bytes),
        _ => of_count::<8, F>(kind, bytes),
    }
}

/// A valid checkpoint of state type `kind` with N = `COUNTS[count]`, after
/// a run of `length` samples under `strategy`: a seed.
pub fn valid<F: FuzzFloat>(count: u8, kind: u8, strategy: Strategy, length: u64) -> CheckpointInput<F> {
    fn state<const N: usize, F: FuzzFloat>(kind: u8, strategy: Strategy, n: u64) -> Vec<u8> {
        let config = Config::new(strategy).with_warmup(Warmup::new(4).expect("valid"));
        let forgetting = || Forgetting::<N, F>::new(HalfLife::new(61).expect("valid"));
        macro_rules! mis {
            ($e:ty, $m:expr) => {{
                let mut mis = SampleAllocator::<N, F, $e, _>::with_estimator_and_memory(config, $m).expect("valid");
                samples(&mut mis, 11, 0, n, 32);
                encode(&mis)
            }};
        }
        match kind {
            0 => mis!(RunningMoments<F>, Cumulative::<N, F>::new()),
            1 => mis!(ControlVariates<N, F>, Cumulative::<N, F>::new()),
            2 => mis!(PrecisionWeighted<F>, Cumulative::<N, F>::new()),
            3 => mis!(RunningMoments<F>, forgetting()),
            4 => mis!(ControlVariates<N, F>, forgetting()),
            5 => mis!(PrecisionWeighted<F>, forgetting()),
            6 | 7 => {
                let mut mis = SampleAllocator::<N, F>::new(config).expect("valid");
                samples(&mut mis, 11, 0, n, 32);
                if kind == 6 {
                    let mut s = TechniqueSequence::new(*mis.mixture());
                    for _ in 0..n {
                        s.next_technique();
                    }
                    encode(&s)
                } else {
                    let mut b = mis.plan_controlled_batch(24, 2);
                    for i in 0..N {
                        for j in 0..b.planned()[i] / 2 {
                            let (f, pdfs) = sample_of::<N, F>(i, uniform(5, u64::from(j), i as u64));
                            let _ = b.record(i, f, &pdfs);
                        }
                    }
                    encode(&b)
                }
            }
            _ => {
                let mut r = RunningEstimate::<F>::new();
                for k in 0..n.min(5) {
                    let _ = r.add(&Estimate {
                        value: lit(k as f64 * 0.25),
                        standard_error: lit(0.5),
                        samples: k + 1,
                    });
                }
                encode(&r)
            }
        }
    }
    let bytes = match count {
        0 => state::<1, F>(kind, strategy, length),
        1 => state::<2, F>(kind, strategy, length),
        2 => state::<3, F>(kind, strategy, length),
        _ => state::<8, F>(kind, strategy, length),
    };
    CheckpointInput {
        selector: (kind << 2) | (count & 3),
        bytes,
        float: core::marker::PhantomData,
    }
}
