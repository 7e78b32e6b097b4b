//! misalloc across processes on MPI: every rank samples its share of fixed
//! chunks, `α` is synchronised on a schedule, and the final estimate is the
//! ordered fold of every chunk's state.
//!
//! ```text
//! cargo build --release -p distributed
//! mpirun -n 4 target/release/distributed          # 1, 2, 4, … ranks: the same bits
//! target/release/distributed --serial             # one process, no MPI, the same bits
//! bash demos/distributed/run.sh                   # both, compared (what CI runs)
//! ```
//!
//! The schedule is `distributed::Schedule::DEMO` (64 chunks of 4096 samples
//! of SPEC Example 1, synchronised every 8 chunks). Rank `r` of `K` samples
//! chunks `r, r + K, …` of each round into forks of the global state. At the
//! end of a round every rank sends its chunk states to rank 0 as `postcard`
//! checkpoints; rank 0 merges all of them **in chunk order** into the global
//! state, updates `α` and broadcasts the global state (its `α` as bits with
//! it) as a checkpoint, from which every rank forks the next round's chunks.
//! No `MPI_Reduce`: a reduction with a user operation may be bracketed as MPI
//! likes, and float merges are not associative, so the bits could depend on
//! the rank count; the fold here is always the same one.
//!
//! Printed: the result line (estimate, standard error and `α` as bits),
//! each rank's sampling throughput, and the cost of a synchronisation round
//! (rank 0, from a barrier to the end of the broadcast: the transfers, the
//! decoding, the fold and the update).

use distributed::{decode, encode, fold_round, fresh, result_line, sample_chunk, serial, Schedule, State};
use mpi::traits::*;
use std::time::Instant;

fn schedule_from_args(args: &[String]) -> Schedule {
    let mut schedule = Schedule::DEMO;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().and_then(|v| v.parse().ok()).expect("a number after the flag");
        match a.as_str() {
            "--chunks" => schedule.chunks = value(),
            "--chunk-samples" => schedule.chunk_samples = value(),
            "--sync-every" => schedule.sync_every = value(),
            _ => {}
        }
    }
    schedule
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let schedule = schedule_from_args(&args);
    if args.iter().any(|a| a == "--serial") {
        let start = Instant::now();
        let state = serial(&schedule)?;
        let seconds = start.elapsed().as_secs_f64();
        println!("{}", result_line(&state));
        println!(
            "serial: {} samples in {seconds:.3} s ({:.2} M samples/s), estimate {:.7} ± {:.7} (μ = {:.7})",
            schedule.samples(),
            schedule.samples() as f64 / seconds / 1e6,
            state.estimate().map_or(f64::NAN, |e| e.value),
            state.estimate().map_or(f64::NAN, |e| e.standard_error),
            misalloc_support::spec::Example::One.mu()
        );
        return Ok(());
    }

    let universe = mpi::initialize().ok_or("MPI did not initialise")?;
    let world = universe.world();
    let (rank, ranks) = (world.rank() as usize, world.size() as usize);
    let root = world.process_at_rank(0);
    let mut global: State = fresh()?;
    let (mut sampled, mut sampling_seconds) = (0usize, 0.0f64);
    let mut sync_seconds = Vec::new();
    for (start, end) in schedule.rounds() {
        let mine: Vec<usize> = (start..end).filter(|c| c % ranks == rank).collect();
        let t = Instant::now();
        let states = mine
            .iter()
            .map(|&c| sample_chunk(&schedule, &global, c))
            .collect::<Result<Vec<_>, _>>()?;
        sampling_seconds += t.elapsed().as_secs_f64();
        sampled += mine.len() * schedule.chunk_samples;

        world.barrier();
        let t = Instant::now();
        let mut bytes = if rank == 0 {
            let mut slots: Vec<Option<State>> = (start..end).map(|_| None).collect();
            for (&c, s) in mine.iter().zip(states) {
                slots[c - start] = Some(s);
            }
            for r in 1..ranks {
                for c in (start..end).filter(|c| c % ranks == r) {
                    let (received, _) = world.process_at_rank(r as i32).receive_vec::<u8>();
                    slots[c - start] = Some(decode(&received)?);
                }
            }
            let chunks: Vec<State> = slots.into_iter().map(|s| s.expect("every chunk arrived")).collect();
            fold_round(&mut global, &chunks)?;
            encode(&global)
        } else {
            for s in &states {
                root.send(&encode(s)[..]);
            }
            Vec::new()
        };
        let mut length = bytes.len() as u64;
        root.broadcast_into(&mut length);
        bytes.resize(length as usize, 0);
        root.broadcast_into(&mut bytes[..]);
        if rank != 0 {
            global = decode(&bytes)?;
        }
        sync_seconds.push(t.elapsed().as_secs_f64());
    }

    // Every rank's figures to rank 0, which prints them.
    let mean_sync = sync_seconds.iter().sum::<f64>() / sync_seconds.len().max(1) as f64;
    let figures = [sampled as f64, sampling_seconds, mean_sync];
    if rank == 0 {
        println!("{}", result_line(&global));
        let e = global.estimate().ok_or("no estimate")?;
        println!(
            "{ranks} rank(s): {} chunks × {} samples, α synchronised every {} chunks ({} rounds); estimate {:.7} ± {:.7} (μ = {:.7})",
            schedule.chunks,
            schedule.chunk_samples,
            schedule.sync_every,
            sync_seconds.len(),
            e.value,
            e.standard_error,
            misalloc_support::spec::Example::One.mu()
        );
        println!("  rank  samples   sampling s   M samples/s");
        let mut all = vec![figures.to_vec()];
        for r in 1..ranks {
            all.push(world.process_at_rank(r as i32).receive_vec::<f64>().0);
        }
        for (r, f) in all.iter().enumerate() {
            println!(
                "  {r:>4}  {:>8}   {:>10.4}   {:>11.2}",
                f[0],
                f[1],
                f[0] / f[1].max(1e-12) / 1e6
            );
        }
        println!(
            "  synchronisation round (rank 0: barrier → broadcast done; {} bytes of global state): {:.1} µs mean",
            encode(&global).len(),
            mean_sync * 1e6
        );
    } else {
        root.send(&figures[..]);
    }
    Ok(())
}
