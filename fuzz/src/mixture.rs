//! Target `mixture`: [`Mixture::from_weights`], [`Mixture::with_floor`], and
//! everything that consumes a mixture: [`misalloc::select`],
//! [`misalloc::select_rng`], [`misalloc::TechniqueSequence`],
//! [`misalloc::sample_budget`] and [`misalloc::cost_budget`], on arbitrary
//! weights (not only the ones a rule produces).
//!
//! Input: technique count byte, N weights ([`input::pos`]), floor
//! ([`input::frac`]), N costs ([`input::pos`]), sample budget and minimum
//! (a byte, or 255 then a `u32`), cost budget ([`input::num`]), sequence
//! length (byte × 4), then pairs of a uniform `u` ([`input::num`]) and an RNG
//! word (`u64`) until the input ends (at most [`MAX_DRAWS`]).

use crate::float::FuzzFloat;
use crate::input::{self, first, Encoder};
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::Mixture;
use misalloc_support::oracle;

/// The most `(u, word)` pairs one input runs.
pub const MAX_DRAWS: usize = 64;

/// A whole `mixture` input (`mixture` in `f64`, `mixture_f32` in `f32`).
#[derive(Clone, Debug, PartialEq)]
pub struct MixtureInput<F: FuzzFloat = f64> {
    /// The technique count.
    pub n: usize,
    /// Weights (first N used).
    pub weights: [F; 8],
    /// The floor.
    pub floor: F,
    /// Costs (first N used).
    pub costs: [F; 8],
    /// Sample budget.
    pub budget: u32,
    /// Minimum per technique.
    pub min: u32,
    /// Cost budget.
    pub cost_budget: F,
    /// Sequence length.
    pub steps: u32,
    /// Uniform numbers and RNG words.
    pub draws: Vec<(F, u64)>,
}

/// The first byte of a count that names one of `F`'s special counts (none
/// for `f64`): for `f32`, bytes 240 … 251 are `u32::MAX`, `2^24`, ...
/// ([`crate::float::SPECIAL_COUNTS_F32`]).
pub const SPECIAL_COUNT_BYTE: u8 = 240;

fn count<F: FuzzFloat>(u: &mut Unstructured) -> Result<u32> {
    Ok(match input::byte(u)? {
        255 => u32::arbitrary(u)?,
        b => input::special_count::<F>(b, SPECIAL_COUNT_BYTE).unwrap_or(u32::from(b)),
    })
}

impl<'a, F: FuzzFloat> Arbitrary<'a> for MixtureInput<F> {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let n = input::technique_count(u)?;
        let weights = input::array8(u, n, input::pos)?;
        let floor = input::frac(u, n)?;
        let costs = input::array8(u, n, input::pos)?;
        let budget = count::<F>(u)?;
        let min = count::<F>(u)?;
        let cost_budget = input::num(u)?;
        let steps = u32::from(input::byte(u)?) * 4;
        let mut draws = Vec::new();
        while !u.is_empty() && draws.len() < MAX_DRAWS {
            draws.push((input::num(u)?, u64::arbitrary(u)?));
        }
        Ok(MixtureInput {
            n,
            weights,
            floor,
            costs,
            budget,
            min,
            cost_budget,
            steps,
            draws,
        })
    }
}

impl<F: FuzzFloat> MixtureInput<F> {
    /// The bytes that decode to this input (for seeds).
    pub fn encode(&self) -> Vec<u8> {
        let n = self.n;
        let mut e = Encoder::new();
        e.technique_count(n);
        for &w in &self.weights[..n] {
            e.pos(w);
        }
        e.frac(self.floor, n);
        for &c in &self.costs[..n] {
            e.pos(c);
        }
        for c in [self.budget, self.min] {
            let special = F::SPECIAL_COUNTS.iter().position(|&s| s == c);
            let first = u32::from(SPECIAL_COUNT_BYTE);
            let shadowed = (first..first + F::SPECIAL_COUNTS.len() as u32).contains(&c);
            if let Some(k) = special {
                e.u8(SPECIAL_COUNT_BYTE + k as u8);
            } else if c < 255 && !shadowed {
                e.u8(c as u8);
            } else {
                e.u8(255).u32(c);
            }
        }
        e.num(self.cost_budget).u8((self.steps / 4).min(255) as u8);
        for &(x, w) in &self.draws {
            e.num(x).u64(w);
        }
        e.bytes
    }
}

/// Runs a `mixture` input.
pub fn run<F: FuzzFloat>(input: &MixtureInput<F>) {
    match input.n {
        1 => run_n::<1, F>(input),
        2 => run_n::<2, F>(input),
        3 => run_n::<3, F>(input),
        _ => run_n::<8, F>(input),
    }
}

fn run_n<const N: usize, F: FuzzFloat>(input: &MixtureInput<F>) {
    let equal = Mixture::<N, F>::equal();
    // fl(1/N) is within u of 1/N: at least 1/N · (1 − ε).
    let below = F::ONE / F::from_usize(N) * (F::ONE - F::EPSILON);
    oracle::mixture(&equal, below);
    let base = oracle::from_weights_checked::<N, F>(first(&input.weights)).unwrap_or(equal);
    let floored = oracle::with_floor_checked(&base, input.floor).ok();
    let costs: [F; N] = first(&input.costs);
    for m in core::iter::once(base).chain(floored) {
        for &(u, word) in &input.draws {
            oracle::select_checked(&m, u);
            oracle::select_rng_checked(&m, &[word]);
        }
        oracle::sample_budget_checked(&m, input.budget, input.min);
        let _ = oracle::cost_budget_checked(&m, &costs, input.cost_budget);
        oracle::sequence_checked(&m, input.steps);
    }
}
