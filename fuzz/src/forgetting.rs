//! Target `forgetting`: a [`SampleAllocator`] with the [`Forgetting`] memory
//! (and a fork of it), under every [`misalloc::Strategy`] and any half-life,
//! driven by an operation stream, with every invariant checked after every
//! call; and beside it a twin pair that never forgets
//! (`HalfLife::new(u64::MAX)`, a retention of exactly 1) run on the same
//! operations as a pair with the default [`Cumulative`] memory, which must
//! give the same bits.
//!
//! Input: technique count byte (1, 2, 3, 8), the configuration (as in `ops`:
//! rule byte, N costs, floor, warm-up), a half-life code ([`half_life`]),
//! then operations until the input ends (at most [`MAX_OPS`]); see [`Op`] for
//! the codes.
//!
//! What is checked, for each of the three pairs (`main` and its `fork`):
//!
//! * after every call, every invariant of the oracle:
//!   `oracle::forgetting_allocator` for the two that forget (α on the
//!   simplex and above the floor, each technique's decaying accumulator
//!   valid for its retention: weights finite and at most the geometric
//!   series, the effective count between the weight and the count while
//!   the squared weights are normal, the moments valid where defined),
//!   `oracle::allocator` for the cumulative one.
//!   After merges the weight bound is the series times the number of
//!   streams merged (`oracle::merged_forgetting_allocator`), since `merge`
//!   adds the weights (FUZZING.md, Findings);
//! * every refused call leaves the state bit for bit as it was
//!   (`oracle::assert_same_state`), and an update that does not update, a
//!   `take_estimate`, a freeze or a fork change nothing else either;
//! * the documented errors: the sample checks' error exactly (index, `f`,
//!   pdfs, ratios), `ZeroMixtureDensity` exactly when every `α_k p_k` is zero,
//!   no other error than `Overflow` for a checked sample or a merge;
//! * an accepted `record` returns `one_sample_balance` of the α it was drawn
//!   with (the contribution model of `check`), and the estimate becomes the
//!   plain mean's `push` of it, bit for bit; counts go up by one;
//! * `update` is `allocate(rule, moments, costs, floor)` bit for bit on the
//!   memory's moments under a rule, a valid α with nothing else changed under
//!   the sample-driven strategies, `WarmingUp` exactly below the warm-up;
//! * `take_estimate` returns the estimate and empties the estimator, and
//!   nothing else moves; `merge` adds the counts and combines the estimates
//!   as `RunningMoments::merged` (merges that would take a count beyond the
//!   count type's limit are not run: an open finding);
//! * the never-forgetting pair and the cumulative pair give the same result
//!   for every call (each `Ok`/`Err`, each contribution's bits, each
//!   `Update`, each estimate taken) and, after every operation, the same α,
//!   counts, estimate and moments, bit for bit, and the same adapter, while
//!   every count is exact in the float type and at most `u32::MAX` (beyond,
//!   two open findings).
//!
//! The open findings (FUZZING.md, Findings) are where the harness stops
//! short; each place says so.
//!
//! Generic over the float type: `forgetting` runs it in `f64`,
//! `forgetting_f32` in `f32`.

use crate::check::{self, Contribution};
use crate::float::FuzzFloat;
use crate::input::{self, first, Encoder};
use crate::ops::{self, encode_who, who, ConfigIn, MergeKind, Sampler, Who};
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{
    Cumulative, Error, Estimator, Forgetting, HalfLife, Memory, Mixture, RunningMoments, SampleAllocator,
    TechniqueMoments, Update,
};
use misalloc_support::oracle::{self, assert_same_state, estimate_bits, same_bits};

/// The most operations one input runs.
pub const MAX_OPS: usize = 384;

/// A state with the default estimator and the memory `M`.
pub type State<const N: usize, F, M> = SampleAllocator<N, F, RunningMoments<F>, M>;

/// The moments a memory keeps of a technique, in its state's unit (what the
/// rules read; `SampleAllocator::moments` reports them in the user's).
pub trait KeptMoments<F> {
    /// Technique `i`'s moments, `None` out of range or without a variance.
    fn kept_moments(&self, i: usize) -> Option<TechniqueMoments<F>>;
}

impl<const N: usize, F: FuzzFloat> KeptMoments<F> for misalloc::Cumulative<N, F> {
    fn kept_moments(&self, i: usize) -> Option<TechniqueMoments<F>> {
        self.technique(i)?.moments()
    }
}

impl<const N: usize, F: FuzzFloat> KeptMoments<F> for misalloc::Forgetting<N, F> {
    fn kept_moments(&self, i: usize) -> Option<TechniqueMoments<F>> {
        self.technique(i)?.moments()
    }
}

/// A sample as an operation gives it: technique (in range or not), `f` as
/// [`input::val`], N pdfs as [`input::pos`] (the rest 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<F: FuzzFloat = f64> {
    /// The technique that drew it.
    pub technique: usize,
    /// `f(x)`.
    pub f: F,
    /// Every technique's pdf at `x` (the first N used).
    pub pdfs: [F; 8],
}

/// A simulated sampling loop, `ops`' (seed u64, count byte, integrand byte,
/// scale as [`input::val`]): `count` samples selected with `select_rng`,
/// recorded, and an update after every 16th.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Loop<F: FuzzFloat = f64> {
    /// The seed of its `SplitMix`.
    pub seed: u64,
    /// The number of samples.
    pub count: u8,
    /// Which integrand (modulo 8).
    pub integrand: u8,
    /// The integrand's factor.
    pub scale: F,
}

/// One operation (on `main` or its `fork`, the who byte). Tag byte modulo 8,
/// in this order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op<F: FuzzFloat = f64> {
    /// 0: `record` (who byte, a [`Sample`]).
    Record(Who, Sample<F>),
    /// 1: `learn` (who byte, a [`Sample`]).
    Learn(Who, Sample<F>),
    /// 2: `update` (who byte).
    Update(Who),
    /// 3: `take_estimate` (who byte).
    TakeEstimate(Who),
    /// 4: the fork becomes `main.fork()`.
    Fork,
    /// 5: merge (kind byte % 3: fork into main, main into fork, main into itself).
    Merge(MergeKind),
    /// 6: `freeze` or `unfreeze` (who byte), whichever changes the flag.
    Toggle(Who),
    /// 7: a simulated sampling loop (who byte, a [`Loop`]).
    Simulate(Who, Loop<F>),
}

/// A whole `forgetting` input.
#[derive(Clone, Debug, PartialEq)]
pub struct ForgettingInput<F: FuzzFloat = f64> {
    /// The technique count.
    pub n: usize,
    /// The configuration of every state.
    pub config: ConfigIn<F>,
    /// The half-life of the forgetting pair, in samples (0 must be refused
    /// with `InvalidHalfLife`; the pair then forgets with a half-life of 1).
    pub half_life: u64,
    /// The operations.
    pub ops: Vec<Op<F>>,
}

/// The half-lives a half-life code names with one byte, from byte 240 on:
/// those where the retention rounds to 1 or just below it in either type,
/// and a few ordinary ones.
pub const HALF_LIVES: [u64; 15] = [
    u64::MAX,
    u64::MAX - 1,
    1 << 63,
    1 << 54,
    1 << 53,
    (1 << 53) - 1,
    1 << 26,
    1 << 25,
    1 << 24,
    (1 << 24) - 1,
    1 << 23,
    1 << 16,
    10_000,
    4096,
    1000,
];

/// A half-life: byte `b < 240` is `b` (0 invalid, 1 the shortest), bytes 240
/// to 254 name [`HALF_LIVES`], 255 is followed by the `u64`.
pub fn half_life(u: &mut Unstructured) -> Result<u64> {
    Ok(match input::byte(u)? {
        b @ 0..=239 => u64::from(b),
        255 => u64::arbitrary(u)?,
        b => HALF_LIVES[usize::from(b - 240)],
    })
}

fn encode_half_life(e: &mut Encoder, h: u64) {
    if h < 240 {
        e.u8(h as u8);
    } else if let Some(k) = HALF_LIVES.iter().position(|&x| x == h) {
        e.u8(240 + k as u8);
    } else {
        e.u8(255).u64(h);
    }
}

fn op<F: FuzzFloat>(u: &mut Unstructured, n: usize) -> Result<Op<F>> {
    let tag = input::byte(u)? % 8;
    if tag == 4 {
        return Ok(Op::Fork);
    }
    if tag == 5 {
        return Ok(Op::Merge(ops::merge_kind(u)?));
    }
    let w = who(u)?;
    Ok(match tag {
        0 | 1 => {
            let (technique, f, pdfs) = ops::sample(u, n)?;
            let sample = Sample { technique, f, pdfs };
            if tag == 0 {
                Op::Record(w, sample)
            } else {
                Op::Learn(w, sample)
            }
        }
        2 => Op::Update(w),
        3 => Op::TakeEstimate(w),
        6 => Op::Toggle(w),
        _ => Op::Simulate(
            w,
            Loop {
                seed: u64::arbitrary(u)?,
                count: input::byte(u)?,
                integrand: input::byte(u)?,
                scale: input::val(u)?,
            },
        ),
    })
}

impl<'a, F: FuzzFloat> Arbitrary<'a> for ForgettingInput<F> {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let n = input::technique_count(u)?;
        let config = ops::config_in(u, n)?;
        let half_life = half_life(u)?;
        let mut ops = Vec::new();
        while !u.is_empty() && ops.len() < MAX_OPS {
            ops.push(op(u, n)?);
        }
        Ok(ForgettingInput {
            n,
            config,
            half_life,
            ops,
        })
    }
}

impl<F: FuzzFloat> ForgettingInput<F> {
    /// The bytes that decode to this input (for seeds).
    pub fn encode(&self) -> Vec<u8> {
        let mut e = Encoder::new();
        let n = self.n;
        e.technique_count(n);
        ops::encode_config(&mut e, &self.config, n);
        encode_half_life(&mut e, self.half_life);
        for op in &self.ops {
            let (tag, w) = match *op {
                Op::Record(w, _) => (0, Some(w)),
                Op::Learn(w, _) => (1, Some(w)),
                Op::Update(w) => (2, Some(w)),
                Op::TakeEstimate(w) => (3, Some(w)),
                Op::Fork => (4, None),
                Op::Merge(_) => (5, None),
                Op::Toggle(w) => (6, Some(w)),
                Op::Simulate(w, _) => (7, Some(w)),
            };
            e.u8(tag);
            if let Some(w) = w {
                e.u8(encode_who(w));
            }
            match *op {
                Op::Record(_, x) | Op::Learn(_, x) => ops::encode_sample(&mut e, n, x.technique, x.f, &x.pdfs),
                Op::Merge(k) => {
                    e.u8(k as u8);
                }
                Op::Simulate(_, l) => {
                    e.u64(l.seed).u8(l.count).u8(l.integrand).val(l.scale);
                }
                _ => {}
            }
        }
        e.bytes
    }
}

/// What one call returned, compared between the never-forgetting and the
/// cumulative pair (contributions as bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    /// `record`.
    Record(core::result::Result<u64, Error>),
    /// `learn`.
    Learn(core::result::Result<(), Error>),
    /// `update`.
    Update(Update),
    /// `take_estimate`.
    Take(Option<(u64, u64, u64)>),
    /// `merge`.
    Merge(core::result::Result<(), Error>),
}

/// A state and its fork, with the calls they answered since the last look.
#[derive(Clone, Debug)]
pub struct Pair<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>> {
    /// The state the input configured.
    pub main: State<N, F, M>,
    /// `main.fork()`, refreshed by [`Op::Fork`].
    pub fork: State<N, F, M>,
    /// The results of the calls, in order.
    pub calls: Vec<Call>,
    /// How many streams merges combined into `main` and `fork` (1 for a
    /// state that never merged; a merge adds them, with a rounding margin):
    /// a merge adds the weights, so a technique's weight is bounded by this
    /// many geometric series (`oracle::merged_forgetting_allocator`).
    pub streams: [f64; 2],
    /// The oracle's invariants of a state of this memory, given its
    /// number of merged streams; checked after every call.
    invariants: fn(&State<N, F, M>, f64),
    who: Who,
}

impl<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>> Pair<N, F, M> {
    fn new(main: State<N, F, M>, invariants: fn(&State<N, F, M>, f64)) -> Self {
        assert_eq!(main.samples(), [0; N]);
        assert!(main.estimate().is_none());
        assert!(!main.is_frozen());
        assert_eq!(
            oracle::bits(main.alpha()),
            oracle::bits(Mixture::<N, F>::equal().as_array())
        );
        Pair {
            fork: main.fork(),
            main,
            calls: Vec::new(),
            streams: [1.0; 2],
            invariants,
            who: Who::Main,
        }
    }

    /// The invariants of both states.
    fn check(&self) {
        (self.invariants)(&self.main, self.streams[0]);
        (self.invariants)(&self.fork, self.streams[1]);
    }

    fn state(&mut self, who: Who) -> &mut State<N, F, M> {
        match who {
            Who::Main => &mut self.main,
            Who::Other => &mut self.fork,
        }
    }
}

/// The pair as a [`Sampler`] of the state it was last pointed at.
impl<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>> Sampler<N, F> for Pair<N, F, M> {
    fn mixture(&self) -> &Mixture<N, F> {
        match self.who {
            Who::Main => self.main.mixture(),
            Who::Other => self.fork.mixture(),
        }
    }
    fn record(&mut self, technique: usize, f: F, pdfs: &[F; N]) {
        let r = record_checked(self.state(self.who), technique, f, pdfs);
        self.calls.push(Call::Record(r.map(F::to_bits64)));
        self.check();
    }
    fn update(&mut self) {
        let r = update_checked(self.state(self.who));
        self.calls.push(Call::Update(r));
        self.check();
    }
}

/// α, configuration, frozen flag and memory as before (what a sample's
/// estimate, `take_estimate` and a merge do not touch, or not all of).
fn assert_kept<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>>(
    before: &State<N, F, M>,
    after: &State<N, F, M>,
    what: &str,
) {
    assert_eq!(
        oracle::bits(before.alpha()),
        oracle::bits(after.alpha()),
        "{what}: α changed"
    );
    assert!(before.config() == after.config(), "{what}: configuration changed");
    assert_eq!(before.is_frozen(), after.is_frozen(), "{what}: frozen flag changed");
}

/// `record`: the documented checks' error exactly; otherwise the sample
/// recorded (counts +1, saturating; the contribution `one_sample_balance` of
/// the α it was drawn with, within the contribution model; the estimate the
/// plain mean with it pushed; α and configuration kept), or refused with
/// `ZeroMixtureDensity` exactly when every `α_k p_k` is zero, or with
/// `Overflow`. Any error changes nothing.
pub fn record_checked<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>>(
    s: &mut State<N, F, M>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) -> core::result::Result<F, Error> {
    let before = s.clone();
    let result = s.record(technique, f, pdfs);
    let what = || format!("record({technique}, {f:e}, {pdfs:?}) at α {:?}", before.alpha());
    // The model works in the state's unit, as the state does.
    let unit = check::unit_after(&before, f, pdfs);
    if let Some(e) = check::sample_error_in_unit(technique, f, pdfs, unit) {
        assert_eq!(result, Err(e), "{}", what());
        assert_same_state(&before, s, "record error");
        return result;
    }
    let f = check::in_unit(f, unit);
    let contribution = Contribution::of(before.mixture(), f, pdfs);
    match result {
        Ok(reported) => {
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
            let mut estimator = before.estimator().clone();
            estimator.push(c).expect("an accepted contribution is pushed");
            assert_eq!(
                estimate_bits(Estimator::<N, F>::estimate(s.estimator())),
                estimate_bits(Estimator::<N, F>::estimate(&estimator)),
                "{}: the estimate is not the stream with the contribution",
                what()
            );
            learned(&before, s, technique, &what());
        }
        Err(Error::ZeroMixtureDensity) => {
            assert!(
                matches!(contribution, Contribution::Zero),
                "{}: ZeroMixtureDensity though Σ α_k p_k > 0 ({contribution:?})",
                what()
            );
            assert_same_state(&before, s, "record error");
        }
        Err(Error::Overflow) => assert_same_state(&before, s, "record error"),
        Err(e) => panic!("{}: {e:?} for a valid sample", what()),
    }
    result
}

/// After an accepted sample of `technique`: its count one more (saturating
/// at the count type's limit), the others' the same, α and configuration kept.
fn learned<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>>(
    before: &State<N, F, M>,
    after: &State<N, F, M>,
    technique: usize,
    what: &str,
) {
    let mut want = before.samples();
    want[technique] = (want[technique] + 1).min(F::MAX_COUNT);
    assert_eq!(after.samples(), want, "{what}: counts");
    assert_kept(before, after, what);
}

/// `learn`: as `record` without the estimate (which stays, bit for bit) and
/// without `ZeroMixtureDensity`.
pub fn learn_checked<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>>(
    s: &mut State<N, F, M>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) -> core::result::Result<(), Error> {
    let before = s.clone();
    let result = s.learn(technique, f, pdfs);
    let what = || format!("learn({technique}, {f:e}, {pdfs:?}) at α {:?}", before.alpha());
    let unit = check::unit_after(&before, f, pdfs);
    match (check::sample_error_in_unit(technique, f, pdfs, unit), result) {
        (Some(e), r) => {
            assert_eq!(r, Err(e), "{}", what());
            assert_same_state(&before, s, "learn error");
        }
        (None, Ok(())) => {
            assert!(
                same_bits(before.estimator(), s.estimator()),
                "{}: the estimate moved",
                what()
            );
            learned(&before, s, technique, &what());
        }
        (None, Err(e)) => {
            assert_eq!(e, Error::Overflow, "{}", what());
            assert_same_state(&before, s, "learn error");
        }
    }
    result
}

/// `update`: `Frozen` when frozen, `WarmingUp` exactly when some technique
/// has no moments or fewer samples than the warm-up, and then nothing
/// changes; under a rule α becomes `allocate(rule, moments, costs, floor)` of
/// the memory's moments bit for bit (`Updated`), or, when that is
/// `NoInformation`, nothing changes; under the sample-driven strategies a
/// valid α, and a second update finds no information. Only α (and the
/// adapter's window) ever changes.
pub fn update_checked<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>>(
    s: &mut State<N, F, M>,
) -> Update {
    let before = s.clone();
    let result = s.update();
    let config = before.config();
    let warmup = u64::from(config.warmup().samples());
    let warm = (0..N).all(|i| before.moments(i).is_some() && before.samples()[i] >= warmup);
    let expected = if before.is_frozen() {
        Some(Update::Frozen)
    } else if !warm {
        Some(Update::WarmingUp)
    } else {
        None
    };
    if let Some(want) = expected {
        assert_eq!(result, want, "update of {:?}, warm-up {warmup}", before.samples());
    }
    if result != Update::Updated {
        assert_same_state(&before, s, "an update that did not update");
        if result == Update::NoInformation {
            assert!(warm && !before.is_frozen());
        }
    } else {
        oracle::mixture(s.mixture(), config.floor());
        assert!(same_bits(before.memory(), s.memory()), "update changed the memory");
        assert!(
            same_bits(before.estimator(), s.estimator()),
            "update changed the estimate"
        );
        assert!(before.config() == s.config() && before.is_frozen() == s.is_frozen());
    }
    match config.strategy() {
        misalloc::Strategy::Rule(rule) if expected.is_none() => {
            // The moments the rule reads: those the state keeps, in its unit.
            let moments = core::array::from_fn(|i| before.memory().kept_moments(i).expect("warm"));
            check::assert_rule_update(result, s.alpha(), rule, &moments, config);
        }
        misalloc::Strategy::Optimal | misalloc::Strategy::KleissPittau if result == Update::Updated => {
            let again = s.clone();
            assert_eq!(s.update(), Update::NoInformation, "the window was not emptied");
            assert_same_state(&again, s, "update on an empty window");
        }
        _ => {}
    }
    result
}

/// `take_estimate`: the estimate as it was, then none; nothing else moves
/// (α, memory, adapter, configuration, flag); a second call takes nothing.
pub fn take_checked<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>>(
    s: &mut State<N, F, M>,
) -> Option<(u64, u64, u64)> {
    let before = s.clone();
    let taken = estimate_bits(s.take_estimate());
    assert_eq!(taken, estimate_bits(before.estimate()), "take_estimate");
    assert!(s.estimate().is_none(), "an estimate after take_estimate");
    assert_kept(&before, s, "take_estimate");
    assert!(
        same_bits(before.memory(), s.memory()),
        "take_estimate changed the memory"
    );
    assert!(
        same_bits(before.adapter(), s.adapter()),
        "take_estimate changed the adapter"
    );
    let emptied = s.clone();
    assert_eq!(s.take_estimate(), None);
    assert_same_state(&emptied, s, "a second take_estimate");
    taken
}

/// `merge`: counts add up (a total beyond the count type is `Overflow`), the
/// estimate is the plain means merged, α, configuration and flag stay, an
/// empty argument changes nothing; or `Overflow` (the only error) and nothing
/// changes.
pub fn merge_checked<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>>(
    s: &mut State<N, F, M>,
    other: &State<N, F, M>,
) -> core::result::Result<(), Error> {
    let before = s.clone();
    let result = s.merge(other);
    match result {
        Ok(()) => {
            let want: [u64; N] =
                core::array::from_fn(|i| before.samples()[i].saturating_add(other.samples()[i]).min(F::MAX_COUNT));
            assert_eq!(s.samples(), want, "merge: counts");
            // The other's estimate in this state's unit (or this state takes
            // the other's, having none yet).
            let shift = match (before.scale_exponent(), other.scale_exponent()) {
                (Some(a), Some(b)) => b - a,
                _ => 0,
            };
            let estimator = other
                .estimator()
                .rescaled(shift)
                .and_then(|o| before.estimator().merged(&o))
                .expect("merge succeeded, so the estimates combine");
            assert!(same_bits(s.estimator(), &estimator), "merge: the estimate");
            assert_kept(&before, s, "merge");
            if other.samples() == [0; N] && other.estimate().is_none() && same_bits(other, &other.fork()) {
                assert_same_state(&before, s, "merging an empty fork");
            }
        }
        Err(e) => {
            assert_eq!(e, Error::Overflow, "merge");
            assert_same_state(&before, s, "merge error");
        }
    }
    result
}

/// Applies one operation to a pair, checking every call, and records what
/// each call returned.
fn apply<const N: usize, F: FuzzFloat, M: Memory<N, F> + KeptMoments<F>>(p: &mut Pair<N, F, M>, op: &Op<F>) {
    match *op {
        Op::Record(who, x) => {
            let r = record_checked(p.state(who), x.technique, x.f, &first(&x.pdfs));
            p.calls.push(Call::Record(r.map(F::to_bits64)));
        }
        Op::Learn(who, x) => {
            let r = learn_checked(p.state(who), x.technique, x.f, &first(&x.pdfs));
            p.calls.push(Call::Learn(r));
        }
        Op::Update(who) => {
            let r = update_checked(p.state(who));
            p.calls.push(Call::Update(r));
        }
        Op::TakeEstimate(who) => {
            let r = take_checked(p.state(who));
            p.calls.push(Call::Take(r));
        }
        Op::Fork => {
            p.fork = p.main.fork();
            p.streams[1] = 1.0;
            let (fork, main) = (&p.fork, &p.main);
            assert_eq!(fork.samples(), [0; N]);
            assert!(fork.estimate().is_none());
            assert_kept(main, fork, "fork");
            assert!(same_bits(fork, &fork.fork()), "a fork of a fresh fork differs");
        }
        Op::Merge(kind) => {
            let (into, from) = match kind {
                MergeKind::MainFromOther => (p.main.samples(), p.fork.samples()),
                MergeKind::OtherFromMain => (p.fork.samples(), p.main.samples()),
                MergeKind::MainFromItself => (p.main.samples(), p.main.samples()),
            };
            if into.iter().zip(&from).any(|(a, b)| a.saturating_add(*b) > F::MAX_COUNT) {
                // Beyond the count type's limit `Forgetting::merge` keeps this
                // state's count and succeeds where `Cumulative` refuses
                // (FUZZING.md, Findings; open): not run until that is
                // decided. `ops` covers `Cumulative`'s refusal there.
                return;
            }
            let [main, fork] = p.streams;
            let (into, streams) = match kind {
                MergeKind::MainFromOther => (0, main + fork),
                MergeKind::OtherFromMain => (1, fork + main),
                MergeKind::MainFromItself => (0, main + main),
            };
            let r = match kind {
                MergeKind::MainFromOther => merge_checked(&mut p.main, &p.fork.clone()),
                MergeKind::OtherFromMain => merge_checked(&mut p.fork, &p.main.clone()),
                MergeKind::MainFromItself => {
                    let copy = p.main.clone();
                    merge_checked(&mut p.main, &copy)
                }
            };
            if r.is_ok() {
                p.streams[into] = streams * (1.0 + F::eps());
            }
            p.calls.push(Call::Merge(r));
        }
        Op::Toggle(who) => check::toggle_checked(p.state(who)),
        Op::Simulate(who, l) => {
            p.who = who;
            ops::simulate_on(p, l.seed, l.count, l.integrand, l.scale);
        }
    }
}

/// The same results, bit for bit: α, counts, estimate, moments, adapter and
/// frozen flag of two states with different memories.
fn assert_twins<const N: usize, F: FuzzFloat, A: Memory<N, F>, B: Memory<N, F>>(
    a: &State<N, F, A>,
    b: &State<N, F, B>,
    what: &str,
) {
    assert_eq!(oracle::bits(a.alpha()), oracle::bits(b.alpha()), "{what}: α");
    assert_eq!(a.samples(), b.samples(), "{what}: counts");
    assert_eq!(
        estimate_bits(a.estimate()),
        estimate_bits(b.estimate()),
        "{what}: estimate"
    );
    for i in 0..N {
        assert!(same_bits(&a.moments(i), &b.moments(i)), "{what}: moments of {i}");
    }
    assert!(same_bits(a.adapter(), b.adapter()), "{what}: adapter");
    assert_eq!(a.is_frozen(), b.is_frozen(), "{what}: frozen flag");
}

/// Runs a `forgetting` input, panicking on any broken invariant.
pub fn run<F: FuzzFloat>(input: &ForgettingInput<F>) {
    match input.n {
        1 => run_n::<1, F>(input),
        2 => run_n::<2, F>(input),
        3 => run_n::<3, F>(input),
        _ => run_n::<8, F>(input),
    }
}

fn run_n<const N: usize, F: FuzzFloat>(input: &ForgettingInput<F>) {
    let half_life = match HalfLife::new(input.half_life) {
        Ok(h) => {
            assert_eq!(h.samples(), input.half_life);
            h
        }
        Err(e) => {
            assert_eq!((input.half_life, e), (0, Error::InvalidHalfLife));
            HalfLife::new(1).expect("1 is a half-life")
        }
    };
    let retention = half_life.retention::<F>();
    assert!(retention > F::ZERO && retention < F::ONE || retention == F::ONE && half_life.samples() > 1 << 20);
    let never = HalfLife::new(u64::MAX).expect("u64::MAX is a half-life");
    assert_eq!(never.retention::<F>().to_bits64(), F::ONE.to_bits64());
    let forgetting_invariants: fn(&State<N, F, Forgetting<N, F>>, f64) = oracle::merged_forgetting_allocator;
    let mut forgetting = Pair::new(
        ops::built(&input.config, |c| {
            State::with_memory(c, Forgetting::<N, F>::new(half_life))
        }),
        forgetting_invariants,
    );
    assert_eq!(forgetting.main.memory().half_life(), half_life);
    assert_eq!(forgetting.main.memory().retention().to_bits64(), retention.to_bits64());
    let mut twin = Pair::new(
        ops::built(&input.config, |c| State::with_memory(c, Forgetting::<N, F>::new(never))),
        forgetting_invariants,
    );
    let mut plain = Pair::new(
        ops::built(&input.config, |c| State::with_memory(c, Cumulative::<N, F>::new())),
        |s, _| oracle::allocator(s),
    );
    // Counts up to 2^digits (2^53, 2^24 for f32) are exact in the float
    // type; beyond, `Forgetting`'s weight `W + 1` rounds where `Cumulative`'s
    // count does not, and never forgetting differs from it by an ulp; and
    // `Forgetting`'s weight remembered, which `Strategy::Optimal`'s schedule
    // reads, saturates at `u32::MAX` where `Cumulative`'s sum of counts does
    // not (FUZZING.md, Findings; both open): the twins are compared while
    // every state's total count is within both ranges.
    let exact = ((2.0 / F::eps()) as u64).min(u64::from(u32::MAX));
    let mut twins_exact = true;
    for op in &input.ops {
        for p in [&mut forgetting.calls, &mut twin.calls, &mut plain.calls] {
            p.clear();
        }
        apply(&mut forgetting, op);
        apply(&mut twin, op);
        apply(&mut plain, op);
        let total = |samples: [u64; N]| samples.iter().fold(0u64, |t, &n| t.saturating_add(n));
        twins_exact &= [
            twin.main.samples(),
            twin.fork.samples(),
            plain.main.samples(),
            plain.fork.samples(),
        ]
        .into_iter()
        .all(|samples| total(samples) <= exact);
        forgetting.check();
        twin.check();
        plain.check();
        if !twins_exact {
            continue;
        }
        if let Some(k) = (0..twin.calls.len().max(plain.calls.len())).find(|&k| twin.calls.get(k) != plain.calls.get(k))
        {
            panic!(
                "never forgetting and cumulative answered call {k} of {op:?} differently: {:?} against {:?}",
                twin.calls.get(k),
                plain.calls.get(k),
            );
        }
        assert_twins(&twin.main, &plain.main, "never forgetting against cumulative (main)");
        assert_twins(&twin.fork, &plain.fork, "never forgetting against cumulative (fork)");
    }
}
