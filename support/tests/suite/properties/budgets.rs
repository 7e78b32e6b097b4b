//! Budgets: `sample_budget` and `cost_budget`.

use misalloc::{cost_budget, sample_budget, spent, Error, Mixture};
use proptest::prelude::*;

use super::config_persisting_to;
use super::exact::within_one;
use super::state_machine::sample_budget_value;
use super::values::{costs, floored_mixture, mixture, wild};
use super::EPS;

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/budgets.txt"
    ))
}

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

pub(super) fn minimum() -> impl Strategy<Value = u32> {
    prop_oneof![Just(0), 1u32..5, 0u32..1000, any::<u32>(), Just(u32::MAX / 8)]
}

proptest_variants! {
    /// `sample_budget`: the counts sum to the budget and are within one of
    /// their quotas; a minimum that fits is met and changes nothing when
    /// every quota already meets it.
    fn <N, F>(m in floored_mixture::<N>(), b in sample_budget_value(), min in minimum()) {
        check_sample_budget(&m, b, min)?;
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
        check_cost_budget(&m, &c, b)?;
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
        match cost_budget(&m, &c, b) {
            Err(Error::InvalidBudget) => prop_assert!(!(b.is_finite() && b >= 0.0)),
            Err(e) => prop_assert_eq!(e, Error::BudgetTooLarge),
            Ok(counts) => prop_assert!(b >= 0.0 && spent(&counts, &c) <= b),
        }
    }
}
