//! Strategy::Optimal's realised-variance measurement against its targets, shared by
//! the `optimal` example, the paper demonstration and the optimal tests:
//! realised `N·Var` at `N = 10⁴` samples, warm-up included, over seeded runs of
//! a SPEC example, of the adaptive one-sample estimator ([`measure`]) and of
//! the adaptive multi-sample balance estimator ([`measure_multi`]).

use super::spec::{self, Example};
use misalloc::{unit_interval, Config, RunningEstimate, SampleAllocator, Strategy};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// Samples per run.
pub const SAMPLES: usize = 10_000;
/// Samples between updates.
pub const UPDATE_EVERY: usize = 128;
/// The defensive floor of every run.
pub const FLOOR: f64 = 0.005;
/// Samples per batch of the multi-sample runs (an update after each).
pub const BATCH: u32 = 128;

/// Realised `N·Var` and mean cost per sample over `runs` seeded runs.
pub struct Measured {
    /// `N ×` the sample variance of the run estimates.
    pub n_var: f64,
    /// Its standard error, `N·√((m4 − s⁴)/R)`.
    pub n_var_se: f64,
    /// Mean cost per sample `C_T` (total cost of a run / N), averaged over runs.
    pub cost_per_sample: f64,
}

/// Runs `runs` adaptive one-sample runs of `example` under `rule` (seeds 0, 1, …).
pub fn measure(example: Example, rule: Strategy, costs: [f64; 3], runs: u64) -> Measured {
    measure_from(example, rule, costs, 0, runs)
}

/// [`measure`] with the seeds of runs `first, first + 1, …`: every rule sees
/// the same seeds, so rules are compared on the same random numbers.
pub fn measure_from(example: Example, rule: Strategy, costs: [f64; 3], first: u64, runs: u64) -> Measured {
    let mut estimates = Vec::with_capacity(runs as usize);
    let mut cost_total = 0.0;
    for seed in first..first + runs {
        let mut rng = XorShiftRng::seed_from_u64(0x6_0000 + seed);
        let config = Config::new(rule).with_costs(costs).with_floor(FLOOR);
        let mut mis = SampleAllocator::<3>::new(config).expect("valid config");
        let mut spent = 0.0;
        for step in 1..=SAMPLES {
            let i = mis.select_rng(&mut rng);
            let x = spec::sample(i, unit_interval(rng.next_u64()));
            mis.record(i, example.f(x), &spec::pdfs(x)).expect("valid sample");
            spent += costs[i];
            if step % UPDATE_EVERY == 0 {
                mis.update();
            }
        }
        estimates.push(mis.estimate().expect("has samples").value);
        cost_total += spent / SAMPLES as f64;
    }
    summarise(&estimates, cost_total)
}

/// Runs `runs` adaptive multi-sample runs (seeds `first, first + 1, …`): batches
/// of [`BATCH`] samples with counts from `plan_batch` (no minimum per
/// technique), every sample through `record_batch`, an `update` after each
/// batch, and the batch balance estimates (eq. 12) combined by
/// `RunningEstimate`. The state learns `misalloc::Strategy::Optimal`'s gradient from the
/// pooled batch, which stands in for draws from `q_α` (exact when the counts
/// are proportional to `α`; rounded to integers here).
pub fn measure_multi(example: Example, rule: Strategy, costs: [f64; 3], first: u64, runs: u64) -> Measured {
    let mut estimates = Vec::with_capacity(runs as usize);
    let mut cost_total = 0.0;
    let total = SAMPLES as u32;
    for seed in first..first + runs {
        let mut rng = XorShiftRng::seed_from_u64(0x7_0000 + seed);
        let config = Config::new(rule).with_costs(costs).with_floor(FLOOR);
        let mut mis = SampleAllocator::<3>::new(config).expect("valid config");
        let mut balance = RunningEstimate::new();
        let (mut n, mut spent) = (0u32, 0.0);
        while n < total {
            let budget = BATCH.min(total - n);
            let mut batch = mis.plan_batch(budget, 0);
            let planned = *batch.planned();
            for (i, &count) in planned.iter().enumerate() {
                for _ in 0..count {
                    let x = spec::sample(i, unit_interval(rng.next_u64()));
                    mis.record_batch(&mut batch, i, example.f(x), &spec::pdfs(x))
                        .expect("valid sample");
                }
                spent += f64::from(count) * costs[i];
            }
            balance.add(&batch.balance().expect("complete batch")).expect("finite");
            n += budget;
            mis.update();
        }
        estimates.push(balance.estimate().expect("has batches").value);
        cost_total += spent / f64::from(total);
    }
    summarise(&estimates, cost_total)
}

fn summarise(estimates: &[f64], cost_total: f64) -> Measured {
    let r = estimates.len() as f64;
    let mean = estimates.iter().sum::<f64>() / r;
    let var = estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (r - 1.0);
    let m4 = estimates.iter().map(|e| (e - mean).powi(4)).sum::<f64>() / r;
    let n = SAMPLES as f64;
    Measured {
        n_var: n * var,
        // m4 − s⁴ can come out negative for a handful of runs.
        n_var_se: n * ((m4 - var * var).max(0.0) / r).sqrt(),
        cost_per_sample: cost_total / r,
    }
}
