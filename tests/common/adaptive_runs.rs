//! Issue 6's measurement, shared by `examples/optimal.rs` and `tests/optimal.rs`:
//! realised `N·Var` of the adaptive one-sample estimator at `N = 10⁴` samples,
//! warm-up included, over seeded runs of a SPEC example.

#![allow(dead_code)]

use super::spec::{self, Example};
use misalloc::{unit_interval, Config, Rule, SampleAllocator};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// Samples per run.
pub const SAMPLES: usize = 10_000;
/// Samples between updates.
pub const UPDATE_EVERY: usize = 128;
/// The defensive floor of every run.
pub const FLOOR: f64 = 0.005;

/// Realised `N·Var` and mean cost per sample over `runs` seeded runs.
pub struct Measured {
    /// `N ×` the sample variance of the run estimates.
    pub n_var: f64,
    /// Its standard error, `N·√((m4 − s⁴)/R)`.
    pub n_var_se: f64,
    /// Mean cost per sample `C_T` (total cost of a run / N), averaged over runs.
    pub cost_per_sample: f64,
}

/// Runs `runs` adaptive one-sample runs of `example` under `rule`.
pub fn measure(example: Example, rule: Rule, costs: [f64; 3], runs: u64) -> Measured {
    let mut estimates = Vec::with_capacity(runs as usize);
    let mut cost_total = 0.0;
    for seed in 0..runs {
        let mut rng = XorShiftRng::seed_from_u64(0x6_0000 + seed);
        let config = Config::new(rule).costs(costs).floor(FLOOR);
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
    let r = runs as f64;
    let mean = estimates.iter().sum::<f64>() / r;
    let var = estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (r - 1.0);
    let m4 = estimates.iter().map(|e| (e - mean).powi(4)).sum::<f64>() / r;
    let n = SAMPLES as f64;
    Measured {
        n_var: n * var,
        n_var_se: n * ((m4 - var * var) / r).sqrt(),
        cost_per_sample: cost_total / r,
    }
}
