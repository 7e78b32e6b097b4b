//! The computation behind `cargo run --release -p parallel`, shared with its
//! test, `tests/rounds.rs`.
//!
//! A one-sample adaptive loop in rounds. In each round `α` is fixed; the round's
//! samples are split into chunks with seeds of their own, every chunk is
//! sampled by a worker into a state of its own, and the chunk states are merged
//! into the global one in chunk order; then the global state updates `α`.
//!
//! A worker's state is a [`SampleAllocator::fork`] of the global state: empty,
//! with the round's `α`, so the worker records its samples with
//! [`SampleAllocator::record`] exactly as a sequential loop would, and merging
//! the forks brings back both the learned moments and the one-sample estimate.

use misalloc::{select_rng, unit_interval, Config, Error, Mixture, Rule, SampleAllocator};
use misalloc_support::spec::{self, Example};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;
use rayon::prelude::*;

/// The size of the run.
#[derive(Clone, Copy, Debug)]
pub struct Setup {
    /// The example integrated.
    pub example: Example,
    /// The allocation rule.
    pub rule: Rule,
    /// Rounds; `α` is updated after each.
    pub rounds: usize,
    /// Chunks per round: the unit of parallel work, each with its own seed.
    pub chunks: usize,
    /// Samples per chunk.
    pub chunk_samples: usize,
}

impl Setup {
    /// The demonstration: 8 rounds of 64 chunks of 4096 samples (2 Mi samples).
    pub const DEMO: Setup = Setup {
        example: Example::One,
        rule: Rule::MEq,
        rounds: 8,
        chunks: 64,
        chunk_samples: 4096,
    };

    /// The configuration every state uses.
    pub fn config(&self) -> Config<3> {
        Config::new(self.rule).with_costs(spec::COSTS)
    }

    /// The total number of samples.
    pub fn samples(&self) -> usize {
        self.rounds * self.chunks * self.chunk_samples
    }
}

/// The seed of one chunk: distinct for every round and chunk.
pub fn chunk_seed(round: usize, chunk: usize) -> u64 {
    ((round as u64) << 32) | chunk as u64
}

/// One chunk's sample: the technique, `f(x)` and every pdf at `x`.
fn draw(example: Example, mixture: &Mixture<3>, rng: &mut XorShiftRng) -> (usize, f64, [f64; 3]) {
    let i = select_rng(mixture, rng);
    let x = spec::sample(i, unit_interval(rng.next_u64()));
    (i, example.f(x), spec::pdfs(x))
}

/// Samples one chunk with the global state's `α` into a fork of it.
pub fn sample_chunk(
    setup: &Setup,
    global: &SampleAllocator<3>,
    round: usize,
    chunk: usize,
) -> Result<SampleAllocator<3>, Error> {
    let mut worker = global.fork();
    let mixture = *global.mixture();
    let mut rng = XorShiftRng::seed_from_u64(chunk_seed(round, chunk));
    for _ in 0..setup.chunk_samples {
        let (i, f, pdfs) = draw(setup.example, &mixture, &mut rng);
        worker.record(i, f, &pdfs)?;
    }
    Ok(worker)
}

/// The end of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// `α` after the last update.
    pub alpha: [f64; 3],
    /// The one-sample estimate of `μ`.
    pub estimate: f64,
    /// Its standard error.
    pub standard_error: f64,
    /// Samples learned per technique.
    pub samples: [u64; 3],
    /// The `α` each round sampled with.
    pub round_alpha: Vec<[f64; 3]>,
}

fn outcome(state: &SampleAllocator<3>, round_alpha: Vec<[f64; 3]>) -> Result<Outcome, Error> {
    let estimate = state.estimate().ok_or(Error::InvalidEstimate)?;
    Ok(Outcome {
        alpha: *state.alpha(),
        estimate: estimate.value,
        standard_error: estimate.standard_error,
        samples: state.samples(),
        round_alpha,
    })
}

/// How the chunks of a round are computed: in parallel (rayon, any number of
/// threads) or one after another.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `into_par_iter` over chunks, collected in chunk order.
    Parallel,
    /// A plain loop over chunks.
    Chunked,
}

/// The round loop with one state per chunk, merged in chunk order.
pub fn merged(setup: &Setup, mode: Mode) -> Result<Outcome, Error> {
    let mut global = SampleAllocator::new(setup.config())?;
    let mut round_alpha = Vec::new();
    for round in 0..setup.rounds {
        round_alpha.push(*global.alpha());
        let snapshot = global.clone();
        let chunks: Vec<SampleAllocator<3>> = match mode {
            Mode::Parallel => (0..setup.chunks)
                .into_par_iter()
                .map(|c| sample_chunk(setup, &snapshot, round, c))
                .collect::<Result<_, _>>()?,
            Mode::Chunked => (0..setup.chunks)
                .map(|c| sample_chunk(setup, &snapshot, round, c))
                .collect::<Result<_, _>>()?,
        };
        for chunk in &chunks {
            global.merge(chunk)?;
        }
        global.update();
    }
    outcome(&global, round_alpha)
}

/// One state, fed every sample of every chunk in chunk order with
/// [`SampleAllocator::record`], updating `α` after each round: the sequential
/// run over the same samples (the same seeds give the same techniques and
/// points as long as `α` is the same, which the test checks round by round).
pub fn sequential(setup: &Setup) -> Result<Outcome, Error> {
    let mut state = SampleAllocator::new(setup.config())?;
    let mut round_alpha = Vec::new();
    for round in 0..setup.rounds {
        let mixture = *state.mixture();
        round_alpha.push(*mixture.as_array());
        for chunk in 0..setup.chunks {
            let mut rng = XorShiftRng::seed_from_u64(chunk_seed(round, chunk));
            for _ in 0..setup.chunk_samples {
                let (i, f, pdfs) = draw(setup.example, &mixture, &mut rng);
                state.record(i, f, &pdfs)?;
            }
        }
        state.update();
    }
    outcome(&state, round_alpha)
}

/// The largest relative difference between two outcomes' α and estimate.
pub fn largest_difference(a: &Outcome, b: &Outcome) -> f64 {
    let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(y.abs()).max(f64::MIN_POSITIVE);
    a.alpha
        .iter()
        .zip(&b.alpha)
        .map(|(x, y)| rel(*x, *y))
        .chain([rel(a.estimate, b.estimate), rel(a.standard_error, b.standard_error)])
        .fold(0.0, f64::max)
}
