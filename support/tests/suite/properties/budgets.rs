//! Budgets: `sample_budget` and `cost_budget`, on mixtures from zero weights
//! to subnormal ones, budgets from zero to beyond what a `u32` count holds,
//! against the oracle's budget laws (`misalloc_support::oracle`).

use misalloc::{cost_budget, spent, Error, Mixture};
use misalloc_support::oracle;
use proptest::prelude::*;

use super::config_persisting_to;
use super::state_machine::sample_budget_value;
use super::values::{costs, floored_mixture, mixture, wild};

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/budgets.txt"
    ))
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
    let _ = oracle::cost_budget_checked(&m, &[1.0, 1.0], 3.0);
}

pub(super) fn minimum() -> impl Strategy<Value = u32> {
    prop_oneof![Just(0), 1u32..5, 0u32..1000, any::<u32>(), Just(u32::MAX / 8)]
}

proptest_variants! {
    /// `sample_budget`: the counts sum to the budget and are within one of
    /// their quotas; a minimum that fits is met and changes nothing when
    /// every quota already meets it.
    fn <N, F>(m in floored_mixture::<N>(), b in sample_budget_value(), min in minimum()) {
        oracle::sample_budget_checked(&m, b, min);
    }
    sample_budget_apportions_exactly_1 = <1, f64>;
    sample_budget_apportions_exactly_2 = <2, f64>;
    sample_budget_apportions_exactly_3 = <3, f64>;
    sample_budget_apportions_exactly_8 = <8, f64>;
}

proptest_variants! {
    /// `cost_budget`: spends at most the budget, each count within one of its
    /// quota and below it only when one more sample does not fit.
    fn <N, F>((m, c, b) in cost_budget_case::<N>()) {
        let _ = oracle::cost_budget_checked(&m, &c, b);
    }
    cost_budget_fits_and_is_proportional_1 = <1, f64>;
    cost_budget_fits_and_is_proportional_3 = <3, f64>;
    cost_budget_fits_and_is_proportional_8 = <8, f64>;
}

proptest! {
    #![proptest_config(proptest_config())]

    /// Any budget that is not a finite non-negative number is refused as such.
    #[test]
    fn cost_budget_refuses_invalid_budgets(m in mixture::<3>(), c in costs::<3>(), b in wild()) {
        let _ = oracle::cost_budget_checked(&m, &c, b);
        match cost_budget(&m, &c, b) {
            Err(Error::InvalidBudget) => prop_assert!(!(b.is_finite() && b >= 0.0)),
            Err(e) => prop_assert_eq!(e, Error::BudgetTooLarge),
            Ok(counts) => prop_assert!(b >= 0.0 && spent(&counts, &c) <= b),
        }
    }
}
