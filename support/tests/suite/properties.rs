//! Property tests of the core crate: invariants of the streaming state under
//! arbitrary (valid and invalid) sample streams, error atomicity, merge,
//! budgets, selection, the deterministic sequence, and symmetries of the rules.
//!
//! Tolerances are written in units of `ε`, the machine epsilon of the float
//! type the property runs in (`f64::EPSILON = 2^-52`; `f32::EPSILON = 2^-23`
//! for the `_f32` properties); the unit roundoff of one correctly rounded
//! operation is `u = ε/2`. The state properties (operation streams, error
//! atomicity, determinism, merge, selection) run in both float types; their
//! bounds count roundings, so the same derivation gives each type's tolerance.
//!
//! Cases follow `PROPTEST_CASES` (default 256). The RNG seed is fixed unless
//! `PROPTEST_RNG_SEED` is set, so a run is deterministic.

use std::fmt::{Debug, LowerExp};

use misalloc::{
    allocate, cost_budget, sample_budget, select, select_rng, spent, unit_interval, Batch, Config, Error, Estimate,
    Float, Mixture, Rule, RunningEstimate, RunningMoments, SampleAllocator, TechniqueMoments, TechniqueSequence,
    Update, MAX_ABS, MEQ_EFFICIENT_ITERATIONS,
};
use misalloc_support::spec;
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, RngSeed};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

const EPS: f64 = f64::EPSILON;

/// `ProptestConfig::default()` (which reads `PROPTEST_CASES` and the other
/// `PROPTEST_*` variables) with a fixed seed unless `PROPTEST_RNG_SEED` chose
/// one, and failures persisted in `proptest-regressions/suite/properties.txt`
/// of the support crate (proptest's own default finds no `lib.rs` next to
/// `tests/` and would write beside this file) unless persistence was disabled.
fn proptest_config() -> ProptestConfig {
    let default = ProptestConfig::default();
    let rng_seed = match default.rng_seed {
        RngSeed::Random => RngSeed::Fixed(0x6d69_7361_6c6c_6f63),
        chosen => chosen,
    };
    let failure_persistence = default.failure_persistence.as_ref().map(|_| {
        Box::new(FileFailurePersistence::Direct(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/proptest-regressions/suite/properties.txt"
        ))) as Box<dyn proptest::test_runner::FailurePersistence>
    });
    ProptestConfig {
        rng_seed,
        failure_persistence,
        ..default
    }
}

// ---------------------------------------------------------------------------
// The float types
// ---------------------------------------------------------------------------

/// A float type the state properties run in: `f64` with the generators this
/// file always had, `f32` with the same kinds of value at `f32`'s own limits
/// (`MAX_ABS = 2^62`, `f32::MAX`, subnormals from `1.4e-45`).
///
/// Reference values and tolerances are computed in `f64` ([`TestFloat::to_f64`]
/// is exact), so for `f32` they bound the crate's rounding, not the test's.
trait TestFloat: Float + LowerExp {
    /// `ε` of the type, as an `f64`.
    const EPS: f64;
    /// The bits of the type's `unit_interval`: 53 or 24.
    const UNIT_BITS: u32;

    /// The value as an `f64` (exact).
    fn to_f64(self) -> f64;
    /// The bit pattern, widened.
    fn to_bits64(self) -> u64;
    /// The largest value of the type not above `x` (`x ≥ 0` finite): so a
    /// floor `x ≤ 1/N` stays `≤ 1/N` (`fl32(1/3)` is above 1/3).
    fn down(x: f64) -> Self;
    /// Any value a caller could pass (see [`wild`]).
    fn wild() -> BoxedStrategy<Self>;
    /// Any value as a selection input, the special ones made likely.
    fn any_u() -> BoxedStrategy<Self>;
    /// Mixture weights: zeros, subnormal, tiny, ordinary and huge.
    fn weight() -> BoxedStrategy<Self>;
    /// The extreme scales of a stream: near `MAX_ABS` and far below `MIN_POSITIVE`.
    fn edge_scale() -> BoxedStrategy<f64>;
    /// Scales at which merging two streams of opposite sign may overflow.
    fn overflow_scale() -> BoxedStrategy<f64>;
    /// A huge but finite budget (`1e300`, `1e30`).
    fn huge() -> Self;
    /// NaN (the positive quiet one).
    fn nan() -> Self;

    /// The smallest positive value as an `f64`: the absolute error of one
    /// rounding in the subnormal range, where no relative bound holds.
    fn subnormal_step() -> f64 {
        Self::MIN_SUBNORMAL.to_f64()
    }
}

impl TestFloat for f64 {
    const EPS: f64 = f64::EPSILON;
    const UNIT_BITS: u32 = 53;
    fn to_f64(self) -> f64 {
        self
    }
    fn to_bits64(self) -> u64 {
        self.to_bits()
    }
    fn down(x: f64) -> Self {
        x
    }
    fn wild() -> BoxedStrategy<f64> {
        prop_oneof![
            4 => -1e3..1e3f64,
            1 => prop_oneof![Just(0.0), Just(-0.0)],
            1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
            1 => (1u64..1 << 52, any::<bool>()).prop_map(|(m, neg)| if neg { -f64::from_bits(m) } else { f64::from_bits(m) }),
            1 => (100.0..308.0f64, any::<bool>()).prop_map(|(e, neg)| if neg { -(10f64.powf(e)) } else { 10f64.powf(e) }),
            1 => (-308.0..-100.0f64).prop_map(|e| 10f64.powf(e)),
            1 => prop_oneof![Just(MAX_ABS), Just(-MAX_ABS), Just(2.0 * MAX_ABS), Just(f64::MAX), Just(f64::MIN_POSITIVE)],
            1 => any::<u64>().prop_map(f64::from_bits),
        ]
        .boxed()
    }
    fn any_u() -> BoxedStrategy<f64> {
        prop_oneof![
            2 => 0.0..1.0f64,
            1 => any::<u64>().prop_map(f64::from_bits),
            1 => prop_oneof![
                Just(f64::NAN), Just(-f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1.0), Just(-0.0),
                Just(0.0), Just(1.0 - EPS / 2.0), Just(-1.0), Just(2.0), Just(f64::MAX), Just(5e-324)
            ],
        ]
        .boxed()
    }
    fn weight() -> BoxedStrategy<f64> {
        prop_oneof![
            2 => Just(0.0),
            6 => 0.0..1.0f64,
            1 => Just(1.0),
            1 => (-300.0..300.0f64).prop_map(|e| 10f64.powf(e)),
            1 => (1u64..1 << 52).prop_map(f64::from_bits),
        ]
        .boxed()
    }
    fn edge_scale() -> BoxedStrategy<f64> {
        prop_oneof![Just(1e152), Just(1.5e153), Just(3e153), Just(1e-300), Just(1e-320)].boxed()
    }
    fn overflow_scale() -> BoxedStrategy<f64> {
        (1e152..3.3e153f64).boxed()
    }
    fn huge() -> Self {
        1e300
    }
    fn nan() -> Self {
        f64::NAN
    }
}

/// `2^62`, the `f32` magnitude limit.
const MAX_ABS_F32: f32 = <f32 as Float>::MAX_ABS;

impl TestFloat for f32 {
    const EPS: f64 = f32::EPSILON as f64;
    const UNIT_BITS: u32 = 24;
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn to_bits64(self) -> u64 {
        u64::from(self.to_bits())
    }
    fn down(x: f64) -> Self {
        let y = x as f32;
        if f64::from(y) > x {
            f32::from_bits(y.to_bits() - 1)
        } else {
            y
        }
    }
    fn wild() -> BoxedStrategy<f32> {
        prop_oneof![
            4 => -1e3..1e3f32,
            1 => prop_oneof![Just(0.0), Just(-0.0)],
            1 => prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
            1 => (1u32..1 << 23, any::<bool>()).prop_map(|(m, neg)| if neg { -f32::from_bits(m) } else { f32::from_bits(m) }),
            1 => (10.0..38.5f64, any::<bool>()).prop_map(|(e, neg)| if neg { -(10f64.powf(e) as f32) } else { 10f64.powf(e) as f32 }),
            1 => (-38.0..-10.0f64).prop_map(|e| 10f64.powf(e) as f32),
            1 => prop_oneof![Just(MAX_ABS_F32), Just(-MAX_ABS_F32), Just(2.0 * MAX_ABS_F32), Just(f32::MAX), Just(f32::MIN_POSITIVE)],
            1 => any::<u32>().prop_map(f32::from_bits),
        ]
        .boxed()
    }
    fn any_u() -> BoxedStrategy<f32> {
        prop_oneof![
            2 => 0.0..1.0f32,
            1 => any::<u32>().prop_map(f32::from_bits),
            1 => prop_oneof![
                Just(f32::NAN), Just(-f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY), Just(1.0), Just(-0.0),
                Just(0.0), Just(1.0 - f32::EPSILON / 2.0), Just(-1.0), Just(2.0), Just(f32::MAX), Just(f32::from_bits(1))
            ],
        ]
        .boxed()
    }
    fn weight() -> BoxedStrategy<f32> {
        prop_oneof![
            2 => Just(0.0),
            6 => 0.0..1.0f32,
            1 => Just(1.0),
            1 => (-38.0..38.0f64).prop_map(|e| 10f64.powf(e) as f32),
            1 => (1u32..1 << 23).prop_map(f32::from_bits),
        ]
        .boxed()
    }
    fn edge_scale() -> BoxedStrategy<f64> {
        prop_oneof![Just(1e17), Just(2e18), Just(4e18), Just(1e-35), Just(1e-42)].boxed()
    }
    fn overflow_scale() -> BoxedStrategy<f64> {
        (1e17..4.6e18f64).boxed()
    }
    fn huge() -> Self {
        1e30
    }
    fn nan() -> Self {
        f32::NAN
    }
}

// ---------------------------------------------------------------------------
// Exact comparisons
// ---------------------------------------------------------------------------

/// Bit-for-bit equality of two values whose floats are all reachable by `Debug`.
///
/// `==` alone treats `-0.0 == 0.0`; Rust's `Debug` for `f64` and `f32` prints
/// the shortest string that parses back to the same value and keeps the sign
/// of zero, so equal `Debug` strings plus `==` (which also fails on NaN, which
/// must never be stored) mean equal bits in every field, private ones included.
fn same_bits<T: PartialEq + Debug>(a: &T, b: &T) -> bool {
    a == b && format!("{a:?}") == format!("{b:?}")
}

fn bits<const N: usize, F: TestFloat>(a: &[F; N]) -> [u64; N] {
    a.map(F::to_bits64)
}

fn estimate_bits<F: TestFloat>(e: Option<Estimate<F>>) -> Option<(u64, u64, u64)> {
    e.map(|e| (e.value.to_bits64(), e.standard_error.to_bits64(), e.samples))
}

/// The whole state unchanged: `==`, `Debug` (every private float), and
/// explicitly the bits of α and of the running estimate.
fn assert_same_state<const N: usize, F: TestFloat>(
    before: &SampleAllocator<N, F>,
    after: &SampleAllocator<N, F>,
    what: &str,
) -> Result<(), TestCaseError> {
    prop_assert!(same_bits(before, after), "{what}: state changed\n{before:?}\n{after:?}");
    prop_assert_eq!(bits(before.alpha()), bits(after.alpha()), "{}: alpha bits", what);
    prop_assert_eq!(
        estimate_bits(before.estimate()),
        estimate_bits(after.estimate()),
        "{}: estimate bits",
        what
    );
    Ok(())
}

/// Whether `|n − a·t| < 1` holds in exact real arithmetic, for `0 ≤ a ≤ 1`
/// finite and `t < 2^64`.
///
/// `a = m · 2^-k` with `m < 2^53` and `k ≥ 52`, so `a·t = m·t / 2^k` with
/// `m·t < 2^117` (exact in `u128`), and the test is
/// `(n − 1)·2^k < m·t < (n + 1)·2^k`.
fn within_one(n: u64, a: f64, t: u64) -> bool {
    assert!((0.0..=1.0).contains(&a), "{a}");
    let raw = a.to_bits();
    let exponent = ((raw >> 52) & 0x7ff) as i64;
    let fraction = raw & ((1u64 << 52) - 1);
    let (m, k) = if exponent == 0 {
        (fraction, 1074)
    } else {
        (fraction | (1u64 << 52), 1075 - exponent)
    };
    let mt = u128::from(m) * u128::from(t);
    // `x · 2^k`, or `None` when it exceeds `u128` (and so exceeds `mt`).
    let shifted = |x: u64| -> Option<u128> {
        if x == 0 {
            return Some(0);
        }
        if k >= 128 {
            return None;
        }
        u128::from(x).checked_mul(1u128 << k)
    };
    let below_upper = n.checked_add(1).is_none_or(|n1| shifted(n1).is_none_or(|hi| mt < hi));
    let above_lower = n == 0 || shifted(n - 1).is_some_and(|lo| lo < mt);
    below_upper && above_lower
}

#[test]
fn within_one_is_exact() {
    assert!(within_one(1, 0.5, 1));
    assert!(within_one(0, 0.5, 1));
    assert!(!within_one(2, 0.5, 2)); // |2 − 1| = 1 is not < 1
    assert!(!within_one(0, 0.5, 2));
    assert!(within_one(1, 0.5, 2));
    assert!(within_one(0, 0.0, 10));
    assert!(!within_one(1, 0.0, 10));
    assert!(within_one(1, 5e-324, 1)); // 1 − 4.9e-324 < 1
    assert!(within_one(0, 5e-324, u64::MAX));
    assert!(!within_one(u64::MAX, 1.0, 0));
    // 1/3 rounds down, so 3 · fl(1/3) < 1 and |0 − 3 fl(1/3)| < 1.
    assert!(within_one(0, 1.0 / 3.0, 3));
    // ... and |2 − 3 fl(1/3)| is just above 1.
    assert!(!within_one(2, 1.0 / 3.0, 3));
    assert!(within_one(1, 1.0 / 3.0, 3));
    assert!(!within_one(4, 1.0, 3));
}

// ---------------------------------------------------------------------------
// Value generators
// ---------------------------------------------------------------------------

/// Any f64 a caller could pass: ordinary, signed zeros, NaN, ±∞, subnormal,
/// tiny and huge normals, the magnitude limit, and arbitrary bit patterns
/// ([`TestFloat::wild`]; the `f32` one has the same kinds at `f32`'s limits).
///
/// Boxed, as are the strategies built from it, so that arrays of them do not
/// build value trees too large for a test thread's stack.
fn wild() -> BoxedStrategy<f64> {
    f64::wild()
}

/// A uniform number in `(0, 1)`: the inverse CDFs below map it to a point where
/// the drawing technique's pdf is positive.
fn open_unit() -> impl Strategy<Value = f64> {
    (1u64..1 << 32).prop_map(|k| k as f64 / 4_294_967_296.0)
}

/// Any f64 at all as a selection input, with the special values made likely.
fn any_u() -> impl Strategy<Value = f64> {
    f64::any_u()
}

fn rule() -> impl Strategy<Value = Rule> {
    (0..Rule::ALL.len()).prop_map(|i| Rule::ALL[i])
}

fn cost() -> impl Strategy<Value = f64> {
    cost_of::<f64>()
}

/// A cost of the type: 1, or `10^e` for `e ∈ [−3, 3)` (rounded to the type).
fn cost_of<F: TestFloat>() -> impl Strategy<Value = F> {
    prop_oneof![Just(F::ONE), (-3.0..3.0f64).prop_map(|e| F::from_f64(10f64.powf(e)))]
}

fn costs<const N: usize>() -> impl Strategy<Value = [f64; N]> {
    costs_of::<N, f64>()
}

fn costs_of<const N: usize, F: TestFloat>() -> impl Strategy<Value = [F; N]> {
    proptest::array::uniform::<_, N>(cost_of::<F>())
}

/// A valid configuration: any rule, floor from 0 to exactly `1/N`, costs over
/// six decades, warm-up 2 to 11.
fn config<const N: usize>() -> impl Strategy<Value = Config<N>> {
    config_of::<N, f64>()
}

/// [`config`] in any float type: the floors are the largest values of the
/// type not above `x/N` ([`TestFloat::down`]), so every one is valid
/// (`N · floor ≤ 1` exactly).
fn config_of<const N: usize, F: TestFloat>() -> impl Strategy<Value = Config<N, F>> {
    let n = N as f64;
    let floor = prop_oneof![
        Just(F::ZERO),
        Just(F::down(1.0 / n)),
        (0.0..=1.0f64).prop_map(move |x| F::down(x / n))
    ];
    (rule(), floor, costs_of::<N, F>(), 2u64..12)
        .prop_map(|(rule, floor, costs, warmup)| Config::new(rule).floor(floor).costs(costs).warmup(warmup))
}

/// Mixture weights: zeros, subnormal, tiny, ordinary and huge, never all zero.
fn mixture<const N: usize>() -> impl Strategy<Value = Mixture<N>> {
    mixture_of::<N, f64>()
}

fn mixture_of<const N: usize, F: TestFloat>() -> impl Strategy<Value = Mixture<N, F>> {
    (proptest::array::uniform::<_, N>(F::weight()), 0..N).prop_map(|(mut w, keep)| {
        if w.iter().all(|w| *w == F::ZERO) {
            w[keep] = F::ONE;
        }
        Mixture::from_weights(w).expect("non-negative finite weights, not all zero")
    })
}

/// A mixture, possibly with a floor applied.
fn floored_mixture<const N: usize>() -> impl Strategy<Value = Mixture<N>> {
    floored_mixture_of::<N, f64>()
}

fn floored_mixture_of<const N: usize, F: TestFloat>() -> impl Strategy<Value = Mixture<N, F>> {
    (mixture_of::<N, F>(), prop::option::weighted(0.3, 0.0..=1.0f64))
        .prop_map(|(m, floor)| floor.map_or(m, |x| m.with_floor(F::down(x / N as f64)).expect("N · floor ≤ 1")))
}

// ---------------------------------------------------------------------------
// Realistic sample streams, and their corruption
// ---------------------------------------------------------------------------

/// The integrand of a stream: a quadratic `c0 + c1 x + c2 x²` on `[0, 1]` with
/// techniques `p_k(x) = (k + 1) x^k`, or (for `N = 3`) a SPEC §6 example with
/// its three techniques. `scale` multiplies `f`. Values are computed in `f64`
/// and, for an `f32` state, rounded to `f32` once, as a caller with `f64`
/// samplers would pass them.
#[derive(Clone, Copy, Debug)]
struct Stream {
    coefficients: [f64; 3],
    example: Option<usize>,
    scale: f64,
}

impl Stream {
    fn with_scale(self, scale: f64) -> Self {
        Stream { scale, ..self }
    }

    /// Technique `k` draws a point from `u ∈ (0, 1)`; returns `f` and every pdf there.
    fn sample<const N: usize>(&self, k: usize, u: f64) -> (f64, [f64; N]) {
        match self.example {
            Some(e) if N == 3 => {
                let example = spec::Example::ALL[e];
                let x = spec::sample(k, u);
                let p = spec::pdfs(x);
                (self.scale * example.f(x), core::array::from_fn(|i| p[i]))
            }
            _ => {
                let x = u.powf(1.0 / (k as f64 + 1.0));
                let [c0, c1, c2] = self.coefficients;
                let f = c0 + c1 * x + c2 * x * x;
                (
                    self.scale * f,
                    core::array::from_fn(|i| (i as f64 + 1.0) * x.powi(i as i32)),
                )
            }
        }
    }

    fn realise<const N: usize>(&self, raw: &Raw) -> (usize, f64, [f64; N]) {
        self.realise_as::<N, f64>(raw)
    }

    /// The sample in the state's float type, with its corruption applied.
    fn realise_as<const N: usize, F: TestFloat>(&self, raw: &Raw<F>) -> (usize, F, [F; N]) {
        let (f, pdfs) = self.sample::<N>(raw.technique, raw.u);
        let (mut f, mut pdfs) = (F::from_f64(f), pdfs.map(F::from_f64));
        let mut technique = raw.technique;
        match raw.corrupt {
            None => {}
            Some(Corrupt::F(v)) => f = v,
            Some(Corrupt::Pdf(k, v)) => pdfs[k % N] = v,
            Some(Corrupt::Index(i)) => technique = i,
        }
        (technique, f, pdfs)
    }
}

fn coefficient() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 4 => -2.0..2.0f64]
}

/// A stream whose values stay far from the magnitude limits.
fn moderate_stream() -> impl Strategy<Value = Stream> {
    (proptest::array::uniform3(coefficient()), prop::option::of(0..3usize)).prop_map(|(coefficients, example)| Stream {
        coefficients,
        example,
        scale: 1.0,
    })
}

/// A stream at any scale, including ones that reach the overflow limits.
fn stream() -> impl Strategy<Value = Stream> {
    stream_of::<f64>()
}

/// [`stream`] with the extreme scales of `F` ([`TestFloat::edge_scale`]).
fn stream_of<F: TestFloat>() -> impl Strategy<Value = Stream> {
    let scale = prop_oneof![
        6 => Just(1.0),
        1 => Just(-1.0),
        1 => (-40i32..40).prop_map(|e| 2f64.powi(e)),
        1 => F::edge_scale(),
    ];
    (moderate_stream(), scale).prop_map(|(s, scale)| s.with_scale(scale))
}

#[derive(Clone, Copy, Debug)]
enum Corrupt<F = f64> {
    F(F),
    Pdf(usize, F),
    Index(usize),
}

/// One sample as drawn: technique, uniform number, and possibly one field
/// replaced by a wild value (or an out-of-range technique index).
#[derive(Clone, Copy, Debug)]
struct Raw<F = f64> {
    technique: usize,
    u: f64,
    corrupt: Option<Corrupt<F>>,
}

fn raw(n: usize, corrupt_probability: f64) -> impl Strategy<Value = Raw> {
    raw_of::<f64>(n, corrupt_probability)
}

fn raw_of<F: TestFloat>(n: usize, corrupt_probability: f64) -> impl Strategy<Value = Raw<F>> {
    let corrupt = prop_oneof![
        1 => F::wild().prop_map(Corrupt::F),
        2 => (0..n, F::wild()).prop_map(|(k, v)| Corrupt::Pdf(k, v)),
        1 => prop_oneof![n..n + 3, Just(usize::MAX)].prop_map(Corrupt::Index),
    ];
    (0..n, open_unit(), prop::option::weighted(corrupt_probability, corrupt)).prop_map(|(technique, u, corrupt)| Raw {
        technique,
        u,
        corrupt,
    })
}

fn clean_raw(n: usize) -> impl Strategy<Value = Raw> {
    clean_raw_of::<f64>(n)
}

fn clean_raw_of<F: TestFloat>(n: usize) -> impl Strategy<Value = Raw<F>> {
    (0..n, open_unit()).prop_map(|(technique, u)| Raw {
        technique,
        u,
        corrupt: None,
    })
}

// ---------------------------------------------------------------------------
// Operation sequences on a SampleAllocator
// ---------------------------------------------------------------------------

#[derive(Clone, Debug)]
enum Op<F = f64> {
    Record(Raw<F>),
    Learn(Raw<F>),
    Update,
    Freeze,
    Unfreeze,
    /// Merge the state of another worker that recorded these samples.
    Merge(Vec<Raw<F>>),
    PlanBatch(u32, u32),
    RecordBatch(Raw<F>),
    Select(F),
    Budget(u32, u32),
    CostBudget(F),
}

fn sample_budget_value() -> impl Strategy<Value = u32> {
    prop_oneof![Just(0), Just(1), Just(u32::MAX), 0u32..100, any::<u32>()]
}

fn cost_budget_value<F: TestFloat>() -> impl Strategy<Value = F> {
    prop_oneof![
        4 => (0.0..1e4f64).prop_map(F::from_f64),
        1 => prop_oneof![
            Just(F::ZERO), Just(-F::ZERO), Just(F::nan()), Just(F::INFINITY), Just(-F::ONE), Just(F::huge())
        ],
        1 => F::wild(),
    ]
}

fn op<F: TestFloat>(n: usize) -> impl Strategy<Value = Op<F>> {
    prop_oneof![
        10 => raw_of::<F>(n, 0.3).prop_map(Op::Record),
        3 => raw_of::<F>(n, 0.3).prop_map(Op::Learn),
        3 => Just(Op::Update),
        1 => Just(Op::Freeze),
        1 => Just(Op::Unfreeze),
        1 => vec(raw_of::<F>(n, 0.2), 0..24).prop_map(Op::Merge),
        1 => (0u32..64, 0u32..8).prop_map(|(b, m)| Op::PlanBatch(b, m)),
        3 => raw_of::<F>(n, 0.3).prop_map(Op::RecordBatch),
        1 => F::any_u().prop_map(Op::Select),
        1 => (sample_budget_value(), prop_oneof![0u32..8, any::<u32>()]).prop_map(|(b, m)| Op::Budget(b, m)),
        1 => cost_budget_value::<F>().prop_map(Op::CostBudget),
    ]
}

fn ops<F: TestFloat>(n: usize) -> impl Strategy<Value = Vec<Op<F>>> {
    vec(op::<F>(n), 0..160)
}

/// `Σ α_i` is 1 within `4 N ε`.
///
/// `normalise` computes `α_i = fl(s_i / T)` with `T = fl(Σ s_i)` (relative error
/// `(N − 1) u`), so `Σ α_i = 1 ± N u` to first order; the floor step
/// `fl(floor + fl(spare · α_i))` with `spare = fl(1 − fl(N · floor))` adds at
/// most `(2N + 2) u`, and this test's own summation (in the state's type)
/// `(N − 1) u`: in all `(4N + 1) u ≤ 4 N ε`, with `ε` the type's (second-order
/// terms, `(N u)²`, are below `10⁻¹¹` even in `f32`).
fn simplex_tolerance<F: TestFloat>(n: usize) -> f64 {
    4.0 * n as f64 * F::EPS
}

/// α finite, `≥ floor` (so `≥ 0`), on the simplex within [`simplex_tolerance`].
fn check_alpha<const N: usize, F: TestFloat>(alpha: &[F; N], floor: F) -> Result<(), TestCaseError> {
    prop_assert!(
        alpha.iter().all(|a| a.is_finite() && *a >= floor && *a >= F::ZERO),
        "alpha {alpha:?} floor {floor:e}"
    );
    let sum = alpha.iter().fold(F::ZERO, |s, &a| s + a).to_f64();
    prop_assert!(
        (sum - 1.0).abs() <= simplex_tolerance::<F>(N),
        "alpha {alpha:?} sums to 1 + {:e}",
        sum - 1.0
    );
    Ok(())
}

/// Every observable of the state is finite and consistent.
fn check_state<const N: usize, F: TestFloat>(s: &SampleAllocator<N, F>) -> Result<(), TestCaseError> {
    check_alpha(s.alpha(), s.config().get_floor())?;
    if let Some(e) = s.estimate() {
        prop_assert!(
            e.value.is_finite() && e.standard_error >= F::ZERO && e.samples > 0,
            "{e:?}"
        );
        prop_assert_eq!(e.standard_error.is_infinite(), e.samples < 2);
    }
    for i in 0..N {
        let t = s.technique(i).expect("in range");
        for stream in [t.balance_stream(), t.own_stream()] {
            prop_assert!(
                stream.mean().is_finite() && stream.mean().abs() <= F::MAX_ABS,
                "{stream:?}"
            );
            prop_assert!(
                stream.sum_sq_dev().is_finite() && stream.sum_sq_dev() >= F::ZERO,
                "{stream:?}"
            );
        }
        if let Some(m) = s.moments(i) {
            prop_assert!(m.mu_eq.is_finite() && m.mu.is_finite(), "{m:?}");
            for x in [m.sigma_eq, m.m_eq, m.second_moment, m.variance] {
                prop_assert!(x.is_finite() && x >= F::ZERO, "{m:?}");
            }
        }
    }
    prop_assert!(s.technique(N).is_none() && s.moments(N).is_none());
    Ok(())
}

struct World<const N: usize, F: TestFloat = f64> {
    mis: SampleAllocator<N, F>,
    batch: Batch<N, F>,
    stream: Stream,
}

impl<const N: usize, F: TestFloat> World<N, F> {
    fn new(config: Config<N, F>, stream: Stream) -> Self {
        World {
            mis: SampleAllocator::new(config).expect("valid config"),
            batch: Batch::with_plan([0; N]),
            stream,
        }
    }

    /// Applies one operation, checking what it promises; then the invariants.
    fn apply(&mut self, op: &Op<F>) -> Result<(), TestCaseError> {
        let before = self.mis;
        let batch_before = self.batch;
        match op {
            Op::Record(raw) => {
                let (t, f, p) = self.stream.realise_as::<N, F>(raw);
                match self.mis.record(t, f, &p) {
                    Ok(c) => {
                        prop_assert!(c.is_finite());
                        self.check_learned(&before, t)?;
                        let n = before.estimate().map_or(0, |e| e.samples);
                        prop_assert_eq!(self.mis.estimate().map(|e| e.samples), Some(n + 1));
                    }
                    Err(_) => assert_same_state(&before, &self.mis, "record error")?,
                }
            }
            Op::Learn(raw) => {
                let (t, f, p) = self.stream.realise_as::<N, F>(raw);
                match self.mis.learn(t, f, &p) {
                    Ok(()) => {
                        self.check_learned(&before, t)?;
                        prop_assert_eq!(estimate_bits(before.estimate()), estimate_bits(self.mis.estimate()));
                    }
                    Err(e) => {
                        prop_assert_ne!(e, Error::ZeroMixtureDensity);
                        assert_same_state(&before, &self.mis, "learn error")?;
                    }
                }
            }
            Op::Update => {
                let outcome = self.mis.update();
                if outcome != Update::Updated {
                    assert_same_state(&before, &self.mis, "update without change")?;
                }
                let warm = before.samples().iter().all(|&n| n >= before.config().get_warmup());
                let expected_skip = if before.is_frozen() {
                    Some(Update::Frozen)
                } else if !warm {
                    Some(Update::WarmingUp)
                } else {
                    None
                };
                match expected_skip {
                    Some(skip) => prop_assert_eq!(outcome, skip),
                    None => prop_assert!(matches!(outcome, Update::Updated | Update::NoInformation)),
                }
            }
            Op::Freeze => {
                self.mis.freeze();
                prop_assert!(self.mis.is_frozen());
            }
            Op::Unfreeze => {
                self.mis.unfreeze();
                prop_assert!(!self.mis.is_frozen());
            }
            Op::Merge(raws) => {
                let mut other = SampleAllocator::new(*self.mis.config()).expect("valid config");
                for raw in raws {
                    let (t, f, p) = self.stream.realise_as::<N, F>(raw);
                    let _ = other.record(t, f, &p);
                }
                match self.mis.merge(&other) {
                    Ok(()) => {
                        for i in 0..N {
                            prop_assert_eq!(self.mis.samples()[i], before.samples()[i] + other.samples()[i]);
                        }
                        prop_assert_eq!(bits(self.mis.alpha()), bits(before.alpha()));
                        prop_assert_eq!(self.mis.is_frozen(), before.is_frozen());
                    }
                    Err(e) => {
                        prop_assert_eq!(e, Error::Overflow);
                        assert_same_state(&before, &self.mis, "merge error")?;
                    }
                }
            }
            Op::PlanBatch(budget, minimum) => {
                self.batch = self.mis.plan_batch(*budget, *minimum);
                prop_assert_eq!(
                    self.batch.planned().iter().map(|&n| u64::from(n)).sum::<u64>(),
                    u64::from(*budget)
                );
            }
            Op::RecordBatch(raw) => {
                let (t, f, p) = self.stream.realise_as::<N, F>(raw);
                match self.mis.record_batch(&mut self.batch, t, f, &p) {
                    Ok(()) => {
                        self.check_learned(&before, t)?;
                        prop_assert_eq!(self.batch.recorded(t), batch_before.recorded(t) + 1);
                    }
                    Err(_) => {
                        assert_same_state(&before, &self.mis, "record_batch error")?;
                        prop_assert!(
                            same_bits(&batch_before, &self.batch),
                            "record_batch error changed the batch"
                        );
                    }
                }
            }
            Op::Select(u) => {
                let i = self.mis.select(*u);
                prop_assert!(i < N && self.mis.alpha()[i] > F::ZERO, "u = {u:e} gave {i}");
            }
            Op::Budget(budget, minimum) => {
                let counts = self.mis.sample_budget(*budget, *minimum);
                prop_assert_eq!(counts.iter().map(|&n| u64::from(n)).sum::<u64>(), u64::from(*budget));
            }
            Op::CostBudget(budget) => match self.mis.cost_budget(*budget) {
                Ok(counts) => prop_assert!(spent(&counts, self.mis.config().get_costs()) <= *budget),
                Err(e) => {
                    if budget.is_finite() && *budget >= F::ZERO {
                        prop_assert_eq!(e, Error::BudgetTooLarge);
                    } else {
                        prop_assert_eq!(e, Error::InvalidBudget);
                    }
                }
            },
        }
        check_state(&self.mis)
    }

    /// A successful record/learn added one sample to technique `t` and nothing
    /// else; α, configuration and frozen flag did not move.
    fn check_learned(&self, before: &SampleAllocator<N, F>, t: usize) -> Result<(), TestCaseError> {
        for i in 0..N {
            let expected = before.samples()[i] + u64::from(i == t);
            prop_assert_eq!(self.mis.samples()[i], expected);
        }
        prop_assert_eq!(bits(self.mis.alpha()), bits(before.alpha()));
        prop_assert_eq!(self.mis.config(), before.config());
        prop_assert_eq!(self.mis.is_frozen(), before.is_frozen());
        Ok(())
    }
}

fn run_ops<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    stream: Stream,
    ops: &[Op<F>],
) -> Result<World<N, F>, TestCaseError> {
    let mut world = World::new(config, stream);
    check_state(&world.mis)?;
    prop_assert_eq!(bits(world.mis.alpha()), bits(Mixture::<N, F>::uniform().as_array()));
    for op in ops {
        world.apply(op)?;
    }
    Ok(world)
}

/// One plain (non-property) run of the state machine to show the generators
/// reach the interesting outcomes: if they did not, the invariants above
/// would hold vacuously.
fn reach_every_outcome<F: TestFloat>() {
    let config = Config::<3, F>::new(Rule::MEq).warmup(2);
    let stream = Stream {
        coefficients: [1.0, -0.5, 2.0],
        example: None,
        scale: 1.0,
    };
    let mut world = World::new(config, stream);
    let ok = |t, u| Raw::<F> {
        technique: t,
        u,
        corrupt: None,
    };
    for k in 0..6 {
        world.apply(&Op::Record(ok(k % 3, 0.1 + 0.1 * k as f64))).unwrap();
    }
    world.apply(&Op::Update).unwrap();
    assert_ne!(bits(world.mis.alpha()), bits(Mixture::<3, F>::uniform().as_array()));
    world
        .apply(&Op::Record(Raw {
            corrupt: Some(Corrupt::Pdf(1, F::nan())),
            ..ok(0, 0.5)
        }))
        .unwrap();
    world.apply(&Op::Merge(vec![ok(0, 0.3), ok(2, 0.6)])).unwrap();
    assert_eq!(world.mis.samples(), [3, 2, 3]);
}

#[test]
fn operation_streams_reach_every_outcome() {
    reach_every_outcome::<f64>();
}

#[test]
fn operation_streams_reach_every_outcome_f32() {
    reach_every_outcome::<f32>();
}

macro_rules! state_machine_properties {
    ($($name:ident: $n:literal, $f:ty);* $(;)?) => {$(
        proptest! {
            #![proptest_config(proptest_config())]

            /// After any sequence of operations on any stream, α is valid, and
            /// every operation that failed left the whole state bit-for-bit as it was.
            #[test]
            fn $name(config in config_of::<$n, $f>(), stream in stream_of::<$f>(), ops in ops::<$f>($n)) {
                run_ops(config, stream, &ops)?;
            }
        }
    )*};
}

state_machine_properties!(
    invariants_hold_for_1: 1, f64;
    invariants_hold_for_2: 2, f64;
    invariants_hold_for_3: 3, f64;
    invariants_hold_for_8: 8, f64;
    invariants_hold_for_1_f32: 1, f32;
    invariants_hold_for_2_f32: 2, f32;
    invariants_hold_for_3_f32: 3, f32;
    invariants_hold_for_8_f32: 8, f32;
);

/// The same operations on the same stream give the same bits.
fn determinism<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    stream: Stream,
    ops: &[Op<F>],
    batch: bool,
) -> Result<(), TestCaseError> {
    let a = run_ops(config, stream, ops)?;
    let b = run_ops(config, stream, ops)?;
    assert_same_state(&a.mis, &b.mis, "determinism")?;
    if batch {
        prop_assert!(same_bits(&a.batch, &b.batch));
    }
    Ok(())
}

proptest! {
    #![proptest_config(proptest_config())]

    /// The same operations on the same stream give the same bits.
    #[test]
    fn same_stream_gives_identical_state(config in config::<3>(), stream in stream(), ops in ops::<f64>(3)) {
        determinism(config, stream, &ops, true)?;
    }

    #[test]
    fn same_stream_gives_identical_state_for_8(config in config::<8>(), stream in stream(), ops in ops::<f64>(8)) {
        determinism(config, stream, &ops, false)?;
    }

    #[test]
    fn same_stream_gives_identical_state_f32(
        config in config_of::<3, f32>(), stream in stream_of::<f32>(), ops in ops::<f32>(3)
    ) {
        determinism(config, stream, &ops, true)?;
    }

    #[test]
    fn same_stream_gives_identical_state_for_8_f32(
        config in config_of::<8, f32>(), stream in stream_of::<f32>(), ops in ops::<f32>(8)
    ) {
        determinism(config, stream, &ops, false)?;
    }
}

// ---------------------------------------------------------------------------
// Error atomicity of the other stateful types
// ---------------------------------------------------------------------------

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
    let mut acc = RunningMoments::<F>::empty();
    for &x in values {
        let before = acc;
        match acc.push(x) {
            Ok(()) => {
                prop_assert_eq!(acc.count(), before.count() + 1);
                prop_assert!(acc.mean().is_finite() && acc.sum_sq_dev().is_finite() && acc.sum_sq_dev() >= F::ZERO);
                prop_assert!(acc.mean_square().is_some_and(F::is_finite));
                prop_assert!(acc.variance().is_none_or(F::is_finite));
                prop_assert!(acc.standard_error().is_none_or(F::is_finite));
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
        let copy = acc;
        let _ = copy.pushed(F::ONE);
        prop_assert!(same_bits(&copy, &acc));
    }
    Ok(())
}

/// `Batch::record`: a refused sample changes nothing, an accepted one is
/// counted once; the estimators never return a non-finite value.
fn batch_is_atomic<F: TestFloat>(planned: [u32; 3], stream: Stream, raws: &[Raw<F>]) -> Result<(), TestCaseError> {
    let mut batch = Batch::<3, F>::with_plan(planned);
    for raw in raws {
        let (t, f, p) = stream.realise_as::<3, F>(raw);
        let before = batch;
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
            prop_assert!(e.value.is_finite() && e.standard_error >= F::ZERO);
        }
        Err(e) => prop_assert!(
            matches!(e, Error::BatchIncomplete | Error::InvalidEstimate | Error::Overflow),
            "{e:?}"
        ),
    }
    match batch.equal_weights() {
        Ok(e) => prop_assert!(e.value.is_finite() && e.standard_error >= F::ZERO),
        Err(Error::MissingTechnique { technique }) => prop_assert_eq!(batch.recorded(technique), 0),
        Err(e) => prop_assert_eq!(e, Error::Overflow),
    }
    Ok(())
}

/// `RunningEstimate::add`: a refused estimate changes nothing; an accepted
/// one adds its samples and one batch, and the combined estimate is finite
/// with a standard error that is infinite only if an input's was.
fn add_is_atomic<F: TestFloat>(estimates: &[Estimate<F>]) -> Result<(), TestCaseError> {
    let mut run = RunningEstimate::<F>::empty();
    let mut infinite_input = false;
    for e in estimates {
        let before = run;
        match run.add(e) {
            Ok(()) => {
                infinite_input |= e.standard_error.is_infinite();
                prop_assert_eq!(run.batches(), before.batches() + 1);
                let combined = run.estimate().expect("a batch was added");
                prop_assert_eq!(combined.samples, before.estimate().map_or(0, |b| b.samples) + e.samples);
                prop_assert!(combined.value.is_finite());
                prop_assert!(combined.standard_error >= F::ZERO);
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

proptest! {
    #![proptest_config(proptest_config())]

    /// `RunningMoments::push`: a refused value changes nothing; an accepted one
    /// adds one to the count and keeps every field finite.
    #[test]
    fn running_moments_push_is_atomic(values in vec(wild(), 0..64)) {
        push_is_atomic(&values)?;
    }

    #[test]
    fn running_moments_push_is_atomic_f32(values in vec(f32::wild(), 0..64)) {
        push_is_atomic(&values)?;
    }

    /// `Batch::record`: a refused sample changes nothing, an accepted one is
    /// counted once; the estimators never return a non-finite value.
    #[test]
    fn batch_record_is_atomic(
        planned in proptest::array::uniform3(0u32..6),
        stream in stream(),
        raws in vec(raw(3, 0.3), 0..48),
    ) {
        batch_is_atomic(planned, stream, &raws)?;
    }

    #[test]
    fn batch_record_is_atomic_f32(
        planned in proptest::array::uniform3(0u32..6),
        stream in stream_of::<f32>(),
        raws in vec(raw_of::<f32>(3, 0.3), 0..48),
    ) {
        batch_is_atomic(planned, stream, &raws)?;
    }

    /// `RunningEstimate::add`: a refused estimate changes nothing; an accepted
    /// one adds its samples and one batch, and the combined estimate is finite
    /// with a standard error that is infinite only if an input's was.
    #[test]
    fn running_estimate_add_is_atomic(estimates in vec(estimate_input::<f64>(), 0..16)) {
        add_is_atomic(&estimates)?;
    }

    #[test]
    fn running_estimate_add_is_atomic_f32(estimates in vec(estimate_input::<f32>(), 0..16)) {
        add_is_atomic(&estimates)?;
    }
}

// ---------------------------------------------------------------------------
// Merge
// ---------------------------------------------------------------------------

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
    let mean_tolerance = 8.0 * n * F::EPS * spread.max_abs + subnormal;
    let ssd_tolerance = 16.0 * n * n * F::EPS * spread.max_abs * spread.max_abs + subnormal;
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
    let (mut sequential, mut first, mut second) = (fresh, fresh, fresh);
    let mut balance = [Spread::default(); N];
    let mut own = [Spread::default(); N];
    let mut contributions = Spread::default();
    for (k, raw) in raws.iter().enumerate() {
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
    for i in 0..N {
        let (s, m) = (sequential.technique(i).unwrap(), merged.technique(i).unwrap());
        assert_streams_close(&s.balance_stream(), &m.balance_stream(), balance[i])?;
        assert_streams_close(&s.own_stream(), &m.own_stream(), own[i])?;
    }
    match (sequential.estimate(), merged.estimate()) {
        (None, None) => {}
        (Some(s), Some(m)) => {
            prop_assert_eq!(s.samples, m.samples);
            let n = s.samples as f64;
            let subnormal = 8.0 * n * F::subnormal_step();
            let mean_tolerance = 8.0 * n * F::EPS * contributions.max_abs + subnormal;
            prop_assert!(
                (s.value.to_f64() - m.value.to_f64()).abs() <= mean_tolerance,
                "{s:?} vs {m:?}"
            );
            if s.samples >= 2 {
                // `se² n (n − 1)` is the sum of squared deviations, recovered
                // with a further `≤ 6u` relative rounding (the crate's
                // division by `n − 1` and by `n` and its sqrt, squared here).
                let ssd = |e: Estimate<F>| {
                    let se = e.standard_error.to_f64();
                    se * se * n * (n - 1.0)
                };
                let ssd_tolerance =
                    16.0 * n * n * F::EPS * contributions.max_abs.powi(2) + 6.0 * F::EPS * ssd(s) + subnormal;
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
    let mut merged = state;
    merged.merge(&empty)?;
    assert_same_state(&state, &merged, "state.merge(empty)")?;
    let mut copy = empty;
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
    let (mut x, mut y) = (fresh, fresh);
    for raw in a {
        let (t, f, p) = stream.realise_as::<2, F>(raw);
        let _ = x.record(t, f, &p);
    }
    for raw in b {
        let (t, f, p) = stream.with_scale(-scale).realise_as::<2, F>(raw);
        let _ = y.record(t, f, &p);
    }
    let before = x;
    match x.merge(&y) {
        Ok(()) => check_state(&x)?,
        Err(e) => {
            prop_assert_eq!(e, Error::Overflow);
            assert_same_state(&before, &x, "merge overflow")?;
        }
    }
    Ok(())
}

macro_rules! merge_halves_properties {
    ($($name:ident: $n:literal, $f:ty);* $(;)?) => {$(
        proptest! {
            #![proptest_config(proptest_config())]

            #[test]
            fn $name(
                config in config_of::<$n, $f>(),
                stream in moderate_stream(),
                raws in vec(raw_of::<$f>($n, 0.1), 0..200),
                split in any::<usize>(),
            ) {
                merge_matches_sequential(config, stream, &raws, split)?;
            }
        }
    )*};
}

merge_halves_properties!(
    merge_of_halves_matches_sequential_pass_3: 3, f64;
    merge_of_halves_matches_sequential_pass_2: 2, f64;
    merge_of_halves_matches_sequential_pass_8: 8, f64;
    merge_of_halves_matches_sequential_pass_3_f32: 3, f32;
    merge_of_halves_matches_sequential_pass_2_f32: 2, f32;
    merge_of_halves_matches_sequential_pass_8_f32: 8, f32;
);

macro_rules! merge_empty_properties {
    ($($name:ident: $n:literal, $f:ty);* $(;)?) => {$(
        proptest! {
            #![proptest_config(proptest_config())]

            #[test]
            fn $name(config in config_of::<$n, $f>(), stream in stream_of::<$f>(), ops in ops::<$f>($n)) {
                merge_empty_is_identity(config, stream, &ops)?;
            }
        }
    )*};
}

merge_empty_properties!(
    merging_an_empty_state_is_identity_1: 1, f64;
    merging_an_empty_state_is_identity_3: 3, f64;
    merging_an_empty_state_is_identity_1_f32: 1, f32;
    merging_an_empty_state_is_identity_3_f32: 3, f32;
);

proptest! {
    #![proptest_config(proptest_config())]

    /// Near the magnitude limit, merging can overflow; it then fails with
    /// `Overflow` and leaves the receiver bit-for-bit unchanged.
    #[test]
    fn merge_overflow_is_atomic(
        stream in moderate_stream(),
        scale in f64::overflow_scale(),
        a in vec(clean_raw(2), 0..80),
        b in vec(clean_raw(2), 0..80),
    ) {
        merge_overflow(stream, scale, &a, &b)?;
    }

    #[test]
    fn merge_overflow_is_atomic_f32(
        stream in moderate_stream(),
        scale in f32::overflow_scale(),
        a in vec(clean_raw_of::<f32>(2), 0..80),
        b in vec(clean_raw_of::<f32>(2), 0..80),
    ) {
        merge_overflow(stream, scale, &a, &b)?;
    }
}

// ---------------------------------------------------------------------------
// Budgets
// ---------------------------------------------------------------------------

fn check_sample_budget<const N: usize>(m: &Mixture<N>, budget: u32, minimum: u32) -> Result<(), TestCaseError> {
    let alpha = m.as_array();
    let counts = sample_budget(m, budget, minimum);
    let plain = sample_budget(m, budget, 0);
    let total = |c: &[u32; N]| c.iter().map(|&n| u64::from(n)).sum::<u64>();
    prop_assert_eq!(total(&counts), u64::from(budget), "{:?}", counts);
    prop_assert_eq!(total(&plain), u64::from(budget), "{:?}", plain);
    // Largest remainder: |N_i − α_i B| < 1 exactly (real arithmetic).
    for i in 0..N {
        prop_assert!(
            within_one(u64::from(plain[i]), alpha[i], u64::from(budget)),
            "technique {i}: {} samples for quota {} (α {alpha:?}, B {budget})",
            plain[i],
            alpha[i] * f64::from(budget)
        );
    }
    let fits = u64::from(minimum) * N as u64 <= u64::from(budget);
    if fits {
        prop_assert!(
            counts.iter().all(|&n| n >= minimum),
            "{counts:?} below minimum {minimum}"
        );
    } else {
        prop_assert_eq!(counts, plain, "a minimum the budget cannot give is ignored");
    }
    // Every quota at least the minimum: the minimum changes nothing. The crate
    // forms the quota as `α_i / Σα · B`, and `Σα = 1 ± 4Nε`, so a margin of
    // `8Nε` relative keeps this test off the rounding boundary.
    let margin = 1.0 + 8.0 * N as f64 * EPS;
    if alpha
        .iter()
        .all(|a| a * f64::from(budget) >= f64::from(minimum) * margin)
    {
        prop_assert_eq!(counts, plain);
    }
    Ok(())
}

/// `cost_budget`: spends at most the budget; with `T = C / Σ α_i c_i` mixture
/// samples bought, each count is within one of its quota `α_i T`
/// (`|N_i − α_i T| < 1`), except that a count may fall lower only when one more
/// sample of that technique would not fit the budget. The quota is computed
/// here in floating point: `fl(α_i · fl(C / fl(Σ α_k c_k)))` is within
/// `(N + 2) u` relative of the real `α_i T`, so the bounds get that slack.
fn check_cost_budget<const N: usize>(m: &Mixture<N>, costs: &[f64; N], budget: f64) -> Result<(), TestCaseError> {
    let alpha = m.as_array();
    let unit = alpha.iter().zip(costs).fold(0.0, |s, (a, c)| s + a * c);
    let quota = alpha.map(|a| a * (budget / unit));
    let slack = |q: f64| q * (N as f64 + 2.0) * EPS;
    match cost_budget(m, costs, budget) {
        Ok(counts) => {
            prop_assert!(
                spent(&counts, costs) <= budget,
                "{counts:?} spends {} > {budget}",
                spent(&counts, costs)
            );
            for i in 0..N {
                // `n ± 1` is exact (n < 2^33), so these compare `n − q` with ±1
                // without rounding `q ± 1`: a tiny quota with one sample is in bound.
                let n = f64::from(counts[i]);
                prop_assert!(
                    n - 1.0 < quota[i] + slack(quota[i]),
                    "{i}: {counts:?} vs quotas {quota:?}"
                );
                if n + 1.0 <= quota[i] - slack(quota[i]) {
                    let mut more = counts;
                    more[i] += 1;
                    prop_assert!(
                        spent(&more, costs) > budget,
                        "{i}: {counts:?} vs quotas {quota:?}, yet one more fits"
                    );
                }
            }
        }
        Err(e) => {
            prop_assert_eq!(e, Error::BudgetTooLarge);
            // A count that fits a u32 with room to spare must not be refused.
            let largest = quota.iter().fold(0.0_f64, |m, &q| m.max(q));
            prop_assert!(largest + slack(largest) >= 4_294_967_295.0, "refused quotas {quota:?}");
        }
    }
    Ok(())
}

/// Budgets from 0 to far beyond what a u32 count holds, as a multiple of the
/// mixture's unit cost so both sides of the limit are reached.
fn cost_budget_case<const N: usize>() -> impl Strategy<Value = (Mixture<N>, [f64; N], f64)> {
    let mixture_samples = prop_oneof![
        Just(0.0),
        0.0..20.0f64,
        (0.0..11.0f64).prop_map(|e| 10f64.powf(e)),
        Just(4_294_967_295.0)
    ];
    (floored_mixture::<N>(), costs::<N>(), mixture_samples).prop_map(|(m, c, t)| {
        let unit = m.as_array().iter().zip(&c).fold(0.0, |s, (a, c)| s + a * c);
        (m, c, t * unit)
    })
}

/// The count may exceed its quota (by less than one): with `α = (½, ½)`,
/// unit costs and `C = 3`, the quotas are 1.5 each, the floors spend 2, and
/// the leftover 1 buys one more sample of the first technique.
#[test]
fn cost_budget_may_exceed_a_quota_by_less_than_one() {
    let m = Mixture::from_weights([0.5, 0.5]).unwrap();
    assert_eq!(cost_budget(&m, &[1.0, 1.0], 3.0), Ok([2, 1]));
    check_cost_budget(&m, &[1.0, 1.0], 3.0).unwrap();
}

fn minimum() -> impl Strategy<Value = u32> {
    prop_oneof![Just(0), 1u32..5, 0u32..1000, any::<u32>(), Just(u32::MAX / 8)]
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn sample_budget_apportions_exactly_1(m in floored_mixture::<1>(), b in sample_budget_value(), min in minimum()) {
        check_sample_budget(&m, b, min)?;
    }

    #[test]
    fn sample_budget_apportions_exactly_2(m in floored_mixture::<2>(), b in sample_budget_value(), min in minimum()) {
        check_sample_budget(&m, b, min)?;
    }

    #[test]
    fn sample_budget_apportions_exactly_3(m in floored_mixture::<3>(), b in sample_budget_value(), min in minimum()) {
        check_sample_budget(&m, b, min)?;
    }

    #[test]
    fn sample_budget_apportions_exactly_8(m in floored_mixture::<8>(), b in sample_budget_value(), min in minimum()) {
        check_sample_budget(&m, b, min)?;
    }

    #[test]
    fn cost_budget_fits_and_is_proportional_1((m, c, b) in cost_budget_case::<1>()) {
        check_cost_budget(&m, &c, b)?;
    }

    #[test]
    fn cost_budget_fits_and_is_proportional_3((m, c, b) in cost_budget_case::<3>()) {
        check_cost_budget(&m, &c, b)?;
    }

    #[test]
    fn cost_budget_fits_and_is_proportional_8((m, c, b) in cost_budget_case::<8>()) {
        check_cost_budget(&m, &c, b)?;
    }

    /// Any budget that is not a finite non-negative number is refused as such.
    #[test]
    fn cost_budget_refuses_invalid_budgets(m in mixture::<3>(), c in costs::<3>(), b in wild()) {
        match cost_budget(&m, &c, b) {
            Err(Error::InvalidBudget) => prop_assert!(!(b.is_finite() && b >= 0.0)),
            Err(e) => prop_assert_eq!(e, Error::BudgetTooLarge),
            Ok(counts) => prop_assert!(b >= 0.0 && spent(&counts, &c) <= b),
        }
    }
}

// ---------------------------------------------------------------------------
// Selection
// ---------------------------------------------------------------------------

/// `select` on the stratified grid `u_k = (k + ½)/K`: technique `i` owns the
/// interval `[C_{i−1}, C_i)` of the cumulative sums as computed, which holds
/// either `⌊L K⌋` or `⌈L K⌉` grid points for its length `L`, so
/// `|count_i − L K| < 1`. `L` differs from `α_i` by the rounding of one
/// addition (`≤ 2u`), and the last positive technique also owns `[C_last, 1)`,
/// of length `≤ 4Nε` (the simplex bound). The grid points themselves are
/// rounded once in the type (`k + ½` and `K` are exact, `K < 2^24`): that
/// moves each end of the interval by at most `u`, one more `2uK = εK`. In all
/// `|count_i − α_i K| < 1 + (4N + 2)εK ≤ 1 + 8NεK`, with the type's `ε`.
fn check_grid<const N: usize, F: TestFloat>(m: &Mixture<N, F>, grid: u32) -> Result<(), TestCaseError> {
    let alpha = m.as_array();
    let mut counts = [0u32; N];
    for k in 0..grid {
        let i = select(m, (F::from_u32(k) + F::from_f64(0.5)) / F::from_u32(grid));
        prop_assert!(i < N && alpha[i] > F::ZERO);
        counts[i] += 1;
    }
    let k = f64::from(grid);
    let slack = 1.0 + 8.0 * N as f64 * F::EPS * k;
    for i in 0..N {
        prop_assert!(
            (f64::from(counts[i]) - alpha[i].to_f64() * k).abs() < slack,
            "technique {i}: {} of {grid} for α {alpha:?}",
            counts[i]
        );
        if alpha[i] == F::ZERO {
            prop_assert_eq!(counts[i], 0);
        }
    }
    Ok(())
}

/// Any value at all selects an index in range with positive weight.
fn select_total<const N: usize, F: TestFloat>(m: &Mixture<N, F>, us: &[F]) -> Result<(), TestCaseError> {
    for &u in us {
        let i = select(m, u);
        prop_assert!(
            i < N && m.as_array()[i] > F::ZERO,
            "u = {u:e} gave {i} for {:?}",
            m.as_array()
        );
    }
    Ok(())
}

/// `select_rng` is `select` of the type's `unit_interval` of one `next_u64`,
/// and that is exactly the top `B` bits over `2^B ∈ [0, 1)` (`B` = 53, 24).
fn select_rng_is_select_of_top_bits<F: TestFloat>(
    m: &Mixture<3, F>,
    seed: u64,
    bits: u64,
) -> Result<(), TestCaseError> {
    let u = F::unit_interval(bits);
    prop_assert!(u >= F::ZERO && u < F::ONE);
    let top = bits >> (64 - F::UNIT_BITS);
    prop_assert_eq!(u.to_f64() * 2f64.powi(F::UNIT_BITS as i32), top as f64);
    let mut rng = XorShiftRng::seed_from_u64(seed);
    let mut copy = rng.clone();
    for _ in 0..64 {
        let i = select_rng(m, &mut rng);
        prop_assert_eq!(i, select(m, F::unit_interval(copy.next_u64())));
    }
    Ok(())
}

proptest! {
    #![proptest_config(proptest_config())]

    /// Any f64 at all selects an index in range with positive weight.
    #[test]
    fn select_is_total_1(m in floored_mixture::<1>(), u in any_u()) {
        prop_assert_eq!(select(&m, u), 0);
    }

    #[test]
    fn select_is_total_3(m in floored_mixture::<3>(), us in vec(any_u(), 1..64)) {
        select_total(&m, &us)?;
    }

    #[test]
    fn select_is_total_8(m in floored_mixture::<8>(), us in vec(any_u(), 1..64)) {
        select_total(&m, &us)?;
    }

    /// Any f32 at all selects an index in range with positive weight.
    #[test]
    fn select_is_total_1_f32(m in floored_mixture_of::<1, f32>(), u in f32::any_u()) {
        prop_assert_eq!(select(&m, u), 0);
    }

    #[test]
    fn select_is_total_3_f32(m in floored_mixture_of::<3, f32>(), us in vec(f32::any_u(), 1..64)) {
        select_total(&m, &us)?;
    }

    #[test]
    fn select_is_total_8_f32(m in floored_mixture_of::<8, f32>(), us in vec(f32::any_u(), 1..64)) {
        select_total(&m, &us)?;
    }

    #[test]
    fn select_frequencies_match_alpha_on_a_grid_2(m in floored_mixture::<2>(), grid in 1u32..5000) {
        check_grid(&m, grid)?;
    }

    #[test]
    fn select_frequencies_match_alpha_on_a_grid_3(m in floored_mixture::<3>(), grid in 1u32..5000) {
        check_grid(&m, grid)?;
    }

    #[test]
    fn select_frequencies_match_alpha_on_a_grid_8(m in floored_mixture::<8>(), grid in 1u32..5000) {
        check_grid(&m, grid)?;
    }

    #[test]
    fn select_frequencies_match_alpha_on_a_grid_2_f32(m in floored_mixture_of::<2, f32>(), grid in 1u32..5000) {
        check_grid(&m, grid)?;
    }

    #[test]
    fn select_frequencies_match_alpha_on_a_grid_3_f32(m in floored_mixture_of::<3, f32>(), grid in 1u32..5000) {
        check_grid(&m, grid)?;
    }

    #[test]
    fn select_frequencies_match_alpha_on_a_grid_8_f32(m in floored_mixture_of::<8, f32>(), grid in 1u32..5000) {
        check_grid(&m, grid)?;
    }

    /// `select_rng` is `select` of `unit_interval` of one `next_u64`, and
    /// `unit_interval` is exactly `(bits >> 11) / 2^53 ∈ [0, 1)`.
    #[test]
    fn select_rng_is_select_of_53_bits(m in floored_mixture::<3>(), seed in any::<u64>(), bits in any::<u64>()) {
        prop_assert_eq!(unit_interval(bits).to_bits(), <f64 as Float>::unit_interval(bits).to_bits());
        select_rng_is_select_of_top_bits(&m, seed, bits)?;
    }

    /// In `f32`, `unit_interval` is exactly `(bits >> 40) / 2^24 ∈ [0, 1)`.
    #[test]
    fn select_rng_is_select_of_24_bits_f32(
        m in floored_mixture_of::<3, f32>(), seed in any::<u64>(), bits in any::<u64>()
    ) {
        select_rng_is_select_of_top_bits(&m, seed, bits)?;
    }
}

/// `select_rng` with a seeded RNG: over `n` draws the count of technique `i`
/// is Binomial(n, α_i); every count is within 4 standard errors
/// `4 √(n α_i (1 − α_i))` of `n α_i` (each check fails by chance with
/// probability ≈ 6e-5 under the normal approximation, which is accurate here
/// since every `n α_i (1 − α_i)` is at least 90), and a zero weight is never
/// drawn. In `f32`, `u` takes `2^24` values, so each selection probability is
/// `α_i` within `2^-24 + 2Nε` (the grid and the rounded cumulative sums), a
/// bias of under 0.2 draws in `n = 10^5`, against a `4σ` of at least 38.
fn binomial_frequencies<F: TestFloat>() {
    let mixtures: Vec<[f64; 3]> = spec::table()
        .iter()
        .map(|row| row.alpha)
        .chain([[0.5, 0.0, 0.5], [0.001, 0.998, 0.001], [0.0, 0.0, 1.0]])
        .collect();
    let n = 100_000u32;
    let mut rng = XorShiftRng::seed_from_u64(20_140_517);
    for weights in mixtures {
        let m = Mixture::<3, F>::from_weights(weights.map(F::from_f64)).unwrap();
        let alpha = m.as_array().map(F::to_f64);
        let mut counts = [0u32; 3];
        for _ in 0..n {
            counts[select_rng(&m, &mut rng)] += 1;
        }
        for i in 0..3 {
            let expected = f64::from(n) * alpha[i];
            let se = (expected * (1.0 - alpha[i])).sqrt();
            assert!(
                alpha[i] == 0.0 || alpha[i] == 1.0 || expected * (1.0 - alpha[i]) >= 90.0,
                "normal approximation not justified for {alpha:?}"
            );
            assert!(
                (f64::from(counts[i]) - expected).abs() <= 4.0 * se,
                "technique {i}: {} draws, expected {expected} ± {se} for {alpha:?}",
                counts[i]
            );
        }
    }
}

#[test]
fn select_rng_frequencies_are_binomial() {
    binomial_frequencies::<f64>();
}

#[test]
fn select_rng_frequencies_are_binomial_f32() {
    binomial_frequencies::<f32>();
}

// ---------------------------------------------------------------------------
// Deterministic technique sequence
// ---------------------------------------------------------------------------

fn check_sequence<const N: usize>(m: Mixture<N>, steps: u64) -> Result<(), TestCaseError> {
    let alpha = *m.as_array();
    let mut seq = TechniqueSequence::new(m);
    let mut counts = [0u64; N];
    for t in 1..=steps {
        let i = seq.next_technique();
        prop_assert!(i < N && alpha[i] > 0.0, "step {t}: chose {i} of {alpha:?}");
        counts[i] += 1;
        prop_assert_eq!(seq.counts(), &counts);
        prop_assert_eq!(seq.steps(), t);
        for k in 0..N {
            prop_assert!(
                within_one(counts[k], alpha[k], t),
                "step {t}: technique {k} chosen {} times for quota {} (α {alpha:?})",
                counts[k],
                alpha[k] * t as f64
            );
        }
    }
    let mut restarted = seq;
    restarted.restart(m);
    prop_assert_eq!(restarted, TechniqueSequence::new(m));
    Ok(())
}

proptest! {
    #![proptest_config(proptest_config())]

    /// Every prefix `t` of the sequence has `|n_i(t) − α_i t| < 1` exactly, and
    /// a technique with `α_i = 0` is never chosen.
    #[test]
    fn sequence_tracks_alpha_at_every_prefix_1(m in floored_mixture::<1>(), steps in 0u64..100) {
        check_sequence(m, steps)?;
    }

    #[test]
    fn sequence_tracks_alpha_at_every_prefix_2(m in floored_mixture::<2>(), steps in 0u64..2000) {
        check_sequence(m, steps)?;
    }

    #[test]
    fn sequence_tracks_alpha_at_every_prefix_3(m in floored_mixture::<3>(), steps in 0u64..2000) {
        check_sequence(m, steps)?;
    }

    #[test]
    fn sequence_tracks_alpha_at_every_prefix_8(m in floored_mixture::<8>(), steps in 0u64..2000) {
        check_sequence(m, steps)?;
    }
}

// ---------------------------------------------------------------------------
// Symmetries of the rules
// ---------------------------------------------------------------------------

fn permutation(n: usize) -> impl Strategy<Value = Vec<usize>> {
    Just((0..n).collect::<Vec<_>>()).prop_shuffle()
}

fn permute<T: Copy, const N: usize>(x: &[T; N], perm: &[usize]) -> [T; N] {
    core::array::from_fn(|i| x[perm[i]])
}

/// A technique whose every rule weight is a power of two `2^e` (cost `4^j`),
/// or zero, or infinite: sums of such weights are exact, so no rule's result
/// can depend on the order of summation.
#[derive(Clone, Copy, Debug)]
enum Dyadic {
    Power(i32, i32),
    Zero(i32),
    Infinite(i32),
}

fn dyadic() -> impl Strategy<Value = Dyadic> {
    prop_oneof![
        8 => (-20i32..=20, -5i32..=5).prop_map(|(e, j)| Dyadic::Power(e, j)),
        1 => (-5i32..=5).prop_map(Dyadic::Zero),
        1 => (-5i32..=5).prop_map(Dyadic::Infinite),
    ]
}

/// Moments and cost giving the weight `2^e` under every closed-form rule:
/// `M_eq/√c = σ_eq/√c = 2^(e+j)/2^j` and `1/(c v) = 1/(c m²) = 1/(4^j 2^(−e−2j))`.
fn dyadic_technique(d: Dyadic) -> (TechniqueMoments, f64) {
    let p = |k: i32| 2f64.powi(k);
    let (j, m, v) = match d {
        Dyadic::Power(e, j) => (j, p(e + j), p(-e - 2 * j)),
        Dyadic::Zero(j) => (j, 0.0, f64::INFINITY),
        Dyadic::Infinite(j) => (j, f64::INFINITY, 0.0),
    };
    let moments = TechniqueMoments {
        mu_eq: m / 2.0,
        sigma_eq: m,
        m_eq: m,
        mu: 0.0,
        second_moment: v,
        variance: v,
    };
    (moments, p(2 * j))
}

/// Ordinary positive moments, consistent (`|μ_eq| ≤ M_eq`), over six decades.
fn positive_moments() -> impl Strategy<Value = TechniqueMoments> {
    let magnitude = || (-3.0..3.0f64).prop_map(|e| 10f64.powf(e));
    (magnitude(), magnitude(), -1.0..1.0f64, magnitude(), magnitude()).prop_map(|(sigma, m, r, m2, v)| {
        TechniqueMoments {
            mu_eq: r * m,
            sigma_eq: sigma,
            m_eq: m,
            mu: 0.0,
            second_moment: m2,
            variance: v,
        }
    })
}

fn floor_for(n: usize) -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), (0.0..=1.0f64).prop_map(move |x| x / n as f64)]
}

/// Permuting the techniques permutes α, bit for bit, when the rule weights are
/// powers of two (every sum exact).
fn permutation_exact<const N: usize>(techniques: [Dyadic; N], perm: &[usize], floor: f64) -> Result<(), TestCaseError> {
    let pairs = techniques.map(dyadic_technique);
    let moments = pairs.map(|p| p.0);
    let costs = pairs.map(|p| p.1);
    for rule in Rule::MOMENT_RULES {
        if rule == Rule::MEqEfficient {
            continue; // iterates with inexact sums: see `permutation_within_rounding`
        }
        let direct = allocate(rule, &moments, &costs, floor);
        let permuted = allocate(rule, &permute(&moments, perm), &permute(&costs, perm), floor);
        match (direct, permuted) {
            (Ok(a), Ok(b)) => prop_assert_eq!(bits(&permute(a.as_array(), perm)), bits(b.as_array()), "{:?}", rule),
            (Err(Error::NoInformation), Err(Error::NoInformation)) => {}
            (a, b) => prop_assert!(false, "{rule:?}: {a:?} vs {b:?}"),
        }
    }
    Ok(())
}

/// For general inputs the sums change order. For the closed-form rules
/// `α_i = fl(s_i / T)` with `s_i` the same either way and `T` off by at most
/// `2(N − 1)u` relative between orders; the division and the floor step
/// `fl(floor + fl(spare · α_i))` add `3u`: `|α_i − α'_i| ≤ (2N + 1) u α_i ≤ (N + 1) ε α_i`.
/// MEqEfficient iterates eq. 49 at most [`MEQ_EFFICIENT_ITERATIONS`] = 64
/// times; one step (three sums of `N` terms, square roots, a normalisation) is
/// evaluated with at most `(4N + 8) u` relative error, and near the fixed point
/// the step does not amplify earlier differences, so the two orders differ by
/// at most `64 (4N + 8) u = 64 (2N + 4) ε` relative (observed: under `20 ε`).
fn permutation_within_rounding<const N: usize>(
    moments: [TechniqueMoments; N],
    costs: [f64; N],
    perm: &[usize],
    floor: f64,
) -> Result<(), TestCaseError> {
    for rule in Rule::MOMENT_RULES {
        let a = allocate(rule, &moments, &costs, floor)?;
        let b = allocate(rule, &permute(&moments, perm), &permute(&costs, perm), floor)?;
        let a = permute(a.as_array(), perm);
        let tolerance = if rule == Rule::MEqEfficient {
            MEQ_EFFICIENT_ITERATIONS as f64 * (2.0 * N as f64 + 4.0) * EPS
        } else {
            (N as f64 + 1.0) * EPS
        };
        for i in 0..N {
            prop_assert!(
                (a[i] - b.as_array()[i]).abs() <= tolerance * a[i],
                "{rule:?} technique {i}: {a:?} vs {:?} ({:e} relative)",
                b.as_array(),
                (a[i] - b.as_array()[i]).abs() / a[i]
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn permuting_techniques_permutes_alpha_exactly_2(t in proptest::array::uniform2(dyadic()), perm in permutation(2), floor in floor_for(2)) {
        permutation_exact(t, &perm, floor)?;
    }

    #[test]
    fn permuting_techniques_permutes_alpha_exactly_3(t in proptest::array::uniform3(dyadic()), perm in permutation(3), floor in floor_for(3)) {
        permutation_exact(t, &perm, floor)?;
    }

    #[test]
    fn permuting_techniques_permutes_alpha_exactly_8(t in proptest::array::uniform8(dyadic()), perm in permutation(8), floor in floor_for(8)) {
        permutation_exact(t, &perm, floor)?;
    }

    #[test]
    fn permuting_techniques_permutes_alpha_within_rounding_3(
        m in proptest::array::uniform3(positive_moments()), c in costs::<3>(), perm in permutation(3), floor in floor_for(3)
    ) {
        permutation_within_rounding(m, c, &perm, floor)?;
    }

    #[test]
    fn permuting_techniques_permutes_alpha_within_rounding_8(
        m in proptest::array::uniform8(positive_moments()), c in costs::<8>(), perm in permutation(8), floor in floor_for(8)
    ) {
        permutation_within_rounding(m, c, &perm, floor)?;
    }
}

/// Runs the same clean samples (and updates, `None`) through two states, the
/// second seeing each sample through `transform`; compares them after every step.
fn paired_runs<const N: usize>(
    configs: (Config<N>, Config<N>),
    stream: Stream,
    steps: &[Option<Raw>],
    transform: impl Fn(usize, f64, [f64; N]) -> (usize, f64, [f64; N]),
    mut compare: impl FnMut(&SampleAllocator<N>, &SampleAllocator<N>) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    let mut a = SampleAllocator::new(configs.0).expect("valid config");
    let mut b = SampleAllocator::new(configs.1).expect("valid config");
    for step in steps {
        match step {
            Some(raw) => {
                let (t, f, p) = stream.realise::<N>(raw);
                let (u, g, q) = transform(t, f, p);
                let x = a.record(t, f, &p);
                let y = b.record(u, g, &q);
                prop_assert_eq!(x.is_ok(), y.is_ok(), "{:?} vs {:?}", x, y);
            }
            None => prop_assert_eq!(a.update(), b.update()),
        }
        compare(&a, &b)?;
    }
    Ok(())
}

/// Runs the same samples through two states, the second with `f` times `scale`.
fn scaled_runs<const N: usize>(
    config: Config<N>,
    stream: Stream,
    scale: f64,
    steps: &[Option<Raw>],
    compare: impl FnMut(&SampleAllocator<N>, &SampleAllocator<N>) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    paired_runs((config, config), stream, steps, |t, f, p| (t, f * scale, p), compare)
}

fn steps(n: usize) -> impl Strategy<Value = Vec<Option<Raw>>> {
    vec(prop::option::weighted(0.9, clean_raw(n)), 0..200)
}

/// Scaling `f` by `2^k` scales every stream value `f/S`, `f/p_i`, `f/q_α`
/// exactly, hence (Welford uses only `+ − × ÷`, each commuting with exact
/// power-of-two scaling, and `sqrt(4^k x) = 2^k sqrt(x)` exactly) every mean by
/// `2^k`, every sum of squared deviations by `4^k`, and every rule weight by a
/// common power of two that the normalisation removes: α is bit-identical.
/// `|k| ≤ 60` keeps every value of these streams far from overflow and from
/// the subnormal range.
fn scaling_by_power_of_two<const N: usize>(
    config: Config<N>,
    stream: Stream,
    k: i32,
    steps: &[Option<Raw>],
) -> Result<(), TestCaseError> {
    let scale = 2f64.powi(k);
    scaled_runs(config, stream, scale, steps, |a, b| {
        prop_assert_eq!(bits(a.alpha()), bits(b.alpha()));
        for i in 0..N {
            let (x, y) = (a.technique(i).unwrap(), b.technique(i).unwrap());
            for (s, t) in [
                (x.balance_stream(), y.balance_stream()),
                (x.own_stream(), y.own_stream()),
            ] {
                prop_assert_eq!((s.mean() * scale).to_bits(), t.mean().to_bits());
                prop_assert_eq!((s.sum_sq_dev() * scale * scale).to_bits(), t.sum_sq_dev().to_bits());
            }
        }
        prop_assert_eq!(
            a.estimate().map(|e| (e.value * scale).to_bits()),
            b.estimate().map(|e| e.value.to_bits())
        );
        Ok(())
    })
}

/// Scaling `f` by any `c > 0` rounds each stream value once more (`≤ 2u`
/// relative), which moves a sum of squared deviations `S` by `≤ 4u Σx² = 4u κ S`
/// with `κ = 1 + n x̄² / S` (the squared condition number of the variance);
/// Welford's own rounding, different in the two runs, adds `≲ 3 n u κ S`.
/// Every rule weight is a square root or a reciprocal of such a moment, so
/// its relative error is at most that, and `α_i = w_i / Σ w` at most twice
/// that: `≤ (6n + 8) κ u ≤ 8 n κ ε`. We allow `64 n κ ε` relative on each
/// `α_i − floor` (MEqEfficient, a smooth fixed point of these weights, stays
/// within it too: observed `≤ n κ ε`), plus `4ε` absolute for the rounding of
/// the floor step `fl(floor + fl(spare · α))` in each run.
/// `64 n κ ε`, the relative tolerance of the doc comment above, from the
/// largest count `n` and condition number `κ` of any stream of `s`.
fn rounding_tolerance<const N: usize>(s: &SampleAllocator<N>) -> f64 {
    let mut kappa = 1.0_f64;
    let mut n = 1.0_f64;
    for i in 0..N {
        let t = s.technique(i).expect("in range");
        for stream in [t.balance_stream(), t.own_stream()] {
            n = n.max(stream.count() as f64);
            if stream.sum_sq_dev() > 0.0 {
                kappa = kappa.max(1.0 + stream.count() as f64 * stream.mean() * stream.mean() / stream.sum_sq_dev());
            }
        }
    }
    64.0 * n * kappa * EPS
}

/// `α_i − floor` of `a` and `b` within `tolerance` relative plus `4ε` absolute.
fn assert_alpha_close<const N: usize>(
    a: &[f64; N],
    b: &[f64; N],
    floor: f64,
    tolerance: f64,
) -> Result<(), TestCaseError> {
    for i in 0..N {
        let (x, y) = (a[i] - floor, b[i] - floor);
        prop_assert!(
            (x - y).abs() <= tolerance * x.max(y) + 4.0 * EPS,
            "technique {i}: {a:?} vs {b:?} (tolerance {tolerance:e})"
        );
    }
    Ok(())
}

fn scaling_by_any_constant<const N: usize>(
    config: Config<N>,
    stream: Stream,
    scale: f64,
    steps: &[Option<Raw>],
) -> Result<(), TestCaseError> {
    scaled_runs(config, stream, scale, steps, |a, b| {
        assert_alpha_close(a.alpha(), b.alpha(), a.config().get_floor(), rounding_tolerance(a))
    })
}

/// Permuting the techniques of a stream (each sample's pdfs and technique
/// index, and the costs) permutes α. Only the order of the sums `Σ p_k` and
/// `Σ α_k p_k` changes, which perturbs each `f/S` by `≤ 2(N − 1)u` relative:
/// the same kind of perturbation as a non-power-of-two scaling of `f`, with
/// the same tolerance, plus the summation-order tolerance of MEqEfficient's
/// iteration (`permutation_within_rounding`).
fn permutation_in_the_stream<const N: usize>(
    config: Config<N>,
    stream: Stream,
    perm: &[usize],
    steps: &[Option<Raw>],
) -> Result<(), TestCaseError> {
    // Technique `j` of the permuted run is technique `perm[j]` of the original.
    let mut inverse = [0usize; N];
    for (j, &i) in perm.iter().enumerate() {
        inverse[i] = j;
    }
    let permuted = config.costs(permute(config.get_costs(), perm));
    paired_runs(
        (config, permuted),
        stream,
        steps,
        |t, f, p| (inverse[t], f, permute(&p, perm)),
        |a, b| {
            for (j, &from) in perm.iter().enumerate() {
                prop_assert_eq!(b.samples()[j], a.samples()[from]);
            }
            let iteration = MEQ_EFFICIENT_ITERATIONS as f64 * (2.0 * N as f64 + 4.0) * EPS;
            let tolerance = rounding_tolerance(a) + iteration;
            let expected = permute(a.alpha(), perm);
            assert_alpha_close(&expected, b.alpha(), a.config().get_floor(), tolerance)
        },
    )
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn scaling_f_by_a_power_of_two_keeps_alpha_bits_3(
        config in config::<3>(), stream in moderate_stream(), k in -60i32..=60, steps in steps(3)
    ) {
        scaling_by_power_of_two(config, stream, k, &steps)?;
    }

    #[test]
    fn scaling_f_by_a_power_of_two_keeps_alpha_bits_8(
        config in config::<8>(), stream in moderate_stream(), k in -60i32..=60, steps in steps(8)
    ) {
        scaling_by_power_of_two(config, stream, k, &steps)?;
    }

    #[test]
    fn permuting_techniques_in_the_stream_permutes_alpha_3(
        config in config::<3>(), stream in moderate_stream(), perm in permutation(3), steps in steps(3)
    ) {
        permutation_in_the_stream(config, stream, &perm, &steps)?;
    }

    #[test]
    fn permuting_techniques_in_the_stream_permutes_alpha_8(
        config in config::<8>(), stream in moderate_stream(), perm in permutation(8), steps in steps(8)
    ) {
        permutation_in_the_stream(config, stream, &perm, &steps)?;
    }

    #[test]
    fn scaling_f_by_any_constant_keeps_alpha_within_rounding_3(
        config in config::<3>(), stream in moderate_stream(), c in 0.1..10.0f64, steps in steps(3)
    ) {
        scaling_by_any_constant(config, stream, c, &steps)?;
    }
}

// ---------------------------------------------------------------------------
// The pure rule function on arbitrary input
// ---------------------------------------------------------------------------

fn wild_moments() -> BoxedStrategy<TechniqueMoments> {
    let field = || prop_oneof![3 => (-3.0..3.0f64).prop_map(|e| 10f64.powf(e)), 2 => wild()];
    (field(), field(), field(), field(), field(), field())
        .prop_map(
            |(mu_eq, sigma_eq, m_eq, mu, second_moment, variance)| TechniqueMoments {
                mu_eq,
                sigma_eq,
                m_eq,
                mu,
                second_moment,
                variance,
            },
        )
        .boxed()
}

fn wild_floor(n: usize) -> impl Strategy<Value = f64> {
    prop_oneof![4 => floor_for(n), 1 => wild()]
}

fn wild_costs<const N: usize>() -> impl Strategy<Value = [f64; N]> {
    proptest::array::uniform::<_, N>(prop_oneof![4 => cost(), 1 => wild()])
}

/// The fields a rule reads, and whether a value is acceptable for it:
/// not NaN, and `≥ 0` except `μ_eq`, which MEqEfficient needs finite.
fn invalid_field(rule: Rule, m: &TechniqueMoments) -> bool {
    // Not `≥ 0`, NaN included.
    let bad = |x: f64| x.partial_cmp(&0.0).is_none_or(|o| o.is_lt());
    match rule {
        Rule::Equal => false,
        Rule::InverseVariance => bad(m.variance),
        Rule::SigmaEq => bad(m.sigma_eq),
        Rule::MEq => bad(m.m_eq),
        Rule::InverseSecondMoment => bad(m.second_moment),
        Rule::MEqEfficient => bad(m.m_eq) || !m.mu_eq.is_finite(),
        // Not a function of moments: refused after the floor and cost checks.
        Rule::Optimal => false,
    }
}

/// `allocate` on anything either returns a valid mixture or the typed error
/// the documented checks predict, in their order: floor, costs, moments.
fn allocate_is_total<const N: usize>(
    moments: [TechniqueMoments; N],
    costs: [f64; N],
    floor: f64,
) -> Result<(), TestCaseError> {
    for rule in Rule::ALL {
        let result = allocate(rule, &moments, &costs, floor);
        let floor_ok = floor >= 0.0 && N as f64 * floor <= 1.0;
        let bad_cost = costs.iter().position(|c| !(c.is_finite() && *c > 0.0));
        let bad_moment = moments.iter().position(|m| invalid_field(rule, m));
        match result {
            Ok(m) => {
                prop_assert!(
                    rule != Rule::Optimal && floor_ok && bad_cost.is_none() && bad_moment.is_none(),
                    "{rule:?} accepted {moments:?}"
                );
                check_alpha(m.as_array(), floor)?;
            }
            Err(e) => {
                let expected = if !floor_ok {
                    Error::InvalidFloor
                } else if let Some(technique) = bad_cost {
                    Error::InvalidCost { technique }
                } else if rule == Rule::Optimal {
                    Error::RequiresSamples
                } else if let Some(technique) = bad_moment {
                    Error::InvalidMoments { technique }
                } else {
                    // Valid input: only "every weight is zero" may remain.
                    prop_assert_ne!(rule, Rule::Equal);
                    Error::NoInformation
                };
                prop_assert_eq!(e, expected, "{:?}", rule);
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn allocate_returns_a_valid_mixture_or_a_typed_error_1(
        m in proptest::array::uniform1(wild_moments()), c in wild_costs::<1>(), floor in wild_floor(1)
    ) {
        allocate_is_total(m, c, floor)?;
    }

    #[test]
    fn allocate_returns_a_valid_mixture_or_a_typed_error_3(
        m in proptest::array::uniform3(wild_moments()), c in wild_costs::<3>(), floor in wild_floor(3)
    ) {
        allocate_is_total(m, c, floor)?;
    }

    #[test]
    fn allocate_returns_a_valid_mixture_or_a_typed_error_8(
        m in proptest::array::uniform8(wild_moments()), c in wild_costs::<8>(), floor in wild_floor(8)
    ) {
        allocate_is_total(m, c, floor)?;
    }
}
