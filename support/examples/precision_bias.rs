//! The bias of `misalloc::PrecisionWeighted` under `Strategy::Optimal`,
//! measured: seeded adaptive one-sample runs of `N = 10⁴` samples (warm-up
//! included, an update every 128, floor 0.005; the harness of
//! `misalloc_support::adaptive_runs`) on each SPEC example, Example 3 (`f` in
//! the span of the three pdfs) first, with the plain mean on the same seeds as
//! the control (its contributions are unbiased given the `α` they were drawn
//! with, so its mean error is zero in expectation).
//!
//! For each estimator: the mean error over the runs against the exact `μ`
//! (quadrature), in standard errors of that mean (`z`), relative to one run's
//! standard deviation and to its root mean squared error, and the share of the
//! mean squared error that the squared bias is.
//!
//! `cargo run --release -p misalloc-support --example precision_bias [RUNS [FIRST_SEED]]`
//! (default 4000 runs from seed 0; about a minute per thousand runs on one core)

use misalloc::Strategy;
use misalloc_support::adaptive_runs::{self, measure, Reported, Setting};
use misalloc_support::spec::Example;

fn main() {
    let runs: u64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(4000);
    let first: u64 = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(0);
    let n = adaptive_runs::SAMPLES as f64;
    println!(
        "Strategy::Optimal, one-sample loop: N = {}, {runs} seeded runs from seed {first}, update every {}, floor {}",
        adaptive_runs::SAMPLES,
        adaptive_runs::UPDATE_EVERY,
        adaptive_runs::FLOOR
    );
    println!(
        "{:<10} {:<19} {:>12} {:>12} {:>8} {:>10} {:>10} {:>11} {:>11}",
        "example", "estimator", "mean error", "its SE", "z", "bias/SD", "bias/RMSE", "bias²/MSE", "N·MSE"
    );
    for example in [Example::Three, Example::One, Example::Two] {
        for reported in [Reported::PrecisionWeighted, Reported::Plain] {
            let setting = Setting {
                example,
                strategy: Strategy::Optimal,
                costs: [1.0; 3],
                reported,
            };
            let m = measure(setting, first, runs, 0);
            // One run's standard deviation and the standard error of the mean error.
            let sd = (m.n_var / n).sqrt();
            let se = sd / (runs as f64).sqrt();
            let bias = m.bias_z * se;
            let rmse = (m.n_mse / n).sqrt();
            println!(
                "{:<10} {:<19} {:>12.4e} {:>12.4e} {:>8.2} {:>10.4} {:>10.4} {:>11.2e} {:>11.4e}",
                format!("Example {}", example.number()),
                reported.label(),
                bias,
                se,
                m.bias_z,
                bias / sd,
                bias / rmse,
                (bias / rmse).powi(2),
                m.n_mse
            );
        }
    }
}
