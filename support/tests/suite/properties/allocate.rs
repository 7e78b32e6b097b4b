//! The pure rule function on arbitrary input.

use misalloc::{allocate, Error, Rule, TechniqueMoments};
use misalloc_support::oracle;
use proptest::prelude::*;

use super::config_persisting_to;
use super::symmetries::floor_for;
use super::values::{cost, wild};

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/allocate.txt"
    ))
}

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
        let floor_ok = oracle::floor_valid(N, floor);
        let bad_cost = costs.iter().position(|c| !(c.is_finite() && *c > 0.0));
        let bad_moment = moments.iter().position(|m| invalid_field(rule, m));
        match result {
            Ok(m) => {
                prop_assert!(
                    floor_ok && bad_cost.is_none() && bad_moment.is_none(),
                    "{rule:?} accepted {moments:?}"
                );
                oracle::mixture(&m, floor);
            }
            Err(e) => {
                let expected = if !floor_ok {
                    Error::InvalidFloor
                } else if let Some(technique) = bad_cost {
                    Error::InvalidCost { technique }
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

proptest_variants! {
    /// `allocate` on anything returns a valid mixture or the typed error its
    /// documented checks predict.
    fn <N, F>(
        m in proptest::array::uniform::<_, N>(wild_moments()),
        c in wild_costs::<N>(),
        floor in wild_floor(N),
    ) {
        allocate_is_total(m, c, floor)?;
    }
    allocate_returns_a_valid_mixture_or_a_typed_error_1 = <1, f64>;
    allocate_returns_a_valid_mixture_or_a_typed_error_3 = <3, f64>;
    allocate_returns_a_valid_mixture_or_a_typed_error_8 = <8, f64>;
}
