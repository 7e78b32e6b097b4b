//! Value generators: floats a caller could pass, rules, costs,
//! configurations, mixtures.

use misalloc::{Config, Mixture};
use proptest::prelude::*;

use super::float::TestFloat;

/// Any f64 a caller could pass: ordinary, signed zeros, NaN, ±∞, subnormal,
/// tiny and huge normals, the magnitude limit, and arbitrary bit patterns
/// ([`TestFloat::wild`]; the `f32` one has the same kinds at `f32`'s limits).
///
/// Boxed, as are the strategies built from it, so that arrays of them do not
/// build value trees too large for a test thread's stack.
pub(super) fn wild() -> BoxedStrategy<f64> {
    f64::wild()
}

/// A uniform number in `(0, 1)`: the inverse CDFs below map it to a point where
/// the drawing technique's pdf is positive.
pub(super) fn open_unit() -> impl Strategy<Value = f64> {
    (1u64..1 << 32).prop_map(|k| k as f64 / 4_294_967_296.0)
}

pub(super) fn rule() -> impl Strategy<Value = misalloc::Strategy> {
    (0..misalloc::Strategy::ALL.len()).prop_map(|i| misalloc::Strategy::ALL[i])
}

pub(super) fn cost() -> impl Strategy<Value = f64> {
    cost_of::<f64>()
}

/// A cost of the type: 1, or `10^e` for `e ∈ [−3, 3)` (rounded to the type).
fn cost_of<F: TestFloat>() -> impl Strategy<Value = F> {
    prop_oneof![Just(F::ONE), (-3.0..3.0f64).prop_map(|e| F::from_f64(10f64.powf(e)))]
}

pub(super) fn costs<const N: usize>() -> impl Strategy<Value = [f64; N]> {
    costs_of::<N, f64>()
}

fn costs_of<const N: usize, F: TestFloat>() -> impl Strategy<Value = [F; N]> {
    proptest::array::uniform::<_, N>(cost_of::<F>())
}

/// A valid configuration: any rule, floor from 0 to exactly `1/N`, costs over
/// six decades, warm-up 2 to 11.
pub(super) fn config<const N: usize>() -> impl Strategy<Value = Config<N>> {
    config_of::<N, f64>()
}

/// [`config`] in any float type: the floors are the largest values of the
/// type not above `x/N` ([`TestFloat::down`]), so every one is valid
/// (`N · floor ≤ 1` exactly).
pub(super) fn config_of<const N: usize, F: TestFloat>() -> impl Strategy<Value = Config<N, F>> {
    let n = N as f64;
    let floor = prop_oneof![
        Just(F::ZERO),
        Just(F::down(1.0 / n)),
        (0.0..=1.0f64).prop_map(move |x| F::down(x / n))
    ];
    (rule(), floor, costs_of::<N, F>(), 2u64..12).prop_map(|(rule, floor, costs, warmup)| {
        Config::new(rule)
            .with_floor(floor)
            .with_costs(costs)
            .with_warmup(misalloc::Warmup::try_from(warmup).unwrap())
    })
}

/// Mixture weights: zeros, subnormal, tiny, ordinary and huge, never all zero.
pub(super) fn mixture<const N: usize>() -> impl Strategy<Value = Mixture<N>> {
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
pub(super) fn floored_mixture<const N: usize>() -> impl Strategy<Value = Mixture<N>> {
    floored_mixture_of::<N, f64>()
}

pub(super) fn floored_mixture_of<const N: usize, F: TestFloat>() -> impl Strategy<Value = Mixture<N, F>> {
    (mixture_of::<N, F>(), prop::option::weighted(0.3, 0.0..=1.0f64))
        .prop_map(|(m, floor)| floor.map_or(m, |x| m.with_floor(F::down(x / N as f64)).expect("N · floor ≤ 1")))
}
