//! Target `ops`: a sequence of operations on two [`SampleAllocator`] states
//! (`main`, `other`) and a [`Batch`], with every invariant checked after every
//! operation.
//!
//! Input: technique count byte (1, 2, 3, 8), the two configurations, then
//! operations until the input ends (at most [`MAX_OPS`]). See [`Op`] for the
//! operation codes.
//!
//! Generic over the float type: `ops` runs it in `f64`, `ops_f32` in `f32`
//! (whose count codes also name counts around `2^24` and `u32::MAX` with one
//! byte, and whose self-merges reach the `u32` sample-count limit after 32
//! doublings).

use crate::check::{self, Contribution, Snapshot};
use crate::float::{lit, FuzzFloat};
use crate::input::{self, first, Encoder};
use crate::rng::SplitMix;
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{allocate, Batch, Config, Error, Mixture, RunningMoments, SampleAllocator, TechniqueMoments, Update};
use misalloc_support::oracle;
use rand_core::Rng;

/// The most operations one input runs.
pub const MAX_OPS: usize = 512;

/// A configuration as read from the input (not yet validated).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigIn<F: FuzzFloat = f64> {
    /// The rule.
    pub rule: misalloc::Strategy,
    /// Costs (first N used), [`input::pos`]-coded.
    pub costs: [F; 8],
    /// Floor, [`input::frac`]-coded.
    pub floor: F,
    /// Warm-up: one byte, 255 meaning `u64::MAX`.
    pub warmup: u64,
}

/// Which of the two states an operation acts on (byte & 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Who {
    /// The first state.
    Main,
    /// The second state.
    Other,
}

/// How two states are merged (byte % 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MergeKind {
    /// `main.merge(&other)`.
    MainFromOther,
    /// `other.merge(&main)`.
    OtherFromMain,
    /// `main.merge(&copy_of_main)`.
    MainFromItself,
}

/// One operation. Tag byte modulo 16, in this order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op<F: FuzzFloat = f64> {
    /// 0: `record` (who byte, technique, `f` as [`input::val`], N pdfs as [`input::pos`]).
    Record {
        who: Who,
        technique: usize,
        f: F,
        pdfs: [F; 8],
    },
    /// 1: `learn` (same fields).
    Learn {
        who: Who,
        technique: usize,
        f: F,
        pdfs: [F; 8],
    },
    /// 2: `main.record_batch` into the batch (technique, f, pdfs).
    RecordBatch { technique: usize, f: F, pdfs: [F; 8] },
    /// 3: `Batch::record` (technique, f, pdfs).
    BatchRecord { technique: usize, f: F, pdfs: [F; 8] },
    /// 4: the batch becomes `main.plan_batch(budget, min)` (two counts).
    PlanBatch { budget: u32, min: u32 },
    /// 5: `update`.
    Update(Who),
    /// 6: `freeze`.
    Freeze(Who),
    /// 7: `unfreeze`.
    Unfreeze(Who),
    /// 8: `main.select(u)` (`u` a [`input::num`]).
    Select(F),
    /// 9: `main.select_rng` from an RNG fed with one input `u64`.
    SelectRng(u64),
    /// 10: `main.sample_budget(budget, min)` (two counts).
    SampleBudget { budget: u32, min: u32 },
    /// 11: `main.cost_budget(budget)` (a [`input::num`]).
    CostBudget(F),
    /// 12: merge (kind byte).
    Merge(MergeKind),
    /// 13: a [`misalloc::TechniqueSequence`] on main's α for `byte` steps.
    Sequence(u32),
    /// 14: a simulated sampling loop (who, seed u64, count byte, integrand byte,
    /// scale as [`input::val`]): `count` samples selected with `select_rng`,
    /// recorded, and an update every 16.
    Simulate {
        who: Who,
        seed: u64,
        count: u8,
        integrand: u8,
        scale: F,
    },
    /// 15: the state is rebuilt from its configuration.
    Reset(Who),
}

/// A whole `ops` input.
#[derive(Clone, Debug, PartialEq)]
pub struct OpsInput<F: FuzzFloat = f64> {
    /// The technique count.
    pub n: usize,
    /// The configuration of `main`.
    pub main: ConfigIn<F>,
    /// The configuration of `other`.
    pub other: ConfigIn<F>,
    /// The operations.
    pub ops: Vec<Op<F>>,
}

/// A count: byte `b < 192` is `b`; for `f32` the next bytes name its special
/// counts ([`crate::float::SPECIAL_COUNTS_F32`]: `u32::MAX`, `2^24`, ...);
/// any other byte is followed by the `u32`.
pub(crate) fn count<F: FuzzFloat>(u: &mut Unstructured) -> Result<u32> {
    Ok(match input::byte(u)? {
        b @ 0..=191 => u32::from(b),
        b => match input::special_count::<F>(b, 192) {
            Some(c) => c,
            None => u32::arbitrary(u)?,
        },
    })
}

pub(crate) fn encode_count<F: FuzzFloat>(e: &mut Encoder, x: u32) {
    e.count::<F>(x, 192, 0xff);
}

/// A [`Who`]: byte & 1.
pub(crate) fn who(u: &mut Unstructured) -> Result<Who> {
    Ok(if input::byte(u)? & 1 == 0 {
        Who::Main
    } else {
        Who::Other
    })
}

/// A [`MergeKind`]: byte % 3.
pub(crate) fn merge_kind(u: &mut Unstructured) -> Result<MergeKind> {
    Ok(match input::byte(u)? % 3 {
        0 => MergeKind::MainFromOther,
        1 => MergeKind::OtherFromMain,
        _ => MergeKind::MainFromItself,
    })
}

/// The byte [`who`] reads as `w`.
pub(crate) fn encode_who(w: Who) -> u8 {
    u8::from(w != Who::Main)
}

/// Writes a configuration as [`config_in`] reads it for `n` techniques.
pub(crate) fn encode_config<F: FuzzFloat>(e: &mut Encoder, c: &ConfigIn<F>, n: usize) {
    e.rule(c.rule);
    for &x in &c.costs[..n] {
        e.pos(x);
    }
    e.frac(c.floor, n);
    e.u8(if c.warmup == u64::MAX {
        255
    } else {
        c.warmup.min(254) as u8
    });
}

/// Writes a sample as [`sample`] reads it for `n` techniques.
pub(crate) fn encode_sample<F: FuzzFloat>(e: &mut Encoder, n: usize, technique: usize, f: F, pdfs: &[F]) {
    e.technique(technique).val(f);
    for &p in &pdfs[..n] {
        e.pos(p);
    }
}

pub(crate) fn config_in<F: FuzzFloat>(u: &mut Unstructured, n: usize) -> Result<ConfigIn<F>> {
    let rule = input::rule(u)?;
    let costs = input::array8(u, n, input::pos)?;
    let floor = input::frac(u, n)?;
    let warmup = match input::byte(u)? {
        255 => u64::MAX,
        b => u64::from(b),
    };
    Ok(ConfigIn {
        rule,
        costs,
        floor,
        warmup,
    })
}

/// A sample for `n` techniques: technique, `f` as [`input::val`], `n` pdfs as [`input::pos`].
pub(crate) fn sample<F: FuzzFloat>(u: &mut Unstructured, n: usize) -> Result<(usize, F, [F; 8])> {
    let technique = input::technique(u, n)?;
    let f = input::val(u)?;
    let pdfs = input::array8(u, n, input::pos)?;
    Ok((technique, f, pdfs))
}

fn op<F: FuzzFloat>(u: &mut Unstructured, n: usize) -> Result<Op<F>> {
    Ok(match input::byte(u)? % 16 {
        0 => {
            let w = who(u)?;
            let (technique, f, pdfs) = sample(u, n)?;
            Op::Record {
                who: w,
                technique,
                f,
                pdfs,
            }
        }
        1 => {
            let w = who(u)?;
            let (technique, f, pdfs) = sample(u, n)?;
            Op::Learn {
                who: w,
                technique,
                f,
                pdfs,
            }
        }
        2 => {
            let (technique, f, pdfs) = sample(u, n)?;
            Op::RecordBatch { technique, f, pdfs }
        }
        3 => {
            let (technique, f, pdfs) = sample(u, n)?;
            Op::BatchRecord { technique, f, pdfs }
        }
        4 => Op::PlanBatch {
            budget: count::<F>(u)?,
            min: count::<F>(u)?,
        },
        5 => Op::Update(who(u)?),
        6 => Op::Freeze(who(u)?),
        7 => Op::Unfreeze(who(u)?),
        8 => Op::Select(input::num(u)?),
        9 => Op::SelectRng(u64::arbitrary(u)?),
        10 => Op::SampleBudget {
            budget: count::<F>(u)?,
            min: count::<F>(u)?,
        },
        11 => Op::CostBudget(input::num(u)?),
        12 => Op::Merge(merge_kind(u)?),
        13 => Op::Sequence(u32::from(input::byte(u)?)),
        14 => Op::Simulate {
            who: who(u)?,
            seed: u64::arbitrary(u)?,
            count: input::byte(u)?,
            integrand: input::byte(u)?,
            scale: input::val(u)?,
        },
        _ => Op::Reset(who(u)?),
    })
}

impl<'a, F: FuzzFloat> Arbitrary<'a> for OpsInput<F> {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let n = input::technique_count(u)?;
        let main = config_in(u, n)?;
        let other = config_in(u, n)?;
        let mut ops = Vec::new();
        while !u.is_empty() && ops.len() < MAX_OPS {
            ops.push(op(u, n)?);
        }
        Ok(OpsInput { n, main, other, ops })
    }
}

impl<F: FuzzFloat> OpsInput<F> {
    /// The bytes that decode to this input (for seeds).
    pub fn encode(&self) -> Vec<u8> {
        let mut e = Encoder::new();
        let n = self.n;
        e.technique_count(n);
        for c in [&self.main, &self.other] {
            encode_config(&mut e, c, n);
        }
        let who = encode_who;
        let sample = |e: &mut Encoder, t: usize, f: F, pdfs: &[F; 8]| encode_sample(e, n, t, f, pdfs);
        for op in &self.ops {
            match *op {
                Op::Record {
                    who: w,
                    technique,
                    f,
                    ref pdfs,
                } => {
                    e.u8(0).u8(who(w));
                    sample(&mut e, technique, f, pdfs);
                }
                Op::Learn {
                    who: w,
                    technique,
                    f,
                    ref pdfs,
                } => {
                    e.u8(1).u8(who(w));
                    sample(&mut e, technique, f, pdfs);
                }
                Op::RecordBatch { technique, f, ref pdfs } => {
                    e.u8(2);
                    sample(&mut e, technique, f, pdfs);
                }
                Op::BatchRecord { technique, f, ref pdfs } => {
                    e.u8(3);
                    sample(&mut e, technique, f, pdfs);
                }
                Op::PlanBatch { budget, min } => {
                    e.u8(4);
                    encode_count::<F>(&mut e, budget);
                    encode_count::<F>(&mut e, min);
                }
                Op::Update(w) => {
                    e.u8(5).u8(who(w));
                }
                Op::Freeze(w) => {
                    e.u8(6).u8(who(w));
                }
                Op::Unfreeze(w) => {
                    e.u8(7).u8(who(w));
                }
                Op::Select(x) => {
                    e.u8(8).num(x);
                }
                Op::SelectRng(bits) => {
                    e.u8(9).u64(bits);
                }
                Op::SampleBudget { budget, min } => {
                    e.u8(10);
                    encode_count::<F>(&mut e, budget);
                    encode_count::<F>(&mut e, min);
                }
                Op::CostBudget(x) => {
                    e.u8(11).num(x);
                }
                Op::Merge(k) => {
                    e.u8(12).u8(k as u8);
                }
                Op::Sequence(steps) => {
                    e.u8(13).u8(steps.min(255) as u8);
                }
                Op::Simulate {
                    who: w,
                    seed,
                    count,
                    integrand,
                    scale,
                } => {
                    e.u8(14).u8(who(w)).u64(seed).u8(count).u8(integrand).val(scale);
                }
                Op::Reset(w) => {
                    e.u8(15).u8(who(w));
                }
            }
        }
        e.bytes
    }
}

/// Runs an `ops` input, panicking on any broken invariant.
pub fn run<F: FuzzFloat>(input: &OpsInput<F>) {
    match input.n {
        1 => run_n::<1, F>(input),
        2 => run_n::<2, F>(input),
        3 => run_n::<3, F>(input),
        _ => run_n::<8, F>(input),
    }
}

/// The configuration, or the error it must be refused with: an invalid
/// warm-up by `Warmup::try_from` (the configuration then keeps the default
/// warm-up), then the first bad cost, then the floor, by `Config::validate`
/// and `SampleAllocator::new`.
pub(crate) fn config<const N: usize, F: FuzzFloat>(c: &ConfigIn<F>) -> (Config<N, F>, Option<Error>, Option<Error>) {
    let costs: [F; N] = first(&c.costs);
    let warmup = misalloc::Warmup::try_from(c.warmup);
    let valid_warmup = (2..=u64::from(u16::MAX)).contains(&c.warmup);
    assert_eq!(warmup.is_ok(), valid_warmup, "Warmup::try_from({})", c.warmup);
    if let Ok(w) = warmup {
        assert_eq!(u64::from(w.samples()), c.warmup);
    } else {
        assert_eq!(warmup, Err(Error::InvalidWarmup));
    }
    let config = Config::<N, F>::new(c.rule)
        .with_costs(costs)
        .with_floor(c.floor)
        .with_warmup(warmup.unwrap_or_default());
    let expected = if let Some(technique) = costs.iter().position(|x| !(x.is_finite() && *x > F::ZERO)) {
        Some(Error::InvalidCost { technique })
    } else if !oracle::floor_valid(N, c.floor) {
        Some(Error::InvalidFloor)
    } else {
        None
    };
    (config, expected, warmup.err())
}

/// A state for the configuration, or (if it is invalid, which `new` must
/// report exactly) the default configuration for its rule.
fn build<const N: usize, F: FuzzFloat>(c: &ConfigIn<F>) -> Tracked<N, F> {
    let fresh = Tracked::new(built(c, SampleAllocator::new));
    assert_eq!(fresh.mis.samples(), [0; N]);
    assert!(fresh.mis.estimate().is_none());
    assert!(!fresh.mis.is_frozen());
    assert_eq!(fresh.mis.alpha(), Mixture::<N, F>::equal().as_array());
    fresh.check();
    fresh
}

/// The state `make` builds from the configuration `c`, which must refuse an
/// invalid configuration with exactly the error `Config::validate` gives (the
/// first bad cost, then the floor); for an invalid configuration (or an
/// invalid warm-up, which `Warmup::try_from` refused) the state `make` builds
/// from the default configuration of the rule.
pub(crate) fn built<const N: usize, F: FuzzFloat, S: core::fmt::Debug>(
    c: &ConfigIn<F>,
    make: impl Fn(Config<N, F>) -> core::result::Result<S, Error>,
) -> S {
    let (config, expected, warmup_error) = config::<N, F>(c);
    assert_eq!(config.validate().err(), expected, "Config::validate for {c:?}");
    let default = || make(Config::new(c.rule)).expect("the default configuration is valid");
    match (make(config), expected) {
        (Ok(s), None) if warmup_error.is_none() => s,
        (Ok(_), None) => default(),
        (Err(e), Some(want)) => {
            assert_eq!(e, want, "building a state for {c:?}");
            default()
        }
        (r, want) => panic!("building a state for {c:?}: {r:?}, expected error {want:?}"),
    }
}

/// A state and the shadow of its one-sample stream: every contribution
/// `record` accepted, pushed (and merged, and reset) exactly as the crate
/// documents its running one-sample estimate, so that the estimate can be
/// checked bit for bit and a refusal with `Overflow` attributed to its cause.
#[derive(Clone, Debug)]
pub struct Tracked<const N: usize, F: FuzzFloat> {
    /// The state.
    pub mis: SampleAllocator<N, F>,
    /// Its one-sample stream, as the harness recorded it.
    pub one_sample: RunningMoments<F>,
}

impl<const N: usize, F: FuzzFloat> Tracked<N, F> {
    /// A state that has recorded nothing.
    pub fn new(mis: SampleAllocator<N, F>) -> Self {
        assert!(mis.estimate().is_none(), "a new state has an estimate");
        Tracked {
            mis,
            one_sample: RunningMoments::new(),
        }
    }

    /// Every invariant of the state, and its estimate is the shadow's
    /// (`estimate()` is the stream's mean, `s/√n` or `+∞` below two, and its count).
    pub fn check(&self) {
        oracle::allocator(&self.mis);
        let shadow = &self.one_sample;
        let unit = self.mis.scale_exponent().unwrap_or(0);
        // The shadow is in the state's unit; the estimate in the user's.
        let reported = |x: F| check::reported_value(x, 1, unit).map(F::to_bits64);
        match self.mis.estimate() {
            None => assert_eq!(shadow.count(), 0, "no estimate after {} contributions", shadow.count()),
            Some(e) => {
                assert_eq!(e.samples, shadow.count(), "one-sample count");
                assert_eq!(
                    Some(e.value.to_bits64()),
                    reported(shadow.mean()),
                    "one-sample mean {e:?} vs {shadow:?}"
                );
                let se = shadow.standard_error().unwrap_or(F::INFINITY);
                assert_eq!(
                    Some(e.standard_error.to_bits64()),
                    reported(se),
                    "one-sample standard error {e:?} vs {shadow:?}"
                );
            }
        }
    }
}

/// One stratum of a batch as the harness saw it: the samples recorded and
/// the sum and largest magnitude of their estimator terms, in `f64`.
#[derive(Clone, Copy, Debug, Default)]
struct Stratum {
    n: u64,
    sum: f64,
    max: f64,
}

impl Stratum {
    fn add(&mut self, term: f64) {
        self.n += 1;
        self.sum += term;
        self.max = self.max.max(term.abs());
    }
}

/// A batch and, per technique, the reference sums of what it recorded, to
/// check the values of both estimators (paper eqs. 12 and 19).
#[derive(Clone, Debug)]
pub struct CheckedBatch<const N: usize, F: FuzzFloat> {
    /// The batch.
    pub batch: Batch<N, F>,
    balance: [Stratum; N],
    equal_weights: [Stratum; N],
}

impl<const N: usize, F: FuzzFloat> CheckedBatch<N, F> {
    /// An empty batch with this plan.
    pub fn new(batch: Batch<N, F>) -> Self {
        assert!((0..N).all(|i| batch.recorded(i) == 0), "a new batch holds samples");
        CheckedBatch {
            batch,
            balance: [Stratum::default(); N],
            equal_weights: [Stratum::default(); N],
        }
    }

    /// Records, in the reference, a sample the batch accepted: the balance
    /// term `N_i f / Σ_k N_k p_k` in `f64`, scaled by the largest planned pdf
    /// `M` (`N_i (f/M) / Σ_{N_k > 0} N_k (p_k/M)`, where `f/M ≤ f/p_i ≤ MAX_ABS`
    /// and the denominator is at least 1, so nothing overflows; unplanned
    /// techniques are left out, as `p_k/M` may overflow for them), relative
    /// error below `(N + 3) · 2⁻⁵³`; and the equal-weight term `f / S` as the
    /// crate forms it.
    fn accepted(&mut self, technique: usize, f: F, pdfs: &[F; N]) {
        let planned = self.batch.planned();
        let largest = planned
            .iter()
            .zip(pdfs)
            .filter(|(&n, _)| n > 0)
            .fold(0.0_f64, |m, (_, p)| m.max(p.to_f64()));
        let denominator = planned
            .iter()
            .zip(pdfs)
            .filter(|(&n, _)| n > 0)
            .fold(0.0, |s, (&n, p)| s + f64::from(n) * (p.to_f64() / largest));
        let term = f64::from(planned[technique]) * (f.to_f64() / largest) / denominator;
        self.balance[technique].add(term);
        self.equal_weights[technique].add(check::ratios(technique, f, pdfs).0.to_f64());
    }

    /// An estimate's value against the reference: `Σ_i mean_i` over the
    /// strata with samples, within the crate's rounding of each term (at most
    /// `(N + 2)ε` relative: N products and conversions, the sum, the division
    /// and the factor `N_i`), of each Welford mean (`1.5 n_i ε · max|term|`), of
    /// the sum of means (`N u`), and the reference's own (the same order in
    /// `f64`): in all below `4 (N + n_i + 1) ε · max_i` per stratum, plus one
    /// subnormal step per operation.
    fn assert_value(strata: &[Stratum; N], value: F, what: &str) {
        let reference: f64 = strata.iter().filter(|s| s.n > 0).map(|s| s.sum / s.n as f64).sum();
        let ops: f64 = strata.iter().map(|s| s.n as f64 * (N as f64 + 4.0)).sum();
        let tol = strata
            .iter()
            .map(|s| 4.0 * (N as f64 + s.n as f64 + 1.0) * F::eps() * s.max)
            .sum::<f64>()
            + 4.0 * ops * F::subnormal_step();
        assert!(
            (value.to_f64() - reference).abs() <= tol,
            "{what} estimate {value:e}, reference Σ mean_i = {reference:e} (tolerance {tol:e}) from {strata:?}"
        );
    }
}

struct World<const N: usize, F: FuzzFloat> {
    main: Tracked<N, F>,
    other: Tracked<N, F>,
    main_config: ConfigIn<F>,
    other_config: ConfigIn<F>,
    batch: CheckedBatch<N, F>,
}

impl<const N: usize, F: FuzzFloat> World<N, F> {
    fn state(&mut self, who: Who) -> &mut Tracked<N, F> {
        match who {
            Who::Main => &mut self.main,
            Who::Other => &mut self.other,
        }
    }
}

fn run_n<const N: usize, F: FuzzFloat>(input: &OpsInput<F>) {
    let main = build::<N, F>(&input.main);
    let mut w = World::<N, F> {
        main: main.clone(),
        other: build::<N, F>(&input.other),
        main_config: input.main,
        other_config: input.other,
        batch: CheckedBatch::new(main.mis.plan_batch(16, 1)),
    };
    for op in &input.ops {
        apply(&mut w, op);
        w.main.check();
        w.other.check();
        batch_checked(&w.batch);
    }
}

fn apply<const N: usize, F: FuzzFloat>(w: &mut World<N, F>, op: &Op<F>) {
    match *op {
        Op::Record {
            who,
            technique,
            f,
            ref pdfs,
        } => {
            record_checked(w.state(who), technique, f, &first(pdfs));
        }
        Op::Learn {
            who,
            technique,
            f,
            ref pdfs,
        } => {
            learn_checked(&mut w.state(who).mis, technique, f, &first(pdfs));
        }
        Op::RecordBatch { technique, f, ref pdfs } => {
            record_batch_checked(&mut w.main.mis, &mut w.batch, technique, f, &first(pdfs));
        }
        Op::BatchRecord { technique, f, ref pdfs } => {
            batch_record_checked(&mut w.batch, technique, f, &first(pdfs));
        }
        Op::PlanBatch { budget, min } => {
            let batch = w.main.mis.plan_batch(budget, min);
            assert_eq!(
                batch.planned(),
                &oracle::sample_budget_checked(w.main.mis.mixture(), budget, min)
            );
            w.batch = CheckedBatch::new(batch);
        }
        Op::Update(who) => update_checked(&mut w.state(who).mis),
        Op::Freeze(who) => {
            let s = &mut w.state(who).mis;
            let before = s.clone();
            s.freeze();
            assert!(s.is_frozen());
            let mut back = s.clone();
            if !before.is_frozen() {
                back.unfreeze();
            }
            Snapshot::of(&before).assert_unchanged(&back, "freeze changed more than the flag");
            update_checked(s);
        }
        Op::Unfreeze(who) => {
            let s = &mut w.state(who).mis;
            let before = s.clone();
            s.unfreeze();
            assert!(!s.is_frozen());
            let mut back = s.clone();
            if before.is_frozen() {
                back.freeze();
            }
            Snapshot::of(&before).assert_unchanged(&back, "unfreeze changed more than the flag");
        }
        Op::Select(u) => {
            let i = oracle::select_checked(w.main.mis.mixture(), u);
            assert_eq!(w.main.mis.select(u), i);
        }
        Op::SelectRng(bits) => {
            let i = oracle::select_rng_checked(w.main.mis.mixture(), &[bits]);
            let mut rng = crate::rng::FedRng::new(vec![bits]);
            assert_eq!(w.main.mis.select_rng(&mut rng), i);
            assert_eq!(rng.draws, 1);
        }
        Op::SampleBudget { budget, min } => {
            let counts = oracle::sample_budget_checked(w.main.mis.mixture(), budget, min);
            assert_eq!(w.main.mis.sample_budget(budget, min), counts);
        }
        Op::CostBudget(budget) => {
            let r = oracle::cost_budget_checked(w.main.mis.mixture(), w.main.mis.config().costs(), budget);
            assert_eq!(w.main.mis.cost_budget(budget), r);
        }
        Op::Merge(kind) => match kind {
            MergeKind::MainFromOther => merge_checked(&mut w.main, &w.other.clone()),
            MergeKind::OtherFromMain => merge_checked(&mut w.other, &w.main.clone()),
            MergeKind::MainFromItself => {
                let copy = w.main.clone();
                merge_checked(&mut w.main, &copy);
            }
        },
        Op::Sequence(steps) => oracle::sequence_checked(w.main.mis.mixture(), steps),
        Op::Simulate {
            who,
            seed,
            count,
            integrand,
            scale,
        } => simulate(w.state(who), seed, count, integrand, scale),
        Op::Reset(who) => {
            let c = match who {
                Who::Main => w.main_config,
                Who::Other => w.other_config,
            };
            *w.state(who) = build::<N, F>(&c);
        }
    }
}

/// `record`: a sample that fails the documented checks gets exactly their
/// error; one that passes is recorded (counts +1, the contribution returned is
/// `one_sample_balance` of the α it was drawn with, α and configuration kept,
/// the one-sample estimate the stream with the contribution pushed) or
/// refused for a documented reason only: `ZeroMixtureDensity` when every
/// `α_k p_k` is zero (not merely their rounded sum), `Overflow` when the
/// technique's accumulator, the contribution (beyond `MAX_ABS`) or the
/// one-sample stream would overflow, under every rule alike.
/// Any error leaves the state bit for bit as it was.
pub fn record_checked<const N: usize, F: FuzzFloat>(s: &mut Tracked<N, F>, technique: usize, f: F, pdfs: &[F; N]) {
    let snap = Snapshot::of(&s.mis);
    let before = snap.state().clone();
    let result = s.mis.record(technique, f, pdfs);
    let mut twin = before.clone();
    let learned = twin.learn(technique, f, pdfs);
    let what = || {
        format!(
            "record({technique}, {f:e}, {pdfs:?}) at α {:?} ({:?}, unit {:?})",
            before.alpha(),
            before.config().strategy(),
            before.scale_exponent()
        )
    };
    // The model works in the state's unit, as the state does.
    let unit = check::unit_after(&before, f, pdfs);
    if let Some(e) = check::sample_error_in_unit(technique, f, pdfs, unit) {
        assert_eq!(result, Err(e), "{}", what());
        assert_eq!(learned, Err(e), "learn({technique}, {f:e}, {pdfs:?})");
        snap.assert_unchanged(&s.mis, "record error");
        return;
    }
    let f = check::in_unit(f, unit);
    let learning_overflows = check::learning_overflows(&before, technique, f, pdfs);
    let contribution = Contribution::of(before.mixture(), f, pdfs);
    match result {
        Ok(reported) => {
            assert!(
                !learning_overflows,
                "{}: recorded though its accumulator overflows",
                what()
            );
            assert_eq!(s.mis.scale_exponent().unwrap_or(0), unit, "{}: unit", what());
            // The contribution in the state's unit, checked against the model.
            let (c, _) = check::kept_contribution(
                reported,
                unit,
                &contribution,
                before.mixture(),
                technique,
                f,
                pdfs,
                &what(),
            );
            assert_eq!(learned, Ok(()), "record succeeded but learn failed");
            for i in 0..N {
                assert!(
                    s.mis.technique(i) == twin.technique(i),
                    "record and learn learned differently"
                );
            }
            let mut want = before.samples();
            want[technique] += 1;
            assert_eq!(s.mis.samples(), want);
            s.one_sample = s.one_sample.pushed(c).unwrap_or_else(|e| {
                panic!(
                    "{}: recorded {c:e}, which its one-sample stream refuses ({e:?})",
                    what()
                )
            });
            snap.assert_alpha_config_unchanged(&s.mis, "record");
        }
        Err(Error::ZeroMixtureDensity) => {
            assert!(
                matches!(contribution, Contribution::Zero),
                "{}: ZeroMixtureDensity though Σ α_k p_k > 0 ({contribution:?})",
                what()
            );
            snap.assert_unchanged(&s.mis, "record error");
        }
        Err(Error::Overflow) => {
            let stream_full = contribution
                .candidates()
                .iter()
                .any(|&c| s.one_sample.pushed(c).is_err());
            // A contribution within range in the unit may still be beyond the
            // float range in the user's.
            let beyond = contribution
                .candidates()
                .iter()
                .any(|&c| check::reported_value(c, 1, unit).is_none_or(|x| !x.is_finite()));
            assert!(
                learning_overflows || contribution.allows_overflow() || stream_full || beyond,
                "{}: Overflow, but neither the accumulator, the contribution ({contribution:?}) nor the one-sample stream ({:?}) overflows",
                what(),
                s.one_sample
            );
            snap.assert_unchanged(&s.mis, "record error");
        }
        Err(e) => panic!("{}: {e:?} for a valid sample", what()),
    }
}

/// `learn`: as `record` without the one-sample estimate (no
/// `ZeroMixtureDensity`): `Overflow` only when the technique's accumulator
/// overflows, or, under `misalloc::Strategy::Optimal`, whose gradient window takes the
/// contribution `f / q_α`, when that is beyond `MAX_ABS` (the error `record`
/// gives it).
pub fn learn_checked<const N: usize, F: FuzzFloat>(
    s: &mut SampleAllocator<N, F>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) {
    let snap = Snapshot::of(s);
    let unit = check::unit_after(snap.state(), f, pdfs);
    let model = check::sample_error_in_unit(technique, f, pdfs, unit);
    let result = s.learn(technique, f, pdfs);
    let what = || {
        format!(
            "learn({technique}, {f:e}, {pdfs:?}) at α {:?} ({:?})",
            snap.state().alpha(),
            snap.state().config().strategy()
        )
    };
    match (model, result) {
        (Some(e), r) => {
            assert_eq!(r, Err(e), "{}", what());
            snap.assert_unchanged(s, "learn error");
        }
        (None, Ok(())) => {
            let mut want = snap.state().samples();
            want[technique] += 1;
            assert_eq!(s.samples(), want);
            let est = |s: &SampleAllocator<N, F>| {
                s.estimate()
                    .map(|e| [e.value.to_bits64(), e.standard_error.to_bits64(), e.samples])
            };
            assert_eq!(est(s), est(snap.state()), "learn changed the one-sample estimate");
            snap.assert_alpha_config_unchanged(s, "learn");
        }
        (None, Err(e)) => {
            assert_eq!(e, Error::Overflow, "{}", what());
            assert!(
                refusal_documented(snap.state(), technique, check::in_unit(f, unit), pdfs),
                "{}: Overflow, but the accumulator does not overflow",
                what()
            );
            snap.assert_unchanged(s, "learn error");
        }
    }
}

/// Whether `learn` (and the learning half of `record_batch`) may refuse a
/// checked sample with `Overflow`: its accumulator overflows, or the rule is
/// `Optimal` and the contribution `f/q_α` is beyond `MAX_ABS`.
fn refusal_documented<const N: usize, F: FuzzFloat>(
    s: &SampleAllocator<N, F>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) -> bool {
    check::learning_overflows(s, technique, f, pdfs)
        || (!matches!(s.config().strategy(), misalloc::Strategy::Rule(_))
            && Contribution::of(s.mixture(), f, pdfs).allows_overflow())
}

/// `record_batch`: both the state and the batch learn the sample, or neither
/// changes (check errors, `BatchFull` when the quota is full, `Overflow` when
/// learning it overflows or the batch alone refuses it so).
pub fn record_batch_checked<const N: usize, F: FuzzFloat>(
    s: &mut SampleAllocator<N, F>,
    tracked: &mut CheckedBatch<N, F>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) {
    let snap = Snapshot::of(s);
    let batch_before = tracked.batch.clone();
    let batch_bits = check::batch_bits(&tracked.batch);
    // The state checks the sample in its unit, the batch as it comes.
    let unit = check::unit_after(snap.state(), f, pdfs);
    let model = check::sample_error_in_unit(technique, f, pdfs, unit).or(check::sample_error(technique, f, pdfs));
    let result = s.record_batch(&mut tracked.batch, technique, f, pdfs);
    let what = || {
        let before = snap.state();
        format!(
            "record_batch({technique}, {f:e}, {pdfs:?}) at α {:?} ({:?}), plan {:?}",
            before.alpha(),
            before.config().strategy(),
            batch_before.planned()
        )
    };
    let unchanged = |s: &SampleAllocator<N, F>, batch: &Batch<N, F>| {
        snap.assert_unchanged(s, "record_batch error");
        assert!(*batch == batch_before, "record_batch error changed the batch");
        assert_eq!(
            check::batch_bits(batch),
            batch_bits,
            "record_batch error changed the batch bits"
        );
    };
    match (model, result) {
        (Some(e), r) => {
            assert_eq!(r, Err(e), "{}", what());
            unchanged(s, &tracked.batch);
        }
        (None, Ok(())) => {
            let mut want = snap.state().samples();
            want[technique] += 1;
            assert_eq!(s.samples(), want);
            let batch = &tracked.batch;
            assert_eq!(batch.recorded(technique), batch_before.recorded(technique) + 1);
            assert!(batch.recorded(technique) <= u64::from(batch.planned()[technique]));
            assert_eq!(batch.planned(), batch_before.planned());
            snap.assert_alpha_config_unchanged(s, "record_batch");
            tracked.accepted(technique, f, pdfs);
        }
        (None, Err(e)) => {
            match e {
                Error::BatchFull { technique: t } => {
                    assert_eq!(t, technique);
                    assert!(batch_before.recorded(technique) >= u64::from(batch_before.planned()[technique]));
                }
                Error::Overflow => {
                    let mut alone = batch_before.clone();
                    let batch_refuses = alone.record(technique, f, pdfs) == Err(Error::Overflow);
                    assert!(
                        batch_refuses || refusal_documented(snap.state(), technique, check::in_unit(f, unit), pdfs),
                        "{}: Overflow, but neither the accumulator nor the batch overflows",
                        what()
                    );
                }
                e => panic!("{}: {e:?} for a valid sample", what()),
            }
            unchanged(s, &tracked.batch);
        }
    }
}

/// `Batch::record`: as `record_batch` for the batch alone.
pub fn batch_record_checked<const N: usize, F: FuzzFloat>(
    tracked: &mut CheckedBatch<N, F>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) {
    let before = tracked.batch.clone();
    let bits = check::batch_bits(&before);
    let model = check::sample_error(technique, f, pdfs);
    let result = tracked.batch.record(technique, f, pdfs);
    let batch = &tracked.batch;
    match (model, result) {
        (Some(e), r) => assert_eq!(r, Err(e), "Batch::record({technique}, {f:e}, {pdfs:?})"),
        (None, Ok(())) => {
            assert_eq!(batch.recorded(technique), before.recorded(technique) + 1);
            assert!(batch.recorded(technique) <= u64::from(batch.planned()[technique]));
            for i in (0..N).filter(|&i| i != technique) {
                assert_eq!(batch.recorded(i), before.recorded(i));
            }
            tracked.accepted(technique, f, pdfs);
            return;
        }
        (None, Err(Error::BatchFull { technique: t })) => {
            assert_eq!(t, technique);
            assert!(before.recorded(technique) >= u64::from(before.planned()[technique]));
        }
        (None, Err(Error::Overflow)) => {}
        (None, Err(e)) => panic!("Batch::record of a valid sample: {e:?}"),
    }
    assert!(*batch == before, "Batch::record error changed the batch");
    assert_eq!(
        check::batch_bits(batch),
        bits,
        "Batch::record error changed the batch bits"
    );
}

/// The estimators of a batch: `balance` exactly when complete (and not empty),
/// `equal_weights` exactly when every technique has a sample; estimates finite
/// with a standard error that is never NaN, infinite only if some technique
/// has a single sample, and values the sums of the per-technique means of
/// the terms recorded (checked against the reference within rounding).
pub fn batch_checked<const N: usize, F: FuzzFloat>(tracked: &CheckedBatch<N, F>) {
    let batch = &tracked.batch;
    assert_eq!(batch.recorded(N), 0);
    let recorded: [u64; N] = core::array::from_fn(|i| batch.recorded(i));
    for (i, &r) in recorded.iter().enumerate() {
        assert_eq!(
            r, tracked.balance[i].n,
            "technique {i}: recorded {r}, the harness saw {}",
            tracked.balance[i].n
        );
    }
    let complete = recorded.iter().zip(batch.planned()).all(|(&r, &p)| r == u64::from(p));
    assert_eq!(batch.is_complete(), complete);
    let total: u64 = recorded.iter().sum();
    let finite_se = recorded.iter().all(|&r| r != 1);
    match batch.balance() {
        Ok(e) => {
            assert!(complete, "balance of an incomplete batch");
            oracle::estimate(&e);
            assert_eq!(e.samples, total);
            assert_eq!(
                e.standard_error.is_finite(),
                finite_se,
                "balance se {:e} for {recorded:?}",
                e.standard_error
            );
            CheckedBatch::<N, F>::assert_value(&tracked.balance, e.value, "balance");
        }
        Err(Error::BatchIncomplete) => assert!(!complete),
        Err(Error::InvalidEstimate) => assert!(complete && total == 0),
        Err(e) => panic!("balance: {e:?}"),
    }
    match batch.equal_weights() {
        Ok(e) => {
            assert!(recorded.iter().all(|&r| r > 0));
            oracle::estimate(&e);
            assert_eq!(e.samples, total);
            assert_eq!(
                e.standard_error.is_finite(),
                finite_se,
                "equal-weight se {:e}",
                e.standard_error
            );
            CheckedBatch::<N, F>::assert_value(&tracked.equal_weights, e.value, "equal-weight");
        }
        Err(Error::MissingTechnique { technique }) => {
            assert_eq!(Some(technique), recorded.iter().position(|&r| r == 0));
        }
        Err(e) => panic!("equal_weights: {e:?}"),
    }
}

/// `update`: `Frozen` when frozen, `WarmingUp` when some technique has fewer
/// than the warm-up (or two) samples, otherwise α becomes exactly
/// `allocate(rule, moments, costs, floor)` (`Updated`) or, when that is
/// `NoInformation`, is kept (`NoInformation`); `allocate` can fail in no other
/// way on accumulated moments. Only α ever changes.
pub fn update_checked<const N: usize, F: FuzzFloat>(s: &mut SampleAllocator<N, F>) {
    let snap = Snapshot::of(s);
    let before = s.clone();
    let result = s.update();
    let config = before.config();
    let warm = (0..N).all(|i| {
        let t = before.technique(i).expect("in range");
        t.count() >= u64::from(config.warmup().samples()) && t.moments().is_some()
    });
    if before.is_frozen() {
        assert_eq!(result, Update::Frozen);
        snap.assert_unchanged(s, "frozen update");
        return;
    }
    if !warm {
        assert_eq!(
            result,
            Update::WarmingUp,
            "samples {:?}, warm-up {}",
            before.samples(),
            config.warmup().samples()
        );
        snap.assert_unchanged(s, "warming-up update");
        return;
    }
    // The moments the rule reads: those the state keeps, in its unit.
    let moments: [TechniqueMoments<F>; N] =
        core::array::from_fn(|i| before.technique(i).and_then(|t| t.moments()).expect("warm"));
    for m in &moments {
        oracle::moments_valid(m);
    }
    if !matches!(config.strategy(), misalloc::Strategy::Rule(_)) {
        // Optimal and KleissPittau step from the gradient window, which is not readable: the
        // outcome is a valid α that only α (and the hidden window) changed, or
        // no change at all; a second update finds the window empty.
        match result {
            Update::Updated => {
                oracle::mixture(s.mixture(), config.floor());
                for i in 0..N {
                    assert!(s.technique(i) == before.technique(i), "update changed accumulator {i}");
                }
                let again_snap = Snapshot::of(s);
                assert_eq!(s.update(), Update::NoInformation, "the window was not emptied");
                again_snap.assert_unchanged(s, "update on an empty window");
            }
            Update::NoInformation => snap.assert_unchanged(s, "no-information update"),
            other => panic!("sample-driven update on warm moments gave {other:?}"),
        }
        return;
    }
    let misalloc::Strategy::Rule(rule) = config.strategy() else {
        unreachable!("the sample-driven strategies returned above")
    };
    let expected = allocate(rule, &moments, config.costs(), config.floor());
    match expected {
        Ok(m) => {
            assert_eq!(result, Update::Updated);
            let got: Vec<u64> = s.alpha().iter().map(|a| a.to_bits64()).collect();
            let want: Vec<u64> = m.as_array().iter().map(|a| a.to_bits64()).collect();
            assert_eq!(got, want, "update α is not allocate(...)");
            assert_only_alpha_changed(s, &before);
        }
        Err(Error::NoInformation) => {
            assert_eq!(result, Update::NoInformation);
            snap.assert_unchanged(s, "no-information update");
        }
        Err(e) => panic!("allocate on accumulated moments {moments:?} failed with {e:?}"),
    }
    // A second update on the same moments gives the same α, bit for bit.
    let again_snap = Snapshot::of(s);
    let again = s.update();
    assert_eq!(again, result);
    again_snap.assert_unchanged(s, "repeated update");
}

/// Everything but α is as in `before`, bit for bit.
fn assert_only_alpha_changed<const N: usize, F: FuzzFloat>(s: &SampleAllocator<N, F>, before: &SampleAllocator<N, F>) {
    for i in 0..N {
        assert!(s.technique(i) == before.technique(i), "update changed accumulator {i}");
        let bits = |s: &SampleAllocator<N, F>| {
            let t = s.technique(i).expect("in range");
            (
                check::running_bits(&t.balance_stream()),
                check::running_bits(&t.own_stream()),
            )
        };
        assert_eq!(bits(s), bits(before), "update changed accumulator {i} (bits)");
    }
    let est = |s: &SampleAllocator<N, F>| {
        s.estimate()
            .map(|e| [e.value.to_bits64(), e.standard_error.to_bits64(), e.samples])
    };
    assert_eq!(est(s), est(before), "update changed the estimate");
    assert_eq!(s.is_frozen(), before.is_frozen());
    assert!(s.config() == before.config());
}

/// `merge`: counts add up, α, configuration and frozen flag stay, the other
/// state is untouched; `Overflow` (the only error) exactly when combining
/// some technique's accumulators or the one-sample streams overflows (for
/// `f32`: in particular when a count would pass `u32::MAX`), and it changes
/// nothing.
pub fn merge_checked<const N: usize, F: FuzzFloat>(s: &mut Tracked<N, F>, other: &Tracked<N, F>) {
    let snap = Snapshot::of(&s.mis);
    let other_snap = Snapshot::of(&other.mis);
    let result = s.mis.merge(&other.mis);
    other_snap.assert_unchanged(&other.mis, "merge changed its argument");
    let before = snap.state();
    // The other's statistics, in this state's unit (or this state takes the
    // other's, having none yet).
    let shift = match (before.scale_exponent(), other.mis.scale_exponent()) {
        (Some(a), Some(b)) => b - a,
        _ => 0,
    };
    let techniques_overflow = (0..N).any(|i| {
        let (a, b) = (
            before.technique(i).expect("in range"),
            other.mis.technique(i).expect("in range"),
        );
        b.rescaled(shift).and_then(|b| a.merged(&b)).is_err()
    });
    let window_overflows = other
        .mis
        .adapter()
        .window()
        .iter()
        .any(|&w| (w.to_f64() * 2f64.powi(2 * shift)).abs() > F::MAX.to_f64());
    let streams = other.one_sample.rescaled(shift).and_then(|o| s.one_sample.merged(&o));
    let counts_overflow = (0..N).any(|i| {
        before.samples()[i]
            .checked_add(other.mis.samples()[i])
            .is_none_or(|n| n > F::MAX_COUNT)
    }) || s
        .one_sample
        .count()
        .checked_add(other.one_sample.count())
        .is_none_or(|n| n > F::MAX_COUNT);
    match result {
        Ok(()) => {
            assert!(
                !techniques_overflow && !counts_overflow,
                "merge succeeded though an accumulator overflows"
            );
            let want: [u64; N] = core::array::from_fn(|i| before.samples()[i] + other.mis.samples()[i]);
            assert_eq!(s.mis.samples(), want);
            s.one_sample = streams.expect("merge succeeded, so the one-sample streams combine");
            snap.assert_alpha_config_unchanged(&s.mis, "merge");
            if other.mis.samples() == [0; N] && other.mis.estimate().is_none() {
                snap.assert_unchanged(&s.mis, "merging an empty state");
            }
        }
        Err(e) => {
            assert_eq!(e, Error::Overflow, "merge");
            assert!(
                techniques_overflow || streams.is_err() || window_overflows,
                "merge refused with Overflow, but every accumulator combines"
            );
            snap.assert_unchanged(&s.mis, "merge error");
        }
    }
}

/// A sampling loop on `[0, 1]` with `p_k(x) = (k + 1) x^k` (drawn by inverse
/// CDF), a small family of integrands times `scale`, `select_rng` for the
/// technique and an update every 16 samples, all checked.
pub fn simulate<const N: usize, F: FuzzFloat>(s: &mut Tracked<N, F>, seed: u64, count: u8, integrand: u8, scale: F) {
    simulate_on(s, seed, count, integrand, scale);
}

/// What [`simulate_on`] drives: a state (or several in step) that selects from
/// its mixture, records the samples and updates, each call checked.
pub(crate) trait Sampler<const N: usize, F: FuzzFloat> {
    /// The mixture the next technique is selected from.
    fn mixture(&self) -> &Mixture<N, F>;
    /// Records a sample, checked.
    fn record(&mut self, technique: usize, f: F, pdfs: &[F; N]);
    /// Updates, checked.
    fn update(&mut self);
}

impl<const N: usize, F: FuzzFloat> Sampler<N, F> for Tracked<N, F> {
    fn mixture(&self) -> &Mixture<N, F> {
        self.mis.mixture()
    }
    fn record(&mut self, technique: usize, f: F, pdfs: &[F; N]) {
        record_checked(self, technique, f, pdfs);
    }
    fn update(&mut self) {
        update_checked(&mut self.mis);
    }
}

/// The loop of [`simulate`] on any [`Sampler`]: `count` samples from the
/// seed's `SplitMix`, the technique by `select_rng` (checked against the
/// oracle) from the sampler's mixture, an update after every 16th.
pub(crate) fn simulate_on<const N: usize, F: FuzzFloat>(
    s: &mut impl Sampler<N, F>,
    seed: u64,
    count: u8,
    integrand: u8,
    scale: F,
) {
    let mut rng = SplitMix(seed);
    for step in 0..count {
        let bits = rng.next_u64();
        let i = oracle::select_rng_checked(s.mixture(), &[bits]);
        let u = F::unit_interval(rng.next_u64());
        let x = u.powf(F::ONE / (F::from_usize(i) + F::ONE));
        let pdfs: [F; N] = core::array::from_fn(|k| (F::from_usize(k) + F::ONE) * x.powi(k as i32));
        let f = scale
            * match integrand % 8 {
                0 => F::ZERO,
                1 => F::ONE,
                2 => x * x,
                3 => F::ONE / x.sqrt(),
                4 => x.powi(N as i32 + 2),
                5 => lit::<F>(0.3) - x,
                6 => F::from_u32(u32::from(x > lit(0.9))),
                // 1e-300 in f64; in f32 a value as far down its range (below
                // MIN_POSITIVE, so f·x is subnormal for small x).
                _ => tiny::<F>() * x,
            };
        s.record(i, f, &pdfs);
        if step % 16 == 15 {
            s.update();
        }
    }
}

/// The "tiny" integrand scale of [`simulate`]: `1e-300` in `f64`, `1e-38` in `f32`.
fn tiny<F: FuzzFloat>() -> F {
    if F::MIN_POSITIVE.to_f64() < 1e-300 {
        lit(1e-300)
    } else {
        lit(1e-38)
    }
}
