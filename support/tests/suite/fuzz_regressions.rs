//! Crashes found by the fuzz targets in `fuzz/` (see FUZZING.md), minimised
//! and written as plain tests of the public API.

use misalloc::{allocate, Config, Error, Mixture, Rule, SampleAllocator, TechniqueMoments};

/// `fuzz/` target `estimate`, input `AgIAAP5hAAD+YQAAYQ==` (base64): N = 3 and
/// a floor one ulp above 1/3 passed the check `3 · floor ≤ 1`, because the
/// product rounds to exactly 1. The allocator then started from equal weights
/// `fl(1/3)`, one ulp *below* the floor it had accepted.
#[test]
fn floor_one_ulp_above_one_third_is_refused() {
    let floor = f64::from_bits((1.0f64 / 3.0).to_bits() + 1);
    assert_eq!(3.0 * floor, 1.0, "the rounded product the old check relied on");
    assert!(1.0 / 3.0 < floor);
    let config = Config::<3>::new(Rule::Equal).with_floor(floor);
    assert_eq!(config.validate(), Err(Error::InvalidFloor));
    assert_eq!(SampleAllocator::new(config).err(), Some(Error::InvalidFloor));
    assert_eq!(Mixture::<3>::equal().with_floor(floor), Err(Error::InvalidFloor));
    let m = [TechniqueMoments::default(); 3];
    assert_eq!(allocate(Rule::Equal, &m, &[1.0; 3], floor), Err(Error::InvalidFloor));
}

/// For every N, the largest accepted floor is `1/N` as rounded, and a state
/// built with it starts at or above it; one ulp more is refused.
#[test]
fn the_largest_valid_floor_is_one_over_n() {
    fn check<const N: usize>() {
        let top = 1.0 / N as f64;
        let state = SampleAllocator::new(Config::<N>::new(Rule::MEq).with_floor(top)).unwrap();
        assert!(state.alpha().iter().all(|&a| a >= top), "N = {N}: {:?}", state.alpha());
        let m = Mixture::<N>::equal().with_floor(top).unwrap();
        assert!(m.as_array().iter().all(|&a| a >= top), "N = {N}: {:?}", m.as_array());
        let above = f64::from_bits(top.to_bits() + 1);
        assert_eq!(
            Config::<N>::new(Rule::MEq).with_floor(above).validate(),
            Err(Error::InvalidFloor),
            "N = {N}"
        );
    }
    check::<1>();
    check::<2>();
    check::<3>();
    check::<5>();
    check::<6>();
    check::<7>();
    check::<8>();
    check::<10>();
    check::<11>();
    check::<13>();
}

/// `fuzz/` target `mixture`, seed `subnormal_weights_n2`: costs so small that
/// `Σ α_i c_i` underflows to 0 made a zero budget `0 / 0 = NaN` samples, and
/// `cost_budget` answered `BudgetTooLarge` instead of zero counts.
#[test]
fn zero_cost_budget_with_subnormal_costs_buys_nothing() {
    let m = Mixture::from_weights([1.0, 1.0]).unwrap();
    let tiny = f64::from_bits(1);
    assert_eq!(0.5 * tiny + 0.5 * tiny, 0.0, "the underflow behind it");
    assert_eq!(misalloc::cost_budget(&m, &[tiny, tiny], 0.0), Ok([0, 0]));
    assert_eq!(misalloc::cost_budget(&m, &[tiny, tiny], -0.0), Ok([0, 0]));
    assert_eq!(misalloc::cost_budget(&m, &[1.0, 3.0], 0.0), Ok([0, 0]));
    // A positive budget at such costs really is too many samples.
    assert_eq!(
        misalloc::cost_budget(&m, &[tiny, tiny], 1.0),
        Err(Error::BudgetTooLarge)
    );
}

/// `fuzz/` target `rules`: with every cost `f64::MAX`, `InverseVariance`
/// computed `1 / (c · v)` with `c · v = ∞`, so every weight was 0 and the rule
/// reported `NoInformation`, where unit costs give `α ∝ 1/v`. Costs are in any
/// unit and equal costs must cancel, so they are now divided by the largest
/// one first. The same overflow (or underflow) hit every cost-aware rule at
/// huge or tiny costs.
#[test]
fn equal_costs_cancel_at_any_scale() {
    let m = |variance, m_eq, second_moment| TechniqueMoments {
        mu_eq: 1.0,
        sigma_eq: m_eq / 2.0,
        m_eq,
        mu: 1.0,
        second_moment,
        variance,
    };
    let moments = [m(2.5, 1e150, 1e-300), m(4.0, 2e150, 3e-300)];
    for rule in Rule::ALL {
        let unit = allocate(rule, &moments, &[1.0; 2], 0.0).unwrap();
        for c in [f64::MAX, 1e300, 3.0, 1e-300, f64::MIN_POSITIVE, f64::from_bits(1)] {
            let equal = allocate(rule, &moments, &[c; 2], 0.0);
            assert_eq!(equal, Ok(unit), "{rule:?} with costs {c:e}");
        }
    }
    let at_max_cost = allocate(Rule::InverseVariance, &moments, &[f64::MAX; 2], 0.0).unwrap();
    assert!((at_max_cost.as_array()[0] - 4.0 / 6.5).abs() < 1e-15);
}

/// Only ratios matter: scaling unequal costs by a power of two gives the same
/// α bit for bit, also where `c · v` or `m / √c` used to overflow or underflow.
#[test]
fn cost_units_do_not_matter() {
    let moments = [
        TechniqueMoments {
            mu_eq: 1.0,
            sigma_eq: 0.5,
            m_eq: 1.2,
            mu: 1.0,
            second_moment: 2.0,
            variance: 1.0,
        },
        TechniqueMoments {
            mu_eq: 2.0,
            sigma_eq: 0.8,
            m_eq: 2.3,
            mu: 1.0,
            second_moment: 7.0,
            variance: 6.0,
        },
    ];
    for rule in Rule::ALL {
        let base = allocate(rule, &moments, &[1.0, 6.24], 0.01).unwrap();
        for k in [-1000, -600, -1, 1, 600, 1000] {
            let s = 2f64.powi(k);
            let scaled = allocate(rule, &moments, &[s, 6.24 * s], 0.01);
            assert_eq!(scaled, Ok(base), "{rule:?} with costs scaled by 2^{k}");
        }
    }
}
