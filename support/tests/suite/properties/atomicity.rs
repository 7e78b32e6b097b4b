//! Error atomicity of the other stateful types: `RunningMoments`, `Batch`,
//! `RunningEstimate`.

use misalloc::{Batch, Error, Estimate, RunningEstimate, RunningMoments};
use misalloc_support::oracle::{self, same_bits};
use proptest::collection::vec;
use proptest::prelude::*;

use super::config_persisting_to;
use super::float::TestFloat;
use super::stream::{raw_of, stream_of, Raw, Stream};

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/atomicity.txt"
    ))
}

fn estimate_input<F: TestFloat>() -> impl Strategy<Value = Estimate<F>> {
    let samples = prop_oneof![Just(0u64), 1u64..1000, Just(u64::MAX), Just(u64::MAX / 2)];
    let se = prop_oneof![2 => (0.0..10.0f64).prop_map(F::from_f64), 1 => F::wild()];
    (F::wild(), se, samples).prop_map(|(value, standard_error, samples)| Estimate {
        value,
        standard_error,
        samples,
    })
}

/// `RunningMoments::push`: a refused value changes nothing; an accepted one
/// adds one to the count and keeps every field finite.
fn push_is_atomic<F: TestFloat>(values: &[F]) -> Result<(), TestCaseError> {
    let mut acc = RunningMoments::<F>::new();
    for &x in values {
        let before = acc.clone();
        match acc.push(x) {
            Ok(()) => {
                prop_assert_eq!(acc.count(), before.count() + 1);
                oracle::running(&acc);
            }
            Err(e) => {
                prop_assert_eq!(
                    e,
                    if x.is_finite() {
                        Error::Overflow
                    } else {
                        Error::NonFiniteValue
                    }
                );
                prop_assert!(same_bits(&before, &acc));
                prop_assert_eq!(before.mean().to_bits64(), acc.mean().to_bits64());
                prop_assert_eq!(before.sum_sq_dev().to_bits64(), acc.sum_sq_dev().to_bits64());
            }
        }
        // A pushed copy is what push stores, and `pushed` never changes `self`.
        let copy = acc.clone();
        let _ = copy.pushed(F::ONE);
        prop_assert!(same_bits(&copy, &acc));
    }
    Ok(())
}

/// `Batch::record`: a refused sample changes nothing, an accepted one is
/// counted once; the estimators never return a non-finite value.
fn batch_is_atomic<F: TestFloat>(planned: [u32; 3], stream: Stream, raws: &[Raw<F>]) -> Result<(), TestCaseError> {
    let mut batch = Batch::<3, F>::new(planned);
    for raw in raws {
        let (t, f, p) = stream.realise_as::<3, F>(raw);
        let before = batch.clone();
        match batch.record(t, f, &p) {
            Ok(()) => {
                prop_assert!(t < 3);
                prop_assert_eq!(batch.recorded(t), before.recorded(t) + 1);
                prop_assert!(batch.recorded(t) <= u64::from(planned[t]));
            }
            Err(e) => {
                if t < 3 && before.recorded(t) == u64::from(planned[t]) && e == (Error::BatchFull { technique: t }) {
                    // Only a full quota may give BatchFull.
                } else {
                    prop_assert!(!matches!(e, Error::BatchFull { .. }), "{e:?}");
                }
                prop_assert!(same_bits(&before, &batch), "batch changed on {e:?}");
            }
        }
    }
    prop_assert_eq!(
        batch.is_complete(),
        (0..3).all(|i| batch.recorded(i) == u64::from(planned[i]))
    );
    match batch.balance() {
        Ok(e) => {
            prop_assert!(batch.is_complete());
            oracle::estimate(&e);
        }
        Err(e) => prop_assert!(
            matches!(e, Error::BatchIncomplete | Error::InvalidEstimate | Error::Overflow),
            "{e:?}"
        ),
    }
    match batch.equal_weights() {
        Ok(e) => oracle::estimate(&e),
        Err(Error::MissingTechnique { technique }) => prop_assert_eq!(batch.recorded(technique), 0),
        Err(e) => prop_assert_eq!(e, Error::Overflow),
    }
    Ok(())
}

/// `RunningEstimate::add`: a refused estimate changes nothing; an accepted
/// one adds its samples and one batch, and the combined estimate is finite
/// with a standard error that is infinite only if an input's was.
fn add_is_atomic<F: TestFloat>(estimates: &[Estimate<F>]) -> Result<(), TestCaseError> {
    let mut run = RunningEstimate::<F>::new();
    let mut infinite_input = false;
    for e in estimates {
        let before = run.clone();
        match run.add(e) {
            Ok(()) => {
                infinite_input |= e.standard_error.is_infinite();
                prop_assert_eq!(run.batches(), before.batches() + 1);
                let combined = run.estimate().expect("a batch was added");
                prop_assert_eq!(combined.samples, before.estimate().map_or(0, |b| b.samples) + e.samples);
                oracle::estimate(&combined);
                prop_assert!(
                    combined.standard_error.is_finite() || infinite_input,
                    "finite inputs gave an infinite standard error: {combined:?}"
                );
            }
            Err(err) => {
                let valid = e.value.is_finite() && e.standard_error >= F::ZERO && e.samples > 0;
                prop_assert_eq!(err, if valid { Error::Overflow } else { Error::InvalidEstimate });
                prop_assert!(same_bits(&before, &run), "running estimate changed on {err:?}");
            }
        }
    }
    Ok(())
}

proptest_variants! {
    /// `RunningMoments::push`: a refused value changes nothing; an accepted one
    /// adds one to the count and keeps every field finite.
    fn <F>(values in vec(F::wild(), 0..64)) {
        push_is_atomic(&values)?;
    }
    running_moments_push_is_atomic = <f64>;
    running_moments_push_is_atomic_f32 = <f32>;
}

proptest_variants! {
    /// `Batch::record`: a refused sample changes nothing, an accepted one is
    /// counted once; the estimators never return a non-finite value.
    fn <F>(
        planned in proptest::array::uniform3(0u32..6),
        stream in stream_of::<F>(),
        raws in vec(raw_of::<F>(3, 0.3), 0..48),
    ) {
        batch_is_atomic(planned, stream, &raws)?;
    }
    batch_record_is_atomic = <f64>;
    batch_record_is_atomic_f32 = <f32>;
}

proptest_variants! {
    /// `RunningEstimate::add`: a refused estimate changes nothing; an accepted
    /// one adds its samples and one batch, and the combined estimate is finite
    /// with a standard error that is infinite only if an input's was.
    fn <F>(estimates in vec(estimate_input::<F>(), 0..16)) {
        add_is_atomic(&estimates)?;
    }
    running_estimate_add_is_atomic = <f64>;
    running_estimate_add_is_atomic_f32 = <f32>;
}
