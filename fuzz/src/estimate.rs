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
//!
//! Generic over the float type (`estimate` in `f64`, `estimate_f32` in `f32`,
//! where an `Estimate` of `u64::MAX` samples already overflows `n²` in the
//! running estimate's weighted variance).

use crate::check::{self, Contribution};
use crate::float::FuzzFloat;
use crate::input::{self, first, Encoder};
use crate::ops::{batch_checked, batch_record_checked, record_checked, CheckedBatch, Tracked};
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{one_sample_balance, Batch, Config, Error, Estimate, Mixture, RunningEstimate, SampleAllocator};
use misalloc_support::oracle;

/// The most steps one input runs.
pub const MAX_STEPS: usize = 512;

/// One step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step<F: FuzzFloat = f64> {
    /// A drawn sample.
    Sample { technique: usize, f: F, pdfs: [F; 8] },
    /// An arbitrary estimate for `RunningEstimate::add`.
    Add(Estimate<F>),
    /// Evaluate the batch, add its estimates, plan a new one.
    Flush([u32; 8]),
    /// Merge running estimates (`true`: a copy of the first into itself).
    Merge(bool),
    /// The allocator's one-sample estimate into the second running estimate.
    AddOneSample,
}

/// A whole `estimate` input.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateInput<F: FuzzFloat = f64> {
    /// The technique count.
    pub n: usize,
    /// Mixture weights (first N used; invalid weights mean equal weights).
    pub weights: [F; 8],
    /// Floor of the mixture and of the allocator (invalid: none / default).
    pub floor: F,
    /// The allocator's rule.
    pub rule: misalloc::Strategy,
    /// The first batch's planned counts.
    pub plan: [u32; 8],
    /// The steps.
    pub steps: Vec<Step<F>>,
}

fn plan(u: &mut Unstructured, n: usize) -> Result<[u32; 8]> {
    let mut p = [0u32; 8];
    for slot in p.iter_mut().take(n) {
        *slot = u32::from(input::byte(u)? % 16);
    }
    Ok(p)
}

impl<'a, F: FuzzFloat> Arbitrary<'a> for EstimateInput<F> {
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

impl<F: FuzzFloat> EstimateInput<F> {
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
pub fn run<F: FuzzFloat>(input: &EstimateInput<F>) {
    match input.n {
        1 => run_n::<1, F>(input),
        2 => run_n::<2, F>(input),
        3 => run_n::<3, F>(input),
        _ => run_n::<8, F>(input),
    }
}

/// A running estimate with the range of the values added to it, to check that
/// the combination is a weighted mean.
#[derive(Clone, Debug)]
struct Combined<F: FuzzFloat> {
    run: RunningEstimate<F>,
    lo: f64,
    hi: f64,
    samples: u64,
}

impl<F: FuzzFloat> Combined<F> {
    fn new() -> Self {
        Combined {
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
                oracle::estimate(&e);
                assert_eq!(e.samples, self.samples);
                // A weighted mean lies within the values, up to the roundings
                // of Σ n v, Σ n and the division (and n as F, rounded for
                // counts above 2^53 in f64 or 2^24 in f32: a weight off by u
                // is still a weight, and the divisor's u is counted).
                let scale = self.lo.abs().max(self.hi.abs());
                let tol = 8.0 * (self.run.batches() as f64 + 2.0) * (F::eps() * scale + F::subnormal_step());
                let value = e.value.to_f64();
                assert!(
                    value >= self.lo - tol && value <= self.hi + tol,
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
    fn add(&mut self, est: &Estimate<F>) {
        let before = self.clone();
        let bits = check::running_estimate_bits(&self.run);
        let result = self.run.add(est);
        let invalid = !(est.value.is_finite() && est.standard_error >= F::ZERO && est.samples > 0);
        match result {
            Ok(()) => {
                assert!(!invalid, "add accepted {est:?}");
                assert_eq!(self.run.batches(), before.run.batches() + 1);
                self.lo = self.lo.min(est.value.to_f64());
                self.hi = self.hi.max(est.value.to_f64());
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

    fn merge(&mut self, other: &Combined<F>) {
        let before = self.clone();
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
pub fn one_sample_balance_checked<const N: usize, F: FuzzFloat>(
    m: &Mixture<N, F>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) {
    let result = one_sample_balance(m, technique, f, pdfs);
    let what = || format!("one_sample_balance({:?}, {technique}, {f:e}, {pdfs:?})", m.as_array());
    match check::sample_error(technique, f, pdfs) {
        Some(e) => assert_eq!(result, Err(e), "{}", what()),
        None => {
            let model = Contribution::of(m, f, pdfs);
            match result {
                Ok(c) => assert!(model.allows_value(c), "{}: {c:e}, expected {model:?}", what()),
                Err(Error::ZeroMixtureDensity) => assert!(
                    matches!(model, Contribution::Zero),
                    "{}: ZeroMixtureDensity though Σ α_k p_k > 0 ({model:?})",
                    what()
                ),
                Err(Error::Overflow) => assert!(model.allows_overflow(), "{}: Overflow, expected {model:?}", what()),
                Err(e) => panic!("{}: {e:?}", what()),
            }
        }
    }
    let q = m.density(pdfs);
    let direct = m.as_array().iter().zip(pdfs).fold(F::ZERO, |s, (&a, &p)| s + a * p);
    assert_eq!(
        q.to_bits64(),
        direct.to_bits64(),
        "density is not Σ α_k p_k in index order"
    );
}

fn run_n<const N: usize, F: FuzzFloat>(input: &EstimateInput<F>) {
    let weights: [F; N] = first(&input.weights);
    let base = oracle::from_weights_checked(weights).unwrap_or_else(|_| Mixture::equal());
    let mixture = oracle::with_floor_checked(&base, input.floor).unwrap_or(base);
    let config = Config::<N, F>::new(input.rule);
    let config = if config.with_floor(input.floor).validate().is_ok() {
        config.with_floor(input.floor)
    } else {
        config
    };
    let mut state = Tracked::new(SampleAllocator::new(config).expect("valid configuration"));
    let mut batch = CheckedBatch::new(Batch::new(first(&input.plan)));
    let mut runs = [Combined::<F>::new(), Combined::<F>::new()];
    for step in &input.steps {
        match *step {
            Step::Sample { technique, f, ref pdfs } => {
                let pdfs: [F; N] = first(pdfs);
                one_sample_balance_checked(&mixture, technique, f, &pdfs);
                record_checked(&mut state, technique, f, &pdfs);
                if state.mis.update() == misalloc::Update::Updated {
                    oracle::allocator(&state.mis);
                }
                batch_record_checked(&mut batch, technique, f, &pdfs);
            }
            Step::Add(est) => runs[0].add(&est),
            Step::Flush(plan) => {
                batch_checked(&batch);
                if let Ok(e) = batch.batch.balance() {
                    runs[0].add(&e);
                }
                if let Ok(e) = batch.batch.equal_weights() {
                    runs[1].add(&e);
                }
                batch = CheckedBatch::new(Batch::new(first(&plan)));
            }
            Step::Merge(own) => {
                let other = if own { runs[0].clone() } else { runs[1].clone() };
                runs[0].merge(&other);
            }
            Step::AddOneSample => {
                if let Some(e) = state.mis.estimate() {
                    runs[1].add(&e);
                }
            }
        }
        state.check();
        batch_checked(&batch);
        runs[0].check();
        runs[1].check();
    }
}
