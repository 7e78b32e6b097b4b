//! Merge: halves merged equal one sequential pass, merging an empty state is
//! the identity, and an overflowing merge changes nothing.

use misalloc::{Config, Error, Estimate, Rule, RunningMoments, SampleAllocator};
use misalloc_support::oracle::{self, assert_same_state, bits, estimate_bits, same_bits};
use proptest::collection::vec;
use proptest::prelude::*;

use super::config_persisting_to;
use super::float::TestFloat;
use super::state_machine::{ops, run_ops, Op};
use super::stream::{clean_raw_of, moderate_stream, raw_of, stream_of, Raw, Stream};
use super::values::config_of;

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/merge.txt"
    ))
}

/// Scale of one stream of values, for the rounding bounds of Welford/Chan.
#[derive(Clone, Copy, Default)]
struct Spread {
    count: u64,
    max_abs: f64,
}

impl Spread {
    fn add(&mut self, x: f64) {
        self.count += 1;
        self.max_abs = self.max_abs.max(x.abs());
    }

    /// The spread of the same values in a state's unit `2^unit`.
    fn in_unit(self, unit: i32) -> Self {
        Spread {
            max_abs: self.max_abs * 2f64.powi(-unit),
            ..self
        }
    }
}

/// A sequential (Welford) pass and a merge (Chan et al.) of two Welford passes
/// over the same `n` values agree within
///
/// * mean: `8 n ε · max|x|`: each Welford step rounds the mean by at most
///   `3u · max|x|` and earlier errors are damped by `(1 − 1/k)`, so each mean
///   is within `3 n u max|x|` of the exact one; the merge adds `3u max|x|`;
///   the difference of two such errors is at most `(6n + 3) u ≤ 8 n ε` times `max|x|`.
/// * sum of squared deviations: `16 n² ε · max x²`: step `k` forms
///   `δ (x − m_k)` from means off by `≤ 3 k u max|x|` with factors `≤ 2 max|x|`,
///   so it errs by `≤ 12 k u max x²` (plus `u` of the running sum); summed over
///   `k ≤ n` that is `≤ 7 n² u max x²` per pass, and the merge term
///   `δ² n_a n_b / n` with `n_a n_b / n ≤ n/4` adds `≤ 6 n² u max x²`.
///
/// These are first-order worst cases, far above the typical error, and far
/// below the O(1) relative error of a wrong combination formula. `ε` and `u`
/// are the state's: the same bound holds in `f32`, whose technique streams
/// are plain Welford and whose one-sample stream is Welford with Kahan-
/// compensated sums (more accurate; the merge folds the compensation in
/// first), with `n ≤ 200` so that every count converts to `f32` exactly and
/// `n ε ≤ 3 · 10⁻⁵` keeps the second-order terms negligible.
///
/// A result in the subnormal range is rounded to a multiple of the smallest
/// subnormal `s`, an absolute error of up to `s/2` that no relative bound
/// covers (in `f32`, a stream of values near `10⁻²²` has squared deviations
/// there). Each Welford step rounds four times (the quotient and the sum of
/// the mean update, the product and the sum of the deviation term; a
/// difference with a subnormal result is exact), at most `2s` absolute in all,
/// so each pass errs by at most `2ns` more, and the two passes and the merge
/// by less than `8ns`: both bounds get `8 n s`.
fn assert_streams_close<F: TestFloat>(
    seq: &RunningMoments<F>,
    merged: &RunningMoments<F>,
    spread: Spread,
) -> Result<(), TestCaseError> {
    prop_assert_eq!(seq.count(), merged.count());
    prop_assert_eq!(seq.count(), spread.count);
    let n = spread.count as f64;
    let subnormal = 8.0 * n * F::subnormal_step();
    let mean_tolerance = 8.0 * n * F::eps() * spread.max_abs + subnormal;
    let ssd_tolerance = 16.0 * n * n * F::eps() * spread.max_abs * spread.max_abs + subnormal;
    let (seq_mean, merged_mean) = (seq.mean().to_f64(), merged.mean().to_f64());
    prop_assert!(
        (seq_mean - merged_mean).abs() <= mean_tolerance,
        "mean {} vs {} (tolerance {mean_tolerance:e})",
        seq_mean,
        merged_mean
    );
    let (seq_ssd, merged_ssd) = (seq.sum_sq_dev().to_f64(), merged.sum_sq_dev().to_f64());
    prop_assert!(
        (seq_ssd - merged_ssd).abs() <= ssd_tolerance,
        "sum of squared deviations {} vs {} (tolerance {ssd_tolerance:e})",
        seq_ssd,
        merged_ssd
    );
    Ok(())
}

fn merge_matches_sequential<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    stream: Stream,
    raws: &[Raw<F>],
    split: usize,
) -> Result<(), TestCaseError> {
    let split = split % (raws.len() + 1);
    let fresh = SampleAllocator::new(config).expect("valid config");
    let (mut sequential, mut first, mut second) = (fresh.clone(), fresh.clone(), fresh);
    let mut balance = [Spread::default(); N];
    let mut own = [Spread::default(); N];
    let mut contributions = Spread::default();
    for (k, raw) in raws.iter().enumerate() {
        if k == split && k > 0 {
            // The second worker is a fork of the first, taken when it starts:
            // it shares the first's unit, as a parallel loop's workers do.
            second = first.fork();
        }
        let (t, f, p) = stream.realise_as::<N, F>(raw);
        let half = if k < split { &mut first } else { &mut second };
        let a = sequential.record(t, f, &p);
        let b = half.record(t, f, &p);
        prop_assert_eq!(a, b, "same α, same sample, same result");
        if let Ok(c) = a {
            let sum = p.iter().fold(F::ZERO, |s, &q| s + q);
            balance[t].add((f / sum).to_f64());
            own[t].add((f / p[t]).to_f64());
            contributions.add(c.to_f64());
        }
    }
    let mut merged = first;
    merged.merge(&second)?;
    prop_assert_eq!(merged.samples(), sequential.samples());
    prop_assert_eq!(bits(merged.alpha()), bits(sequential.alpha()));
    // Both keep their streams in the unit the stream's first sample fixed.
    prop_assert_eq!(merged.scale_exponent(), sequential.scale_exponent());
    let unit = sequential.scale_exponent().unwrap_or(0);
    for i in 0..N {
        let (s, m) = (sequential.technique(i).unwrap(), merged.technique(i).unwrap());
        assert_streams_close(&s.balance_stream(), &m.balance_stream(), balance[i].in_unit(unit))?;
        assert_streams_close(&s.own_stream(), &m.own_stream(), own[i].in_unit(unit))?;
    }
    match (sequential.estimate(), merged.estimate()) {
        (None, None) => {}
        (Some(s), Some(m)) => {
            prop_assert_eq!(s.samples, m.samples);
            let n = s.samples as f64;
            // The subnormal steps are those of the state's unit.
            let subnormal = 8.0 * n * F::subnormal_step() * 2f64.powi(unit);
            let mean_tolerance = 8.0 * n * F::eps() * contributions.max_abs + subnormal;
            prop_assert!(
                (s.value.to_f64() - m.value.to_f64()).abs() <= mean_tolerance,
                "{s:?} vs {m:?}"
            );
            if s.samples >= 2 {
                // `se² n (n − 1)` is the sum of squared deviations, recovered
                // with a further `≤ 6u` relative rounding (the crate's
                // division by `n − 1` and by `n` and its sqrt, squared here).
                // In units of the largest contribution, so that nothing
                // overflows in `f64` (contributions reach `MAX_ABS · 2^e`)
                // and the subnormal steps of the state's unit count.
                let max = contributions.max_abs.max(f64::MIN_POSITIVE);
                let ssd = |e: Estimate<F>| {
                    let se = e.standard_error.to_f64() / max;
                    se * se * n * (n - 1.0)
                };
                let subnormal_ssd = 8.0 * n * F::subnormal_step() * (2f64.powi(unit) / max).powi(2);
                let ssd_tolerance = 16.0 * n * n * F::eps() + 6.0 * F::eps() * ssd(s) + subnormal_ssd;
                prop_assert!((ssd(s) - ssd(m)).abs() <= ssd_tolerance, "{s:?} vs {m:?}");
            }
        }
        (s, m) => prop_assert!(false, "{s:?} vs {m:?}"),
    }
    Ok(())
}

/// Merging an empty state changes nothing (bit for bit), and merging a state
/// into an empty one copies its accumulators and estimate exactly.
fn merge_empty_is_identity<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    stream: Stream,
    ops: &[Op<F>],
) -> Result<(), TestCaseError> {
    let world = run_ops(config, stream, ops)?;
    let state = world.mis;
    let empty = SampleAllocator::new(config).expect("valid config");
    let mut merged = state.clone();
    merged.merge(&empty)?;
    assert_same_state(&state, &merged, "state.merge(empty)");
    let mut copy = empty.clone();
    copy.merge(&state)?;
    for i in 0..N {
        prop_assert!(same_bits(copy.technique(i).unwrap(), state.technique(i).unwrap()));
    }
    prop_assert_eq!(estimate_bits(copy.estimate()), estimate_bits(state.estimate()));
    prop_assert!(
        same_bits(copy.mixture(), empty.mixture()),
        "merge keeps the receiver's α"
    );
    Ok(())
}

/// Near the magnitude limit, merging can overflow; it then fails with
/// `Overflow` and leaves the receiver bit-for-bit unchanged.
fn merge_overflow<F: TestFloat>(stream: Stream, scale: f64, a: &[Raw<F>], b: &[Raw<F>]) -> Result<(), TestCaseError> {
    let stream = stream.with_scale(scale);
    let fresh = SampleAllocator::new(Config::<2, F>::new(Rule::MEq)).expect("valid config");
    let (mut x, mut y) = (fresh.clone(), fresh);
    for raw in a {
        let (t, f, p) = stream.realise_as::<2, F>(raw);
        let _ = x.record(t, f, &p);
    }
    for raw in b {
        let (t, f, p) = stream.with_scale(-scale).realise_as::<2, F>(raw);
        let _ = y.record(t, f, &p);
    }
    let before = x.clone();
    match x.merge(&y) {
        Ok(()) => oracle::allocator(&x),
        Err(e) => {
            prop_assert_eq!(e, Error::Overflow);
            assert_same_state(&before, &x, "merge overflow");
        }
    }
    Ok(())
}

proptest_variants! {
    /// Two halves of a stream, recorded into two states and merged, give the
    /// state of one sequential pass within the rounding of Welford and Chan.
    fn <N, F>(
        config in config_of::<N, F>(),
        stream in moderate_stream(),
        raws in vec(raw_of::<F>(N, 0.1), 0..200),
        split in any::<usize>(),
    ) {
        merge_matches_sequential(config, stream, &raws, split)?;
    }
    merge_of_halves_matches_sequential_pass_3 = <3, f64>;
    merge_of_halves_matches_sequential_pass_2 = <2, f64>;
    merge_of_halves_matches_sequential_pass_8 = <8, f64>;
    merge_of_halves_matches_sequential_pass_3_f32 = <3, f32>;
    merge_of_halves_matches_sequential_pass_2_f32 = <2, f32>;
    merge_of_halves_matches_sequential_pass_8_f32 = <8, f32>;
}

proptest_variants! {
    /// Merging an empty state changes nothing, and merging into an empty
    /// state copies.
    fn <N, F>(config in config_of::<N, F>(), stream in stream_of::<F>(), ops in ops::<F>(N)) {
        merge_empty_is_identity(config, stream, &ops)?;
    }
    merging_an_empty_state_is_identity_1 = <1, f64>;
    merging_an_empty_state_is_identity_3 = <3, f64>;
    merging_an_empty_state_is_identity_1_f32 = <1, f32>;
    merging_an_empty_state_is_identity_3_f32 = <3, f32>;
}

proptest_variants! {
    /// Near the magnitude limit, merging can overflow; it then fails with
    /// `Overflow` and leaves the receiver bit-for-bit unchanged.
    fn <F>(
        stream in moderate_stream(),
        scale in F::overflow_scale(),
        a in vec(clean_raw_of::<F>(2), 0..80),
        b in vec(clean_raw_of::<F>(2), 0..80),
    ) {
        merge_overflow(stream, scale, &a, &b)?;
    }
    merge_overflow_is_atomic = <f64>;
    merge_overflow_is_atomic_f32 = <f32>;
}
