//! The schedule of the distributed demonstration, without MPI: fixed chunks,
//! `α` synchronised every [`Schedule::sync_every`] chunks, and the final
//! estimate as the ordered fold of every chunk's state.
//!
//! Chunk `c` samples [`Schedule::chunk_samples`] samples of SPEC Example 1
//! (`M_eq/√c` with the paper's costs) from an RNG seeded by `c`, with the `α`
//! of its round, into a fork of the global state. A round is
//! `sync_every` consecutive chunks; after it the chunk states are merged into
//! the global state **in chunk order** and `α` is updated. Which process
//! sampled a chunk changes nothing: the bits depend only on the chunk
//! numbers and the order of the fold, so 1, 2 or 4 ranks (or this module's
//! [`serial`], one process) give the same result.
//!
//! Between processes a state travels as a `postcard` checkpoint
//! ([`encode`], [`decode`]: the library's `serde` feature), which restores
//! it bit for bit.

use misalloc::{select_rng, unit_interval, Config, Error, Rule, SampleAllocator};
use misalloc_support::spec::{self, Example};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// The state every chunk and the global run keep.
pub type State = SampleAllocator<3>;

/// How the work is cut and when `α` is synchronised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Schedule {
    /// The number of chunks.
    pub chunks: usize,
    /// Samples per chunk.
    pub chunk_samples: usize,
    /// Chunks per round: `α` is synchronised after every this many.
    pub sync_every: usize,
}

impl Schedule {
    /// The demonstration's: 64 chunks of 4096 samples, synchronised every 8.
    pub const DEMO: Schedule = Schedule {
        chunks: 64,
        chunk_samples: 4096,
        sync_every: 8,
    };

    /// The rounds: `(first chunk, one past the last)` of each.
    pub fn rounds(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let step = self.sync_every.max(1);
        (0..self.chunks)
            .step_by(step)
            .map(move |start| (start, (start + step).min(self.chunks)))
    }

    /// The total number of samples.
    pub fn samples(&self) -> usize {
        self.chunks * self.chunk_samples
    }
}

/// The configuration of the global state: `M_eq/√c` with SPEC's costs.
pub fn config() -> Config<3> {
    Config::new(Rule::MEq).with_costs(spec::COSTS)
}

/// A fresh global state.
pub fn fresh() -> Result<State, Error> {
    State::new(config())
}

/// Samples chunk `chunk` with `global`'s `α` into a fork of it.
pub fn sample_chunk(schedule: &Schedule, global: &State, chunk: usize) -> Result<State, Error> {
    let mut worker = global.fork();
    let mut rng = XorShiftRng::seed_from_u64(chunk as u64);
    let example = Example::One;
    for _ in 0..schedule.chunk_samples {
        let i = select_rng(global.mixture(), &mut rng);
        let x = spec::sample(i, unit_interval(rng.next_u64()));
        worker.record(i, example.f(x), &spec::pdfs(x))?;
    }
    Ok(worker)
}

/// Merges the chunk states of one round, in chunk order, into `global`, and
/// updates `α`.
pub fn fold_round(global: &mut State, chunks: &[State]) -> Result<(), Error> {
    for chunk in chunks {
        global.merge(chunk)?;
    }
    global.update();
    Ok(())
}

/// The whole schedule in one process.
pub fn serial(schedule: &Schedule) -> Result<State, Error> {
    let mut global = fresh()?;
    for (start, end) in schedule.rounds() {
        let chunks = (start..end)
            .map(|c| sample_chunk(schedule, &global, c))
            .collect::<Result<Vec<_>, _>>()?;
        fold_round(&mut global, &chunks)?;
    }
    Ok(global)
}

/// A state as bytes (a `postcard` checkpoint).
pub fn encode(state: &State) -> Vec<u8> {
    postcard::to_allocvec(state).expect("a state encodes")
}

/// A state from bytes, checked.
pub fn decode(bytes: &[u8]) -> Result<State, postcard::Error> {
    postcard::from_bytes(bytes)
}

/// One line that names the result bit for bit: the estimate, its standard
/// error, the samples and `α`, as hexadecimal bits. Two runs agree exactly
/// when their lines do.
pub fn result_line(state: &State) -> String {
    let e = state.estimate().expect("samples were recorded");
    let alpha: Vec<String> = state.alpha().iter().map(|a| format!("{:016x}", a.to_bits())).collect();
    format!(
        "result value={:016x} se={:016x} samples={} alpha={}",
        e.value.to_bits(),
        e.standard_error.to_bits(),
        e.samples,
        alpha.join(",")
    )
}
