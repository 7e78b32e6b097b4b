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
    let config = Config::<3>::new(Rule::Equal).floor(floor);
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
        let state = SampleAllocator::new(Config::<N>::new(Rule::MEq).floor(top)).unwrap();
        assert!(state.alpha().iter().all(|&a| a >= top), "N = {N}: {:?}", state.alpha());
        let m = Mixture::<N>::equal().with_floor(top).unwrap();
        assert!(m.as_array().iter().all(|&a| a >= top), "N = {N}: {:?}", m.as_array());
        let above = f64::from_bits(top.to_bits() + 1);
        assert_eq!(
            Config::<N>::new(Rule::MEq).floor(above).validate(),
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
