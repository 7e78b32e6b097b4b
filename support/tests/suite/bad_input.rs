//! One test per class of bad input (SPEC §2–§5): each asserts the exact
//! [`Error`] variant and that the state it was called on is unchanged, bit for
//! bit. Then the degenerate rule cases of SPEC §3. `docs/bad-input.md` maps
//! every class to its variant and its test here.

use misalloc::{
    allocate, cost_budget, one_sample_balance, sample_budget, Batch, Config, Error, Estimate, Mixture, Rule,
    RunningEstimate, RunningMoments, SampleAllocator, TechniqueMoments, Update, MAX_ABS,
};
use misalloc_support::oracle::{assert_same, assert_same_state};
use misalloc_support::spec::{self, Example};

/// A state that has learned from 60 samples of SPEC Example 1 and updated
/// once, so α is not the initial equal mixture and nothing is trivially zero.
fn warmed() -> SampleAllocator<3> {
    let mut mis = SampleAllocator::new(
        Config::new(Rule::MEq)
            .with_costs(spec::COSTS)
            .with_warmup(misalloc::Warmup::new(4).unwrap()),
    )
    .unwrap();
    for k in 0..60 {
        let t = k % 3;
        let x = spec::sample(t, (k as f64 + 0.5) / 60.0);
        mis.record(t, Example::One.f(x), &spec::pdfs(x)).unwrap();
    }
    assert_eq!(mis.update(), Update::Updated);
    assert_ne!(mis.alpha(), Mixture::<3>::equal().as_array());
    mis
}

/// A batch planned for two samples of each technique, one of each recorded.
fn half_batch() -> Batch<3> {
    let mut batch = Batch::new([2, 2, 2]);
    for t in 0..3 {
        let x = spec::sample(t, 0.5);
        batch.record(t, Example::One.f(x), &spec::pdfs(x)).unwrap();
    }
    batch
}

/// The sample `(technique, f, pdfs)` is refused with `expected` by every entry
/// point that checks samples (`record`, `learn`, `record_batch`,
/// `Batch::record`, `one_sample_balance`), and none of them changes anything.
fn assert_rejected(technique: usize, f: f64, pdfs: [f64; 3], expected: Error) {
    let mut mis = warmed();
    let before = mis.clone();
    assert_eq!(mis.record(technique, f, &pdfs), Err(expected), "record");
    assert_same_state(&before, &mis, "record");
    assert_eq!(mis.learn(technique, f, &pdfs), Err(expected), "learn");
    assert_same_state(&before, &mis, "learn");

    let mut batch = half_batch();
    let batch_before = batch.clone();
    assert_eq!(
        mis.record_batch(&mut batch, technique, f, &pdfs),
        Err(expected),
        "record_batch"
    );
    assert_same_state(&before, &mis, "record_batch");
    assert_same(&batch_before, &batch, "record_batch batch");
    assert_eq!(batch.record(technique, f, &pdfs), Err(expected), "Batch::record");
    assert_same(&batch_before, &batch, "Batch::record");

    assert_eq!(
        one_sample_balance(mis.mixture(), technique, f, &pdfs),
        Err(expected),
        "one_sample_balance"
    );
}

/// An ordinary point of SPEC's domain and its pdfs.
fn point() -> (f64, [f64; 3]) {
    let x = 2.0;
    (Example::One.f(x), spec::pdfs(x))
}

// ---------------------------------------------------------------------------
// Bad samples
// ---------------------------------------------------------------------------

#[test]
fn nan_f_is_non_finite_value() {
    let (_, p) = point();
    assert_rejected(0, f64::NAN, p, Error::NonFiniteValue);
}

#[test]
fn infinite_f_is_non_finite_value() {
    let (_, p) = point();
    assert_rejected(1, f64::INFINITY, p, Error::NonFiniteValue);
    assert_rejected(2, f64::NEG_INFINITY, p, Error::NonFiniteValue);
}

#[test]
fn nan_pdf_is_non_finite_pdf() {
    let (f, p) = point();
    // The drawing technique's own pdf, and another technique's.
    assert_rejected(0, f, [f64::NAN, p[1], p[2]], Error::NonFinitePdf { technique: 0 });
    assert_rejected(0, f, [p[0], p[1], f64::NAN], Error::NonFinitePdf { technique: 2 });
}

#[test]
fn infinite_pdf_is_non_finite_pdf() {
    let (f, p) = point();
    assert_rejected(1, f, [p[0], f64::INFINITY, p[2]], Error::NonFinitePdf { technique: 1 });
    assert_rejected(
        1,
        f,
        [f64::NEG_INFINITY, p[1], p[2]],
        Error::NonFinitePdf { technique: 0 },
    );
}

#[test]
fn negative_pdf_is_negative_pdf() {
    let (f, p) = point();
    assert_rejected(2, f, [p[0], p[1], -0.5], Error::NegativePdf { technique: 2 });
    assert_rejected(2, f, [p[0], -5e-324, p[2]], Error::NegativePdf { technique: 1 });
}

#[test]
fn negative_zero_pdf_is_a_zero_pdf_not_a_negative_one() {
    let (f, p) = point();
    assert_rejected(0, f, [-0.0, p[1], p[2]], Error::ZeroPdf { technique: 0 });
    let mut mis = warmed();
    assert!(mis.record(0, f, &[p[0], -0.0, p[2]]).is_ok());
}

#[test]
fn zero_pdf_of_the_drawing_technique_is_zero_pdf() {
    let (f, p) = point();
    assert_rejected(1, f, [p[0], 0.0, p[2]], Error::ZeroPdf { technique: 1 });
}

#[test]
fn zero_pdfs_of_other_techniques_are_accepted() {
    let (f, p) = point();
    let mut mis = warmed();
    let c = mis.record(1, f, &[0.0, p[1], 0.0]).unwrap();
    assert!(c.is_finite() && c > 0.0);
}

#[test]
fn all_zero_pdfs_is_all_pdfs_zero() {
    let (f, _) = point();
    assert_rejected(0, f, [0.0; 3], Error::AllPdfsZero);
    let mut one = SampleAllocator::<1>::new(Config::new(Rule::MEq)).unwrap();
    assert_eq!(one.record(0, 1.0, &[0.0]), Err(Error::AllPdfsZero));
    assert_eq!(one, SampleAllocator::new(Config::new(Rule::MEq)).unwrap());
}

#[test]
fn technique_out_of_range_is_technique_out_of_range() {
    let (f, p) = point();
    assert_rejected(3, f, p, Error::TechniqueOutOfRange { technique: 3, count: 3 });
    assert_rejected(
        usize::MAX,
        f,
        p,
        Error::TechniqueOutOfRange {
            technique: usize::MAX,
            count: 3,
        },
    );
    // The index is checked first, before the values.
    assert_rejected(
        7,
        f64::NAN,
        [f64::NAN; 3],
        Error::TechniqueOutOfRange { technique: 7, count: 3 },
    );
}

#[test]
fn f_whose_square_overflows_is_overflow() {
    let (_, p) = point();
    assert!((1e200f64 * 1e200).is_infinite());
    assert_rejected(0, 1e200, p, Error::Overflow);
    assert_rejected(0, -1e200, p, Error::Overflow);
}

#[test]
fn tiny_pdf_whose_ratio_squared_overflows_is_overflow() {
    // f / p = 1e210, whose square is infinite.
    assert_rejected(0, 1e10, [1e-200, 1e-200, 1e-200], Error::Overflow);
    // Only the drawing technique's pdf is tiny: f/S is ordinary, f/p_0 is not.
    assert_rejected(0, 1e10, [1e-200, 1.0, 1.0], Error::Overflow);
}

#[test]
fn pdfs_whose_sum_overflows_is_overflow() {
    assert_rejected(0, 1.0, [f64::MAX, f64::MAX, 1.0], Error::Overflow);
}

#[test]
fn subnormal_pdf_of_the_drawing_technique_is_overflow_never_infinity() {
    for pdf in [1e-310, 5e-324, f64::MIN_POSITIVE / 2.0] {
        assert!(pdf > 0.0 && pdf < f64::MIN_POSITIVE);
        for f in [1.0, 1e-10, -3.0] {
            assert_rejected(0, f, [pdf, 0.0, 0.0], Error::Overflow);
            assert_rejected(2, f, [1.0, 1.0, pdf], Error::Overflow);
        }
    }
    // A subnormal pdf of another technique is an ordinary zero-ish value.
    let (f, p) = point();
    let mut mis = warmed();
    let c = mis.record(0, f, &[p[0], 1e-310, 5e-324]).unwrap();
    assert!(c.is_finite());
    // Nothing non-finite anywhere afterwards.
    assert!(mis.alpha().iter().all(|a| a.is_finite()));
    for i in 0..3 {
        let m = mis.moments(i).unwrap();
        for x in [m.mu_eq, m.sigma_eq, m.m_eq, m.mu, m.second_moment, m.variance] {
            assert!(x.is_finite(), "{m:?}");
        }
    }
    let e = mis.estimate().unwrap();
    assert!(e.value.is_finite() && e.standard_error.is_finite());
}

#[test]
fn running_sum_of_squares_overflow_is_overflow() {
    // Each value is below MAX_ABS, but their squared deviations add up past
    // f64::MAX / 2: the sample that would overflow is refused.
    let mut mis = SampleAllocator::<1>::new(Config::new(Rule::MEq)).unwrap();
    // An ordinary first sample fixes the unit 2^0, relative to which the
    // limits apply.
    mis.record(0, 1.0, &[1.0]).unwrap();
    let big = 0.9 * MAX_ABS;
    let mut refused = None;
    for k in 0..1000 {
        let before = mis.clone();
        let f = if k % 2 == 0 { big } else { -big };
        match mis.record(0, f, &[1.0]) {
            Ok(c) => assert!(c.is_finite()),
            Err(e) => {
                assert_eq!(e, Error::Overflow);
                assert_same_state(&before, &mis, "overflowing record");
                refused = Some(k);
                break;
            }
        }
    }
    assert!(refused.is_some(), "the running sum never overflowed");
    let s = mis.technique(0).unwrap().own_stream();
    assert!(s.sum_sq_dev().is_finite() && s.mean_square().unwrap().is_finite());
}

#[test]
fn sample_of_a_technique_with_zero_weight_is_zero_mixture_density() {
    // Floor 0 and technique 2 only ever sees f = 0: M_eq,2 = 0, so α_2 = 0.
    let mut mis = SampleAllocator::<3>::new(
        Config::new(Rule::MEq)
            .with_floor(0.0)
            .with_warmup(misalloc::Warmup::new(2).unwrap()),
    )
    .unwrap();
    for k in 0..6 {
        let x = 1.0 + k as f64 / 8.0;
        mis.record(k % 2, x, &[1.0, x, 0.0]).unwrap();
        mis.record(2, 0.0, &[0.0, 0.0, 1.0]).unwrap();
    }
    assert_eq!(mis.update(), Update::Updated);
    assert_eq!(mis.alpha()[2], 0.0);
    let before = mis.clone();
    assert_eq!(mis.record(2, 1.0, &[0.0, 0.0, 1.0]), Err(Error::ZeroMixtureDensity));
    assert_same_state(&before, &mis, "record");
    assert_eq!(
        one_sample_balance(mis.mixture(), 2, 1.0, &[0.0, 0.0, 1.0]),
        Err(Error::ZeroMixtureDensity)
    );
    // Learning from it is fine: only the one-sample estimator is undefined.
    mis.learn(2, 1.0, &[0.0, 0.0, 1.0]).unwrap();
    assert_eq!(mis.samples()[2], before.samples()[2] + 1);
}

#[test]
fn negative_f_is_accepted() {
    let mut mis = warmed();
    let (f, p) = point();
    let c = mis.record(0, -f, &p).unwrap();
    assert!(c < 0.0 && c.is_finite());
    mis.learn(1, -f, &p).unwrap();
    let mut batch = half_batch();
    batch.record(2, -f, &p).unwrap();
    // A stream of negative values gives the same α as its mirror image.
    let run = |sign: f64| {
        let mut s =
            SampleAllocator::<3>::new(Config::new(Rule::MEq).with_warmup(misalloc::Warmup::new(2).unwrap())).unwrap();
        for k in 0..30 {
            let x = spec::sample(k % 3, (k as f64 + 0.5) / 30.0);
            s.record(k % 3, sign * Example::Two.f(x), &spec::pdfs(x)).unwrap();
        }
        assert_eq!(s.update(), Update::Updated);
        (*s.alpha(), s.estimate().unwrap().value)
    };
    let (plus, v_plus) = run(1.0);
    let (minus, v_minus) = run(-1.0);
    assert_eq!(plus.map(f64::to_bits), minus.map(f64::to_bits));
    assert_eq!(v_plus, -v_minus);
}

// ---------------------------------------------------------------------------
// Bad configurations, budgets, mixtures, moments
// ---------------------------------------------------------------------------

#[test]
fn invalid_costs_are_invalid_cost() {
    for bad in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let config = Config::<3>::new(Rule::MEq).with_costs([1.0, bad, 2.0]);
        assert_eq!(config.validate(), Err(Error::InvalidCost { technique: 1 }), "{bad}");
        assert_eq!(
            SampleAllocator::new(config).err(),
            Some(Error::InvalidCost { technique: 1 })
        );
        let m = Example::One.technique_moments();
        assert_eq!(
            allocate(Rule::MEq, &m, &[1.0, bad, 2.0], 0.0),
            Err(Error::InvalidCost { technique: 1 })
        );
        let mix = Mixture::<3>::equal();
        assert_eq!(
            cost_budget(&mix, &[bad, 1.0, 1.0], 10.0),
            Err(Error::InvalidCost { technique: 0 })
        );
    }
    // Costs are checked before the floor.
    let both = Config::<2>::new(Rule::MEq).with_costs([1.0, -1.0]).with_floor(f64::NAN);
    assert_eq!(both.validate(), Err(Error::InvalidCost { technique: 1 }));
}

#[test]
fn invalid_floors_are_invalid_floor() {
    // Two ulps above fl(1/3): 3 · floor rounds to 1 + 2^-52 > 1. (One ulp above,
    // 3 · floor = 1 + 2^-53 exactly, which rounds to 1: that floor is accepted.)
    let above_a_third = f64::from_bits((1.0f64 / 3.0).to_bits() + 2);
    for bad in [
        f64::NAN,
        -0.01,
        -5e-324,
        f64::NEG_INFINITY,
        f64::INFINITY,
        0.34,
        1.0,
        above_a_third,
    ] {
        let config = Config::<3>::new(Rule::SigmaEq).with_floor(bad);
        assert_eq!(config.validate(), Err(Error::InvalidFloor), "{bad}");
        assert_eq!(SampleAllocator::new(config).err(), Some(Error::InvalidFloor));
        let m = Example::One.technique_moments();
        assert_eq!(allocate(Rule::SigmaEq, &m, &[1.0; 3], bad), Err(Error::InvalidFloor));
        assert_eq!(Mixture::<3>::equal().with_floor(bad), Err(Error::InvalidFloor));
    }
    // The boundary N · floor = 1 is valid (every technique exactly on the floor), as is -0.0.
    for good in [1.0 / 3.0, 0.0, -0.0] {
        assert_eq!(Config::<3>::new(Rule::SigmaEq).with_floor(good).validate(), Ok(()));
    }
    let on_floor = allocate(Rule::MEq, &Example::One.technique_moments(), &[1.0; 3], 1.0 / 3.0).unwrap();
    assert_eq!(on_floor.as_array(), &[1.0 / 3.0; 3]);
}

#[test]
fn warmup_out_of_range_is_invalid_warmup() {
    // A warm-up is a type: an out-of-range count never reaches a configuration.
    for bad in [0, 1, 65_536, u64::MAX] {
        assert_eq!(misalloc::Warmup::try_from(bad), Err(Error::InvalidWarmup), "{bad}");
    }
    for bad in [0, 1] {
        assert_eq!(misalloc::Warmup::new(bad), Err(Error::InvalidWarmup));
    }
    assert_eq!(
        misalloc::Warmup::try_from(65_535).map(misalloc::Warmup::samples),
        Ok(65_535)
    );
    assert_eq!(
        Config::<3>::new(Rule::MEq)
            .with_warmup(misalloc::Warmup::new(2).unwrap())
            .validate(),
        Ok(())
    );
    assert_eq!(
        Config::<3>::new(Rule::MEq)
            .with_warmup(misalloc::Warmup::new(65_535).unwrap())
            .validate(),
        Ok(())
    );
}

#[test]
fn zero_half_life_is_invalid_half_life() {
    // A half-life is a type too: zero never reaches a memory.
    assert_eq!(misalloc::HalfLife::new(0), Err(Error::InvalidHalfLife));
    assert_eq!(misalloc::HalfLife::new(1).map(misalloc::HalfLife::samples), Ok(1));
    assert_eq!(misalloc::HalfLife::new(1).unwrap().retention::<f64>(), 0.5);
    assert_eq!(misalloc::HalfLife::new(u64::MAX).unwrap().retention::<f32>(), 1.0);
}

#[test]
fn invalid_cost_budgets_are_invalid_budget() {
    let mis = warmed();
    let mix = *mis.mixture();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, -5e-324] {
        assert_eq!(cost_budget(&mix, &spec::COSTS, bad), Err(Error::InvalidBudget), "{bad}");
        assert_eq!(mis.cost_budget(bad), Err(Error::InvalidBudget));
    }
    // Zero (of either sign) buys nothing.
    assert_eq!(cost_budget(&mix, &spec::COSTS, 0.0), Ok([0; 3]));
    assert_eq!(cost_budget(&mix, &spec::COSTS, -0.0), Ok([0; 3]));
}

#[test]
fn cost_budget_beyond_u32_counts_is_budget_too_large() {
    let mix = Mixture::<3>::equal();
    // 3 · 2^32 samples of unit cost: each count would be 2^32.
    assert_eq!(
        cost_budget(&mix, &[1.0; 3], 3.0 * 4_294_967_296.0),
        Err(Error::BudgetTooLarge)
    );
    assert_eq!(cost_budget(&mix, &[1.0; 3], f64::MAX), Err(Error::BudgetTooLarge));
    assert_eq!(cost_budget(&mix, &[1e-300; 3], 1.0), Err(Error::BudgetTooLarge));
    // Just below the limit is fine.
    let counts = cost_budget(&mix, &[1.0; 3], 3.0 * 4_294_967_000.0).unwrap();
    assert!(counts.iter().all(|&n| n >= 4_294_966_999));
}

#[test]
fn sample_budget_needs_no_error_for_any_budget() {
    // Every u32 budget is valid; a minimum the budget cannot give is ignored.
    let mix = Mixture::from_weights([0.7, 0.2, 0.1]).unwrap();
    assert_eq!(sample_budget(&mix, 0, 0), [0; 3]);
    assert_eq!(sample_budget(&mix, 0, 5), [0; 3]);
    assert_eq!(sample_budget(&mix, 10, 4), sample_budget(&mix, 10, 0));
    assert_eq!(sample_budget(&mix, 12, 4), [4; 3]);
    assert_eq!(
        sample_budget(&mix, u32::MAX, u32::MAX)
            .iter()
            .map(|&n| u64::from(n))
            .sum::<u64>(),
        u64::from(u32::MAX)
    );
}

#[test]
fn invalid_mixture_weights_are_invalid_mixture() {
    for bad in [
        [f64::NAN, 1.0],
        [-1.0, 1.0],
        [f64::INFINITY, 1.0],
        [0.0, 0.0],
        [-0.0, 0.0],
    ] {
        assert_eq!(Mixture::from_weights(bad), Err(Error::InvalidMixture), "{bad:?}");
    }
}

#[test]
fn nan_or_negative_moments_are_invalid_moments() {
    type Setter = fn(&mut TechniqueMoments, f64);
    let good = Example::One.technique_moments();
    let cases: [(Rule, Setter); 5] = [
        (Rule::InverseVariance, |m, x| m.variance = x),
        (Rule::SigmaEq, |m, x| m.sigma_eq = x),
        (Rule::MEq, |m, x| m.m_eq = x),
        (Rule::InverseSecondMoment, |m, x| m.second_moment = x),
        (Rule::MEqEfficient, |m, x| m.m_eq = x),
    ];
    for (rule, set) in cases {
        for bad in [f64::NAN, -1.0, -5e-324, f64::NEG_INFINITY] {
            let mut m = good;
            set(&mut m[1], bad);
            assert_eq!(
                allocate(rule, &m, &[1.0; 3], 0.01),
                Err(Error::InvalidMoments { technique: 1 }),
                "{rule:?} {bad}"
            );
            // Equal reads no moment at all.
            assert!(allocate(Rule::Equal, &m, &[1.0; 3], 0.01).is_ok());
        }
    }
    // MEqEfficient also needs a finite μ_eq; the closed-form MEq does not read it.
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut m = good;
        m[2].mu_eq = bad;
        assert_eq!(
            allocate(Rule::MEqEfficient, &m, &[1.0; 3], 0.0),
            Err(Error::InvalidMoments { technique: 2 })
        );
        assert!(allocate(Rule::MEq, &m, &[1.0; 3], 0.0).is_ok());
    }
}

// ---------------------------------------------------------------------------
// Estimator misuse
// ---------------------------------------------------------------------------

#[test]
fn sample_beyond_the_plan_is_batch_full() {
    let (f, p) = point();
    let mut batch = Batch::new([1, 0, 2]);
    batch.record(0, f, &p).unwrap();
    let before = batch.clone();
    assert_eq!(batch.record(0, f, &p), Err(Error::BatchFull { technique: 0 }));
    assert_eq!(batch.record(1, f, &p), Err(Error::BatchFull { technique: 1 }));
    assert_same(&before, &batch, "Batch::record");
    let mut mis = warmed();
    let mis_before = mis.clone();
    assert_eq!(
        mis.record_batch(&mut batch, 1, f, &p),
        Err(Error::BatchFull { technique: 1 })
    );
    assert_same_state(&mis_before, &mis, "record_batch");
    assert_same(&before, &batch, "record_batch");
}

#[test]
fn incomplete_batch_is_batch_incomplete() {
    let batch = half_batch();
    assert_eq!(batch.balance(), Err(Error::BatchIncomplete));
    // The equal-weight estimator needs only one sample per technique.
    assert!(batch.equal_weights().is_ok());
}

#[test]
fn technique_without_samples_is_missing_technique() {
    let (f, p) = point();
    let mut batch = Batch::new([1, 0, 1]);
    batch.record(0, f, &p).unwrap();
    batch.record(2, f, &p).unwrap();
    assert!(batch.balance().is_ok());
    assert_eq!(batch.equal_weights(), Err(Error::MissingTechnique { technique: 1 }));
    // An empty plan is complete but holds no sample.
    assert_eq!(Batch::<3>::new([0; 3]).balance(), Err(Error::InvalidEstimate));
}

#[test]
fn invalid_estimates_are_invalid_estimate() {
    let mut run = RunningEstimate::new();
    run.add(&Estimate {
        value: 1.0,
        standard_error: 0.1,
        samples: 10,
    })
    .unwrap();
    let before = run.clone();
    let ok = Estimate {
        value: 2.0,
        standard_error: 0.2,
        samples: 10,
    };
    for bad in [
        Estimate { value: f64::NAN, ..ok },
        Estimate {
            value: f64::INFINITY,
            ..ok
        },
        Estimate {
            standard_error: f64::NAN,
            ..ok
        },
        Estimate {
            standard_error: -0.1,
            ..ok
        },
        Estimate { samples: 0, ..ok },
    ] {
        assert_eq!(run.add(&bad), Err(Error::InvalidEstimate), "{bad:?}");
        assert_same(&before, &run, "RunningEstimate::add");
    }
    // An infinite standard error (too few samples to estimate one) is valid.
    run.add(&Estimate {
        standard_error: f64::INFINITY,
        ..ok
    })
    .unwrap();
    assert_eq!(run.estimate().unwrap().standard_error, f64::INFINITY);
}

#[test]
fn running_estimate_overflow_is_overflow() {
    let base = Estimate {
        value: 1.0,
        standard_error: 0.1,
        samples: 10,
    };
    let mut run = RunningEstimate::new();
    run.add(&base).unwrap();
    let before = run.clone();
    for bad in [
        // n · value overflows.
        Estimate { value: 1e308, ..base },
        // The sample count overflows.
        Estimate {
            samples: u64::MAX,
            ..base
        },
        // n² · se² overflows although se is finite.
        Estimate {
            standard_error: 1e160,
            ..base
        },
    ] {
        assert_eq!(run.add(&bad), Err(Error::Overflow), "{bad:?}");
        assert_same(&before, &run, "RunningEstimate::add");
    }
    // Two runs whose weighted variances are finite but sum past f64::MAX.
    let huge = Estimate {
        value: 1.0,
        standard_error: 1e154,
        samples: 1,
    };
    let (mut a, mut b) = (RunningEstimate::<f64>::new(), RunningEstimate::<f64>::new());
    a.add(&huge).unwrap();
    b.add(&huge).unwrap();
    assert!(a.estimate().unwrap().standard_error.is_finite());
    let a_before = a.clone();
    assert_eq!(a.merge(&b), Err(Error::Overflow));
    assert_same(&a_before, &a, "RunningEstimate::merge");
}

#[test]
fn running_moments_refuse_non_finite_and_huge_values() {
    let mut acc = RunningMoments::new();
    acc.push(1.0).unwrap();
    let before = acc.clone();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(acc.push(bad), Err(Error::NonFiniteValue));
        assert_same(&before, &acc, "push");
    }
    for bad in [2.0 * MAX_ABS, -f64::MAX, 1e300] {
        assert_eq!(acc.push(bad), Err(Error::Overflow));
        assert_same(&before, &acc, "push");
    }
    // Merging two accumulators whose combined deviations overflow.
    let (mut a, mut b) = (RunningMoments::new(), RunningMoments::new());
    for _ in 0..4 {
        a.push(MAX_ABS).unwrap();
        b.push(-MAX_ABS).unwrap();
    }
    let a_before = a.clone();
    assert_eq!(a.merge(&b), Err(Error::Overflow));
    assert_same(&a_before, &a, "merge");
}

#[test]
fn merge_that_overflows_is_overflow() {
    let config = Config::<2>::new(Rule::MEq);
    let (mut a, mut b) = (
        SampleAllocator::new(config).unwrap(),
        SampleAllocator::new(config).unwrap(),
    );
    // An ordinary first sample fixes the unit 2^0 on each side. Each side
    // alone is fine (then f/p_0 = ±MAX_ABS eight times: squared deviations
    // 8/9 MAX_ABS²); combined, δ² n_a n_b / n = (16/9 MAX_ABS)² · 81/18 ≈ 2^1023.8
    // exceeds f64::MAX / 2.
    for side in [&mut a, &mut b] {
        side.record(0, 1.0, &[1.0, 1.0]).unwrap();
        assert_eq!(side.scale_exponent(), Some(0));
    }
    for _ in 0..8 {
        a.record(0, MAX_ABS, &[1.0, 1.0]).unwrap();
        b.record(0, -MAX_ABS, &[1.0, 1.0]).unwrap();
    }
    let before = a.clone();
    assert_eq!(a.merge(&b), Err(Error::Overflow));
    assert_same_state(&before, &a, "merge");
}

// ---------------------------------------------------------------------------
// Degenerate rule cases (SPEC §3)
// ---------------------------------------------------------------------------

#[test]
fn warmup_keeps_equal_alpha_until_every_technique_has_k_samples() {
    let k = 5;
    let mut mis =
        SampleAllocator::<3>::new(Config::new(Rule::MEq).with_warmup(misalloc::Warmup::try_from(k).unwrap())).unwrap();
    let equal = Mixture::<3>::equal().as_array().map(f64::to_bits);
    let mut draw = 0;
    let mut feed = |mis: &mut SampleAllocator<3>, t: usize| {
        let x = spec::sample(t, (draw as f64 + 0.5) / 64.0);
        draw += 1;
        mis.record(t, Example::One.f(x), &spec::pdfs(x)).unwrap();
    };
    for _ in 0..k {
        feed(&mut mis, 0);
        feed(&mut mis, 1);
    }
    for _ in 0..k - 1 {
        feed(&mut mis, 2);
        assert_eq!(mis.update(), Update::WarmingUp);
        assert_eq!(mis.alpha().map(f64::to_bits), equal);
    }
    assert_eq!(mis.samples(), [k, k, k - 1]);
    feed(&mut mis, 2);
    assert_eq!(mis.update(), Update::Updated);
    assert_ne!(mis.alpha().map(f64::to_bits), equal);
}

/// Records samples whose ratio `G = f/p_t` is constant for the techniques in
/// `constant` and varies for the others.
fn zero_variance_state(rule: Rule, constant: &[usize], floor: f64) -> SampleAllocator<3> {
    let mut mis = SampleAllocator::<3>::new(
        Config::new(rule)
            .with_floor(floor)
            .with_warmup(misalloc::Warmup::new(2).unwrap()),
    )
    .unwrap();
    for k in 0..8 {
        // Powers of two, so 3·p/p is exactly 3.
        let p = 2f64.powi(k % 4 - 2);
        for t in 0..3 {
            let f = if constant.contains(&t) { 3.0 * p } else { 1.0 + k as f64 };
            let mut pdfs = [0.25; 3];
            pdfs[t] = p;
            mis.record(t, f, &pdfs).unwrap();
        }
    }
    mis
}

#[test]
fn zero_variance_technique_takes_all_mass_above_the_floor() {
    let floor = 0.05;
    // One zero-variance technique under 1/v: all of 1 − N·floor goes to it.
    let mut one = zero_variance_state(Rule::InverseVariance, &[1], floor);
    assert_eq!(one.moments(1).unwrap().variance, 0.0);
    assert_eq!(one.update(), Update::Updated);
    let expected = Mixture::from_weights([0.0, 1.0, 0.0])
        .unwrap()
        .with_floor(floor)
        .unwrap();
    assert_eq!(one.alpha().map(f64::to_bits), expected.as_array().map(f64::to_bits));
    // Two share it equally.
    let mut two = zero_variance_state(Rule::InverseVariance, &[0, 2], floor);
    assert_eq!(two.update(), Update::Updated);
    let expected = Mixture::from_weights([1.0, 0.0, 1.0])
        .unwrap()
        .with_floor(floor)
        .unwrap();
    assert_eq!(two.alpha().map(f64::to_bits), expected.as_array().map(f64::to_bits));
    assert_eq!(two.alpha()[0], two.alpha()[2]);
    // The pure function agrees: v = 0 is an infinite weight.
    let mut m = Example::One.technique_moments();
    m[0].variance = 0.0;
    m[1].variance = 0.0;
    let alpha = allocate(Rule::InverseVariance, &m, &spec::COSTS, 0.0).unwrap();
    assert_eq!(alpha.as_array(), &[0.5, 0.5, 0.0]);
}

#[test]
fn all_weights_zero_keeps_alpha() {
    // f ≡ 0 so far: M_eq = σ_eq = 0 for every technique.
    for rule in [Rule::MEq, Rule::SigmaEq, Rule::MEqEfficient] {
        let mut mis =
            SampleAllocator::<3>::new(Config::new(rule).with_warmup(misalloc::Warmup::new(2).unwrap())).unwrap();
        for k in 0..9 {
            let x = spec::sample(k % 3, (k as f64 + 0.5) / 9.0);
            mis.record(k % 3, 0.0, &spec::pdfs(x)).unwrap();
        }
        let before = mis.clone();
        assert_eq!(mis.update(), Update::NoInformation, "{rule:?}");
        assert_same_state(&before, &mis, "update with no information");
        let m = [
            mis.moments(0).unwrap(),
            mis.moments(1).unwrap(),
            mis.moments(2).unwrap(),
        ];
        assert_eq!(allocate(rule, &m, &[1.0; 3], 0.0), Err(Error::NoInformation));
    }
    // SigmaEq has no information either when each technique's f/S is constant.
    let mut informative = zero_variance_state(Rule::SigmaEq, &[], 0.0);
    let mut mis =
        SampleAllocator::<3>::new(Config::new(Rule::SigmaEq).with_warmup(misalloc::Warmup::new(2).unwrap())).unwrap();
    for k in 0..6 {
        mis.record(k % 3, 2.0, &[1.0; 3]).unwrap();
    }
    let before = mis.clone();
    assert_eq!(mis.update(), Update::NoInformation);
    assert_same_state(&before, &mis, "SigmaEq with σ_eq = 0");
    // With information, the same rule moves α.
    assert_eq!(informative.update(), Update::Updated);
}

#[test]
fn zero_integrand_under_inverse_rules_is_an_infinite_weight_for_all() {
    // Under 1/v and 1/m², f ≡ 0 gives v = m² = 0, i.e. every weight +∞ (the
    // zero-variance case): the mass above the floor is shared equally.
    for rule in [Rule::InverseVariance, Rule::InverseSecondMoment] {
        let mut mis = SampleAllocator::<3>::new(
            Config::new(rule)
                .with_costs(spec::COSTS)
                .with_warmup(misalloc::Warmup::new(2).unwrap()),
        )
        .unwrap();
        for k in 0..6 {
            mis.record(k % 3, 0.0, &[1.0; 3]).unwrap();
        }
        assert_eq!(mis.update(), Update::Updated);
        assert_eq!(
            mis.alpha(),
            Mixture::<3>::equal().with_floor(0.1 / 3.0).unwrap().as_array()
        );
    }
}

/// `f = 1[x < ½]` on `[0, 1]` with `p_1 = 1` and `p_2 = 2·1[x ≥ ½]`: technique 2
/// never sees `f ≠ 0`, so `v_2 = m²_2 = 0`, and 1/v and 1/m² give it an
/// infinite weight: α settles at (floor, 1 − floor), leaving the whole of `f`
/// to the floor's share of technique 1. MEq, which weighs `M_eq` (zero for
/// technique 2), does the opposite. What the docs of
/// `Rule::InverseSecondMoment` say about biased techniques.
#[test]
fn inverse_rules_favour_a_technique_that_misses_the_support_of_f() {
    use rand_core::{Rng, SeedableRng};
    let floor = 0.05;
    let run = |rule: Rule| {
        let mut mis = SampleAllocator::<2>::new(Config::new(rule).with_floor(floor)).unwrap();
        let mut rng = rand_xorshift::XorShiftRng::seed_from_u64(11);
        for step in 1..=4096 {
            let i = mis.select_rng(&mut rng);
            let u = misalloc::unit_interval(rng.next_u64());
            let x = if i == 0 { u } else { 0.5 + 0.5 * u };
            let f = if x < 0.5 { 1.0 } else { 0.0 };
            let p2 = if x >= 0.5 { 2.0 } else { 0.0 };
            mis.record(i, f, &[1.0, p2]).unwrap();
            if step % 256 == 0 {
                mis.update();
            }
        }
        *mis.alpha()
    };
    for rule in [Rule::InverseVariance, Rule::InverseSecondMoment] {
        assert_eq!(run(rule), [floor, floor + (1.0 - 2.0 * floor)], "{rule:?}");
    }
    assert_eq!(run(Rule::MEq), [floor + (1.0 - 2.0 * floor), floor]);
}

#[test]
fn freeze_keeps_alpha() {
    let mut mis = warmed();
    let alpha = mis.alpha().map(f64::to_bits);
    mis.freeze();
    for k in 0..30 {
        let t = k % 3;
        let x = spec::sample(t, (k as f64 + 0.25) / 30.0);
        // A different integrand: left alone, the rule would move α.
        mis.record(t, Example::Three.f(x), &spec::pdfs(x)).unwrap();
    }
    let before = mis.clone();
    assert_eq!(mis.update(), Update::Frozen);
    assert_same_state(&before, &mis, "frozen update");
    assert_eq!(mis.alpha().map(f64::to_bits), alpha);
    mis.unfreeze();
    assert_eq!(mis.update(), Update::Updated);
    assert_ne!(mis.alpha().map(f64::to_bits), alpha);
}

#[test]
fn non_finite_or_negative_statistic_never_reaches_alpha() {
    // +∞ second moment and variance (SPEC Example 3): zero weight, technique 3 on the floor.
    let m = Example::Three.technique_moments();
    for rule in [Rule::InverseVariance, Rule::InverseSecondMoment] {
        let alpha = allocate(rule, &m, &[1.0; 3], 0.02).unwrap();
        assert_eq!(alpha.as_array()[2], 0.02, "{rule:?}");
        assert!(alpha.as_array().iter().all(|a| a.is_finite()));
    }
    // +∞ M_eq: an infinite weight, all the mass above the floor.
    let mut inf = Example::One.technique_moments();
    inf[0].m_eq = f64::INFINITY;
    for rule in [Rule::MEq, Rule::MEqEfficient] {
        assert_eq!(
            allocate(rule, &inf, &[1.0; 3], 0.0).unwrap().as_array(),
            &[1.0, 0.0, 0.0],
            "{rule:?}"
        );
    }
    // NaN and negative statistics are refused, never normalised into α.
    for bad in [f64::NAN, -1.0] {
        let mut m = Example::One.technique_moments();
        m[0].sigma_eq = bad;
        assert_eq!(
            allocate(Rule::SigmaEq, &m, &[1.0; 3], 0.0),
            Err(Error::InvalidMoments { technique: 0 })
        );
    }
    // The online estimate of m²_3 in Example 3 grows without bound; α stays valid.
    let mut mis = SampleAllocator::<3>::new(Config::new(Rule::InverseSecondMoment).with_floor(0.01)).unwrap();
    for k in 0..3000 {
        let t = k % 3;
        // u close to 1 draws x close to π, where p_3 → 0 and f/p_3 is huge.
        let u = 1.0 - (k as f64 + 1.0).powi(-3);
        let x = spec::sample(t, u);
        if mis.record(t, Example::Three.f(x), &spec::pdfs(x)).is_ok() && k % 100 == 99 {
            mis.update();
            let alpha = mis.alpha();
            assert!(alpha.iter().all(|a| a.is_finite() && *a >= 0.01));
            assert!((alpha.iter().sum::<f64>() - 1.0).abs() <= 12.0 * f64::EPSILON);
        }
    }
    assert!(mis.moments(2).unwrap().second_moment > mis.moments(0).unwrap().second_moment);
}
