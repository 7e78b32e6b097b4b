//! Target `estimate`: the estimators and their standard errors,
//! [`SampleAllocator::estimate`], [`Batch::balance`], [`Batch::equal_weights`],
//! [`RunningEstimate`] and [`one_sample_balance`], on arbitrary samples and
//! arbitrary batch estimates.
//!
//! Input: technique count byte, N mixture weights ([`input::pos`]), floor
//! ([`input::frac`]), rule byte, N planned counts (bytes), then steps until the
//! input ends (tag byte % 5): 0 a sample (technique, `f` as [`input::val`], N
//! pdfs as [`input::pos`]) fed to `one_sample_balance`, the allocator and the
//! batch; 1 an arbitrary [`Estimate`] (value, standard error as
//! [`input::num`], samples as a byte or, for 255, a `u64`) added to the running
//! estimate; 2 the batch's estimates added and a new batch planned (N counts);
//! 3 a merge of the second running estimate (or a copy of the first) into the
//! first; 4 the allocator's estimate added to the second running estimate.

use crate::check;
use crate::input::{self, first, Encoder};
use crate::ops::{batch_checked, batch_record_checked, record_checked};
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{
    one_sample_balance, Batch, Config, Error, Estimate, Mixture, Rule, RunningEstimate, SampleAllocator, MAX_ABS,
};

/// The most steps one input runs.
pub const MAX_STEPS: usize = 512;

/// One step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// A drawn sample.
    Sample { technique: usize, f: f64, pdfs: [f64; 8] },
    /// An arbitrary estimate for `RunningEstimate::add`.
    Add(Estimate),
    /// Evaluate the batch, add its estimates, plan a new one.
    Flush([u32; 8]),
    /// Merge running estimates (`true`: a copy of the first into itself).
    Merge(bool),
    /// The allocator's one-sample estimate into the second running estimate.
    AddOneSample,
}

/// A whole `estimate` input.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateInput {
    /// The technique count.
    pub n: usize,
    /// Mixture weights (first N used; invalid weights mean equal weights).
    pub weights: [f64; 8],
    /// Floor of the mixture and of the allocator (invalid: none / default).
    pub floor: f64,
    /// The allocator's rule.
    pub rule: Rule,
    /// The first batch's planned counts.
    pub plan: [u32; 8],
    /// The steps.
    pub steps: Vec<Step>,
}

fn plan(u: &mut Unstructured, n: usize) -> Result<[u32; 8]> {
    let mut p = [0u32; 8];
    for slot in p.iter_mut().take(n) {
        *slot = u32::from(input::byte(u)? % 16);
    }
    Ok(p)
}

impl<'a> Arbitrary<'a> for EstimateInput {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let n = input::technique_count(u)?;
        let weights = input::array8(u, n, input::pos)?;
        let floor = input::frac(u, n)?;
        let rule = input::rule(u)?;
        let first_plan = plan(u, n)?;
        let mut steps = Vec::new();
        while !u.is_empty() && steps.len() < MAX_STEPS {
            steps.push(match input::byte(u)? % 5 {
                0 => Step::Sample {
                    technique: input::technique(u, n)?,
                    f: input::val(u)?,
                    pdfs: input::array8(u, n, input::pos)?,
                },
                1 => Step::Add(Estimate {
                    value: input::num(u)?,
                    standard_error: input::num(u)?,
                    samples: match input::byte(u)? {
                        255 => u64::arbitrary(u)?,
                        b => u64::from(b),
                    },
                }),
                2 => Step::Flush(plan(u, n)?),
                3 => Step::Merge(input::byte(u)? & 1 == 1),
                _ => Step::AddOneSample,
            });
        }
        Ok(EstimateInput {
            n,
            weights,
            floor,
            rule,
            plan: first_plan,
            steps,
        })
    }
}

impl EstimateInput {
    /// The bytes that decode to this input (for seeds).
    pub fn encode(&self) -> Vec<u8> {
        let n = self.n;
        let mut e = Encoder::new();
        e.technique_count(n);
        for &w in &self.weights[..n] {
            e.pos(w);
        }
        e.frac(self.floor, n).rule(self.rule);
        for &p in &self.plan[..n] {
            e.u8(p.min(15) as u8);
        }
        for step in &self.steps {
            match *step {
                Step::Sample { technique, f, ref pdfs } => {
                    e.u8(0).technique(technique).val(f);
                    for &p in &pdfs[..n] {
                        e.pos(p);
                    }
                }
                Step::Add(est) => {
                    e.u8(1).num(est.value).num(est.standard_error);
                    if est.samples < 255 {
                        e.u8(est.samples as u8);
                    } else {
                        e.u8(255).u64(est.samples);
                    }
                }
                Step::Flush(p) => {
                    e.u8(2);
                    for &c in &p[..n] {
                        e.u8(c.min(15) as u8);
                    }
                }
                Step::Merge(own) => {
                    e.u8(3).u8(u8::from(own));
                }
                Step::AddOneSample => {
                    e.u8(4);
                }
            }
        }
        e.bytes
    }
}

/// Runs an `estimate` input.
pub fn run(input: &EstimateInput) {
    match input.n {
        1 => run_n::<1>(input),
        2 => run_n::<2>(input),
        3 => run_n::<3>(input),
        _ => run_n::<8>(input),
    }
}

/// A running estimate with the range of the values added to it, to check that
/// the combination is a weighted mean.
#[derive(Clone, Copy, Debug)]
struct Tracked {
    run: RunningEstimate,
    lo: f64,
    hi: f64,
    samples: u64,
}

impl Tracked {
    fn new() -> Self {
        Tracked {
            run: RunningEstimate::new(),
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            samples: 0,
        }
    }

    fn check(&self) {
        match self.run.estimate() {
            None => {
                assert_eq!(self.samples, 0);
            }
            Some(e) => {
                check::estimate(&e);
                assert_eq!(e.samples, self.samples);
                // A weighted mean lies within the values, up to the roundings
                // of Σ n v, Σ n and the division (and n as f64).
                let scale = self.lo.abs().max(self.hi.abs());
                let tol = 8.0 * (self.run.batches() as f64 + 2.0) * (f64::EPSILON * scale + 5e-324);
                assert!(
                    e.value >= self.lo - tol && e.value <= self.hi + tol,
                    "combined value {:e} outside [{:e}, {:e}]",
                    e.value,
                    self.lo,
                    self.hi
                );
            }
        }
    }

    /// `add`: `InvalidEstimate` exactly for a non-finite value, a NaN or
    /// negative standard error, or no samples; `Overflow` otherwise possible;
    /// an error changes nothing.
    fn add(&mut self, est: &Estimate) {
        let before = *self;
        let bits = check::running_estimate_bits(&self.run);
        let result = self.run.add(est);
        let invalid = !(est.value.is_finite() && est.standard_error >= 0.0 && est.samples > 0);
        match result {
            Ok(()) => {
                assert!(!invalid, "add accepted {est:?}");
                assert_eq!(self.run.batches(), before.run.batches() + 1);
                self.lo = self.lo.min(est.value);
                self.hi = self.hi.max(est.value);
                self.samples += est.samples;
            }
            Err(e) => {
                if invalid {
                    assert_eq!(e, Error::InvalidEstimate, "add({est:?})");
                } else {
                    assert_eq!(e, Error::Overflow, "add({est:?})");
                }
                assert!(self.run == before.run, "add error changed the running estimate");
                assert_eq!(check::running_estimate_bits(&self.run), bits);
            }
        }
        self.check();
    }

    fn merge(&mut self, other: &Tracked) {
        let before = *self;
        let bits = check::running_estimate_bits(&self.run);
        let other_bits = check::running_estimate_bits(&other.run);
        let result = self.run.merge(&other.run);
        assert_eq!(check::running_estimate_bits(&other.run), other_bits);
        match result {
            Ok(()) => {
                assert_eq!(self.run.batches(), before.run.batches() + other.run.batches());
                self.lo = self.lo.min(other.lo);
                self.hi = self.hi.max(other.hi);
                self.samples += other.samples;
            }
            Err(e) => {
                assert_eq!(e, Error::Overflow, "merge");
                assert!(self.run == before.run, "merge error changed the running estimate");
                assert_eq!(check::running_estimate_bits(&self.run), bits);
            }
        }
        self.check();
    }
}

/// `one_sample_balance` exactly as documented: the sample checks, then
/// `ZeroMixtureDensity` when `q_α = 0`, then `f / q_α`, refused with `Overflow`
/// beyond `MAX_ABS`.
pub fn one_sample_balance_checked<const N: usize>(m: &Mixture<N>, technique: usize, f: f64, pdfs: &[f64; N]) {
    let result = one_sample_balance(m, technique, f, pdfs);
    let expected = match check::sample_error(technique, f, pdfs) {
        Some(e) => Err(e),
        None => {
            let q = m.density(pdfs);
            if q == 0.0 {
                Err(Error::ZeroMixtureDensity)
            } else if (f / q).abs() <= MAX_ABS {
                Ok(f / q)
            } else {
                Err(Error::Overflow)
            }
        }
    };
    assert_eq!(
        result.map(f64::to_bits),
        expected.map(f64::to_bits),
        "one_sample_balance({:?}, {technique}, {f:e}, {pdfs:?})",
        m.as_array()
    );
    let q = m.density(pdfs);
    let direct = m.as_array().iter().zip(pdfs).fold(0.0, |s, (a, p)| s + a * p);
    assert_eq!(q.to_bits(), direct.to_bits(), "density is not Σ α_k p_k in index order");
}

fn run_n<const N: usize>(input: &EstimateInput) {
    let weights: [f64; N] = first(&input.weights);
    let base = crate::laws::from_weights_checked(weights).unwrap_or_else(|_| Mixture::equal());
    let mixture = crate::laws::with_floor_checked(&base, input.floor).unwrap_or(base);
    let config = Config::<N>::new(input.rule);
    let config = if config.floor(input.floor).validate().is_ok() {
        config.floor(input.floor)
    } else {
        config
    };
    let mut state = SampleAllocator::new(config).expect("valid configuration");
    let mut batch = Batch::new(first(&input.plan));
    let mut runs = [Tracked::new(), Tracked::new()];
    for step in &input.steps {
        match *step {
            Step::Sample { technique, f, ref pdfs } => {
                let pdfs: [f64; N] = first(pdfs);
                one_sample_balance_checked(&mixture, technique, f, &pdfs);
                record_checked(&mut state, technique, f, &pdfs);
                if state.update() == misalloc::Update::Updated {
                    check::allocator(&state);
                }
                batch_record_checked(&mut batch, technique, f, &pdfs);
            }
            Step::Add(est) => runs[0].add(&est),
            Step::Flush(plan) => {
                batch_checked(&batch);
                if let Ok(e) = batch.balance() {
                    runs[0].add(&e);
                }
                if let Ok(e) = batch.equal_weights() {
                    runs[1].add(&e);
                }
                batch = Batch::new(first(&plan));
            }
            Step::Merge(own) => {
                let other = if own { runs[0] } else { runs[1] };
                runs[0].merge(&other);
            }
            Step::AddOneSample => {
                if let Some(e) = state.estimate() {
                    runs[1].add(&e);
                }
            }
        }
        check::allocator(&state);
        batch_checked(&batch);
        runs[0].check();
        runs[1].check();
    }
}
