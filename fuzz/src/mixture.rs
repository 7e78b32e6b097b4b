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

use crate::input::{self, first, Encoder};
use crate::laws;
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::Mixture;

/// The most `(u, word)` pairs one input runs.
pub const MAX_DRAWS: usize = 64;

/// A whole `mixture` input.
#[derive(Clone, Debug, PartialEq)]
pub struct MixtureInput {
    /// The technique count.
    pub n: usize,
    /// Weights (first N used).
    pub weights: [f64; 8],
    /// The floor.
    pub floor: f64,
    /// Costs (first N used).
    pub costs: [f64; 8],
    /// Sample budget.
    pub budget: u32,
    /// Minimum per technique.
    pub min: u32,
    /// Cost budget.
    pub cost_budget: f64,
    /// Sequence length.
    pub steps: u32,
    /// Uniform numbers and RNG words.
    pub draws: Vec<(f64, u64)>,
}

fn count(u: &mut Unstructured) -> Result<u32> {
    Ok(match input::byte(u)? {
        255 => u32::arbitrary(u)?,
        b => u32::from(b),
    })
}

impl<'a> Arbitrary<'a> for MixtureInput {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let n = input::technique_count(u)?;
        let weights = input::array8(u, n, input::pos)?;
        let floor = input::frac(u, n)?;
        let costs = input::array8(u, n, input::pos)?;
        let budget = count(u)?;
        let min = count(u)?;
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

impl MixtureInput {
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
            if c < 255 {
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
pub fn run(input: &MixtureInput) {
    match input.n {
        1 => run_n::<1>(input),
        2 => run_n::<2>(input),
        3 => run_n::<3>(input),
        _ => run_n::<8>(input),
    }
}

fn run_n<const N: usize>(input: &MixtureInput) {
    let equal = Mixture::<N>::equal();
    crate::check::mixture(&equal, 1.0 / N as f64 * (1.0 - 1e-15));
    let base = laws::from_weights_checked::<N>(first(&input.weights)).unwrap_or(equal);
    let floored = laws::with_floor_checked(&base, input.floor).ok();
    let costs: [f64; N] = first(&input.costs);
    for m in core::iter::once(base).chain(floored) {
        for &(u, word) in &input.draws {
            laws::select_checked(&m, u);
            laws::select_rng_checked(&m, &[word]);
        }
        laws::sample_budget_checked(&m, input.budget, input.min);
        let _ = laws::cost_budget_checked(&m, &costs, input.cost_budget);
        laws::sequence_checked(&m, input.steps);
    }
}
