//! The switching integrand of `misalloc_support::tracking`, without plots:
//! the mean α over seeded runs at checkpoints after the switch, with and
//! without forgetting, beside the rule's exact α.
//!
//! ```text
//! cargo run --release -p misalloc-support --example tracking [RUNS]
//! ```
use misalloc::{Rule, Strategy};
use misalloc_support::tracking::{self, Remembering, HALF_LIFE, SWITCH_AT};

fn main() {
    if let Some(n) = std::env::args().nth(2) {
        let n: u64 = n.parse().expect("SAMPLES");
        let t0 = std::time::Instant::now();
        let r = tracking::f32_against_f64(Rule::MEq, n, 1 << 20, 7);
        println!("{r:?} in {:?}", t0.elapsed());
        return;
    }
    let runs: u64 = std::env::args().nth(1).map_or(100, |a| a.parse().expect("RUNS"));
    let checkpoints: Vec<u64> = (0..=10).map(|k| SWITCH_AT + k * HALF_LIFE / 2).collect();
    for rule in [
        Strategy::Rule(Rule::MEq),
        Strategy::Rule(Rule::InverseVariance),
        Strategy::Optimal,
    ] {
        let exact = tracking::exact_alpha(rule, true);
        println!(
            "{rule:?}: exact α after the switch {exact:.4?}, before {:.4?}",
            tracking::exact_alpha(rule, false)
        );
        for remembering in [Remembering::Everything, Remembering::HalfLife(HALF_LIFE)] {
            let path = tracking::mean_alpha_path(rule, remembering, 1, runs, &checkpoints);
            for (t, (mean, se)) in checkpoints.iter().zip(&path) {
                println!(
                    "  {remembering:?} t−switch {:>6}: α {mean:.4?} ± {se:.4?}  distance {:.4}",
                    t - SWITCH_AT,
                    tracking::distance(mean, &exact)
                );
            }
        }
    }
}
