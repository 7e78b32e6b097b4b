//! The forgetting memory (`Forgetting`, `HalfLife`), in `f32` and `f64`.
//!
//! * Never forgetting is the default: with a half-life so long that the
//!   retention rounds to 1, every result of a `Forgetting` state (each call's
//!   outcome, α, the moments, the estimate) is that of the `Cumulative` one,
//!   bit for bit, under any stream of valid and invalid samples, updates,
//!   frame estimates and merges.
//! * States: after any stream every invariant of the oracle holds
//!   (`oracle::merged_forgetting_allocator`), every refused call left the state
//!   bit for bit as it was, and a state merged with a copy of itself has
//!   every weight doubled and every mean unchanged.
//! * Exactness: the weights, the weighted means and the weighted variance
//!   of a technique are those of the explicit sums `Σ λ^(t−s) x_s`, to the
//!   rounding bound derived at [`weighted_tolerances`].

use misalloc::{Config, Cumulative, Forgetting, HalfLife, Memory, Rule, SampleAllocator, Update};
use misalloc_support::oracle::{self, assert_same_state, estimate_bits, same_bits};
use proptest::collection::vec;
use proptest::prelude::*;

use super::config_persisting_to;
use super::float::TestFloat;
use super::stream::{clean_raw_of, raw_of, stream_of, Raw, Stream};
use super::values::config_of;

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/forgetting.txt"
    ))
}

/// What a test does with the states between samples.
#[derive(Clone, Copy, Debug)]
enum Op<F> {
    Sample(Raw<F>),
    Learn(Raw<F>),
    Update,
    TakeEstimate,
    /// Merges a copy of the state into itself (every sample twice).
    MergeCopy,
}

fn ops<F: TestFloat>(n: usize) -> impl Strategy<Value = Vec<Op<F>>> {
    let op = prop_oneof![
        12 => raw_of::<F>(n, 0.1).prop_map(Op::Sample),
        2 => raw_of::<F>(n, 0.1).prop_map(Op::Learn),
        2 => Just(Op::Update),
        1 => Just(Op::TakeEstimate),
        1 => Just(Op::MergeCopy),
    ];
    vec(op, 0..160)
}

/// Half-lives from one sample to far beyond any stream here.
fn half_life() -> impl Strategy<Value = HalfLife> {
    prop_oneof![Just(1u64), 1u64..64, 64u64..100_000, Just(u64::MAX)].prop_map(|h| HalfLife::new(h).unwrap())
}

/// `Forgetting` with a retention of exactly 1 gives every bit of `Cumulative`.
fn never_forgetting_is_cumulative<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    stream: Stream,
    ops: &[Op<F>],
) -> Result<(), TestCaseError> {
    let never = HalfLife::new(u64::MAX).unwrap();
    prop_assert_eq!(never.retention::<F>(), F::ONE);
    let mut plain = SampleAllocator::<N, F>::new(config).unwrap();
    let mut tracking = SampleAllocator::with_memory(config, Forgetting::<N, F>::new(never)).unwrap();
    for op in ops {
        match *op {
            Op::Sample(raw) => {
                let (t, f, p) = stream.realise_as::<N, F>(&raw);
                let (a, b) = (plain.record(t, f, &p), tracking.record(t, f, &p));
                prop_assert_eq!(a.map(F::to_bits64), b.map(F::to_bits64));
            }
            Op::Learn(raw) => {
                let (t, f, p) = stream.realise_as::<N, F>(&raw);
                prop_assert_eq!(plain.learn(t, f, &p), tracking.learn(t, f, &p));
            }
            Op::Update => prop_assert_eq!(plain.update(), tracking.update()),
            Op::TakeEstimate => prop_assert_eq!(
                estimate_bits(plain.take_estimate()),
                estimate_bits(tracking.take_estimate())
            ),
            Op::MergeCopy => {
                let (a, b) = (plain.clone(), tracking.clone());
                prop_assert_eq!(plain.merge(&a), tracking.merge(&b));
            }
        }
        prop_assert_eq!(oracle::bits(plain.alpha()), oracle::bits(tracking.alpha()));
        prop_assert_eq!(plain.samples(), tracking.samples());
        prop_assert_eq!(estimate_bits(plain.estimate()), estimate_bits(tracking.estimate()));
        prop_assert!(same_bits(plain.adapter(), tracking.adapter()));
        for i in 0..N {
            prop_assert!(same_bits(&plain.moments(i), &tracking.moments(i)), "moments of {}", i);
        }
    }
    Ok(())
}

/// Any stream: invariants after every call, and a refused call changes nothing.
fn forgetting_stream_is_valid_and_atomic<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    half_life: HalfLife,
    stream: Stream,
    ops: &[Op<F>],
) -> Result<(), TestCaseError> {
    let mut mis = SampleAllocator::with_memory(config, Forgetting::<N, F>::new(half_life)).unwrap();
    // How many streams the state's weights are a sum of (a merge adds them).
    let mut streams = 1.0;
    for op in ops {
        let before = mis.clone();
        let refused = match *op {
            Op::Sample(raw) => {
                let (t, f, p) = stream.realise_as::<N, F>(&raw);
                mis.record(t, f, &p).is_err()
            }
            Op::Learn(raw) => {
                let (t, f, p) = stream.realise_as::<N, F>(&raw);
                mis.learn(t, f, &p).is_err()
            }
            Op::Update => {
                if mis.update() != Update::Updated {
                    assert_same_state(&before, &mis, "an update that did not update");
                }
                false
            }
            Op::TakeEstimate => {
                prop_assert_eq!(estimate_bits(mis.take_estimate()), estimate_bits(before.estimate()));
                prop_assert!(mis.estimate().is_none());
                false
            }
            Op::MergeCopy => {
                let copy = mis.clone();
                match mis.merge(&copy) {
                    // Weights double, each technique's moments stay (to rounding).
                    Ok(()) => {
                        streams *= 2.0;
                        for i in 0..N {
                            let (after, was) = (mis.technique(i).unwrap(), before.technique(i).unwrap());
                            prop_assert_eq!(after.weight(), was.weight() + was.weight());
                            prop_assert_eq!(after.own_mean(), was.own_mean());
                        }
                        false
                    }
                    Err(_) => true,
                }
            }
        };
        if refused {
            assert_same_state(&before, &mis, "a refused sample");
        }
        oracle::merged_forgetting_allocator(&mis, streams);
    }
    Ok(())
}

/// The rounding bounds of a technique's weighted moments after `n` samples
/// of the stream, values at most `m` in magnitude, in a type of machine
/// epsilon `eps`, with weight `w` and variance denominator `d = W − W₂/W`.
///
/// Each step rounds a few operations, each with relative error at most
/// `u = ε/2` of a term at most `max(W, 1)·(2m)²` (deviations) or `m` (mean),
/// and the error of the previous step is multiplied by `λ ≤ 1` or
/// `1 − 1/W ≤ 1`. Summed over `n` steps: the mean within `3nεm`, the weight
/// (and the squared weights) within `nε·w`, the sum of squared deviations
/// within `3nε·4m²(w + 1)` plus the mean's error times the deviations,
/// `2·3nεm·2m` per step. The variance adds the relative error of `d`,
/// whose two terms each carry `2nε w`. Worst cases, first order.
fn weighted_tolerances(n: f64, eps: f64, m: f64, w: f64, d: f64) -> (f64, f64, f64) {
    let mean = 3.0 * n * eps * m;
    let weight = 2.0 * n * eps * w.max(1.0);
    let sum_sq = 12.0 * n * eps * m * m * (w + 1.0) + n * 12.0 * n * eps * m * m;
    let variance = sum_sq / d + (4.0 * n * eps * w.max(1.0) / d) * (4.0 * m * m * w / d);
    (mean, weight, variance)
}

/// The weights, mean and variance of the own stream (`f/p_i` with every pdf
/// 1, so the ratio is `f` exactly) against explicit weighted sums in `f64`.
fn weighted_moments_are_the_explicit_sums<const N: usize, F: TestFloat>(
    half_life: HalfLife,
    values: &[(usize, f64)],
) -> Result<(), TestCaseError> {
    let memory = Forgetting::<N, F>::new(half_life);
    let lambda = memory.retention().to_f64();
    let mut mis = SampleAllocator::with_memory(Config::<N, F>::new(Rule::Equal), memory).unwrap();
    let pdfs = [F::ONE; N];
    let mut seen: Vec<(usize, f64)> = Vec::new();
    for &(technique, value) in values {
        let f = F::from_f64(value);
        mis.learn(technique, f, &pdfs).unwrap();
        seen.push((technique, f.to_f64()));
    }
    let t_end = seen.len();
    let eps = F::EPSILON.to_f64();
    for i in 0..N {
        let mine: Vec<(f64, f64)> = seen
            .iter()
            .enumerate()
            .filter(|(_, (k, _))| *k == i)
            .map(|(s, (_, x))| (lambda.powi((t_end - 1 - s) as i32), *x))
            .collect();
        let w: f64 = mine.iter().map(|(w, _)| w).sum();
        let w2: f64 = mine.iter().map(|(w, _)| w * w).sum();
        let acc = mis.technique(i).unwrap();
        prop_assert_eq!(acc.count(), mine.len() as u64);
        if mine.is_empty() {
            prop_assert_eq!(acc.weight(), F::ZERO);
            continue;
        }
        let mean = mine.iter().map(|(w, x)| w * x).sum::<f64>() / w;
        let sum_sq: f64 = mine.iter().map(|(w, x)| w * (x - mean) * (x - mean)).sum();
        let d = w - w2 / w;
        let m = mine.iter().map(|(_, x)| x.abs()).fold(0.0, f64::max);
        let (tol_mean, tol_weight, tol_var) = weighted_tolerances(t_end as f64, eps, m, w, d.max(f64::MIN_POSITIVE));
        prop_assert!(
            (acc.weight().to_f64() - w).abs() <= tol_weight,
            "weight {:e} vs {}",
            acc.weight(),
            w
        );
        prop_assert!(
            (acc.own_mean().to_f64() - mean).abs() <= tol_mean,
            "mean {:e} vs {}",
            acc.own_mean(),
            mean
        );
        // Compared where the explicit sums leave a variance well clear of one
        // remembered sample (`d` not lost to the rounding of `W` and `W₂/W`).
        if d > 8.0 * tol_weight {
            let variance = mis.moments(i).expect("a variance").variance.to_f64();
            prop_assert!(
                (variance - sum_sq / d).abs() <= tol_var,
                "variance {} vs {} (tolerance {})",
                variance,
                sum_sq / d,
                tol_var
            );
        }
    }
    Ok(())
}

fn weighted_values(n: usize) -> impl Strategy<Value = Vec<(usize, f64)>> {
    vec((0..n, -100.0..100.0f64), 0..120)
}

fn finite_half_life() -> impl Strategy<Value = HalfLife> {
    prop_oneof![1u64..16, 16u64..2000].prop_map(|h| HalfLife::new(h).unwrap())
}

proptest_variants! {
    /// Never forgetting is `Cumulative`, bit for bit.
    fn <N, F>(config in config_of::<N, F>(), stream in stream_of::<F>(), ops in ops::<F>(N)) {
        never_forgetting_is_cumulative(config, stream, &ops)?;
    }
    never_forgetting_is_cumulative_1 = <1, f64>;
    never_forgetting_is_cumulative_3 = <3, f64>;
    never_forgetting_is_cumulative_8 = <8, f64>;
    never_forgetting_is_cumulative_3_f32 = <3, f32>;
    never_forgetting_is_cumulative_8_f32 = <8, f32>;
}

proptest_variants! {
    /// Invariants after every call; refused calls change nothing.
    fn <N, F>(config in config_of::<N, F>(), half_life in half_life(), stream in stream_of::<F>(), ops in ops::<F>(N)) {
        forgetting_stream_is_valid_and_atomic(config, half_life, stream, &ops)?;
    }
    forgetting_stream_is_valid_and_atomic_1 = <1, f64>;
    forgetting_stream_is_valid_and_atomic_3 = <3, f64>;
    forgetting_stream_is_valid_and_atomic_8 = <8, f64>;
    forgetting_stream_is_valid_and_atomic_3_f32 = <3, f32>;
    forgetting_stream_is_valid_and_atomic_8_f32 = <8, f32>;
}

proptest_variants! {
    /// The weighted moments are the explicit weighted sums, to rounding.
    fn <N, F>(half_life in finite_half_life(), values in weighted_values(N)) {
        weighted_moments_are_the_explicit_sums::<N, F>(half_life, &values)?;
    }
    weighted_moments_are_the_explicit_sums_1 = <1, f64>;
    weighted_moments_are_the_explicit_sums_3 = <3, f64>;
    weighted_moments_are_the_explicit_sums_3_f32 = <3, f32>;
}

/// A clean stream under forgetting never refuses a sample (the forgetting
/// adds no error of its own).
fn clean_stream_is_accepted<const N: usize, F: TestFloat>(
    half_life: HalfLife,
    raws: &[Raw<F>],
) -> Result<(), TestCaseError> {
    let stream = Stream {
        coefficients: [1.0, 2.0, 3.0],
        example: None,
        scale: 1.0,
    };
    let mut mis = SampleAllocator::with_memory(Config::<N, F>::new(Rule::MEq), Forgetting::new(half_life)).unwrap();
    let mut plain = SampleAllocator::with_memory(Config::<N, F>::new(Rule::MEq), Cumulative::new()).unwrap();
    for raw in raws {
        let (t, f, p) = stream.realise_as::<N, F>(raw);
        prop_assert!(mis.learn(t, f, &p).is_ok());
        prop_assert!(plain.learn(t, f, &p).is_ok());
    }
    prop_assert_eq!(mis.samples(), plain.samples());
    for i in 0..N {
        prop_assert_eq!(mis.memory().technique(i).map(|t| t.count()), Some(plain.samples()[i]));
    }
    Ok(())
}

proptest_variants! {
    /// Clean samples are accepted whatever the half-life.
    fn <N, F>(half_life in half_life(), raws in vec(clean_raw_of::<F>(N), 0..100)) {
        clean_stream_is_accepted::<N, F>(half_life, &raws)?;
    }
    clean_stream_is_accepted_3 = <3, f64>;
    clean_stream_is_accepted_3_f32 = <3, f32>;
}
