//! Checkpoints (the library's `serde` feature, which the support crate turns on).
//!
//! * Round trip: every state type, after a run, encodes with `postcard` and
//!   decodes to the same state, bit for bit (its bytes re-encode to the same
//!   bytes), for `f32` and `f64` and N ∈ {1, 2, 3, 8}; by the direct path
//!   (`Deserialize` on the type) and the typed one (`Checkpoint::restore`).
//! * Resume: a run checkpointed to bytes and resumed at any sample (before,
//!   at and between updates, under every strategy, estimator and memory)
//!   ends with the bits of the run that was never interrupted.
//! * Corruption: random byte mutations of a valid checkpoint either fail to
//!   decode or decode to a state that holds every invariant of the oracle,
//!   and goes on holding them through more samples and updates.
//! * Hand edits: each refused field gives its typed `Error`
//!   (docs/bad-input.md, "Checkpoints").

use misalloc::checkpoint::{Checkpoint, Checkpointed, Header, VERSION};
use misalloc::{
    Batch, Config, ControlVariates, Cumulative, DecayingAccumulator, Error, Estimate, Estimator, Forgetting, HalfLife,
    Memory, Mixture, PrecisionWeighted, Rule, RunningEstimate, RunningMoments, SampleAllocator, Strategy,
    TechniqueAccumulator, TechniqueSequence,
};
use misalloc_support::oracle::{self, lit, OracleFloat, ValidState};
use misalloc_support::resume::{run, sample_of, uniform};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::strategy::Strategy as _;
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::properties::config_persisting_to;

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/checkpoint.txt"
    ))
}

fn bytes<T: Serialize>(state: &T) -> Vec<u8> {
    postcard::to_allocvec(state).expect("a state encodes")
}

/// Encodes `state`, decodes it both ways, and checks that the decoded state
/// is equal and re-encodes to the same bytes (every float bit for bit).
fn round_trip<T>(state: &T) -> T
where
    T: Checkpointed + Serialize + DeserializeOwned + PartialEq + std::fmt::Debug,
{
    let encoded = bytes(state);
    let decoded: T = postcard::from_bytes(&encoded).expect("a valid checkpoint decodes");
    assert_eq!(&decoded, state);
    assert_eq!(bytes(&decoded), encoded, "not bit for bit");
    let typed: Checkpoint<T> = postcard::from_bytes(&encoded).expect("a valid checkpoint decodes");
    assert_eq!(typed.header(), Header::of::<T>());
    assert_eq!(&typed.restore().expect("a valid checkpoint restores"), state);
    let (header, _) = postcard::take_from_bytes::<Header>(&encoded).expect("a header first");
    assert_eq!(header.check::<T>(), Ok(()));
    decoded
}

/// A fresh state under `strategy` with the memory `memory`.
fn fresh<const N: usize, F: OracleFloat, E: Estimator<N, F>, M: Memory<N, F>>(
    strategy: Strategy,
    memory: M,
) -> SampleAllocator<N, F, E, M> {
    let config = Config::new(strategy).with_warmup(misalloc::Warmup::new(4).expect("valid"));
    SampleAllocator::with_estimator_and_memory(config, memory).expect("a valid configuration")
}

fn forgetting<const N: usize, F: OracleFloat>() -> Forgetting<N, F> {
    Forgetting::new(HalfLife::new(97).expect("valid"))
}

// ---------------------------------------------------------------- round trip

/// Every state type after a run of 1000 samples, round-tripped.
fn round_trip_every_type<const N: usize, F: OracleFloat>() {
    for (s, strategy) in Strategy::ALL.into_iter().enumerate() {
        let seed = 17 + s as u64;
        let mut plain = fresh::<N, F, RunningMoments<F>, _>(strategy, Cumulative::new());
        run(&mut plain, seed, 0, 1000, 50);
        plain.check_invariants();
        round_trip(&plain);
        round_trip(plain.config());
        round_trip(plain.mixture());
        round_trip(plain.memory());
        round_trip(plain.adapter());
        round_trip(plain.estimator());
        for i in 0..N {
            round_trip(plain.technique(i).expect("in range"));
        }
        let mut cv = fresh::<N, F, ControlVariates<N, F>, _>(strategy, forgetting());
        run(&mut cv, seed, 0, 1000, 50);
        cv.check_invariants();
        round_trip(&cv);
        round_trip(cv.estimator());
        round_trip(cv.memory());
        for i in 0..N {
            let t: &DecayingAccumulator<F> = cv.technique(i).expect("in range");
            round_trip(t);
        }
        let mut pw = fresh::<N, F, PrecisionWeighted<F>, _>(strategy, Cumulative::new());
        run(&mut pw, seed, 0, 1000, 50);
        pw.check_invariants();
        round_trip(&pw);
        round_trip(pw.estimator());
        // Fresh states of the other estimator and memory pairs.
        round_trip(&fresh::<N, F, ControlVariates<N, F>, Cumulative<N, F>>(
            strategy,
            Cumulative::new(),
        ));
        round_trip(&fresh::<N, F, PrecisionWeighted<F>, Forgetting<N, F>>(
            strategy,
            forgetting(),
        ));
        // Batches (with and without control variates), half recorded and
        // complete, and the running estimate of complete ones.
        let mut running = RunningEstimate::<F>::new();
        round_trip(&running);
        for b in 0..3u64 {
            let mut batch: Batch<N, F> = plain.plan_batch(60, 2);
            let mut controlled = plain.plan_controlled_batch(60, 2);
            round_trip(&batch);
            for i in 0..N {
                for j in 0..batch.planned()[i] {
                    let (f, pdfs) = sample_of::<N, F>(i, uniform(seed, u64::from(j) + 1000 * b, 2 + i as u64));
                    let _ = plain.record_batch(&mut batch, i, f, &pdfs);
                    let _ = controlled.record(i, f, &pdfs);
                }
                round_trip(&batch);
                round_trip(&controlled);
            }
            if let Ok(e) = batch.balance() {
                running.add(&e).expect("a finite estimate");
            }
            round_trip(&running);
        }
        let mut sequence = TechniqueSequence::new(*plain.mixture());
        round_trip(&sequence);
        for _ in 0..(37 + s) {
            sequence.next_technique();
        }
        round_trip(&sequence);
    }
    let mut r = RunningMoments::<F>::new();
    round_trip(&r);
    r.push(lit(2.5)).expect("finite");
    round_trip(&r);
    round_trip(&TechniqueAccumulator::<F>::new());
    round_trip(&Mixture::<N, F>::equal());
}

test_variants! {
    fn <F>() {
        round_trip_every_type::<1, F>();
        round_trip_every_type::<2, F>();
        round_trip_every_type::<3, F>();
        round_trip_every_type::<8, F>();
    }
    every_state_round_trips_bit_for_bit_f64 = <f64>;
    every_state_round_trips_bit_for_bit_f32 = <f32>;
}

#[test]
fn plain_values_round_trip() {
    let e = Estimate {
        value: 0.25,
        standard_error: f64::INFINITY,
        samples: 1,
    };
    assert_eq!(postcard::from_bytes::<Estimate>(&bytes(&e)), Ok(e));
    for s in Strategy::ALL {
        assert_eq!(postcard::from_bytes::<Strategy>(&bytes(&s)), Ok(s));
    }
    let h = HalfLife::new(5).expect("valid");
    assert_eq!(postcard::from_bytes::<HalfLife>(&bytes(&h)), Ok(h));
    assert!(postcard::from_bytes::<HalfLife>(&bytes(&0u64)).is_err());
    assert!(postcard::from_bytes::<misalloc::Warmup>(&bytes(&1u16)).is_err());
}

// ---------------------------------------------------------------- resume

/// A run of `total` samples checkpointed (to postcard bytes) and resumed at
/// each sample of `stops` ends with the uninterrupted run's bytes.
fn resumes<const N: usize, F: OracleFloat, E, M>(strategy: Strategy, memory: M, total: u64, stops: &[u64])
where
    E: Estimator<N, F> + Checkpointed,
    M: Memory<N, F> + Checkpointed,
    SampleAllocator<N, F, E, M>: Checkpointed + Serialize + DeserializeOwned + ValidState,
{
    let every = 64;
    let seed = 0x5eed ^ N as u64;
    let mut whole = fresh::<N, F, E, M>(strategy, memory.clone());
    run(&mut whole, seed, 0, total, every);
    let want = bytes(&whole);
    for &stop in stops {
        let mut first = fresh::<N, F, E, M>(strategy, memory.clone());
        run(&mut first, seed, 0, stop, every);
        let stored = bytes(&first);
        drop(first);
        let mut resumed: SampleAllocator<N, F, E, M> = postcard::from_bytes(&stored).expect("decodes");
        resumed.check_invariants();
        run(&mut resumed, seed, stop, total, every);
        assert_eq!(
            bytes(&resumed),
            want,
            "{strategy:?}, {} N = {N}: resumed at {stop} of {total}",
            F::NAME
        );
        assert_eq!(
            oracle::estimate_bits(resumed.estimate()),
            oracle::estimate_bits(whole.estimate())
        );
        assert_eq!(oracle::bits(resumed.alpha()), oracle::bits(whole.alpha()));
    }
}

fn resumes_everywhere<const N: usize, F: OracleFloat>() {
    let total = 400;
    // Before the first sample, inside the warm-up, one before, at and one
    // after an update, in the middle of an update window, and at the end.
    let stops = [0, 1, 9, 63, 64, 65, 100, 200, 399, 400];
    for strategy in Strategy::ALL {
        resumes::<N, F, RunningMoments<F>, _>(strategy, Cumulative::new(), total, &stops);
        resumes::<N, F, ControlVariates<N, F>, _>(strategy, Cumulative::new(), total, &stops);
        resumes::<N, F, PrecisionWeighted<F>, _>(strategy, Cumulative::new(), total, &stops);
        resumes::<N, F, RunningMoments<F>, _>(strategy, forgetting(), total, &stops);
        resumes::<N, F, ControlVariates<N, F>, _>(strategy, forgetting(), total, &stops);
        resumes::<N, F, PrecisionWeighted<F>, _>(strategy, forgetting(), total, &stops);
    }
}

test_variants! {
    fn <F>() {
        resumes_everywhere::<1, F>();
        resumes_everywhere::<3, F>();
    }
    a_resumed_run_is_the_uninterrupted_run_bit_for_bit_f64 = <f64>;
    a_resumed_run_is_the_uninterrupted_run_bit_for_bit_f32 = <f32>;
}

// ---------------------------------------------------------------- corruption

/// A state after `samples` samples, encoded, with `mutations` applied to its
/// bytes (an index and a byte xored in; a zero byte truncates there instead):
/// it fails to decode, or decodes to a state that holds every invariant and
/// goes on holding them through 64 more samples and updates.
fn mutated<const N: usize, F: OracleFloat, E, M>(
    strategy: Strategy,
    memory: M,
    seed: u64,
    samples: u64,
    mutations: &[(usize, u8)],
) where
    E: Estimator<N, F> + Checkpointed,
    M: Memory<N, F> + Checkpointed,
    SampleAllocator<N, F, E, M>: Checkpointed + Serialize + DeserializeOwned + ValidState,
{
    let mut mis = fresh::<N, F, E, M>(strategy, memory);
    run(&mut mis, seed, 0, samples, 32);
    let mut encoded = bytes(&mis);
    for &(at, byte) in mutations {
        if encoded.is_empty() {
            break;
        }
        let at = at % encoded.len();
        if byte == 0 {
            encoded.truncate(at);
        } else {
            encoded[at] ^= byte;
        }
    }
    let typed = postcard::from_bytes::<Checkpoint<SampleAllocator<N, F, E, M>>>(&encoded).map(Checkpoint::restore);
    let direct = postcard::from_bytes::<SampleAllocator<N, F, E, M>>(&encoded);
    match (&typed, &direct) {
        (Ok(Ok(a)), Ok(b)) => assert_eq!(bytes(a), bytes(b)),
        (Ok(Err(_)) | Err(_), Err(_)) => {}
        _ => panic!("the typed and direct paths disagree: {typed:?} against {direct:?}"),
    }
    if let Ok(mut decoded) = direct {
        if std::env::var_os("CHECKPOINT_COUNT").is_some() {
            eprintln!("decoded a mutated checkpoint");
        }
        decoded.check_invariants();
        run(&mut decoded, seed ^ 1, samples, samples + 64, 16);
        decoded.check_invariants();
        let mut fork = decoded.fork();
        run(&mut fork, seed ^ 2, 0, 16, 8);
        let _ = decoded.merge(&fork);
        decoded.update();
        decoded.check_invariants();
    }
}

/// [`mutated`] for estimator and memory `kind` (0 to 5).
fn mutated_kind<const N: usize, F: OracleFloat>(
    kind: usize,
    strategy: Strategy,
    seed: u64,
    samples: u64,
    mutations: &[(usize, u8)],
) {
    match kind {
        0 => mutated::<N, F, RunningMoments<F>, _>(strategy, Cumulative::new(), seed, samples, mutations),
        1 => mutated::<N, F, ControlVariates<N, F>, _>(strategy, Cumulative::new(), seed, samples, mutations),
        2 => mutated::<N, F, PrecisionWeighted<F>, _>(strategy, Cumulative::new(), seed, samples, mutations),
        3 => mutated::<N, F, RunningMoments<F>, _>(strategy, forgetting(), seed, samples, mutations),
        4 => mutated::<N, F, ControlVariates<N, F>, _>(strategy, forgetting(), seed, samples, mutations),
        _ => mutated::<N, F, PrecisionWeighted<F>, _>(strategy, forgetting(), seed, samples, mutations),
    }
}

proptest_variants! {
    fn <N, F>(
        kind in 0..6usize,
        strategy in 0..8usize,
        seed in any::<u64>(),
        samples in 0..400u64,
        mutations in vec((any::<usize>(), any::<u8>()), 1..4),
    ) {
        mutated_kind::<N, F>(kind, Strategy::ALL[strategy], seed, samples, &mutations);
    }
    mutated_checkpoints_fail_or_hold_every_invariant_1 = <1, f64>;
    mutated_checkpoints_fail_or_hold_every_invariant_2 = <2, f64>;
    mutated_checkpoints_fail_or_hold_every_invariant_3 = <3, f64>;
    mutated_checkpoints_fail_or_hold_every_invariant_8 = <8, f64>;
    mutated_checkpoints_fail_or_hold_every_invariant_1_f32 = <1, f32>;
    mutated_checkpoints_fail_or_hold_every_invariant_2_f32 = <2, f32>;
    mutated_checkpoints_fail_or_hold_every_invariant_3_f32 = <3, f32>;
    mutated_checkpoints_fail_or_hold_every_invariant_8_f32 = <8, f32>;
}

// ---------------------------------------------------------------- hand edits

/// `RunningMoments<f64>` of 3 values as postcard lays it out: the header
/// (version, kind, N = 0, 64 bits: one byte each), the count (one byte),
/// then the mean, the sum of squared deviations and the carry as
/// little-endian `f64`s.
fn running_bytes() -> Vec<u8> {
    let mut r = RunningMoments::<f64>::new();
    for x in [1.0, 2.0, 4.0] {
        r.push(x).expect("finite");
    }
    let encoded = bytes(&r);
    assert_eq!(encoded.len(), 4 + 1 + 8 * 4);
    assert_eq!(&encoded[..5], &[VERSION as u8, 1, 0, 64, 3]);
    encoded
}

/// Restored by the typed path.
fn restored<T: Checkpointed>(encoded: &[u8]) -> Result<T, Error> {
    postcard::from_bytes::<Checkpoint<T>>(encoded)
        .expect("the format decodes")
        .restore()
}

#[test]
fn a_nan_or_infinite_mean_is_an_invalid_checkpoint() {
    for bad in [f64::NAN, f64::INFINITY, 1e300] {
        let mut encoded = running_bytes();
        encoded[5..13].copy_from_slice(&bad.to_le_bytes());
        assert_eq!(
            restored::<RunningMoments>(&encoded),
            Err(Error::InvalidCheckpoint { what: "mean" })
        );
        // The direct path: the format's error, with the text of the Error.
        assert!(postcard::from_bytes::<RunningMoments>(&encoded).is_err());
    }
}

#[test]
fn a_negative_sum_of_squares_is_an_invalid_checkpoint() {
    let mut encoded = running_bytes();
    encoded[13..21].copy_from_slice(&(-1.0f64).to_le_bytes());
    assert_eq!(
        restored::<RunningMoments>(&encoded),
        Err(Error::InvalidCheckpoint { what: "sum_sq_dev" })
    );
}

#[test]
fn an_empty_stream_with_a_mean_is_an_invalid_checkpoint() {
    let mut encoded = running_bytes();
    encoded[4] = 0;
    assert_eq!(
        restored::<RunningMoments>(&encoded),
        Err(Error::InvalidCheckpoint { what: "empty stream" })
    );
}

#[test]
fn a_negative_count_does_not_decode() {
    // A count is a u64: JSON with a negative one is the format's error.
    let mut value = serde_json::to_value(RunningMoments::<f64>::new()).expect("encodes");
    value["body"]["count"] = serde_json::json!(-1);
    assert!(serde_json::from_value::<RunningMoments>(value).is_err());
}

#[test]
fn an_unknown_version_is_unsupported_version() {
    let mut encoded = running_bytes();
    encoded[0] = 9;
    assert_eq!(
        restored::<RunningMoments>(&encoded),
        Err(Error::UnsupportedVersion { found: 9 })
    );
    let message = postcard::from_bytes::<RunningMoments>(&encoded).expect_err("refused");
    assert!(matches!(message, postcard::Error::SerdeDeCustom), "{message:?}");
}

#[test]
fn another_technique_count_is_technique_count_mismatch() {
    let mis = SampleAllocator::<2>::new(Config::new(Rule::MEq)).expect("valid");
    let encoded = bytes(&mis);
    let (header, _) = postcard::take_from_bytes::<Header>(&encoded).expect("a header first");
    assert_eq!(
        header.check::<SampleAllocator<3>>(),
        Err(Error::TechniqueCountMismatch { found: 2, expected: 3 })
    );
    assert!(postcard::from_bytes::<SampleAllocator<3>>(&encoded).is_err());
    // In JSON the arrays carry their length: the format refuses another N.
    let json = serde_json::to_string(&Mixture::<2>::equal()).expect("encodes");
    assert!(serde_json::from_str::<Mixture<3>>(&json).is_err());
}

#[test]
fn another_state_or_float_type_is_an_invalid_checkpoint() {
    let encoded = bytes(&RunningMoments::<f64>::new());
    let (header, _) = postcard::take_from_bytes::<Header>(&encoded).expect("a header first");
    assert_eq!(
        header.check::<RunningMoments<f32>>(),
        Err(Error::InvalidCheckpoint { what: "float type" })
    );
    assert_eq!(
        header.check::<TechniqueAccumulator>(),
        Err(Error::InvalidCheckpoint { what: "state type" })
    );
    let cv =
        bytes(&SampleAllocator::<2, f64, ControlVariates<2>>::with_estimator(Config::new(Rule::MEq)).expect("valid"));
    let (header, _) = postcard::take_from_bytes::<Header>(&cv).expect("a header first");
    assert_eq!(
        header.check::<SampleAllocator<2>>(),
        Err(Error::InvalidCheckpoint { what: "state type" })
    );
}

#[test]
fn alpha_off_the_simplex_or_below_the_floor_is_an_invalid_checkpoint() {
    let mut value = serde_json::to_value(Mixture::<3>::equal()).expect("encodes");
    value["body"]["alpha"] = serde_json::json!([0.5, 0.5, 0.5]);
    let typed: Checkpoint<Mixture<3>> = serde_json::from_value(value.clone()).expect("the format decodes");
    assert_eq!(
        typed.restore(),
        Err(Error::InvalidCheckpoint {
            what: "alpha off the simplex"
        })
    );
    let message = serde_json::from_value::<Mixture<3>>(value)
        .expect_err("refused")
        .to_string();
    assert!(
        message.contains("checkpoint holds an invalid state (alpha off the simplex)"),
        "{message}"
    );
    value = serde_json::to_value(Mixture::<3>::equal()).expect("encodes");
    value["body"]["alpha"] = serde_json::json!([1.5, -0.5, 0.0]);
    assert!(serde_json::from_value::<Mixture<3>>(value).is_err());

    let mis = SampleAllocator::<2>::new(Config::new(Rule::MEq).with_floor(0.05)).expect("valid");
    let mut value = serde_json::to_value(&mis).expect("encodes");
    value["body"]["alpha"] = serde_json::json!([1.0, 0.0]);
    let typed: Checkpoint<SampleAllocator<2>> = serde_json::from_value(value).expect("the format decodes");
    assert_eq!(
        typed.restore(),
        Err(Error::InvalidCheckpoint {
            what: "alpha below the floor"
        })
    );
}

#[test]
fn an_invalid_configuration_or_memory_is_an_invalid_checkpoint() {
    let mis = SampleAllocator::<2>::new(Config::new(Rule::MEq)).expect("valid");
    let edit = |path: [&str; 2], v: serde_json::Value| {
        let mut value = serde_json::to_value(&mis).expect("encodes");
        value["body"][path[0]][path[1]] = v;
        serde_json::from_value::<Checkpoint<SampleAllocator<2>>>(value)
            .expect("the format decodes")
            .restore()
    };
    assert_eq!(
        edit(["config", "costs"], serde_json::json!([1.0, -1.0])),
        Err(Error::InvalidCheckpoint { what: "costs" })
    );
    assert_eq!(
        edit(["config", "floor"], serde_json::json!(0.75)),
        Err(Error::InvalidCheckpoint { what: "floor" })
    );
    assert_eq!(
        edit(["config", "warmup"], serde_json::json!(1)),
        Err(Error::InvalidCheckpoint { what: "warmup" })
    );
    assert_eq!(
        edit(["adapter", "window_count"], serde_json::json!(3)),
        Err(Error::InvalidCheckpoint {
            what: "window under a rule"
        })
    );
    let tracking = SampleAllocator::with_memory(Config::<2>::new(Rule::MEq), forgetting::<2, f64>()).expect("valid");
    let edit = |half_life: u64| {
        let mut value = serde_json::to_value(&tracking).expect("encodes");
        // The retention is not stored: it follows from the half-life.
        assert_eq!(value["body"]["memory"].get("retention"), None);
        value["body"]["memory"]["half_life"] = serde_json::json!(half_life);
        serde_json::from_value::<Checkpoint<SampleAllocator<2, f64, RunningMoments, Forgetting<2>>>>(value)
            .expect("the format decodes")
            .restore()
    };
    assert_eq!(edit(0), Err(Error::InvalidCheckpoint { what: "half_life" }));
    let other = edit(5).expect("restores");
    assert_eq!(other.memory().half_life().samples(), 5);
    assert_eq!(
        other.memory().retention(),
        HalfLife::new(5).expect("valid").retention::<f64>()
    );
}

#[test]
fn counts_that_disagree_are_an_invalid_checkpoint() {
    let mut sequence = TechniqueSequence::new(Mixture::<2>::from_weights([1.0, 3.0]).expect("valid"));
    for _ in 0..8 {
        sequence.next_technique();
    }
    let edit = |counts: [u64; 2], steps: u64| {
        let mut value = serde_json::to_value(&sequence).expect("encodes");
        value["body"]["counts"] = serde_json::json!(counts);
        value["body"]["steps"] = serde_json::json!(steps);
        serde_json::from_value::<Checkpoint<TechniqueSequence<2>>>(value)
            .expect("the format decodes")
            .restore()
    };
    assert_eq!(edit([2, 6], 8).map(|s| *s.counts()), Ok([2, 6]));
    assert_eq!(edit([2, 6], 9), Err(Error::InvalidCheckpoint { what: "steps" }));
    // Off the sequence's bound |n_i − β_i t| < 1.
    assert_eq!(edit([4, 4], 8), Err(Error::InvalidCheckpoint { what: "counts" }));

    let mut batch = Batch::<2>::new([2, 2]);
    batch.record(0, 1.0, &[1.0, 1.0]).expect("valid");
    let mut value = serde_json::to_value(&batch).expect("encodes");
    value["body"]["planned"] = serde_json::json!([0, 2]);
    let typed: Checkpoint<Batch<2>> = serde_json::from_value(value).expect("the format decodes");
    assert_eq!(typed.restore(), Err(Error::InvalidCheckpoint { what: "recorded" }));
}

// ---------------------------------------------------------------- JSON

/// JSON text of `state` (serde_json, which the suite builds with its
/// `float_roundtrip` feature: every float reads back bit for bit).
fn json<T: Serialize>(state: &T) -> String {
    serde_json::to_string(state).expect("a state encodes")
}

/// A run checkpointed to JSON text and resumed at each sample of `stops`
/// ends with the uninterrupted run's bits.
fn json_resumes<const N: usize, F: OracleFloat, E, M>(strategy: Strategy, memory: M, total: u64, stops: &[u64])
where
    E: Estimator<N, F> + Checkpointed,
    M: Memory<N, F> + Checkpointed,
    SampleAllocator<N, F, E, M>: Checkpointed + Serialize + DeserializeOwned + ValidState + PartialEq,
{
    let (seed, every) = (0x1507 ^ N as u64, 50);
    let mut whole = fresh::<N, F, E, M>(strategy, memory.clone());
    run(&mut whole, seed, 0, total, every);
    for &stop in stops {
        let mut first = fresh::<N, F, E, M>(strategy, memory.clone());
        run(&mut first, seed, 0, stop, every);
        let text = json(&first);
        let mut resumed: SampleAllocator<N, F, E, M> = serde_json::from_str(&text).expect("decodes");
        assert!(resumed == first, "{strategy:?}, {}: not bit for bit at {stop}", F::NAME);
        assert_eq!(bytes(&resumed), bytes(&first));
        let typed: Checkpoint<SampleAllocator<N, F, E, M>> = serde_json::from_str(&text).expect("decodes");
        assert!(typed.restore().expect("restores") == first);
        run(&mut resumed, seed, stop, total, every);
        assert_eq!(
            bytes(&resumed),
            bytes(&whole),
            "{strategy:?}, {} N = {N}: resumed from JSON at {stop} of {total}",
            F::NAME
        );
    }
}

test_variants! {
    fn <F>() {
        let stops = [0, 1, 49, 50, 51, 160, 300];
        for strategy in Strategy::ALL {
            json_resumes::<2, F, RunningMoments<F>, _>(strategy, Cumulative::new(), 300, &stops);
            json_resumes::<2, F, ControlVariates<2, F>, _>(strategy, Cumulative::new(), 300, &stops);
            json_resumes::<2, F, PrecisionWeighted<F>, _>(strategy, Cumulative::new(), 300, &stops);
            json_resumes::<3, F, RunningMoments<F>, _>(strategy, forgetting(), 300, &stops);
            json_resumes::<3, F, ControlVariates<3, F>, _>(strategy, forgetting(), 300, &stops);
            json_resumes::<2, F, PrecisionWeighted<F>, _>(strategy, forgetting(), 300, &stops);
        }
    }
    a_run_resumed_from_json_is_bit_exact_with_float_roundtrip_f64 = <f64>;
    a_run_resumed_from_json_is_bit_exact_with_float_roundtrip_f32 = <f32>;
}

/// What serde_json's default parser (without `float_roundtrip`) may read
/// for the float `x` of type `F` written as text: `x` or a neighbour one
/// ulp away, the same for the same bits (a parse is a function of the text,
/// and the text of the value), zero exactly. Which one is a hash of the bits.
fn nudged<F: OracleFloat>(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let single = F::NAME == "f32";
    let bits = if single {
        u64::from((x as f32).to_bits())
    } else {
        x.to_bits()
    };
    match bits.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 62 {
        0 => x,
        1 | 2 if single => f64::from(f32::from_bits((x as f32).to_bits() + 1)),
        1 | 2 => f64::from_bits(x.to_bits() + 1),
        _ if single => f64::from(f32::from_bits((x as f32).to_bits() - 1)),
        _ => f64::from_bits(x.to_bits() - 1),
    }
}

/// Every float of a JSON value [`nudged`]; how many moved.
fn nudge_all<F: OracleFloat>(value: &mut serde_json::Value) -> usize {
    match value {
        serde_json::Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().expect("a float");
            let y = nudged::<F>(x);
            *n = serde_json::Number::from_f64(y).expect("finite");
            usize::from(x.to_bits() != y.to_bits())
        }
        serde_json::Value::Array(items) => items.iter_mut().map(nudge_all::<F>).sum(),
        serde_json::Value::Object(fields) => fields.values_mut().map(nudge_all::<F>).sum(),
        _ => 0,
    }
}

/// The largest distance in ulps of `F` between the floats of two JSON
/// values of the same shape.
fn ulps_apart<F: OracleFloat>(a: &serde_json::Value, b: &serde_json::Value) -> u64 {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) if x.is_f64() || y.is_f64() => {
            let (x, y) = (x.as_f64().expect("a float"), y.as_f64().expect("a float"));
            // Monotonic in the value, ±0 alike.
            let key = |v: f64| -> i64 {
                let (magnitude, negative) = if F::NAME == "f32" {
                    let b = (v as f32).to_bits();
                    (i64::from(b & 0x7fff_ffff), b >> 31 == 1)
                } else {
                    let b = v.to_bits();
                    ((b & !(1 << 63)) as i64, b >> 63 == 1)
                };
                if negative {
                    -magnitude
                } else {
                    magnitude
                }
            };
            key(x).abs_diff(key(y))
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len());
            x.iter().zip(y).map(|(x, y)| ulps_apart::<F>(x, y)).max().unwrap_or(0)
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len());
            x.iter().map(|(k, v)| ulps_apart::<F>(v, &y[k])).max().unwrap_or(0)
        }
        _ => {
            assert_eq!(a, b);
            0
        }
    }
}

/// A run's state at each of `stops`, written as JSON and read back with
/// every float up to an ulp off (as serde_json's default parser may):
/// decodes, each float within one ulp of the state's, holds every
/// invariant, and resumes (more samples, a fork merged back, updates) with
/// the invariants holding.
fn json_nudged_resumes<const N: usize, F: OracleFloat, E, M>(strategy: Strategy, memory: M, stops: &[u64]) -> usize
where
    E: Estimator<N, F> + Checkpointed,
    M: Memory<N, F> + Checkpointed,
    SampleAllocator<N, F, E, M>: Checkpointed + Serialize + DeserializeOwned + ValidState,
{
    let mut moved = 0;
    for &stop in stops {
        let mut first = fresh::<N, F, E, M>(strategy, memory.clone());
        run(&mut first, 0x0d1ff ^ stop, 0, stop, 40);
        let exact = serde_json::to_value(&first).expect("encodes");
        let mut value = exact.clone();
        moved += nudge_all::<F>(&mut value);
        let text = serde_json::to_string(&value).expect("encodes");
        let typed = serde_json::from_str::<Checkpoint<SampleAllocator<N, F, E, M>>>(&text)
            .expect("the format decodes")
            .restore();
        let mut resumed: SampleAllocator<N, F, E, M> = serde_json::from_str(&text)
            .unwrap_or_else(|e| panic!("{strategy:?}, {} N = {N}: refused at {stop}: {e} ({typed:?})", F::NAME));
        let back = serde_json::to_value(&resumed).expect("encodes");
        assert!(ulps_apart::<F>(&back, &exact) <= 1, "more than an ulp off");
        resumed.check_invariants();
        run(&mut resumed, 3, stop, stop + 100, 30);
        let mut fork = resumed.fork();
        run(&mut fork, 4, 0, 20, 10);
        let _ = resumed.merge(&fork);
        resumed.update();
        resumed.check_invariants();
    }
    moved
}

test_variants! {
    fn <F>() {
        let stops = [0, 1, 39, 40, 41, 200, 500];
        let mut moved = 0;
        for strategy in Strategy::ALL {
            moved += json_nudged_resumes::<2, F, RunningMoments<F>, _>(strategy, Cumulative::new(), &stops);
            moved += json_nudged_resumes::<2, F, ControlVariates<2, F>, _>(strategy, Cumulative::new(), &stops);
            moved += json_nudged_resumes::<2, F, PrecisionWeighted<F>, _>(strategy, Cumulative::new(), &stops);
            moved += json_nudged_resumes::<3, F, RunningMoments<F>, _>(strategy, forgetting(), &stops);
            moved += json_nudged_resumes::<3, F, ControlVariates<3, F>, _>(strategy, forgetting(), &stops);
            moved += json_nudged_resumes::<2, F, PrecisionWeighted<F>, _>(strategy, forgetting(), &stops);
            let tight = Forgetting::new(HalfLife::new(1).expect("valid"));
            moved += json_nudged_resumes::<2, F, RunningMoments<F>, _>(strategy, tight, &stops);
        }
        // The model moves about half the floats: the test is not vacuous.
        assert!(moved > 1000, "{moved} floats moved");
    }
    a_checkpoint_read_an_ulp_off_decodes_and_resumes_f64 = <f64>;
    a_checkpoint_read_an_ulp_off_decodes_and_resumes_f32 = <f32>;
}

// ---------------------------------------------------------------- reachable states

/// One public call (or a few) on a pool of states of one type.
#[derive(Clone, Debug)]
enum Op {
    /// `samples` samples of the run seeded `seed` into state `state`.
    Record { state: usize, seed: u64, samples: u64 },
    /// `update()`.
    Update { state: usize },
    /// State `into` becomes a fork of state `from`.
    Fork { from: usize, into: usize },
    /// State `from` merged into state `into` (of another configuration,
    /// strategy or half-life, or the same state's copy).
    Merge { into: usize, from: usize },
    /// State `state` merged with its own copy, `times` times over.
    SelfMerge { state: usize, times: u32 },
    /// `take_estimate()`.
    TakeEstimate { state: usize },
}

const POOL: usize = 3;

fn op() -> impl proptest::strategy::Strategy<Value = Op> {
    let s = 0..POOL;
    prop_oneof![
        3 => (s.clone(), any::<u64>(), 1..80u64).prop_map(|(state, seed, samples)| Op::Record { state, seed, samples }),
        2 => s.clone().prop_map(|state| Op::Update { state }),
        1 => (s.clone(), s.clone()).prop_map(|(from, into)| Op::Fork { from, into }),
        3 => (s.clone(), s.clone()).prop_map(|(into, from)| Op::Merge { into, from }),
        1 => (s.clone(), 1..90u32).prop_map(|(state, times)| Op::SelfMerge { state, times }),
        1 => s.prop_map(|state| Op::TakeEstimate { state }),
    ]
}

/// `state` encodes (postcard) and decodes to an equal state, bit for bit.
fn restores<T>(state: &T, what: &dyn std::fmt::Debug) -> T
where
    T: Checkpointed + Serialize + DeserializeOwned + PartialEq + std::fmt::Debug,
{
    let encoded = bytes(state);
    let decoded: T = match postcard::from_bytes(&encoded) {
        Ok(decoded) => decoded,
        Err(e) => {
            let typed = postcard::from_bytes::<Checkpoint<T>>(&encoded).map(Checkpoint::restore);
            panic!("a reached state is refused after {what:?}: {e} ({typed:?})")
        }
    };
    assert_eq!(&decoded, state, "after {what:?}");
    assert_eq!(bytes(&decoded), encoded, "not bit for bit after {what:?}");
    decoded
}

/// A pool of states under configurations `setups` (strategy, floor, warm-up
/// and memory each), driven by `ops`: after every call each state reached
/// checkpoints and restores to an equal state that behaves identically
/// afterwards (the same bits after more samples, a fork merged back, an
/// update and an estimate taken).
fn reachable<const N: usize, F: OracleFloat, E, M>(setups: &[(usize, usize, M); POOL], ops: &[Op])
where
    E: Estimator<N, F> + Checkpointed,
    M: Memory<N, F> + Checkpointed,
    SampleAllocator<N, F, E, M>: Checkpointed + Serialize + DeserializeOwned + ValidState + PartialEq + std::fmt::Debug,
{
    let floors = [Config::<N, F>::new(Rule::MEq).floor(), F::ZERO, lit(0.5 / N as f64)];
    let mut pool: Vec<SampleAllocator<N, F, E, M>> = setups
        .iter()
        .map(|(strategy, floor, memory)| {
            let config = Config::new(Strategy::ALL[strategy % 8])
                .with_floor(floors[floor % 3])
                .with_warmup(misalloc::Warmup::new(2 + 2 * (*floor as u16 % 2)).expect("valid"));
            SampleAllocator::with_estimator_and_memory(config, memory.clone()).expect("a valid configuration")
        })
        .collect();
    for (step, op) in ops.iter().enumerate() {
        let changed = match *op {
            Op::Record { state, seed, samples } => {
                run(&mut pool[state], seed, 0, samples, 25);
                state
            }
            Op::Update { state } => {
                pool[state].update();
                state
            }
            Op::Fork { from, into } => {
                pool[into] = pool[from].fork();
                into
            }
            Op::Merge { into, from } => {
                let (other, before) = (pool[from].clone(), pool[into].clone());
                if pool[into].merge(&other).is_err() {
                    assert_eq!(pool[into], before, "a refused merge changed the state");
                }
                into
            }
            Op::SelfMerge { state, times } => {
                for k in 0..times {
                    let copy = pool[state].clone();
                    if pool[state].merge(&copy).is_err() {
                        assert_eq!(pool[state], copy, "a refused merge changed the state");
                        break;
                    }
                    restores(&pool[state], &(op, k));
                }
                state
            }
            Op::TakeEstimate { state } => {
                let _ = pool[state].take_estimate();
                state
            }
        };
        let mut a = pool[changed].clone();
        a.check_invariants();
        let mut b = restores(&a, op);
        b.check_invariants();
        let seed = 0xbe11 ^ step as u64;
        for s in [&mut a, &mut b] {
            run(s, seed, 0, 30, 10);
            let mut fork = s.fork();
            run(&mut fork, seed ^ 1, 0, 10, 5);
            let _ = s.merge(&fork);
            s.update();
        }
        assert_eq!(
            bytes(&a),
            bytes(&b),
            "the restored state behaves otherwise after {op:?}"
        );
        assert_eq!(
            oracle::estimate_bits(a.take_estimate()),
            oracle::estimate_bits(b.take_estimate())
        );
    }
}

/// [`reachable`] for estimator and memory pair `kind` (0 to 5), half-lives
/// from `half_lives`.
fn reachable_kind<const N: usize, F: OracleFloat>(kind: usize, setups: [(usize, usize, u64); POOL], ops: &[Op]) {
    let cumulative = setups.map(|(s, f, _)| (s, f, Cumulative::<N, F>::new()));
    let forgetting = setups.map(|(s, f, h)| (s, f, Forgetting::<N, F>::new(HalfLife::new(h).expect("valid"))));
    match kind {
        0 => reachable::<N, F, RunningMoments<F>, _>(&cumulative, ops),
        1 => reachable::<N, F, ControlVariates<N, F>, _>(&cumulative, ops),
        2 => reachable::<N, F, PrecisionWeighted<F>, _>(&cumulative, ops),
        3 => reachable::<N, F, RunningMoments<F>, _>(&forgetting, ops),
        4 => reachable::<N, F, ControlVariates<N, F>, _>(&forgetting, ops),
        _ => reachable::<N, F, PrecisionWeighted<F>, _>(&forgetting, ops),
    }
}

fn setup() -> impl proptest::strategy::Strategy<Value = (usize, usize, u64)> {
    (
        0..8usize,
        0..6usize,
        prop_oneof![Just(1u64), Just(7), Just(97), Just(u64::MAX), 1..10_000u64],
    )
}

proptest_variants! {
    fn <N, F>(
        kind in 0..6usize,
        setups in [setup(), setup(), setup()],
        ops in vec(op(), 1..14),
    ) {
        reachable_kind::<N, F>(kind, setups, &ops);
    }
    every_reachable_state_checkpoints_and_restores_2 = <2, f64>;
    every_reachable_state_checkpoints_and_restores_3 = <3, f64>;
    every_reachable_state_checkpoints_and_restores_2_f32 = <2, f32>;
    every_reachable_state_checkpoints_and_restores_3_f32 = <3, f32>;
}

/// The two states the property found refused, as fixed cases: a rule's state
/// merged with `Strategy::Optimal`'s, and a forgetting state merged with
/// itself until its counts are the count type's maximum (43 merges in
/// `f32`, 76 in `f64` were refused a checkpoint: the counts saturated while
/// the weights went on doubling).
fn reached_by_merges<F: OracleFloat>() {
    let rule = (1, 0, 97);
    let optimal = (6, 0, 97);
    let ops = [
        Op::Record {
            state: 1,
            seed: 5,
            samples: 40,
        },
        Op::Merge { into: 0, from: 1 },
        Op::Record {
            state: 2,
            seed: 6,
            samples: 3,
        },
        // Without an estimate the merges go on until the memory's counts
        // reach the count type's maximum.
        Op::TakeEstimate { state: 2 },
        Op::SelfMerge { state: 2, times: 90 },
    ];
    for kind in 0..6 {
        reachable_kind::<2, F>(kind, [rule, optimal, rule], &ops);
        reachable_kind::<3, F>(kind, [rule, optimal, optimal], &ops);
    }
}

test_variants! {
    fn <F>() {
        reached_by_merges::<F>();
    }
    states_reached_by_merges_checkpoint_f64 = <f64>;
    states_reached_by_merges_checkpoint_f32 = <f32>;
}

/// The direct path's error is the format's: serde_json carries the
/// `Error`'s text, postcard only `SerdeDeCustom` ("Serde Deserialization
/// Error"), whatever the reason; the typed path gives the `Error` in both.
fn the_direct_path_reports_what_the_format_keeps<F: OracleFloat>() {
    let mut value = serde_json::to_value(Mixture::<3, F>::equal()).expect("encodes");
    value["body"]["alpha"] = serde_json::json!([0.5, 0.5, 0.5]);
    let text = value.to_string();
    let want = Error::InvalidCheckpoint {
        what: "alpha off the simplex",
    };
    let typed: Checkpoint<Mixture<3, F>> = serde_json::from_str(&text).expect("the format decodes");
    assert_eq!(typed.clone().restore(), Err(want));
    let message = serde_json::from_str::<Mixture<3, F>>(&text)
        .expect_err("refused")
        .to_string();
    assert!(message.starts_with(&want.to_string()), "{message}");
    // The same checkpoint in postcard.
    let encoded = bytes(&typed);
    assert_eq!(restored::<Mixture<3, F>>(&encoded), Err(want));
    let refused = postcard::from_bytes::<Mixture<3, F>>(&encoded).expect_err("refused");
    assert_eq!(refused, postcard::Error::SerdeDeCustom);
    assert_eq!(refused.to_string(), "Serde Deserialization Error");
}

test_variants! {
    fn <F>() {
        the_direct_path_reports_what_the_format_keeps::<F>();
    }
    the_direct_path_reports_what_the_format_keeps_f64 = <f64>;
    the_direct_path_reports_what_the_format_keeps_f32 = <f32>;
}
