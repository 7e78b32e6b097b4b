//! Per-chunk states merged in chunk order give the same α and estimate as a
//! sequential run over the same samples, whatever the number of threads
//! (the logic of the parallel demonstration, `parallel::rounds`).

use misalloc::Rule;
use misalloc_support::spec::{self, Example};
use parallel::rounds::{self, Mode, Setup};

/// Smaller than the demonstration, with the same structure.
fn setups() -> [Setup; 3] {
    [
        Setup {
            rounds: 5,
            chunks: 12,
            chunk_samples: 500,
            ..Setup::DEMO
        },
        Setup {
            example: Example::Three,
            rule: Rule::InverseSecondMoment,
            rounds: 4,
            chunks: 7,
            chunk_samples: 333,
        },
        Setup {
            example: Example::Two,
            rule: Rule::MEqEfficient,
            rounds: 3,
            chunks: 16,
            chunk_samples: 100,
        },
    ]
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}

#[test]
fn merged_result_is_bit_identical_for_any_thread_count() {
    for setup in setups() {
        let plain = rounds::merged(&setup, Mode::Chunked).unwrap();
        for threads in [1, 2, 3, 8] {
            let parallel = pool(threads)
                .install(|| rounds::merged(&setup, Mode::Parallel))
                .unwrap();
            assert_eq!(parallel, plain, "{threads} threads, {setup:?}");
            for (p, q) in parallel.alpha.iter().zip(&plain.alpha) {
                assert_eq!(p.to_bits(), q.to_bits());
            }
            assert_eq!(parallel.estimate.to_bits(), plain.estimate.to_bits());
        }
    }
}

#[test]
fn merged_equals_the_sequential_run_over_the_same_samples() {
    for setup in setups() {
        let merged = pool(2).install(|| rounds::merged(&setup, Mode::Parallel)).unwrap();
        let sequential = rounds::sequential(&setup).unwrap();
        // The same techniques were drawn (so the same points): counts agree exactly.
        assert_eq!(merged.samples, sequential.samples, "{setup:?}");
        let total: u64 = merged.samples.iter().sum();
        assert_eq!(total, setup.samples() as u64);
        // Every round sampled with the same α, up to rounding.
        for (a, b) in merged.round_alpha.iter().zip(&sequential.round_alpha) {
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-13, "{a:?} vs {b:?}");
            }
        }
        // α, estimate and standard error agree to rounding error.
        let d = rounds::largest_difference(&merged, &sequential);
        assert!(d <= 1e-12, "{d:e}: {merged:?} vs {sequential:?}");
        // And the first round, at equal α, is exactly the same arithmetic for the estimate's inputs.
        assert_eq!(merged.round_alpha[0], sequential.round_alpha[0]);
    }
}

#[test]
fn merged_estimate_is_near_the_integral() {
    let setup = setups()[0];
    let merged = rounds::merged(&setup, Mode::Chunked).unwrap();
    let mu = spec::integrate_domain(|x| setup.example.f(x));
    assert!(
        (merged.estimate - mu).abs() < 5.0 * merged.standard_error,
        "{} vs {mu} ± {}",
        merged.estimate,
        merged.standard_error
    );
}
