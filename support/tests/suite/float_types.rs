//! The float type parameter: existing `f64` calls still infer, and the `f32`
//! path learns the same `α` as the `f64` path within 1e-3 on SPEC Examples 1–3
//! after 10⁶ samples.

use misalloc::{
    allocate, sample_budget, Batch, Config, Mixture, Rule, RunningEstimate, RunningMoments, SampleAllocator,
    TechniqueAccumulator, TechniqueSequence,
};
use misalloc_support::spec::{self, Example};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// `f64` is the default float type: a type written without it (`Batch<2>`,
/// `Mixture::<3>`) is `f64`, and so is a float literal where nothing else
/// decides the type.
#[test]
fn f64_is_the_default_float_type() {
    let mis = SampleAllocator::<3>::new(Config::new(Rule::MEq)).unwrap();
    assert_eq!(mis.alpha(), &[1.0 / 3.0; 3]);
    assert!(Config::<3>::new(Rule::MEq).with_floor(0.5).validate().is_err());
    assert_eq!(RunningMoments::<f64>::new().variance(), None);
    assert!(TechniqueAccumulator::<f64>::new().moments().is_none());
    assert!(RunningEstimate::<f64>::new().estimate().is_none());
    assert_eq!(Batch::<2>::new([2, 3]).planned(), &[2, 3]);
    assert_eq!(sample_budget(&Mixture::<3>::equal(), 9, 0), [3, 3, 3]);
    let mut seq = TechniqueSequence::new(Mixture::<2>::equal());
    seq.next_technique();
    assert_eq!(seq.counts(), &[1, 0]);
    let m: Mixture<2> = Mixture::from_weights([1.0, 3.0]).unwrap();
    assert_eq!(m.as_array(), &[0.25, 0.75]);
}

/// The same calls for `f32`, through the generic constructors.
#[test]
fn f32_calls() {
    let mut mis = SampleAllocator::<3, f32>::new(Config::new(Rule::MEq)).unwrap();
    assert_eq!(mis.alpha(), &[1.0 / 3.0_f32; 3]);
    assert_eq!(mis.record(0, 1.0, &[1.0, 0.5, 0.5]).unwrap(), 1.5); // f / (Σ p / 3)
    assert_eq!(RunningMoments::<f32>::new().variance(), None);
    assert!(TechniqueAccumulator::<f32>::new().moments().is_none());
    assert!(RunningEstimate::<f32>::new().estimate().is_none());
    assert_eq!(Batch::<2, f32>::new([2, 3]).planned(), &[2, 3]);
    assert_eq!(sample_budget(&Mixture::<3, f32>::equal(), 9, 0), [3, 3, 3]);
    // A streamed value is limited to 2^62 in f32, so that its square is finite.
    let mut a = RunningMoments::<f32>::new();
    assert!(a.push(libm::ldexpf(1.0, 62)).is_ok());
    assert_eq!(a.push(libm::ldexpf(1.0, 63)), Err(misalloc::Error::Overflow));
}

const SAMPLES: u32 = 1_000_000;
const TOLERANCE: f64 = 1e-3;

/// One adaptive run of `SAMPLES` one-sample draws, chosen by an `f64` state
/// under `rule`; an `f32` state records the same samples (rounded to `f32`).
/// Returns the largest `|α_f32 − α_f64|` over the states' own `α` and over
/// `α` recomputed from their moments by every rule, with and without costs.
fn max_alpha_difference(example: Example, rule: Rule, seed: u64) -> (f64, f64) {
    let config = Config::new(rule).with_costs(spec::COSTS);
    let mut wide = SampleAllocator::<3>::new(config).unwrap();
    let narrow_config = Config::new(rule).with_costs(spec::COSTS.map(|c| c as f32));
    let mut narrow = SampleAllocator::<3, f32>::new(narrow_config).unwrap();
    let mut rng = XorShiftRng::seed_from_u64(seed);
    for step in 1..=SAMPLES {
        let i = wide.select_rng(&mut rng);
        let x = spec::sample(i, misalloc::unit_interval(rng.next_u64()));
        let (f, pdfs) = (example.f(x), spec::pdfs(x));
        wide.record(i, f, &pdfs).unwrap();
        narrow.record(i, f as f32, &pdfs.map(|p| p as f32)).unwrap();
        if step % 4096 == 0 {
            wide.update();
            narrow.update();
        }
    }
    wide.update();
    narrow.update();
    let mut worst: f64 = 0.0;
    for (a, b) in wide.alpha().iter().zip(narrow.alpha()) {
        worst = worst.max((a - f64::from(*b)).abs());
    }
    let wide_moments: [_; 3] = core::array::from_fn(|t| wide.moments(t).unwrap());
    let narrow_moments: [_; 3] = core::array::from_fn(|t| narrow.moments(t).unwrap());
    for r in Rule::ALL {
        for costs in [[1.0; 3], spec::COSTS] {
            let a = allocate(r, &wide_moments, &costs, 0.01).unwrap();
            let b = allocate(r, &narrow_moments, &costs.map(|c| c as f32), 0.01).unwrap();
            for (a, b) in a.as_array().iter().zip(b.as_array()) {
                worst = worst.max((a - f64::from(*b)).abs());
            }
        }
    }
    let (we, ne) = (wide.estimate().unwrap(), narrow.estimate().unwrap());
    let estimate_gap = (we.value - f64::from(ne.value)).abs() / we.value.abs();
    (worst, estimate_gap)
}

#[test]
fn f32_alpha_matches_f64_alpha_after_a_million_samples() {
    for (k, example) in Example::ALL.into_iter().enumerate() {
        for (r, rule) in [Rule::MEq, Rule::InverseSecondMoment].into_iter().enumerate() {
            let (worst, estimate_gap) = max_alpha_difference(example, rule, 100 + 10 * k as u64 + r as u64);
            println!(
                "{example:?} {rule:?}: max |α_f32 − α_f64| = {worst:.2e}, relative estimate gap {estimate_gap:.2e}"
            );
            assert!(worst <= TOLERANCE, "{example:?} {rule:?}: {worst}");
            // The one-sample stream is Kahan-compensated in f32: far closer than α.
            assert!(estimate_gap <= 1e-5, "{example:?} {rule:?}: {estimate_gap}");
        }
    }
}
