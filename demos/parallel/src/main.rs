//! Adaptive MIS on every core: one state per chunk of work, merged into one.
//!
//! ```text
//! cargo run --release -p parallel
//! ```
//!
//! SPEC Example 1 with the `M_eq/√c` rule, in rounds: each round samples 64
//! chunks with the round's `α` in parallel (rayon), each chunk with its own seed
//! and its own state; the chunk states are merged in chunk order with
//! `SampleAllocator::merge` and `RunningMoments::merge`, and `α` is updated.
//! The same run is repeated on one thread, and once more as a plain sequential
//! loop in which a single state records every sample itself. The merged result
//! is bit-identical whatever the thread count, and equals the sequential one
//! within float rounding (merging is the pairwise formula of Chan, Golub &
//! LeVeque, not the same additions as Welford's one-by-one updates).
//! `tests/rounds.rs` asserts both. A crate of its own so that rayon stays out of
//! the library's dev-dependencies.

use parallel::rounds::{self, Mode, Outcome, Setup};
use std::time::Instant;

fn timed(what: &str, f: impl FnOnce() -> Result<Outcome, misalloc::Error>) -> Result<(Outcome, f64), misalloc::Error> {
    let start = Instant::now();
    let out = f()?;
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "  {what:<44} {seconds:>6.3} s   α = {:.6} {:.6} {:.6}   estimate {:.7} ± {:.7}",
        out.alpha[0], out.alpha[1], out.alpha[2], out.estimate, out.standard_error
    );
    Ok((out, seconds))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let setup = Setup::DEMO;
    let threads = rayon::current_num_threads();
    println!(
        "SPEC Example {} (μ = {}), rule M_eq/√c with costs (1, 6.24, 3.28): {} rounds × {} chunks × {} samples = {} samples\n",
        setup.example.number(),
        setup.example.mu(),
        setup.rounds,
        setup.chunks,
        setup.chunk_samples,
        setup.samples()
    );
    let (parallel, t_parallel) = timed(&format!("parallel, {threads} threads, merged"), || {
        rounds::merged(&setup, Mode::Parallel)
    })?;
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let (single, t_single) = timed("parallel code on 1 thread, merged", || {
        one_thread.install(|| rounds::merged(&setup, Mode::Parallel))
    })?;
    let (chunked, _) = timed("chunks one after another, merged", || {
        rounds::merged(&setup, Mode::Chunked)
    })?;
    let (sequential, _) = timed("one state recording every sample", || rounds::sequential(&setup))?;

    let same_bits = parallel == single && parallel == chunked;
    let difference = rounds::largest_difference(&parallel, &sequential);
    println!();
    println!(
        "merged results bit-identical for {threads} threads, 1 thread and a plain loop: {}",
        if same_bits { "yes" } else { "NO" }
    );
    println!(
        "samples per technique: merged {:?}, sequential {:?}: {}",
        parallel.samples,
        sequential.samples,
        if parallel.samples == sequential.samples {
            "equal"
        } else {
            "DIFFERENT"
        }
    );
    println!("largest relative difference of α, estimate and SE, merged vs sequential: {difference:.1e}");
    println!(
        "estimate − μ = {:+.2e} ({:+.2} standard errors)",
        parallel.estimate - setup.example.mu(),
        (parallel.estimate - setup.example.mu()) / parallel.standard_error
    );
    println!(
        "speed-up of {threads} threads over 1: {:.2}× (a shared machine: other work competes for the cores)",
        t_single / t_parallel
    );
    if !same_bits || parallel.samples != sequential.samples || difference > 1e-12 {
        return Err("merged and sequential runs disagree".into());
    }
    Ok(())
}
