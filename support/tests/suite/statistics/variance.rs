//! The non-adaptive estimators at a fixed α: the one-sample balance heuristic
//! (eq. 27), the multi-sample balance heuristic (eq. 12) and the multi-sample
//! equal-weight estimator (eq. 19).
//!
//! For each case, `RUNS` independent seeded runs of `SAMPLES` samples each give
//! `RUNS` estimates with their reported standard errors. Three properties are
//! checked on them, each within 4 standard errors of its own Monte Carlo error:
//!
//! * unbiasedness: the mean estimate is the exact `μ` (quadrature);
//! * variance: `N · Var(estimate)` is the exact `V1` of SPEC §4 at the α (or
//!   the integer counts) actually used, by quadrature;
//! * honest error bars: the mean reported `standard_error²` is the realised
//!   variance of the estimates.

use misalloc::{
    allocate, one_sample_balance, sample_budget, select_rng, Batch, Config, Estimate, Mixture, Rule, RunningMoments,
    SampleAllocator, Update,
};
use misalloc_support::spec::{self, Example};
use misalloc_support::stats::{self, assert_within, Summary};
use std::sync::OnceLock;

/// Independent runs per case and estimator. The relative standard error of a
/// sample variance of near-normal estimates is `√(2/R)` = 1.6 %, so 4 SE is
/// ~6 %: enough to tell apart the three estimators' V1 in Example 3 (8.7, 7.1,
/// 10.7 under M_eq), not enough to see the 3 % between V1one and V1mb in Example 1.
const RUNS: usize = 8000;
/// Samples per run (the budget `N` of each batch). V1 = N · Var is independent
/// of `N`; 120 is small enough to be cheap and large enough that the rarest
/// technique (α = 0.065) gets 8 samples, so every per-technique variance exists.
const SAMPLES: u32 = 120;
/// At least two samples of every technique per batch, so that its standard
/// error (a sum of per-technique variances) is defined.
const MIN_PER_TECHNIQUE: u32 = 2;
/// Every bound is 4 standard errors (two-sided normal tail 6.3e-5 each).
const K: f64 = 4.0;

/// Where the fixed α comes from.
#[derive(Clone)]
#[allow(clippy::large_enum_variant)] // a test-only value type; its size is irrelevant here
enum Source {
    /// A `SampleAllocator` that is never updated (α stays equal) or is frozen:
    /// exercises `select_rng`, `record`, `estimate`, `plan_batch`, `record_batch`.
    Allocator(SampleAllocator<3>),
    /// A mixture from `allocate` on SPEC's exact moments: exercises the free
    /// functions `select_rng`, `one_sample_balance`, `sample_budget`, `Batch`.
    Mixture(Mixture<3>),
}

impl Source {
    fn alpha(&self) -> [f64; 3] {
        match self {
            Source::Allocator(mis) => *mis.alpha(),
            Source::Mixture(m) => *m.as_array(),
        }
    }

    /// The counts of a batch of `SAMPLES`.
    fn counts(&self) -> [u32; 3] {
        match self {
            Source::Allocator(mis) => mis.sample_budget(SAMPLES, MIN_PER_TECHNIQUE),
            Source::Mixture(m) => sample_budget(m, SAMPLES, MIN_PER_TECHNIQUE),
        }
    }
}

struct Case {
    name: String,
    example: Example,
    source: Source,
    /// SPEC's printed (V1one, V1mb, V1ew) for the row, for the log only.
    spec_v1: Option<[f64; 3]>,
    seed: u64,
}

/// The run estimates of one case: one-sample, multi-sample balance, equal weights.
struct CaseRuns {
    case: Case,
    counts: [u32; 3],
    estimates: [Vec<Estimate>; 3],
}

const ESTIMATORS: [&str; 3] = ["one-sample balance", "multi-sample balance", "equal weights"];

fn one_sample_run(case: &Case, seed: u64) -> Estimate {
    let mut rng = stats::rng(seed);
    match case.source.clone() {
        Source::Allocator(start) => {
            let mut mis = start.clone();
            for step in 1..=SAMPLES {
                let i = mis.select_rng(&mut rng);
                let (f, p) = stats::draw(case.example, i, &mut rng);
                mis.record(i, f, &p).unwrap();
                if mis.is_frozen() && step % 16 == 0 {
                    // A frozen state keeps α whatever it learns.
                    assert_eq!(mis.update(), Update::Frozen);
                    assert_eq!(mis.alpha(), start.alpha());
                }
            }
            mis.estimate().unwrap()
        }
        Source::Mixture(m) => {
            let mut sum = RunningMoments::new();
            for _ in 0..SAMPLES {
                let i = select_rng(&m, &mut rng);
                let (f, p) = stats::draw(case.example, i, &mut rng);
                sum.push(one_sample_balance(&m, i, f, &p).unwrap()).unwrap();
            }
            Estimate {
                value: sum.mean(),
                standard_error: sum.standard_error().unwrap(),
                samples: sum.count(),
            }
        }
    }
}

/// One batch of `SAMPLES` samples; returns (balance, equal weights).
fn batch_run(case: &Case, seed: u64) -> (Estimate, Estimate) {
    let mut rng = stats::rng(seed);
    let (mut batch, mut mis) = match case.source.clone() {
        Source::Allocator(mis) => (mis.plan_batch(SAMPLES, MIN_PER_TECHNIQUE), Some(mis)),
        Source::Mixture(m) => (Batch::new(sample_budget(&m, SAMPLES, MIN_PER_TECHNIQUE)), None),
    };
    let counts = *batch.planned();
    for (i, &n) in counts.iter().enumerate() {
        for _ in 0..n {
            let (f, p) = stats::draw(case.example, i, &mut rng);
            match mis.as_mut() {
                Some(mis) => mis.record_batch(&mut batch, i, f, &p).unwrap(),
                None => batch.record(i, f, &p).unwrap(),
            }
        }
    }
    (batch.balance().unwrap(), batch.equal_weights().unwrap())
}

fn cases() -> Vec<Case> {
    let row = |example: Example, rule: Rule, with_costs: bool| {
        let r = spec::table()
            .into_iter()
            .find(|r| r.example == example && r.rule == rule && r.with_costs == with_costs)
            .unwrap();
        [r.v1_one, r.v1_mb, r.v1_ew]
    };
    let from_rule = |example: Example, rule: Rule, costs: [f64; 3]| {
        Source::Mixture(allocate(rule, &example.technique_moments(), &costs, 0.0).unwrap())
    };
    // A state that learned 1000 samples of each technique (Example 1), updated
    // once under 1/m² and froze: its α is some fixed point near SPEC's row.
    let frozen = {
        let mut mis = SampleAllocator::<3>::new(Config::new(Rule::InverseSecondMoment).with_floor(0.01)).unwrap();
        let mut rng = stats::rng(77);
        for k in 0..3 {
            for _ in 0..1000 {
                let (f, p) = stats::draw(Example::One, k, &mut rng);
                mis.learn(k, f, &p).unwrap();
            }
        }
        assert_eq!(mis.update(), Update::Updated);
        mis.freeze();
        mis
    };
    let fresh = SampleAllocator::<3>::new(Config::new(Rule::MEq)).unwrap();
    vec![
        Case {
            name: "Example 3, Equal (allocator never updated)".into(),
            example: Example::Three,
            source: Source::Allocator(fresh),
            spec_v1: Some(row(Example::Three, Rule::Equal, false)),
            seed: 1 << 20,
        },
        Case {
            name: "Example 1, M_eq".into(),
            example: Example::One,
            source: from_rule(Example::One, Rule::MEq, [1.0; 3]),
            spec_v1: Some(row(Example::One, Rule::MEq, false)),
            seed: 2 << 20,
        },
        Case {
            name: "Example 2, 1/(c v)".into(),
            example: Example::Two,
            source: from_rule(Example::Two, Rule::InverseVariance, spec::COSTS),
            spec_v1: Some(row(Example::Two, Rule::InverseVariance, true)),
            seed: 3 << 20,
        },
        Case {
            name: "Example 3, M_eq".into(),
            example: Example::Three,
            source: from_rule(Example::Three, Rule::MEq, [1.0; 3]),
            spec_v1: Some(row(Example::Three, Rule::MEq, false)),
            seed: 4 << 20,
        },
        Case {
            name: "Example 1, 1/m² learned then frozen".into(),
            example: Example::One,
            source: Source::Allocator(frozen),
            spec_v1: None,
            seed: 5 << 20,
        },
    ]
}

fn runs() -> &'static [CaseRuns] {
    static RUNS_CELL: OnceLock<Vec<CaseRuns>> = OnceLock::new();
    RUNS_CELL.get_or_init(|| {
        cases()
            .into_iter()
            .map(|case| {
                let mut estimates: [Vec<Estimate>; 3] = Default::default();
                for r in 0..RUNS as u64 {
                    estimates[0].push(one_sample_run(&case, case.seed + 2 * r));
                    let (balance, equal) = batch_run(&case, case.seed + 2 * r + 1);
                    estimates[1].push(balance);
                    estimates[2].push(equal);
                }
                CaseRuns {
                    counts: case.source.counts(),
                    case,
                    estimates,
                }
            })
            .collect()
    })
}

fn values(estimates: &[Estimate]) -> Vec<f64> {
    estimates.iter().map(|e| e.value).collect()
}

#[test]
fn fixed_alpha_estimators_are_unbiased() {
    for runs in runs() {
        let mu = stats::exact_mu(runs.case.example);
        for (name, estimates) in ESTIMATORS.iter().zip(&runs.estimates) {
            let s = Summary::of(&values(estimates));
            println!(
                "{:>42} {name:>22}: mean {:.5} vs μ {mu:.5}, z = {:+.2}",
                runs.case.name,
                s.mean,
                (s.mean - mu) / s.se_mean()
            );
            // SE of the mean of R independent run estimates: sd/√R.
            assert_within(s.mean, mu, s.se_mean(), K, &format!("{} {name} mean", runs.case.name));
        }
    }
}

#[test]
fn fixed_alpha_variances_match_the_exact_v1() {
    for runs in runs() {
        let alpha = runs.case.source.alpha();
        // The batches hold integer counts N_i, whose exact variance is V1 at
        // β = N_i / N, not at α; the one-sample model draws from α itself.
        // This matters: in Example 3 under M_eq, V1mb is 7.053 at α but 7.343
        // at the counts (41, 44, 35) of N = 120 (and 7.068 at N = 1200).
        // (Each quadrature is accurate to ~1e-12, far below any SE here.)
        let n = f64::from(SAMPLES);
        let beta = runs.counts.map(|c| f64::from(c) / n);
        let exact = [
            spec::v1_one_sample(runs.case.example, &alpha),
            spec::v1_multi_balance(runs.case.example, &beta),
            spec::v1_equal_weights(runs.case.example, &beta),
        ];
        for (e, (name, estimates)) in ESTIMATORS.iter().zip(&runs.estimates).enumerate() {
            let s = Summary::of(&values(estimates));
            // V1 = N · Var(estimate). The SE of a sample variance of R values
            // is √((μ4 − σ⁴)/R) = σ²·√((κ − 1)/R); it is taken at the exact
            // σ² = V1/N with the sample kurtosis κ̂ (see `Summary::se_var_at`).
            let (v1, se) = (n * s.var, n * s.se_var_at(exact[e] / n));
            println!(
                "{:>42} {name:>22}: N·Var {v1:.4} ± {se:.4} vs V1 {:.4} (SPEC at α: {:?}), z = {:+.2}",
                runs.case.name,
                exact[e],
                runs.case.spec_v1.map(|v| v[e]),
                (v1 - exact[e]) / se
            );
            assert_within(v1, exact[e], se, K, &format!("{} {name} V1", runs.case.name));
        }
    }
}

#[test]
fn fixed_alpha_standard_errors_are_honest() {
    for runs in runs() {
        for (name, estimates) in ESTIMATORS.iter().zip(&runs.estimates) {
            // Each reported SE² is an unbiased estimate of the variance of its
            // estimate: s²/n for the one-sample mean, Σ s_i²/N_i for a batch
            // (exact for fixed counts). So its mean over the runs must be the
            // realised variance of the run estimates.
            let what = format!("{} {name} SE²", runs.case.name);
            let (ratio, z) = stats::assert_honest_errors(estimates, K, &what);
            println!("{what:>64}: mean SE² / Var = {ratio:.4}, z = {z:+.2}");
        }
    }
}
