//! The adaptive estimators are unbiased: every rule, with and without costs, on
//! every SPEC example, the mean over `RUNS` independent seeded runs is the exact
//! `μ` (quadrature) within 4 standard errors of that mean.
//!
//! Why they should be: in the one-sample model each contribution `f/q_α` is
//! drawn with the α of its moment, which depends only on earlier samples, so
//! its conditional mean is `μ` and so is the mean of all contributions. In the
//! multi-sample model each batch is planned from the α of its moment, so each
//! batch estimate is conditionally unbiased, and `RunningEstimate` weights them
//! by their sample counts, which are the fixed budget `BATCH` here (a weight
//! that depended on the batch's own samples could bias the combination).
//!
//! Separate runs check that the reported standard errors stay honest under
//! adaptation (the fixed-α case is in the `variance` module).
//!
//! Fixed-α unbiasedness of the three estimators is checked in the `variance` module
//! on the runs that also measure their variance.

use misalloc::{Config, Estimate, Rule, RunningEstimate, SampleAllocator};
use misalloc_support::spec::{self, Example};
use misalloc_support::stats::{self, assert_within, Summary};
use std::sync::OnceLock;

/// Independent runs per configuration. The SE of the mean is then
/// `√(V1 / (SAMPLES · RUNS))`, ~0.1 % of μ: a bias of 0.4 % would fail.
///
/// With these seeds the largest deviation is Example 2, `M_eq/√c`, batches:
/// −3.7 SE (balance) and −3.9 SE (equal weights, same samples). Rerun with 3000
/// runs from the same seed family it is −1.25 SE, with 2400 runs from other
/// seeds within ±1.8 SE: a fluctuation, kept as it fell, not reseeded away.
const RUNS: u64 = 300;
/// Samples per run.
const SAMPLES: u32 = 1000;
/// One-sample model: `update()` every this many samples.
const UPDATE_EVERY: u32 = 50;
/// Multi-sample model: batches of this many samples, `SAMPLES / BATCH` per run,
/// with an `update()` after each.
const BATCH: u32 = 100;
/// Defensive floor: keeps every technique sampled, so the one-sample estimator
/// is defined (q_α > 0) and Example 3 keeps a finite variance.
const FLOOR: f64 = 0.02;
/// Every bound is 4 standard errors.
const K: f64 = 4.0;

/// A configuration under test: rule, whether SPEC's costs are used, and after
/// how many samples adaptation is frozen (if ever).
#[derive(Clone, Copy, Debug)]
struct Setting {
    rule: misalloc::Strategy,
    costs: bool,
    freeze_after: Option<u32>,
}

impl Setting {
    fn config(&self) -> Config<3> {
        let config = Config::new(self.rule).with_floor(FLOOR);
        if self.costs {
            config.with_costs(spec::COSTS)
        } else {
            config
        }
    }

    fn allocator(&self) -> SampleAllocator<3> {
        SampleAllocator::new(self.config()).unwrap()
    }

    /// Freezes `mis` once `done` samples are in, if this setting says so.
    fn maybe_freeze(&self, mis: &mut SampleAllocator<3>, done: u32) {
        if self.freeze_after.is_some_and(|at| done >= at) {
            mis.freeze();
        }
    }
}

fn settings() -> Vec<Setting> {
    let mut all = Vec::new();
    for rule in misalloc::Strategy::ALL {
        for costs in [false, true] {
            // With equal weights the costs change nothing.
            if rule != Rule::Equal.into() || !costs {
                all.push(Setting {
                    rule,
                    costs,
                    freeze_after: None,
                });
            }
        }
    }
    // Adaptation frozen half-way.
    all.push(Setting {
        rule: Rule::MEq.into(),
        costs: true,
        freeze_after: Some(SAMPLES / 2),
    });
    all
}

/// One-sample balance heuristic, α updated every `UPDATE_EVERY` samples.
fn one_sample_run(example: Example, setting: Setting, seed: u64) -> Estimate {
    let mut rng = stats::rng(seed);
    let mut mis = setting.allocator();
    for step in 1..=SAMPLES {
        let i = mis.select_rng(&mut rng);
        let (f, p) = stats::draw(example, i, &mut rng);
        mis.record(i, f, &p).unwrap();
        if step % UPDATE_EVERY == 0 {
            setting.maybe_freeze(&mut mis, step);
            mis.update();
        }
    }
    mis.estimate().unwrap()
}

/// Adaptive batches, each planned from the current α, combined by
/// `RunningEstimate`; returns (balance heuristic, equal weights).
fn batch_run(example: Example, setting: Setting, seed: u64) -> (Estimate, Estimate) {
    let mut rng = stats::rng(seed);
    let mut mis = setting.allocator();
    let (mut balance, mut equal) = (RunningEstimate::new(), RunningEstimate::new());
    for t in 1..=SAMPLES / BATCH {
        let mut batch = mis.plan_batch(BATCH, 2);
        let counts = *batch.planned();
        for (i, &n) in counts.iter().enumerate() {
            for _ in 0..n {
                let (f, p) = stats::draw(example, i, &mut rng);
                mis.record_batch(&mut batch, i, f, &p).unwrap();
            }
        }
        balance.add(&batch.balance().unwrap()).unwrap();
        equal.add(&batch.equal_weights().unwrap()).unwrap();
        setting.maybe_freeze(&mut mis, t * BATCH);
        mis.update();
    }
    assert_eq!(balance.batches(), u64::from(SAMPLES / BATCH));
    (balance.estimate().unwrap(), equal.estimate().unwrap())
}

const ESTIMATORS: [&str; 3] = ["one-sample balance", "batches, balance", "batches, equal weights"];

struct Runs {
    example: Example,
    setting: Setting,
    estimates: [Vec<Estimate>; 3],
}

fn runs() -> &'static [Runs] {
    static CELL: OnceLock<Vec<Runs>> = OnceLock::new();
    CELL.get_or_init(|| {
        let mut all = Vec::new();
        for (e, example) in Example::ALL.into_iter().enumerate() {
            for (s, setting) in settings().into_iter().enumerate() {
                let seed = ((e as u64) << 40) | ((s as u64) << 20);
                let mut estimates: [Vec<Estimate>; 3] = Default::default();
                for r in 0..RUNS {
                    estimates[0].push(one_sample_run(example, setting, seed + 2 * r));
                    let (balance, equal) = batch_run(example, setting, seed + 2 * r + 1);
                    estimates[1].push(balance);
                    estimates[2].push(equal);
                }
                all.push(Runs {
                    example,
                    setting,
                    estimates,
                });
            }
        }
        all
    })
}

#[test]
fn adaptive_estimators_are_unbiased() {
    for runs in runs() {
        let mu = stats::exact_mu(runs.example);
        for (name, estimates) in ESTIMATORS.iter().zip(&runs.estimates) {
            let s = Summary::of(&estimates.iter().map(|e| e.value).collect::<Vec<_>>());
            let what = format!("{:?} {:?} {name}", runs.example, runs.setting);
            println!(
                "{what:>100}: mean {:.5} vs μ {mu:.5}, z = {:+.2}",
                s.mean,
                (s.mean - mu) / s.se_mean()
            );
            // SE of the mean of independent run estimates: sd/√R.
            assert_within(s.mean, mu, s.se_mean(), K, &what);
        }
    }
}

/// Runs for the error-bar check: a sample variance needs more runs than a mean
/// for its 4-SE bound to mean what it says (see `Summary::se_var_at`), so a few
/// settings get this many.
const HONEST_RUNS: u64 = 2000;

#[test]
fn adaptive_standard_errors_are_honest() {
    // Under adaptation the errors of successive contributions (or batches) are
    // martingale differences: uncorrelated, each of conditional mean 0. Then
    // E[s²/n] = Var(mean) still holds exactly for the one-sample estimate, and
    // for batches of fixed size E[Σ n_t² s_t²] / (Σ n_t)² = Var(combination),
    // each s_t² being conditionally unbiased given the counts of its batch. So
    // the mean reported SE² over runs must be the realised variance of the runs.
    let settings = [
        (Example::One, Rule::MEqEfficient, true),
        (Example::Two, Rule::SigmaEq, false),
        (Example::Three, Rule::InverseSecondMoment, false),
    ];
    for (n, (example, rule, costs)) in settings.into_iter().enumerate() {
        let setting = Setting {
            rule: rule.into(),
            costs,
            freeze_after: None,
        };
        let seed = (7 << 40) | ((n as u64) << 24);
        let mut estimates: [Vec<Estimate>; 3] = Default::default();
        for r in 0..HONEST_RUNS {
            estimates[0].push(one_sample_run(example, setting, seed + 2 * r));
            let (balance, equal) = batch_run(example, setting, seed + 2 * r + 1);
            estimates[1].push(balance);
            estimates[2].push(equal);
        }
        for (name, estimates) in ESTIMATORS.iter().zip(&estimates) {
            let what = format!("{example:?} {setting:?} {name}");
            let (ratio, z) = stats::assert_honest_errors(estimates, K, &what);
            println!("{what:>100}: mean SE² / Var = {ratio:.4}, z = {z:+.2}");
        }
    }
}
