//! Scale invariance: `f → 2^k f` and every pdf `→ 2^k p` (an unnormalised
//! density), in `f32` and `f64`, over every strategy, estimator and memory,
//! merges across units included.
//!
//! A state keeps its statistics in a power-of-two unit fixed by its first
//! sample, and every computation of the state is homogeneous in `f` (and of
//! degree 0 in the pdfs but for the contributions `f/q_α`, of degree −1).
//! Multiplying by a power of two is exact between normal numbers, so the
//! scaled run gives the same `α`, bit for bit, and every reported value (the
//! contribution `record` returns, the estimate and its standard error)
//! multiplied by `2^k` (`2^−k` for the pdfs), bit for bit, wherever the
//! scaled inputs and the reported values are normal numbers. Cases whose
//! scaled inputs are not (within a margin covering the mixture weights'
//! products) are discarded.

use misalloc::{
    Config, ControlVariates, Cumulative, Estimator, Forgetting, HalfLife, Memory, PrecisionWeighted, RunningMoments,
    SampleAllocator,
};
use misalloc_support::oracle::bits;
use proptest::collection::vec;
use proptest::prelude::*;

use super::config_persisting_to;
use super::float::TestFloat;
use super::stream::{clean_raw_of, moderate_stream, Raw, Stream};
use super::values::config_of;

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/scale.txt"
    ))
}

const N: usize = 3;

/// What is scaled by `2^k`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scaled {
    /// The integrand: reported values scale by `2^k`.
    Integrand,
    /// Every pdf: reported values scale by `2^−k`, `α` is unchanged.
    Pdfs,
}

/// Margin, in binary orders, that a scaled input keeps from the ends of the
/// normal range: the sum of three pdfs may gain 2, `α_k p_k` may lose the
/// exponent of the smallest mixture weight a floor-free rule reaches in these
/// short streams (observed above `2^−40`), and `f/S` the spread of the pdfs.
const MARGIN: i32 = 48;

/// `x · 2^k` in `F`, exact where the result is normal (computed in `f64`,
/// which holds every such product exactly for `|k| ≤ 1000`).
fn times<F: TestFloat>(x: F, k: i32) -> F {
    F::from_f64(x.into_f64() * 2f64.powi(k))
}

/// Whether `x · 2^k` is zero or a normal number at least `2^MARGIN` inside
/// the type's normal range.
fn stays_normal<F: TestFloat>(x: F, k: i32) -> bool {
    let y = (x.into_f64() * 2f64.powi(k)).abs();
    let low = F::MIN_NORMAL.into_f64() * 2f64.powi(MARGIN);
    let high = F::MAX.into_f64() * 2f64.powi(-MARGIN);
    y == 0.0 || (low <= y && y <= high)
}

/// `y` is `x · 2^k` bit for bit where `x · 2^k` is normal (or zero, or
/// infinite with `x`); no claim where it is subnormal (the state rounds once,
/// the test's product would round again).
fn scaled_bits<F: TestFloat>(x: F, y: F, k: i32) -> Result<(), TestCaseError> {
    let want = x.into_f64() * 2f64.powi(k);
    let representable = want == 0.0
        || !want.is_finite() && !x.is_finite()
        || (want.abs() >= F::MIN_NORMAL.into_f64() && want.abs() <= F::MAX.into_f64());
    if representable {
        prop_assert_eq!(
            F::from_f64(want).into_f64().to_bits(),
            y.into_f64().to_bits(),
            "{:e} · 2^{} vs {:e}",
            x,
            k,
            y
        );
    }
    Ok(())
}

/// The samples of `steps` (`None`: an update), realised in `F`.
fn realised<F: TestFloat>(stream: &Stream, steps: &[Option<Raw<F>>]) -> Vec<Option<(usize, F, [F; N])>> {
    steps
        .iter()
        .map(|s| s.as_ref().map(|raw| stream.realise_as::<N, F>(raw)))
        .collect()
}

/// One sample with what `scaled` names multiplied by `2^k`.
fn transformed<F: TestFloat>(sample: (usize, F, [F; N]), scaled: Scaled, k: i32) -> (usize, F, [F; N]) {
    let (t, f, p) = sample;
    match scaled {
        Scaled::Integrand => (t, times(f, k), p),
        Scaled::Pdfs => (t, f, p.map(|x| times(x, k))),
    }
}

/// Whether every scaled input of `samples` stays normal.
fn representable<F: TestFloat>(samples: &[Option<(usize, F, [F; N])>], scaled: Scaled, k: i32) -> bool {
    samples.iter().flatten().all(|&(_, f, p)| match scaled {
        Scaled::Integrand => stays_normal(f, k),
        Scaled::Pdfs => p.iter().all(|&x| stays_normal(x, k)),
    })
}

/// The exponent reported values scale by.
fn reported_shift(scaled: Scaled, k: i32) -> i32 {
    match scaled {
        Scaled::Integrand => k,
        Scaled::Pdfs => -k,
    }
}

/// `b` reports what `a` reports times `2^shift`, with the same `α` bits.
fn compare<F: TestFloat, E: Estimator<N, F>, M: Memory<N, F>>(
    a: &SampleAllocator<N, F, E, M>,
    b: &SampleAllocator<N, F, E, M>,
    shift: i32,
) -> Result<(), TestCaseError> {
    prop_assert_eq!(bits(a.alpha()), bits(b.alpha()));
    prop_assert_eq!(a.samples(), b.samples());
    match (a.estimate(), b.estimate()) {
        (Some(x), Some(y)) => {
            prop_assert_eq!(x.samples, y.samples);
            scaled_bits(x.value, y.value, shift)?;
            scaled_bits(x.standard_error, y.standard_error, shift)?;
        }
        (x, y) => prop_assert_eq!(x.is_none(), y.is_none(), "{:?} vs {:?}", x, y),
    }
    Ok(())
}

/// Runs the samples through a state and through one that sees them scaled,
/// comparing after every step.
fn equivariant<F: TestFloat, E: Estimator<N, F>, M: Memory<N, F>>(
    config: Config<N, F>,
    memory: M,
    stream: &Stream,
    steps: &[Option<Raw<F>>],
    scaled: Scaled,
    k: i32,
) -> Result<(), TestCaseError> {
    let samples = realised(stream, steps);
    prop_assume!(representable(&samples, scaled, k));
    let shift = reported_shift(scaled, k);
    let mut a = SampleAllocator::<N, F, E, M>::with_estimator_and_memory(config, memory.clone()).unwrap();
    let mut b = SampleAllocator::<N, F, E, M>::with_estimator_and_memory(config, memory).unwrap();
    for sample in &samples {
        match *sample {
            Some(s) => {
                let (t, f, p) = s;
                let (u, g, q) = transformed(s, scaled, k);
                match (a.record(t, f, &p), b.record(u, g, &q)) {
                    (Ok(x), Ok(y)) => scaled_bits(x, y, shift)?,
                    (x, y) => prop_assert_eq!(x.err(), y.err()),
                }
            }
            None => prop_assert_eq!(a.update(), b.update()),
        }
        compare(&a, &b, shift)?;
    }
    Ok(())
}

/// Two workers from one fresh state (so each fixes its own unit), the
/// second's integrand `2^j` times the first's, merged: the same `α` after an
/// update, and the estimate scaled, when every input is scaled by `2^k`.
/// `|j|` stays a quarter of the type's range (`2^±250`, `2^±30` for `f32`),
/// so that the merged streams are far from the range a unit holds
/// (`MAX_ABS`, `2^510` and `2^62`) wherever the units fall.
fn merge_equivariant<F: TestFloat, E: Estimator<N, F>, M: Memory<N, F>>(
    config: Config<N, F>,
    memory: M,
    stream: &Stream,
    steps: &[Option<Raw<F>>],
    j: i32,
    k: i32,
) -> Result<(), TestCaseError> {
    let samples: Vec<_> = realised(stream, steps).into_iter().flatten().collect();
    let half = samples.len() / 2;
    let (first, second) = samples.split_at(half);
    let second: Vec<_> = second.iter().map(|&s| transformed(s, Scaled::Integrand, j)).collect();
    let all: Vec<_> = first.iter().chain(&second).map(|&s| Some(s)).collect();
    prop_assume!(representable(&all, Scaled::Integrand, 0) && representable(&all, Scaled::Integrand, k));
    let run = |k: i32| {
        let main = SampleAllocator::<N, F, E, M>::with_estimator_and_memory(config, memory.clone()).unwrap();
        let (mut a, mut b) = (main.fork(), main.fork());
        for &s in first {
            let (t, f, p) = transformed(s, Scaled::Integrand, k);
            let _ = a.record(t, f, &p);
        }
        for &s in &second {
            let (t, f, p) = transformed(s, Scaled::Integrand, k);
            let _ = b.record(t, f, &p);
        }
        let merged = a.merge(&b).map(|()| a.update());
        (merged, a)
    };
    let ((merged_0, a), (merged_k, b)) = (run(0), run(k));
    prop_assert_eq!(merged_0, merged_k);
    compare(&a, &b, k)
}

fn steps_of<F: TestFloat>() -> impl Strategy<Value = Vec<Option<Raw<F>>>> {
    vec(prop::option::weighted(0.9, clean_raw_of::<F>(N)), 0..120)
}

/// The exponents the properties draw `k` from: the type's whole range, and
/// the neighbourhood of the unit's scale-free zone.
fn exponent<F: TestFloat>() -> impl Strategy<Value = i32> {
    let max = if F::NAME == "f64" { 1000 } else { 120 };
    prop_oneof![-max..=max, -70i32..=70]
}

macro_rules! scale_properties {
    ($($name:ident: $F:ty, $E:ty, $memory:expr;)*) => {$(
        mod $name {
            use super::*;
            proptest! {
                #![proptest_config(proptest_config())]

                /// `f → 2^k f`: the same `α` bits, reported values times `2^k`.
                #[test]
                fn scaling_f(config in config_of::<N, $F>(), stream in moderate_stream(), steps in steps_of::<$F>(), k in exponent::<$F>()) {
                    equivariant::<$F, $E, _>(config, $memory, &stream, &steps, Scaled::Integrand, k)?;
                }

                /// Every pdf `→ 2^k p`: the same `α` bits, reported values times `2^−k`.
                #[test]
                fn scaling_pdfs(config in config_of::<N, $F>(), stream in moderate_stream(), steps in steps_of::<$F>(), k in exponent::<$F>()) {
                    equivariant::<$F, $E, _>(config, $memory, &stream, &steps, Scaled::Pdfs, k)?;
                }

                /// Merging workers whose units differ by `2^j`.
                #[test]
                fn merging_units(
                    config in config_of::<N, $F>(), stream in moderate_stream(), steps in steps_of::<$F>(),
                    j in exponent::<$F>(), k in exponent::<$F>(),
                ) {
                    merge_equivariant::<$F, $E, _>(config, $memory, &stream, &steps, j / 4, k)?;
                }
            }
        }
    )*};
}

fn half_life() -> HalfLife {
    HalfLife::new(64).unwrap()
}

scale_properties! {
    plain_f64: f64, RunningMoments<f64>, Cumulative::<N, f64>::new();
    plain_f32: f32, RunningMoments<f32>, Cumulative::<N, f32>::new();
    control_variates_f64: f64, ControlVariates<N, f64>, Cumulative::<N, f64>::new();
    control_variates_f32: f32, ControlVariates<N, f32>, Cumulative::<N, f32>::new();
    precision_weighted_f64: f64, PrecisionWeighted<f64>, Cumulative::<N, f64>::new();
    precision_weighted_f32: f32, PrecisionWeighted<f32>, Cumulative::<N, f32>::new();
    forgetting_f64: f64, RunningMoments<f64>, Forgetting::<N, f64>::new(half_life());
    forgetting_f32: f32, RunningMoments<f32>, Forgetting::<N, f32>::new(half_life());
    forgetting_control_variates_f64: f64, ControlVariates<N, f64>, Forgetting::<N, f64>::new(half_life());
    forgetting_control_variates_f32: f32, ControlVariates<N, f32>, Forgetting::<N, f32>::new(half_life());
}

/// The failure the scale of `f` caused before states had a unit: `f = 10⁻²⁰⁰
/// x` (`10⁻²³ x` in `f32`) with `p = (1, 2x)` gave a standard error of 0 and
/// an update without information; now both follow `f = x`, scaled.
fn tiny_integrand_learns_as_the_plain_one<F: TestFloat>() {
    let tiny = if F::NAME == "f64" {
        2f64.powi(-664)
    } else {
        2f64.powi(-76)
    };
    let config = Config::<2, F>::new(misalloc::Rule::MEq);
    let mut plain = SampleAllocator::new(config).unwrap();
    let mut scaled = SampleAllocator::new(config).unwrap();
    for k in 0..1000 {
        let x = (k as f64 + 0.5) / 1000.0;
        let pdfs = [F::ONE, F::from_f64(2.0 * x)];
        plain.record(k % 2, F::from_f64(x), &pdfs).unwrap();
        scaled.record(k % 2, F::from_f64(tiny * x), &pdfs).unwrap();
    }
    assert_eq!(plain.update(), misalloc::Update::Updated);
    assert_eq!(scaled.update(), misalloc::Update::Updated);
    assert_eq!(bits(plain.alpha()), bits(scaled.alpha()));
    let (p, s) = (plain.estimate().unwrap(), scaled.estimate().unwrap());
    assert!(s.standard_error > F::ZERO);
    assert_eq!(F::from_f64(p.value.into_f64() * tiny), s.value);
    assert_eq!(F::from_f64(p.standard_error.into_f64() * tiny), s.standard_error);
}

#[test]
fn tiny_integrand_learns_as_the_plain_one_f64() {
    tiny_integrand_learns_as_the_plain_one::<f64>();
}

#[test]
fn tiny_integrand_learns_as_the_plain_one_f32() {
    tiny_integrand_learns_as_the_plain_one::<f32>();
}
