//! `misalloc::Strategy::Optimal` against its targets: realised `N·Var` of the adaptive
//! one-sample estimator at `N = 10⁴` samples (warm-up included) under
//! `misalloc::Strategy::Optimal`, beside `MEq` and `Equal` from the same seeds, on SPEC
//! Examples 1–3, and the cost-aware form on Example 1 (`C_T · N·Var`); then the
//! same for the adaptive multi-sample balance estimator (batches of 128, an
//! update after each), which has no target.
//!
//! `cargo run --release --example optimal [RUNS]` (default 1000 runs)

use misalloc_support::adaptive_runs;
use misalloc_support::spec;

use adaptive_runs::{measure, measure_multi, BATCH, FLOOR, SAMPLES, UPDATE_EVERY};
use misalloc::Rule;
use spec::Example;

fn main() {
    let runs = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(1000);
    println!("misalloc::Strategy::Optimal: realised N·Var at N = {SAMPLES}, {runs} seeded runs, update every {UPDATE_EVERY}, floor {FLOOR}");
    println!(
        "{:<22} {:>18} {:>18} {:>18} {:>8}",
        "setting", "Optimal", "MEq", "Equal", "target"
    );
    let unit = [1.0; 3];
    let settings = [
        (Example::One, unit, 25.0, "Example 1, N·Var"),
        (Example::Two, unit, 4.61, "Example 2, N·Var"),
        (Example::Three, unit, 1.34, "Example 3, N·Var"),
        (Example::One, spec::COSTS, 32.0, "Example 1, C_T·N·Var"),
    ];
    for (example, costs, target, label) in settings {
        let cell = |rule| {
            let m = measure(example, rule, costs, runs);
            let scale = if costs == unit { 1.0 } else { m.cost_per_sample };
            (m.n_var * scale, m.n_var_se * scale)
        };
        let (o, os) = cell(misalloc::Strategy::Optimal);
        let (m, ms) = cell(Rule::MEq.into());
        let (e, es) = cell(Rule::Equal.into());
        let verdict = if o + 2.0 * os <= target {
            "met"
        } else if o - 2.0 * os > target {
            "MISSED"
        } else if o <= target {
            "below, within 2 SE"
        } else {
            "above, within 2 SE"
        };
        println!(
            "{label:<22} {:>18} {:>18} {:>18} {target:>8}  {verdict}",
            format!("{o:.3} ± {os:.3}"),
            format!("{m:.3} ± {ms:.3}"),
            format!("{e:.3} ± {es:.3}")
        );
    }
    println!();
    println!("Multi-sample balance estimator (eq. 12): N = {SAMPLES} in batches of {BATCH} (plan_batch, record_batch, update after each batch), {runs} seeded runs, floor {FLOOR}");
    println!("{:<22} {:>18} {:>18} {:>18}", "setting", "Optimal", "MEq", "Equal");
    for (example, costs, _, label) in settings {
        let cell = |rule| {
            let m = measure_multi(example, rule, costs, 0, runs);
            let scale = if costs == unit { 1.0 } else { m.cost_per_sample };
            format!("{:.3} ± {:.3}", m.n_var * scale, m.n_var_se * scale)
        };
        println!(
            "{label:<22} {:>18} {:>18} {:>18}",
            cell(misalloc::Strategy::Optimal),
            cell(Rule::MEq.into()),
            cell(Rule::Equal.into())
        );
    }
}
