//! Target `ops`: a sequence of operations on two [`SampleAllocator`] states
//! (`main`, `other`) and a [`Batch`], with every invariant checked after every
//! operation.
//!
//! Input: technique count byte (1, 2, 3, 8), the two configurations, then
//! operations until the input ends (at most [`MAX_OPS`]). See [`Op`] for the
//! operation codes.

use crate::check::{self, Snapshot};
use crate::input::{self, first, Encoder};
use crate::laws;
use crate::rng::SplitMix;
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{
    allocate, one_sample_balance, unit_interval, Batch, Config, Error, Rule, SampleAllocator, TechniqueMoments, Update,
};
use rand_core::Rng;

/// The most operations one input runs.
pub const MAX_OPS: usize = 512;

/// A configuration as read from the input (not yet validated).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigIn {
    /// The rule.
    pub rule: Rule,
    /// Costs (first N used), [`input::pos`]-coded.
    pub costs: [f64; 8],
    /// Floor, [`input::frac`]-coded.
    pub floor: f64,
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
pub enum Op {
    /// 0: `record` (who byte, technique, `f` as [`input::val`], N pdfs as [`input::pos`]).
    Record {
        who: Who,
        technique: usize,
        f: f64,
        pdfs: [f64; 8],
    },
    /// 1: `learn` (same fields).
    Learn {
        who: Who,
        technique: usize,
        f: f64,
        pdfs: [f64; 8],
    },
    /// 2: `main.record_batch` into the batch (technique, f, pdfs).
    RecordBatch { technique: usize, f: f64, pdfs: [f64; 8] },
    /// 3: `Batch::record` (technique, f, pdfs).
    BatchRecord { technique: usize, f: f64, pdfs: [f64; 8] },
    /// 4: the batch becomes `main.plan_batch(budget, min)` (two counts).
    PlanBatch { budget: u32, min: u32 },
    /// 5: `update`.
    Update(Who),
    /// 6: `freeze`.
    Freeze(Who),
    /// 7: `unfreeze`.
    Unfreeze(Who),
    /// 8: `main.select(u)` (`u` a [`input::num`]).
    Select(f64),
    /// 9: `main.select_rng` from an RNG fed with one input `u64`.
    SelectRng(u64),
    /// 10: `main.sample_budget(budget, min)` (two counts).
    SampleBudget { budget: u32, min: u32 },
    /// 11: `main.cost_budget(budget)` (a [`input::num`]).
    CostBudget(f64),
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
        scale: f64,
    },
    /// 15: the state is rebuilt from its configuration.
    Reset(Who),
}

/// A whole `ops` input.
#[derive(Clone, Debug, PartialEq)]
pub struct OpsInput {
    /// The technique count.
    pub n: usize,
    /// The configuration of `main`.
    pub main: ConfigIn,
    /// The configuration of `other`.
    pub other: ConfigIn,
    /// The operations.
    pub ops: Vec<Op>,
}

/// A count: byte `b < 192` is `b`, else the next `u32`.
fn count(u: &mut Unstructured) -> Result<u32> {
    Ok(match input::byte(u)? {
        b @ 0..=191 => u32::from(b),
        _ => u32::arbitrary(u)?,
    })
}

fn encode_count(e: &mut Encoder, x: u32) {
    if x < 192 {
        e.u8(x as u8);
    } else {
        e.u8(0xff).u32(x);
    }
}

fn who(u: &mut Unstructured) -> Result<Who> {
    Ok(if input::byte(u)? & 1 == 0 {
        Who::Main
    } else {
        Who::Other
    })
}

fn config_in(u: &mut Unstructured, n: usize) -> Result<ConfigIn> {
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

fn sample(u: &mut Unstructured, n: usize) -> Result<(usize, f64, [f64; 8])> {
    let technique = input::technique(u, n)?;
    let f = input::val(u)?;
    let pdfs = input::array8(u, n, input::pos)?;
    Ok((technique, f, pdfs))
}

fn op(u: &mut Unstructured, n: usize) -> Result<Op> {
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
            budget: count(u)?,
            min: count(u)?,
        },
        5 => Op::Update(who(u)?),
        6 => Op::Freeze(who(u)?),
        7 => Op::Unfreeze(who(u)?),
        8 => Op::Select(input::num(u)?),
        9 => Op::SelectRng(u64::arbitrary(u)?),
        10 => Op::SampleBudget {
            budget: count(u)?,
            min: count(u)?,
        },
        11 => Op::CostBudget(input::num(u)?),
        12 => Op::Merge(match input::byte(u)? % 3 {
            0 => MergeKind::MainFromOther,
            1 => MergeKind::OtherFromMain,
            _ => MergeKind::MainFromItself,
        }),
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

impl<'a> Arbitrary<'a> for OpsInput {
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

impl OpsInput {
    /// The bytes that decode to this input (for seeds).
    pub fn encode(&self) -> Vec<u8> {
        let mut e = Encoder::new();
        let n = self.n;
        e.technique_count(n);
        for c in [&self.main, &self.other] {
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
        let who = |w: Who| if w == Who::Main { 0 } else { 1 };
        let sample = |e: &mut Encoder, t: usize, f: f64, pdfs: &[f64; 8]| {
            e.technique(t).val(f);
            for &p in &pdfs[..n] {
                e.pos(p);
            }
        };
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
                    encode_count(&mut e, budget);
                    encode_count(&mut e, min);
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
                    encode_count(&mut e, budget);
                    encode_count(&mut e, min);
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
pub fn run(input: &OpsInput) {
    match input.n {
        1 => run_n::<1>(input),
        2 => run_n::<2>(input),
        3 => run_n::<3>(input),
        _ => run_n::<8>(input),
    }
}

/// The configuration, or the error `SampleAllocator::new` must give for it:
/// the first bad cost, then the floor, then the warm-up.
fn config<const N: usize>(c: &ConfigIn) -> (Config<N>, Option<Error>) {
    let costs: [f64; N] = first(&c.costs);
    let config = Config::<N>::new(c.rule).costs(costs).floor(c.floor).warmup(c.warmup);
    let expected = if let Some(technique) = costs.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
        Some(Error::InvalidCost { technique })
    } else if !check::floor_valid(N, c.floor) {
        Some(Error::InvalidFloor)
    } else if !(2..=u64::from(u16::MAX)).contains(&c.warmup) {
        Some(Error::InvalidWarmup)
    } else {
        None
    };
    (config, expected)
}

/// A state for the configuration, or (if it is invalid, which `new` must
/// report exactly) the default configuration for its rule.
fn build<const N: usize>(c: &ConfigIn) -> SampleAllocator<N> {
    let (config, expected) = config::<N>(c);
    assert_eq!(config.validate().err(), expected, "Config::validate for {c:?}");
    let state = match (SampleAllocator::new(config), expected) {
        (Ok(s), None) => s,
        (Err(e), Some(want)) => {
            assert_eq!(e, want, "SampleAllocator::new for {c:?}");
            SampleAllocator::new(Config::new(c.rule)).expect("the default configuration is valid")
        }
        (r, want) => panic!("SampleAllocator::new for {c:?}: {r:?}, expected error {want:?}"),
    };
    let fresh = state;
    assert_eq!(fresh.samples(), [0; N]);
    assert!(fresh.estimate().is_none());
    assert!(!fresh.is_frozen());
    assert_eq!(fresh.alpha(), misalloc::Mixture::<N>::equal().as_array());
    check::allocator(&fresh);
    state
}

struct World<const N: usize> {
    main: SampleAllocator<N>,
    other: SampleAllocator<N>,
    main_config: ConfigIn,
    other_config: ConfigIn,
    batch: Batch<N>,
}

impl<const N: usize> World<N> {
    fn state(&mut self, who: Who) -> &mut SampleAllocator<N> {
        match who {
            Who::Main => &mut self.main,
            Who::Other => &mut self.other,
        }
    }
}

fn run_n<const N: usize>(input: &OpsInput) {
    let mut w = World::<N> {
        main: build::<N>(&input.main),
        other: build::<N>(&input.other),
        main_config: input.main,
        other_config: input.other,
        batch: Batch::new([0; N]),
    };
    w.batch = w.main.plan_batch(16, 1);
    for op in &input.ops {
        apply(&mut w, op);
        check::allocator(&w.main);
        check::allocator(&w.other);
        batch_checked(&w.batch);
    }
}

fn apply<const N: usize>(w: &mut World<N>, op: &Op) {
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
            learn_checked(w.state(who), technique, f, &first(pdfs));
        }
        Op::RecordBatch { technique, f, ref pdfs } => {
            record_batch_checked(&mut w.main, &mut w.batch, technique, f, &first(pdfs));
        }
        Op::BatchRecord { technique, f, ref pdfs } => {
            batch_record_checked(&mut w.batch, technique, f, &first(pdfs));
        }
        Op::PlanBatch { budget, min } => {
            let batch = w.main.plan_batch(budget, min);
            assert_eq!(
                batch.planned(),
                &laws::sample_budget_checked(w.main.mixture(), budget, min)
            );
            assert!((0..N).all(|i| batch.recorded(i) == 0));
            w.batch = batch;
        }
        Op::Update(who) => update_checked(w.state(who)),
        Op::Freeze(who) => {
            let s = w.state(who);
            let before = *s;
            s.freeze();
            assert!(s.is_frozen());
            let mut back = *s;
            if !before.is_frozen() {
                back.unfreeze();
            }
            Snapshot::of(&before).assert_unchanged(&back, "freeze changed more than the flag");
            update_checked(s);
        }
        Op::Unfreeze(who) => {
            let s = w.state(who);
            let before = *s;
            s.unfreeze();
            assert!(!s.is_frozen());
            let mut back = *s;
            if before.is_frozen() {
                back.freeze();
            }
            Snapshot::of(&before).assert_unchanged(&back, "unfreeze changed more than the flag");
        }
        Op::Select(u) => {
            let i = laws::select_checked(w.main.mixture(), u);
            assert_eq!(w.main.select(u), i);
        }
        Op::SelectRng(bits) => {
            let i = laws::select_rng_checked(w.main.mixture(), &[bits]);
            let mut rng = crate::rng::FedRng::new(vec![bits]);
            assert_eq!(w.main.select_rng(&mut rng), i);
            assert_eq!(rng.draws, 1);
        }
        Op::SampleBudget { budget, min } => {
            let counts = laws::sample_budget_checked(w.main.mixture(), budget, min);
            assert_eq!(w.main.sample_budget(budget, min), counts);
        }
        Op::CostBudget(budget) => {
            let r = laws::cost_budget_checked(w.main.mixture(), w.main.config().get_costs(), budget);
            assert_eq!(w.main.cost_budget(budget), r);
        }
        Op::Merge(kind) => match kind {
            MergeKind::MainFromOther => merge_checked(&mut w.main, &w.other.clone()),
            MergeKind::OtherFromMain => merge_checked(&mut w.other, &w.main.clone()),
            MergeKind::MainFromItself => {
                let copy = w.main;
                merge_checked(&mut w.main, &copy);
            }
        },
        Op::Sequence(steps) => laws::sequence_checked(w.main.mixture(), steps),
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
            *w.state(who) = build::<N>(&c);
        }
    }
}

/// `record`: a sample that fails the documented checks gets exactly their
/// error; one that passes is recorded (counts +1, the contribution returned is
/// `one_sample_balance` of the α it was drawn with, α and configuration kept)
/// or refused with `ZeroMixtureDensity` (exactly when `q_α = 0`) or `Overflow`.
/// Any error leaves the state bit for bit as it was.
pub fn record_checked<const N: usize>(s: &mut SampleAllocator<N>, technique: usize, f: f64, pdfs: &[f64; N]) {
    let snap = Snapshot::of(s);
    let before = snap.state();
    let model = check::sample_error(technique, f, pdfs);
    let result = s.record(technique, f, pdfs);
    let mut twin = *before;
    let learned = twin.learn(technique, f, pdfs);
    let q = before.mixture().density(pdfs);
    match (model, result) {
        (Some(e), r) => {
            assert_eq!(r, Err(e), "record({technique}, {f:e}, {pdfs:?})");
            assert_eq!(learned, Err(e), "learn({technique}, {f:e}, {pdfs:?})");
            snap.assert_unchanged(s, "record error");
        }
        (None, Ok(c)) => {
            assert!(q > 0.0, "record succeeded with q_α = {q:e}");
            assert!(c.is_finite() && c.abs() <= misalloc::MAX_ABS, "contribution {c:e}");
            assert_eq!(c.to_bits(), (f / q).to_bits(), "contribution is not f / q_α");
            let osb = one_sample_balance(before.mixture(), technique, f, pdfs);
            assert_eq!(osb.map(f64::to_bits), Ok(c.to_bits()), "one_sample_balance differs");
            assert_eq!(learned, Ok(()), "record succeeded but learn failed");
            for i in 0..N {
                assert!(
                    s.technique(i) == twin.technique(i),
                    "record and learn learned differently"
                );
            }
            let mut want = before.samples();
            want[technique] += 1;
            assert_eq!(s.samples(), want);
            let n_before = before.estimate().map_or(0, |e| e.samples);
            assert_eq!(s.estimate().map(|e| e.samples), Some(n_before + 1));
            snap.assert_alpha_config_unchanged(s, "record");
        }
        (None, Err(e)) => {
            match e {
                Error::ZeroMixtureDensity => assert_eq!(q, 0.0, "ZeroMixtureDensity with q_α = {q:e}"),
                Error::Overflow => {}
                e => panic!("record({technique}, {f:e}, {pdfs:?}) of a valid sample: {e:?}"),
            }
            snap.assert_unchanged(s, "record error");
        }
    }
}

/// `learn`: as `record` without the one-sample estimate (no `ZeroMixtureDensity`).
pub fn learn_checked<const N: usize>(s: &mut SampleAllocator<N>, technique: usize, f: f64, pdfs: &[f64; N]) {
    let snap = Snapshot::of(s);
    let model = check::sample_error(technique, f, pdfs);
    let result = s.learn(technique, f, pdfs);
    match (model, result) {
        (Some(e), r) => {
            assert_eq!(r, Err(e), "learn({technique}, {f:e}, {pdfs:?})");
            snap.assert_unchanged(s, "learn error");
        }
        (None, Ok(())) => {
            let mut want = snap.state().samples();
            want[technique] += 1;
            assert_eq!(s.samples(), want);
            let est = |s: &SampleAllocator<N>| {
                s.estimate()
                    .map(|e| [e.value.to_bits(), e.standard_error.to_bits(), e.samples])
            };
            assert_eq!(est(s), est(snap.state()), "learn changed the one-sample estimate");
            snap.assert_alpha_config_unchanged(s, "learn");
        }
        (None, Err(e)) => {
            assert_eq!(e, Error::Overflow, "learn of a valid sample");
            snap.assert_unchanged(s, "learn error");
        }
    }
}

/// `record_batch`: both the state and the batch learn the sample, or neither
/// changes (check errors, `BatchFull` when the quota is full, `Overflow`).
pub fn record_batch_checked<const N: usize>(
    s: &mut SampleAllocator<N>,
    batch: &mut Batch<N>,
    technique: usize,
    f: f64,
    pdfs: &[f64; N],
) {
    let snap = Snapshot::of(s);
    let batch_before = *batch;
    let batch_bits = check::batch_bits(batch);
    let model = check::sample_error(technique, f, pdfs);
    let result = s.record_batch(batch, technique, f, pdfs);
    let unchanged = |s: &SampleAllocator<N>, batch: &Batch<N>| {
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
            assert_eq!(r, Err(e), "record_batch({technique}, {f:e}, {pdfs:?})");
            unchanged(s, batch);
        }
        (None, Ok(())) => {
            let mut want = snap.state().samples();
            want[technique] += 1;
            assert_eq!(s.samples(), want);
            assert_eq!(batch.recorded(technique), batch_before.recorded(technique) + 1);
            assert!(batch.recorded(technique) <= u64::from(batch.planned()[technique]));
            assert_eq!(batch.planned(), batch_before.planned());
            snap.assert_alpha_config_unchanged(s, "record_batch");
        }
        (None, Err(e)) => {
            match e {
                Error::BatchFull { technique: t } => {
                    assert_eq!(t, technique);
                    assert!(batch_before.recorded(technique) >= u64::from(batch_before.planned()[technique]));
                }
                Error::Overflow => {}
                e => panic!("record_batch of a valid sample: {e:?}"),
            }
            unchanged(s, batch);
        }
    }
}

/// `Batch::record`: as `record_batch` for the batch alone.
pub fn batch_record_checked<const N: usize>(batch: &mut Batch<N>, technique: usize, f: f64, pdfs: &[f64; N]) {
    let before = *batch;
    let bits = check::batch_bits(batch);
    let model = check::sample_error(technique, f, pdfs);
    let result = batch.record(technique, f, pdfs);
    match (model, result) {
        (Some(e), r) => assert_eq!(r, Err(e), "Batch::record({technique}, {f:e}, {pdfs:?})"),
        (None, Ok(())) => {
            assert_eq!(batch.recorded(technique), before.recorded(technique) + 1);
            assert!(batch.recorded(technique) <= u64::from(batch.planned()[technique]));
            for i in (0..N).filter(|&i| i != technique) {
                assert_eq!(batch.recorded(i), before.recorded(i));
            }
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
/// has a single sample.
pub fn batch_checked<const N: usize>(batch: &Batch<N>) {
    assert_eq!(batch.recorded(N), 0);
    let recorded: [u64; N] = core::array::from_fn(|i| batch.recorded(i));
    let complete = recorded.iter().zip(batch.planned()).all(|(&r, &p)| r == u64::from(p));
    assert_eq!(batch.is_complete(), complete);
    let total: u64 = recorded.iter().sum();
    let finite_se = recorded.iter().all(|&r| r != 1);
    match batch.balance() {
        Ok(e) => {
            assert!(complete, "balance of an incomplete batch");
            check::estimate(&e);
            assert_eq!(e.samples, total);
            assert_eq!(
                e.standard_error.is_finite(),
                finite_se,
                "balance se {:e} for {recorded:?}",
                e.standard_error
            );
        }
        Err(Error::BatchIncomplete) => assert!(!complete),
        Err(Error::InvalidEstimate) => assert!(complete && total == 0),
        Err(e) => panic!("balance: {e:?}"),
    }
    match batch.equal_weights() {
        Ok(e) => {
            assert!(recorded.iter().all(|&r| r > 0));
            check::estimate(&e);
            assert_eq!(e.samples, total);
            assert_eq!(
                e.standard_error.is_finite(),
                finite_se,
                "equal-weight se {:e}",
                e.standard_error
            );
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
pub fn update_checked<const N: usize>(s: &mut SampleAllocator<N>) {
    let snap = Snapshot::of(s);
    let before = *s;
    let result = s.update();
    let config = before.config();
    let warm = (0..N).all(|i| {
        let t = before.technique(i).expect("in range");
        t.count() >= config.get_warmup() && t.moments().is_some()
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
            config.get_warmup()
        );
        snap.assert_unchanged(s, "warming-up update");
        return;
    }
    let moments: [TechniqueMoments; N] = core::array::from_fn(|i| before.moments(i).expect("warm"));
    for m in &moments {
        check::moments_valid(m);
    }
    if config.get_rule() == Rule::Optimal {
        // Its step depends on the gradient window, which is not readable: the
        // outcome is a valid α that only α (and the hidden window) changed, or
        // no change at all; a second update finds the window empty.
        match result {
            Update::Updated => {
                check::mixture(s.mixture(), config.get_floor());
                for i in 0..N {
                    assert!(s.technique(i) == before.technique(i), "update changed accumulator {i}");
                }
                let again_snap = Snapshot::of(s);
                assert_eq!(s.update(), Update::NoInformation, "the window was not emptied");
                again_snap.assert_unchanged(s, "update on an empty window");
            }
            Update::NoInformation => snap.assert_unchanged(s, "no-information update"),
            other => panic!("Optimal update on warm moments gave {other:?}"),
        }
        return;
    }
    let expected = allocate(config.get_rule(), &moments, config.get_costs(), config.get_floor());
    match expected {
        Ok(m) => {
            assert_eq!(result, Update::Updated);
            let got: Vec<u64> = s.alpha().iter().map(|a| a.to_bits()).collect();
            let want: Vec<u64> = m.as_array().iter().map(|a| a.to_bits()).collect();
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
fn assert_only_alpha_changed<const N: usize>(s: &SampleAllocator<N>, before: &SampleAllocator<N>) {
    for i in 0..N {
        assert!(s.technique(i) == before.technique(i), "update changed accumulator {i}");
        let bits = |s: &SampleAllocator<N>| {
            let t = s.technique(i).expect("in range");
            (
                check::running_bits(&t.balance_stream()),
                check::running_bits(&t.own_stream()),
            )
        };
        assert_eq!(bits(s), bits(before), "update changed accumulator {i} (bits)");
    }
    let est = |s: &SampleAllocator<N>| {
        s.estimate()
            .map(|e| [e.value.to_bits(), e.standard_error.to_bits(), e.samples])
    };
    assert_eq!(est(s), est(before), "update changed the estimate");
    assert_eq!(s.is_frozen(), before.is_frozen());
    assert!(s.config() == before.config());
}

/// `merge`: counts add up, α, configuration and frozen flag stay, the other
/// state is untouched; `Overflow` (the only error) changes nothing.
pub fn merge_checked<const N: usize>(s: &mut SampleAllocator<N>, other: &SampleAllocator<N>) {
    let snap = Snapshot::of(s);
    let other_snap = Snapshot::of(other);
    let result = s.merge(other);
    other_snap.assert_unchanged(other, "merge changed its argument");
    match result {
        Ok(()) => {
            let want: [u64; N] = core::array::from_fn(|i| snap.state().samples()[i] + other.samples()[i]);
            assert_eq!(s.samples(), want);
            let n = |s: &SampleAllocator<N>| s.estimate().map_or(0, |e| e.samples);
            assert_eq!(n(s), n(snap.state()) + n(other));
            snap.assert_alpha_config_unchanged(s, "merge");
            if other.samples() == [0; N] && other.estimate().is_none() {
                snap.assert_unchanged(s, "merging an empty state");
            }
        }
        Err(e) => {
            assert_eq!(e, Error::Overflow, "merge");
            snap.assert_unchanged(s, "merge error");
        }
    }
}

/// A sampling loop on `[0, 1]` with `p_k(x) = (k + 1) x^k` (drawn by inverse
/// CDF), a small family of integrands times `scale`, `select_rng` for the
/// technique and an update every 16 samples, all checked.
pub fn simulate<const N: usize>(s: &mut SampleAllocator<N>, seed: u64, count: u8, integrand: u8, scale: f64) {
    let mut rng = SplitMix(seed);
    for step in 0..count {
        let bits = rng.next_u64();
        let i = laws::select_rng_checked(s.mixture(), &[bits]);
        let u = unit_interval(rng.next_u64());
        let x = u.powf(1.0 / (i as f64 + 1.0));
        let pdfs: [f64; N] = core::array::from_fn(|k| (k as f64 + 1.0) * x.powi(k as i32));
        let f = scale
            * match integrand % 8 {
                0 => 0.0,
                1 => 1.0,
                2 => x * x,
                3 => 1.0 / x.sqrt(),
                4 => x.powi(N as i32 + 2),
                5 => 0.3 - x,
                6 => f64::from(u8::from(x > 0.9)),
                _ => 1e-300 * x,
            };
        record_checked(s, i, f, &pdfs);
        if step % 16 == 15 {
            update_checked(s);
        }
    }
}
