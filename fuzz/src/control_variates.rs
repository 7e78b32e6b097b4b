//! Target `control_variates`: a [`SampleAllocator`] with the
//! [`ControlVariates`] estimator (three techniques), a fork of it and a
//! controlled [`Batch`], under every [`misalloc::Strategy`] (the configuration
//! comes from the input), with every invariant checked after every operation;
//! and [`misalloc::fit_control_variates`] on arbitrary [`CoMoments`].
//!
//! Input: the configuration (as in `ops`: rule byte, 3 costs, floor, warm-up),
//! then operations until the input ends (at most [`MAX_OPS`]); see [`Op`] for
//! the codes.
//!
//! Beyond the oracle's invariants of both states (α finite, on the simplex and
//! at least the floor; every accumulator valid; the estimate never NaN, its
//! standard error `≥ 0` or `+∞`; a fit of the co-moments exactly
//! `oracle::fit_checked`'s, the plain mean when it keeps nothing), each
//! operation is checked against what it documents: a sample that fails the
//! documented checks gets exactly their error and changes nothing; an
//! accepted `record` moves the co-moments exactly as
//! [`ControlVariates::push`] of the sample at the α it was drawn with, and a
//! refused one is refused for a documented reason only (`ZeroMixtureDensity`
//! when every `α_k p_k` is zero; `Overflow` when the technique's accumulator,
//! the contribution or the co-moments would overflow); `learn` and
//! `record_batch` leave the co-moments alone; a controlled batch's co-moments
//! move exactly as `push` with the shares `N_k / Σ N` of its plan; `merge` is
//! exactly [`ControlVariates::merged`] of the two, or `Overflow` with nothing
//! changed; `update` is `allocate` bit for bit under a rule, and under
//! `Strategy::Optimal` (whose gradient is taken on the control-variate
//! residual) a valid α that changes nothing else.
//!
//! Generic over the float type: `control_variates` runs it in `f64`,
//! `control_variates_f32` in `f32`.

use crate::check::{self, Contribution, Snapshot};
use crate::float::{lit, FuzzFloat};
use crate::input::{self, Encoder};
use crate::ops::{self, encode_who, who, ConfigIn, MergeKind, Who};
use crate::rng::SplitMix;
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{Batch, CoMoments, ControlVariates, Error, Estimator, SampleAllocator, TechniqueMoments, Update};
use misalloc_support::oracle::{self, estimate_bits, same_control_variates};
use rand_core::Rng;

/// The most operations one input runs.
pub const MAX_OPS: usize = 384;

/// The technique count of the target.
pub const N: usize = 3;

/// The state under test.
pub type CvAllocator<F> = SampleAllocator<N, F, ControlVariates<N, F>>;
/// A batch with the pooled co-moments.
pub type CvBatch<F> = Batch<N, F, ControlVariates<N, F>>;

/// One operation. Tag byte modulo 12, in this order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op<F: FuzzFloat = f64> {
    /// 0: `record` (who byte, technique, `f` as [`input::val`], 3 pdfs as [`input::pos`]).
    Record {
        who: Who,
        technique: usize,
        f: F,
        pdfs: [F; N],
    },
    /// 1: `learn` (same fields).
    Learn {
        who: Who,
        technique: usize,
        f: F,
        pdfs: [F; N],
    },
    /// 2: the main state's `record_batch` into the controlled batch.
    RecordBatch { technique: usize, f: F, pdfs: [F; N] },
    /// 3: `Batch::record` into the controlled batch alone.
    BatchRecord { technique: usize, f: F, pdfs: [F; N] },
    /// 4: the batch becomes `plan_controlled_batch(budget, min)` of the main state (two counts).
    PlanBatch { budget: u32, min: u32 },
    /// 5: `update` (who byte).
    Update(Who),
    /// 6: the fork becomes `main.fork()`.
    Fork,
    /// 7: merge (kind byte: fork into main, main into fork, main into itself).
    Merge(MergeKind),
    /// 8: the estimate through every path (`estimate`, `Estimator::estimate`,
    /// `fit`), and the batch's `controlled`.
    Estimate,
    /// 9: `fit_control_variates` on arbitrary co-moments (a count code, then
    /// 16 [`input::num`]: `ȳ`, `Σ(y − ȳ)²`, `z̄`, `S_ZZ` row by row, `S_ZY`).
    Fit(CoMoments<N, F>),
    /// 10: a simulated sampling loop (who, seed u64, count byte, integrand
    /// byte, scale as [`input::val`]): `count` samples selected with
    /// `select_rng`, recorded, and an update every 16.
    Simulate {
        who: Who,
        seed: u64,
        count: u8,
        integrand: u8,
        scale: F,
    },
    /// 11: `freeze` or `unfreeze` (who byte), whichever changes the flag.
    Toggle(Who),
}

/// A whole `control_variates` input.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlVariatesInput<F: FuzzFloat = f64> {
    /// The configuration of the main state (the fork copies it).
    pub config: ConfigIn<F>,
    /// The operations.
    pub ops: Vec<Op<F>>,
}

fn sample<F: FuzzFloat>(u: &mut Unstructured) -> Result<(usize, F, [F; N])> {
    let (technique, f, pdfs) = ops::sample(u, N)?;
    Ok((technique, f, input::first(&pdfs)))
}

/// A co-moment count: a byte below 250 as it is, 250 `u64::MAX`, 251
/// `u32::MAX`, 252 `2^53`, any other byte followed by the `u64`.
fn co_count(u: &mut Unstructured) -> Result<u64> {
    Ok(match input::byte(u)? {
        b @ 0..=249 => u64::from(b),
        250 => u64::MAX,
        251 => u64::from(u32::MAX),
        252 => 1 << 53,
        _ => u64::arbitrary(u)?,
    })
}

fn encode_co_count(e: &mut Encoder, n: u64) {
    match n {
        0..=249 => e.u8(n as u8),
        u64::MAX => e.u8(250),
        x if x == u64::from(u32::MAX) => e.u8(251),
        x if x == 1 << 53 => e.u8(252),
        x => e.u8(255).u64(x),
    };
}

fn co_moments<F: FuzzFloat>(u: &mut Unstructured) -> Result<CoMoments<N, F>> {
    let count = co_count(u)?;
    let y_mean = input::num(u)?;
    let y_sum_sq_dev = input::num(u)?;
    let mut z_mean = [F::ZERO; N];
    for z in &mut z_mean {
        *z = input::num(u)?;
    }
    let mut z_sum_sq_dev = [[F::ZERO; N]; N];
    for z in z_sum_sq_dev.iter_mut().flatten() {
        *z = input::num(u)?;
    }
    let mut zy_sum_dev = [F::ZERO; N];
    for z in &mut zy_sum_dev {
        *z = input::num(u)?;
    }
    Ok(CoMoments {
        count,
        y_mean,
        y_sum_sq_dev,
        z_mean,
        z_sum_sq_dev,
        zy_sum_dev,
    })
}

fn op<F: FuzzFloat>(u: &mut Unstructured) -> Result<Op<F>> {
    Ok(match input::byte(u)? % 12 {
        0 => {
            let w = who(u)?;
            let (technique, f, pdfs) = sample(u)?;
            Op::Record {
                who: w,
                technique,
                f,
                pdfs,
            }
        }
        1 => {
            let w = who(u)?;
            let (technique, f, pdfs) = sample(u)?;
            Op::Learn {
                who: w,
                technique,
                f,
                pdfs,
            }
        }
        2 => {
            let (technique, f, pdfs) = sample(u)?;
            Op::RecordBatch { technique, f, pdfs }
        }
        3 => {
            let (technique, f, pdfs) = sample(u)?;
            Op::BatchRecord { technique, f, pdfs }
        }
        4 => Op::PlanBatch {
            budget: ops::count::<F>(u)?,
            min: ops::count::<F>(u)?,
        },
        5 => Op::Update(who(u)?),
        6 => Op::Fork,
        7 => Op::Merge(ops::merge_kind(u)?),
        8 => Op::Estimate,
        9 => Op::Fit(co_moments(u)?),
        10 => Op::Simulate {
            who: who(u)?,
            seed: u64::arbitrary(u)?,
            count: input::byte(u)?,
            integrand: input::byte(u)?,
            scale: input::val(u)?,
        },
        _ => Op::Toggle(who(u)?),
    })
}

impl<'a, F: FuzzFloat> Arbitrary<'a> for ControlVariatesInput<F> {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let config = ops::config_in(u, N)?;
        let mut ops = Vec::new();
        while !u.is_empty() && ops.len() < MAX_OPS {
            ops.push(op(u)?);
        }
        Ok(ControlVariatesInput { config, ops })
    }
}

impl<F: FuzzFloat> ControlVariatesInput<F> {
    /// The bytes that decode to this input (for seeds).
    pub fn encode(&self) -> Vec<u8> {
        let mut e = Encoder::new();
        ops::encode_config(&mut e, &self.config, N);
        let sample = |e: &mut Encoder, t: usize, f: F, pdfs: &[F; N]| ops::encode_sample(e, N, t, f, pdfs);
        for op in &self.ops {
            match *op {
                Op::Record {
                    who,
                    technique,
                    f,
                    ref pdfs,
                } => {
                    e.u8(0).u8(encode_who(who));
                    sample(&mut e, technique, f, pdfs);
                }
                Op::Learn {
                    who,
                    technique,
                    f,
                    ref pdfs,
                } => {
                    e.u8(1).u8(encode_who(who));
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
                    ops::encode_count::<F>(&mut e, budget);
                    ops::encode_count::<F>(&mut e, min);
                }
                Op::Update(w) => {
                    e.u8(5).u8(encode_who(w));
                }
                Op::Fork => {
                    e.u8(6);
                }
                Op::Merge(k) => {
                    e.u8(7).u8(k as u8);
                }
                Op::Estimate => {
                    e.u8(8);
                }
                Op::Fit(ref m) => {
                    e.u8(9);
                    encode_co_count(&mut e, m.count);
                    e.num(m.y_mean).num(m.y_sum_sq_dev);
                    for &z in &m.z_mean {
                        e.num(z);
                    }
                    for &z in m.z_sum_sq_dev.iter().flatten() {
                        e.num(z);
                    }
                    for &z in &m.zy_sum_dev {
                        e.num(z);
                    }
                }
                Op::Simulate {
                    who,
                    seed,
                    count,
                    integrand,
                    scale,
                } => {
                    e.u8(10)
                        .u8(encode_who(who))
                        .u64(seed)
                        .u8(count)
                        .u8(integrand)
                        .val(scale);
                }
                Op::Toggle(w) => {
                    e.u8(11).u8(encode_who(w));
                }
            }
        }
        e.bytes
    }
}

/// A state for the configuration, or (if it is invalid, which
/// `with_estimator` must report exactly as `Config::validate` does) one with
/// the default configuration of its rule.
fn build<F: FuzzFloat>(c: &ConfigIn<F>) -> CvAllocator<F> {
    let state = ops::built(c, CvAllocator::<F>::with_estimator);
    assert_eq!(state.estimator().count(), 0);
    assert!(state.estimate().is_none());
    state
}

/// The same batch, bit for bit: `==`, the bits readable from it, and its
/// co-moments' bits.
fn same_batch<F: FuzzFloat>(a: &CvBatch<F>, b: &CvBatch<F>) -> bool {
    a == b
        && check::batch_bits(a) == check::batch_bits(b)
        && same_control_variates(a.control_variates(), b.control_variates())
}

/// The shares `N_k / Σ N` of a batch's plan, formed as the batch forms them
/// (zeros for an empty plan).
fn shares<F: FuzzFloat>(planned: &[u32; N]) -> [F; N] {
    let total = planned.iter().map(|&n| u64::from(n)).sum::<u64>();
    if total == 0 {
        return [F::ZERO; N];
    }
    let total = F::from_u64(total);
    planned.map(|n| F::from_u32(n) / total)
}

/// `record`: the documented checks' error exactly, changing nothing; or the
/// sample recorded (counts +1, the contribution `one_sample_balance` of the α
/// it was drawn with, the co-moments exactly `push` of it, α and
/// configuration kept); or refused for a documented reason only, changing
/// nothing: `ZeroMixtureDensity` when every `α_k p_k` is zero, `Overflow`
/// when the technique's accumulator, the contribution or the co-moments
/// (`push`) would overflow.
pub fn record_checked<F: FuzzFloat>(s: &mut CvAllocator<F>, technique: usize, f: F, pdfs: &[F; N]) {
    let snap = Snapshot::of(s);
    let before = snap.state().clone();
    let result = s.record(technique, f, pdfs);
    let what = || {
        format!(
            "record({technique}, {f:e}, {pdfs:?}) at α {:?} ({:?})",
            before.alpha(),
            before.config().strategy()
        )
    };
    // The model works in the state's unit, as the state does.
    let unit = check::unit_after(&before, f, pdfs);
    if let Some(e) = check::sample_error_in_unit(technique, f, pdfs, unit) {
        assert_eq!(result, Err(e), "{}", what());
        snap.assert_unchanged(s, "record error");
        return;
    }
    let f = check::in_unit(f, unit);
    let learning = check::learning_overflows(&before, technique, f, pdfs);
    let contribution = Contribution::of(before.mixture(), f, pdfs);
    let mut pushed = before.estimator().clone();
    let push = pushed.push(f, before.alpha(), pdfs);
    match result {
        Ok(reported) => {
            assert!(!learning, "{}: recorded though its accumulator overflows", what());
            let (c, exact) = check::kept_contribution(
                reported,
                unit,
                &contribution,
                before.mixture(),
                technique,
                f,
                pdfs,
                &what(),
            );
            if exact {
                assert_eq!(
                    push.map(F::to_bits64),
                    Ok(c.to_bits64()),
                    "{}: push gives {push:?}",
                    what()
                );
            }
            assert!(
                same_control_variates(s.estimator(), &pushed),
                "{}: the co-moments are not push of the sample",
                what()
            );
            let mut want = before.samples();
            want[technique] += 1;
            assert_eq!(s.samples(), want);
            snap.assert_alpha_config_unchanged(s, "record");
        }
        Err(Error::ZeroMixtureDensity) => {
            assert!(
                matches!(contribution, Contribution::Zero),
                "{}: ZeroMixtureDensity though Σ α_k p_k > 0 ({contribution:?})",
                what()
            );
            snap.assert_unchanged(s, "record error");
        }
        Err(Error::Overflow) => {
            let beyond = contribution
                .candidates()
                .iter()
                .any(|&c| check::reported_value(c, 1, unit).is_none_or(|x| !x.is_finite()));
            assert!(
                learning || contribution.allows_overflow() || push.is_err() || beyond,
                "{}: Overflow, but neither the accumulator, the contribution ({contribution:?}) nor the co-moments ({push:?}) overflow",
                what()
            );
            snap.assert_unchanged(s, "record error");
        }
        Err(e) => panic!("{}: {e:?} for a valid sample", what()),
    }
}

/// Whether `learn` (and the learning half of `record_batch`) may refuse a
/// checked sample with `Overflow`: its accumulator overflows, or the rule is
/// `Optimal` and the contribution `f/q_α` is beyond `MAX_ABS`.
fn learning_refusal_documented<F: FuzzFloat>(s: &CvAllocator<F>, technique: usize, f: F, pdfs: &[F; N]) -> bool {
    check::learning_overflows(s, technique, f, pdfs)
        || (!matches!(s.config().strategy(), misalloc::Strategy::Rule(_))
            && Contribution::of(s.mixture(), f, pdfs).allows_overflow())
}

/// `learn`: as `record` without the estimate: the co-moments never move.
pub fn learn_checked<F: FuzzFloat>(s: &mut CvAllocator<F>, technique: usize, f: F, pdfs: &[F; N]) {
    let snap = Snapshot::of(s);
    let result = s.learn(technique, f, pdfs);
    let what = || format!("learn({technique}, {f:e}, {pdfs:?}) at α {:?}", snap.state().alpha());
    let unit = check::unit_after(snap.state(), f, pdfs);
    match (check::sample_error_in_unit(technique, f, pdfs, unit), result) {
        (Some(e), r) => {
            assert_eq!(r, Err(e), "{}", what());
            snap.assert_unchanged(s, "learn error");
        }
        (None, Ok(())) => {
            let mut want = snap.state().samples();
            want[technique] += 1;
            assert_eq!(s.samples(), want);
            assert!(
                same_control_variates(s.estimator(), snap.state().estimator()),
                "learn moved the co-moments"
            );
            snap.assert_alpha_config_unchanged(s, "learn");
        }
        (None, Err(e)) => {
            assert_eq!(e, Error::Overflow, "{}", what());
            assert!(
                learning_refusal_documented(snap.state(), technique, check::in_unit(f, unit), pdfs),
                "{}: Overflow, but the accumulator does not overflow",
                what()
            );
            snap.assert_unchanged(s, "learn error");
        }
    }
}

/// What a controlled batch's `record` must do with a sample the documented
/// checks accepted: `Ok` with its co-moments exactly `push` of the sample with
/// the plan's shares, `BatchFull` exactly when the technique's quota is full,
/// or `Overflow` when its balance term or the co-moments would overflow.
fn batch_outcome<F: FuzzFloat>(
    before: &CvBatch<F>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) -> (bool, ControlVariates<N, F>, bool) {
    let full = before.recorded(technique) >= u64::from(before.planned()[technique]);
    let mut pushed = before.control_variates().clone();
    let push_fails = pushed.push(f, &shares(before.planned()), pdfs).is_err();
    (full, pushed, push_fails)
}

/// `Batch::record` of a controlled batch: the checks' error exactly; or one
/// more sample of its technique and the co-moments `push` of it; or
/// `BatchFull` exactly when its quota is full; or `Overflow` (the balance
/// term or the co-moments); nothing changes on error.
pub fn batch_record_checked<F: FuzzFloat>(batch: &mut CvBatch<F>, technique: usize, f: F, pdfs: &[F; N]) {
    let before = batch.clone();
    let result = batch.record(technique, f, pdfs);
    let what = || {
        format!(
            "Batch::record({technique}, {f:e}, {pdfs:?}) on plan {:?}",
            before.planned()
        )
    };
    if let Some(e) = check::sample_error(technique, f, pdfs) {
        assert_eq!(result, Err(e), "{}", what());
        assert!(same_batch(&before, batch), "{}: error changed the batch", what());
        return;
    }
    let (full, pushed, push_fails) = batch_outcome(&before, technique, f, pdfs);
    match result {
        Ok(()) => {
            assert!(!full && !push_fails, "{}: accepted", what());
            assert_eq!(batch.recorded(technique), before.recorded(technique) + 1);
            assert!(
                same_control_variates(batch.control_variates(), &pushed),
                "{}: co-moments are not push",
                what()
            );
        }
        Err(Error::BatchFull { technique: t }) => {
            assert_eq!(t, technique);
            assert!(full, "{}: BatchFull below the quota", what());
        }
        Err(Error::Overflow) => {}
        Err(e) => panic!("{}: {e:?}", what()),
    }
    if result.is_err() {
        assert!(same_batch(&before, batch), "{}: error changed the batch", what());
    }
}

/// `record_batch` into a controlled batch: both learn the sample (the state's
/// co-moments untouched) or neither changes.
pub fn record_batch_checked<F: FuzzFloat>(
    s: &mut CvAllocator<F>,
    batch: &mut CvBatch<F>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) {
    let snap = Snapshot::of(s);
    let batch_before = batch.clone();
    let result = s.record_batch(batch, technique, f, pdfs);
    let what = || {
        format!(
            "record_batch({technique}, {f:e}, {pdfs:?}) at α {:?}, plan {:?}",
            snap.state().alpha(),
            batch_before.planned()
        )
    };
    let unchanged = |s: &CvAllocator<F>, batch: &CvBatch<F>| {
        snap.assert_unchanged(s, "record_batch error");
        assert!(same_batch(&batch_before, batch), "{}: error changed the batch", what());
    };
    // The state checks the sample in its unit, the batch as it comes.
    let unit = check::unit_after(snap.state(), f, pdfs);
    if let Some(e) = check::sample_error_in_unit(technique, f, pdfs, unit).or(check::sample_error(technique, f, pdfs)) {
        assert_eq!(result, Err(e), "{}", what());
        unchanged(s, batch);
        return;
    }
    let (full, pushed, push_fails) = batch_outcome(&batch_before, technique, f, pdfs);
    match result {
        Ok(()) => {
            assert!(!full && !push_fails, "{}: accepted", what());
            let mut want = snap.state().samples();
            want[technique] += 1;
            assert_eq!(s.samples(), want);
            assert!(
                same_control_variates(s.estimator(), snap.state().estimator()),
                "record_batch moved the state's co-moments"
            );
            assert_eq!(batch.recorded(technique), batch_before.recorded(technique) + 1);
            assert!(
                same_control_variates(batch.control_variates(), &pushed),
                "{}: co-moments are not push",
                what()
            );
            snap.assert_alpha_config_unchanged(s, "record_batch");
        }
        Err(Error::BatchFull { technique: t }) => {
            assert_eq!(t, technique);
            assert!(full, "{}: BatchFull below the quota", what());
            unchanged(s, batch);
        }
        Err(Error::Overflow) => {
            let mut alone = batch_before.clone();
            let batch_refuses = alone.record(technique, f, pdfs) == Err(Error::Overflow);
            assert!(
                batch_refuses || learning_refusal_documented(snap.state(), technique, check::in_unit(f, unit), pdfs),
                "{}: Overflow, but neither the accumulator nor the batch overflows",
                what()
            );
            unchanged(s, batch);
        }
        Err(e) => panic!("{}: {e:?} for a valid sample", what()),
    }
}

/// The invariants of a controlled batch: its co-moments a valid state that
/// counts every sample recorded, and `controlled()` exactly when the batch is
/// complete and not empty, then the estimate of those co-moments.
pub fn batch_checked<F: FuzzFloat>(batch: &CvBatch<F>) {
    let cv = batch.control_variates();
    oracle::control_variates(cv);
    let recorded: u64 = (0..N).map(|i| batch.recorded(i)).sum();
    assert_eq!(cv.count(), recorded);
    match batch.controlled() {
        Ok(e) => {
            assert!(batch.is_complete() && recorded > 0);
            assert_eq!(estimate_bits(Some(e)), estimate_bits(cv.estimate()));
        }
        Err(Error::BatchIncomplete) => assert!(!batch.is_complete()),
        Err(Error::InvalidEstimate) => assert!(batch.is_complete() && recorded == 0),
        Err(e) => panic!("controlled(): {e:?}"),
    }
}

/// `update`: `Frozen` when frozen, `WarmingUp` below the warm-up, otherwise
/// under a rule α exactly `allocate(rule, moments, costs, floor)` (or kept on
/// `NoInformation`), under `Strategy::Optimal` a valid α with nothing else
/// changed and the window emptied (a second update has no information).
/// The co-moments never move.
pub fn update_checked<F: FuzzFloat>(s: &mut CvAllocator<F>) {
    let snap = Snapshot::of(s);
    let before = s.clone();
    let result = s.update();
    assert!(
        same_control_variates(s.estimator(), before.estimator()),
        "update moved the co-moments"
    );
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
        assert_eq!(result, Update::WarmingUp);
        snap.assert_unchanged(s, "warming-up update");
        return;
    }
    // The moments the rule reads: those the state keeps, in its unit.
    let moments: [TechniqueMoments<F>; N] =
        core::array::from_fn(|i| before.technique(i).and_then(|t| t.moments()).expect("warm"));
    match config.strategy() {
        misalloc::Strategy::Optimal | misalloc::Strategy::KleissPittau => match result {
            Update::Updated => {
                oracle::mixture(s.mixture(), config.floor());
                for i in 0..N {
                    assert!(s.technique(i) == before.technique(i), "update changed accumulator {i}");
                }
                let again = Snapshot::of(s);
                assert_eq!(s.update(), Update::NoInformation, "the window was not emptied");
                again.assert_unchanged(s, "update on an empty window");
            }
            Update::NoInformation => snap.assert_unchanged(s, "no-information update"),
            other => panic!("sample-driven update on warm moments gave {other:?}"),
        },
        misalloc::Strategy::Rule(rule) => {
            if check::assert_rule_update(result, s.alpha(), rule, &moments, config) {
                for i in 0..N {
                    assert!(s.technique(i) == before.technique(i), "update changed accumulator {i}");
                }
            } else {
                snap.assert_unchanged(s, "no-information update");
            }
        }
    }
}

/// `merge`: counts add up, the co-moments become exactly
/// `ControlVariates::merged` of the two, α, configuration and frozen flag
/// stay, the argument is untouched; or `Overflow` (the only error) exactly
/// when some technique's accumulators or the co-moments do not combine, and
/// nothing changes.
pub fn merge_checked<F: FuzzFloat>(s: &mut CvAllocator<F>, other: &CvAllocator<F>) {
    let snap = Snapshot::of(s);
    let other_snap = Snapshot::of(other);
    let result = s.merge(other);
    other_snap.assert_unchanged(other, "merge changed its argument");
    let before = snap.state();
    // The other's statistics, in this state's unit (or this state takes the
    // other's, having none yet).
    let shift = match (before.scale_exponent(), other.scale_exponent()) {
        (Some(a), Some(b)) => b - a,
        _ => 0,
    };
    let techniques_overflow = (0..N).any(|i| {
        let (a, b) = (
            before.technique(i).expect("in range"),
            other.technique(i).expect("in range"),
        );
        b.rescaled(shift).and_then(|b| a.merged(&b)).is_err()
    });
    let window_overflows = other
        .adapter()
        .window()
        .iter()
        .any(|&w| (w.to_f64() * 2f64.powi(2 * shift)).abs() > F::MAX.to_f64());
    let merged = other
        .estimator()
        .rescaled(shift)
        .and_then(|o| before.estimator().merged(&o));
    match result {
        Ok(()) => {
            assert!(!techniques_overflow, "merge succeeded though an accumulator overflows");
            let want: [u64; N] = core::array::from_fn(|i| before.samples()[i] + other.samples()[i]);
            assert_eq!(s.samples(), want);
            let merged = merged.expect("merge succeeded, so the co-moments combine");
            assert!(
                same_control_variates(s.estimator(), &merged),
                "merge is not ControlVariates::merged"
            );
            snap.assert_alpha_config_unchanged(s, "merge");
        }
        Err(e) => {
            assert_eq!(e, Error::Overflow, "merge");
            assert!(
                techniques_overflow || merged.is_err() || window_overflows,
                "merge refused with Overflow, but everything combines"
            );
            snap.assert_unchanged(s, "merge error");
        }
    }
}

/// A sampling loop on `[0, 1]` with `p_k(x) = (k + 1) x^k` (drawn by inverse
/// CDF), a small family of integrands times `scale` (zero, constant, in the
/// span of the pdfs, `1/√x`, a step, a tiny one), `select_rng` for the
/// technique and an update every 16 samples, all checked.
pub fn simulate<F: FuzzFloat>(s: &mut CvAllocator<F>, seed: u64, count: u8, integrand: u8, scale: F) {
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
                2 => pdfs[0] - lit::<F>(2.0) * pdfs[1] + lit::<F>(3.0) * pdfs[2],
                3 => F::ONE / x.sqrt(),
                4 => x * x * x,
                5 => lit::<F>(0.3) - x,
                6 => F::from_u32(u32::from(x > lit(0.9))),
                _ => F::MIN_POSITIVE * x,
            };
        record_checked(s, i, f, &pdfs);
        if step % 16 == 15 {
            update_checked(s);
        }
    }
}

/// Every invariant of a state with control variates.
fn state_checked<F: FuzzFloat>(s: &CvAllocator<F>) {
    // With the estimate, in the user's units, the estimator's times the unit.
    oracle::allocator_with(s);
    oracle::control_variates(s.estimator());
}

struct World<F: FuzzFloat> {
    main: CvAllocator<F>,
    fork: CvAllocator<F>,
    batch: CvBatch<F>,
}

impl<F: FuzzFloat> World<F> {
    fn state(&mut self, who: Who) -> &mut CvAllocator<F> {
        match who {
            Who::Main => &mut self.main,
            Who::Other => &mut self.fork,
        }
    }
}

/// Runs a `control_variates` input, panicking on any broken invariant.
pub fn run<F: FuzzFloat>(input: &ControlVariatesInput<F>) {
    let main = build::<F>(&input.config);
    let mut w = World {
        fork: main.fork(),
        batch: main.plan_controlled_batch(6, 1),
        main,
    };
    state_checked(&w.main);
    batch_checked(&w.batch);
    for op in &input.ops {
        apply(&mut w, op);
        state_checked(&w.main);
        state_checked(&w.fork);
        batch_checked(&w.batch);
    }
}

fn apply<F: FuzzFloat>(w: &mut World<F>, op: &Op<F>) {
    match *op {
        Op::Record {
            who,
            technique,
            f,
            ref pdfs,
        } => record_checked(w.state(who), technique, f, pdfs),
        Op::Learn {
            who,
            technique,
            f,
            ref pdfs,
        } => learn_checked(w.state(who), technique, f, pdfs),
        Op::RecordBatch { technique, f, ref pdfs } => {
            record_batch_checked(&mut w.main, &mut w.batch, technique, f, pdfs)
        }
        Op::BatchRecord { technique, f, ref pdfs } => batch_record_checked(&mut w.batch, technique, f, pdfs),
        Op::PlanBatch { budget, min } => {
            let batch = w.main.plan_controlled_batch(budget, min);
            assert_eq!(
                batch.planned(),
                &oracle::sample_budget_checked(w.main.mixture(), budget, min)
            );
            assert_eq!(batch.control_variates().count(), 0);
            w.batch = batch;
        }
        Op::Update(who) => update_checked(w.state(who)),
        Op::Fork => {
            w.fork = w.main.fork();
            assert_eq!(w.fork.samples(), [0; N]);
            assert!(w.fork.estimate().is_none());
            assert_eq!(oracle::bits(w.fork.alpha()), oracle::bits(w.main.alpha()));
            assert!(w.fork.config() == w.main.config());
            assert_eq!(w.fork.is_frozen(), w.main.is_frozen());
        }
        Op::Merge(kind) => match kind {
            MergeKind::MainFromOther => {
                let fork = w.fork.clone();
                merge_checked(&mut w.main, &fork);
            }
            MergeKind::OtherFromMain => {
                let main = w.main.clone();
                merge_checked(&mut w.fork, &main);
            }
            MergeKind::MainFromItself => {
                let copy = w.main.clone();
                merge_checked(&mut w.main, &copy);
            }
        },
        Op::Estimate => {
            for s in [&w.main, &w.fork] {
                // The estimator's estimate, in the state's unit (the state
                // reports it times the unit: `oracle::allocator_with`).
                let e = <ControlVariates<N, F> as Estimator<N, F>>::estimate(s.estimator());
                assert_eq!(
                    estimate_bits(e),
                    estimate_bits(s.estimator().fit().map(|fit| fit.estimate))
                );
                if let Some(e) = e {
                    oracle::estimate(&e);
                    assert_eq!(e.samples, s.estimator().count());
                }
                oracle::allocator_with(s);
            }
            let controlled = w.batch.controlled();
            if let Ok(e) = controlled {
                oracle::estimate(&e);
            }
        }
        Op::Fit(ref m) => {
            let _ = oracle::fit_checked(m);
        }
        Op::Simulate {
            who,
            seed,
            count,
            integrand,
            scale,
        } => simulate(w.state(who), seed, count, integrand, scale),
        Op::Toggle(who) => check::toggle_checked(w.state(who)),
    }
}
