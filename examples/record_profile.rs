//! A driver for instruction-count profiles of `SampleAllocator::record`
//! against the balance-heuristic baseline (`q = Σ α_k p_k`, `sum += f/q`),
//! and of one-sample selection from a uniform number or from an RNG.
//!
//! ```text
//! cargo build --release --example record_profile
//! valgrind --tool=callgrind --callgrind-out-file=record.out \
//!     target/release/examples/record_profile record 3 200
//! callgrind_annotate record.out
//! ```
//!
//! Arguments: mode (`record`, `record_optimal` (the same under
//! `misalloc::Strategy::Optimal`, which also keeps the gradient window), `baseline`,
//! `validated` (the baseline with each sample checked as `record` checks it,
//! through `one_sample_balance`), `estimated` (that, plus the one-sample
//! estimate's Welford stream),
//! `select_u`, `select_rng`, `update` and `update_optimal` (one `update` per
//! pre-drawn sample, each on a fresh copy of a state that has recorded the
//! 1024 samples, so `misalloc::Strategy::Optimal` steps from a full window; the copy is
//! counted under both rules)), the
//! technique count N (3 or 16) and the number of passes over 1024 pre-drawn
//! samples. The difference between the instruction totals of two pass
//! counts, divided by the extra samples, is the count per sample (setup
//! cancels); BENCHMARKS.md lists them.

use misalloc::{one_sample_balance, Config, Rule, RunningMoments, SampleAllocator};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;
use std::hint::black_box;

const STREAM: usize = 1024;

fn run<const N: usize>(mode: &str, passes: usize) {
    let mut rng = XorShiftRng::seed_from_u64(3);
    let mut uniform = || misalloc::unit_interval(rng.next_u64());
    let samples: Vec<(usize, f64, [f64; N])> = (0..STREAM)
        .map(|k| (k % N, 10.0 * uniform(), core::array::from_fn(|_| 0.1 + 2.0 * uniform())))
        .collect();
    let us: Vec<f64> = (0..STREAM).map(|_| uniform()).collect();
    let rule = if mode.ends_with("_optimal") {
        misalloc::Strategy::Optimal
    } else {
        Rule::MEq.into()
    };
    let mut mis = SampleAllocator::<N>::new(Config::new(rule)).expect("valid config");
    let alpha = *mis.alpha();
    match mode {
        "record" | "record_optimal" => {
            for _ in 0..passes {
                for &(i, f, pdfs) in black_box(&samples[..]) {
                    let _ = black_box(mis.record(i, f, &pdfs));
                }
            }
            println!("{:?}", mis.estimate());
        }
        "baseline" => {
            let mut sum = 0.0;
            for _ in 0..passes {
                for (_, f, pdfs) in black_box(&samples[..]) {
                    let q = alpha.iter().zip(pdfs).fold(0.0, |q, (a, p)| q + a * p);
                    sum += f / q;
                }
            }
            println!("{}", black_box(sum));
        }
        // Rungs between the baseline and `record`, on the public API only:
        // `validated` checks each sample as `record` does and sums `f/q`
        // (`one_sample_balance`); `estimated` also keeps the one-sample
        // estimate's Welford stream with its overflow refusal. `record` adds
        // the drawing technique's two learning streams and the staging.
        "validated" => {
            let mixture = *mis.mixture();
            let mut sum = 0.0;
            for _ in 0..passes {
                for (i, f, pdfs) in black_box(&samples[..]) {
                    if let Ok(contribution) = one_sample_balance(&mixture, *i, *f, pdfs) {
                        sum += contribution;
                    }
                }
            }
            println!("{}", black_box(sum));
        }
        "estimated" => {
            let mixture = *mis.mixture();
            let mut estimate = RunningMoments::new();
            for _ in 0..passes {
                for (i, f, pdfs) in black_box(&samples[..]) {
                    if let Ok(contribution) = one_sample_balance(&mixture, *i, *f, pdfs) {
                        let _ = black_box(estimate.push(contribution));
                    }
                }
            }
            println!("{:?}", black_box(estimate));
        }
        "select_u" => {
            let mut acc = 0;
            for _ in 0..passes {
                for &u in black_box(&us[..]) {
                    acc += mis.select(u);
                }
            }
            println!("{acc}");
        }
        "select_rng" => {
            let mut rng = XorShiftRng::seed_from_u64(5);
            let mut acc = 0;
            for _ in 0..passes * STREAM {
                acc += mis.select_rng(&mut rng);
            }
            println!("{acc}");
        }
        "update" | "update_optimal" => {
            for &(i, f, pdfs) in &samples {
                mis.record(i, f, &pdfs).expect("valid sample");
            }
            let mut updated = 0;
            for _ in 0..passes * STREAM {
                let mut fresh = black_box(mis.clone());
                updated += usize::from(fresh.update() == misalloc::Update::Updated);
                black_box(&fresh);
            }
            println!("{updated}");
        }
        other => eprintln!(
            "unknown mode {other:?}: record, record_optimal, baseline, validated, estimated, select_u, select_rng, update or update_optimal"
        ),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = args.first().map_or("record", String::as_str);
    let n: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(3);
    let passes: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1000);
    match n {
        3 => run::<3>(mode, passes),
        16 => run::<16>(mode, passes),
        other => eprintln!("N = {other}: 3 or 16"),
    }
}
