//! Valid samples and arguments at the edges of the float range, in `f32` and
//! `f64`: each must get the answer the mathematics gives, not a refusal and not
//! a silently wrong value. Sums of pdfs that over- or underflow, a mean whose
//! square overflows, gradient terms beyond the float range, and floors a few
//! ulps above `1/N`.

use approx::assert_relative_eq;
use misalloc::{optimal_step, Batch, Config, Error, Mixture, Rule, SampleAllocator, Update};
use misalloc_support::oracle::OracleFloat;

/// `Batch::new([10 000, 1])` with every sample at `f = 10 · p`, `p` so large
/// that `Σ_k N_k p_k` overflows: the balance estimate is `Σ_i N_i · 10 / Σ_k N_k
/// = 10` (each term is `N_i f / Σ_k N_k p_k`), to a few roundings.
fn overflowing_batch<F: OracleFloat>(pdf: F) {
    let f = pdf * F::from_f64(10.0);
    let pdfs = [pdf, pdf];
    let mut batch = Batch::<2, F>::new([10_000, 1]);
    let mut mis = SampleAllocator::<2, F>::new(Config::new(Rule::MEq)).unwrap();
    let mut through_allocator = Batch::<2, F>::new([10_000, 1]);
    for technique in [0, 1] {
        for _ in 0..batch.planned()[technique] {
            batch.record(technique, f, &pdfs).unwrap();
            mis.record_batch(&mut through_allocator, technique, f, &pdfs).unwrap();
        }
    }
    let estimate = batch.balance().unwrap();
    // Each term is one quotient of two rounded sums; the mean of equal terms is
    // exact; two means are added: a few ulps in all.
    assert_relative_eq!(estimate.value.into_f64(), 10.0, max_relative = 8.0 * F::eps());
    assert_eq!(through_allocator.balance().unwrap(), estimate);
}

#[test]
fn balance_estimate_survives_an_overflowing_weighted_sum() {
    overflowing_batch::<f64>(1e305);
    overflowing_batch::<f32>(1e35);
}

/// Every pdf subnormal (`q_α` underflows when summed as written): `record`,
/// `learn`, `Batch::record` and `one_sample_balance` all accept the sample,
/// and `f/q` is exact.
fn subnormal_pdfs<F: OracleFloat>() {
    let tiny = F::MIN_SUBNORMAL;
    let pdfs = [tiny, tiny];
    let mut mis = SampleAllocator::<2, F>::new(Config::new(Rule::MEq)).unwrap();
    assert_eq!(mis.record(0, F::ZERO, &pdfs), Ok(F::ZERO));
    // q = ½·tiny + ½·tiny = tiny exactly, so f/q = 1.
    assert_eq!(mis.record(1, tiny, &pdfs), Ok(F::ONE));
    assert_eq!(mis.learn(0, F::ZERO, &pdfs), Ok(()));
    assert_eq!(
        misalloc::one_sample_balance(&Mixture::<2, F>::equal(), 0, F::ZERO, &pdfs),
        Ok(F::ZERO)
    );
    let mut batch = Batch::<2, F>::new([1, 1]);
    assert_eq!(batch.record(0, F::ZERO, &pdfs), Ok(()));
    let estimate = mis.estimate().unwrap();
    assert_eq!((estimate.value, estimate.samples), (F::ONE / F::from_f64(2.0), 2));
    // A ratio that no float holds is still refused, as for a normal density.
    assert_eq!(mis.record(0, F::ONE, &pdfs), Err(Error::Overflow));
}

#[test]
fn subnormal_pdfs_are_accepted_on_every_path() {
    subnormal_pdfs::<f64>();
    subnormal_pdfs::<f32>();
}

/// `optimal_step` for a finite `μ` whose square overflows gives the step of the
/// same problem scaled down (`μ/s`, `G/s²`): the step is invariant to scaling
/// `f`. The two differ only by the roundings of the scaling and of the step's
/// few operations. (With `μ²` beyond the float range and `G` within it, `G`
/// is small beside `μ²`: the step then shrinks every weight alike.)
fn optimal_step_with_huge_mean<F: OracleFloat>(mu: F, scale: F) {
    let current = Mixture::<3, F>::from_weights([F::ONE, F::from_f64(2.0), F::from_f64(3.0)]).unwrap();
    let costs = [F::ONE; 3];
    let gradient = [0.5, 1.5, 1.0].map(F::from_f64);
    let huge = gradient.map(|g| g * scale * scale);
    assert!(!(mu * mu).is_finite() && huge.iter().all(|g| g.is_finite()));
    let stepped = optimal_step(&current, &huge, mu, &costs, F::ZERO).unwrap();
    let reference = optimal_step(&current, &gradient, mu / scale, &costs, F::ZERO).unwrap();
    for (a, b) in stepped.as_array().iter().zip(reference.as_array()) {
        assert_relative_eq!(a.into_f64(), b.into_f64(), max_relative = 64.0 * F::eps());
    }
}

#[test]
fn optimal_step_takes_a_mean_whose_square_overflows() {
    optimal_step_with_huge_mean::<f64>(1e155, 1e150);
    optimal_step_with_huge_mean::<f32>(2e19, 1e15);
    assert_eq!(
        optimal_step(&Mixture::<2>::equal(), &[0.0, 0.0], 1.0, &[1.0; 2], 0.0),
        Err(Error::NoInformation)
    );
}

/// A sample whose gradient term `(f/q)² p/q` overflows (`f/q` near its limit,
/// `q` tiny) is accepted under `misalloc::Strategy::Optimal` exactly as under every other
/// rule, and the next update still moves α.
fn optimal_accepts_what_every_rule_accepts<F: OracleFloat>(f: F, pdf: F) {
    let pdfs = [pdf, pdf];
    let mut by_rule = misalloc::Strategy::ALL.map(|rule| {
        SampleAllocator::<2, F>::new(Config::new(rule).with_warmup(misalloc::Warmup::new(2).unwrap())).unwrap()
    });
    for mis in &mut by_rule {
        for _ in 0..2 {
            for technique in 0..2 {
                assert_eq!(mis.record(technique, f, &pdfs), Ok(f / pdf), "{:?}", mis.config());
                assert_eq!(mis.learn(technique, f, &pdfs), Ok(()), "{:?}", mis.config());
            }
        }
    }
    let optimal = by_rule
        .iter_mut()
        .find(|m| m.config().strategy() == misalloc::Strategy::Optimal)
        .unwrap();
    assert_eq!(optimal.update(), Update::Updated);
    assert!(optimal.alpha().iter().all(|a| a.is_finite()));
}

#[test]
fn optimal_rule_accepts_samples_whose_gradient_term_overflows() {
    optimal_accepts_what_every_rule_accepts::<f64>(1e-10, 1e-160);
    optimal_accepts_what_every_rule_accepts::<f32>(1e-10, 1e-20);
}

#[test]
fn floor_is_checked_exactly_for_f32() {
    let above = 1.0f32 / 3.0; // 0.333333343…, above 1/3
    assert!(f64::from(above) > 1.0 / 3.0);
    let below = f32::from_bits(above.to_bits() - 1);
    assert_eq!(
        Config::<3, f32>::new(Rule::MEq).with_floor(above).validate(),
        Err(Error::InvalidFloor)
    );
    assert_eq!(Mixture::<3, f32>::equal().with_floor(above), Err(Error::InvalidFloor));
    assert_eq!(Config::<3, f32>::new(Rule::MEq).with_floor(below).validate(), Ok(()));
    let floored = Mixture::<3, f32>::equal().with_floor(below).unwrap();
    assert!(floored.as_array().iter().all(|&a| a >= below));
    // A power-of-two N has 1/N exact: that floor is valid in both types.
    assert_eq!(Config::<4, f32>::new(Rule::MEq).with_floor(0.25).validate(), Ok(()));
    assert_eq!(Config::<4>::new(Rule::MEq).with_floor(0.25).validate(), Ok(()));
}
