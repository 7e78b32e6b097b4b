//! The float types the state properties run in, and the values of each.

use misalloc::{Float, MAX_ABS};
use misalloc_support::oracle::OracleFloat;
use proptest::prelude::*;

use super::EPS;

/// A float type the state properties run in: `f64` with the generators the
/// properties always had, `f32` with the same kinds of value at `f32`'s own limits
/// (`MAX_ABS = 2^62`, `f32::MAX`, subnormals from `1.4e-45`).
///
/// Reference values and tolerances are computed in `f64` (the oracle's
/// [`OracleFloat::to_f64`] is exact), so for `f32` they bound the crate's
/// rounding, not the test's; `ε` is [`OracleFloat::eps`].
pub(super) trait TestFloat: OracleFloat {
    /// The bits of the type's `unit_interval`: 53 or 24.
    const UNIT_BITS: u32;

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
}

impl TestFloat for f64 {
    const UNIT_BITS: u32 = 53;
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
    const UNIT_BITS: u32 = 24;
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
