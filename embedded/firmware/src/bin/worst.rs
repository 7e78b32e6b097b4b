//! Worst-case instructions per operation on the Cortex-M4F, f32 and f64, at
//! several technique counts N: for each operation a set of adversarial inputs
//! and states (the slow paths of the code: the rescaled pdf sum, the saturated
//! gradient terms, the iteration cap of MEqEfficient, the halvings of
//! `Strategy::Optimal`, the floors, the refusals), each measured exactly,
//! and the maximum printed with the state and input that gave it. `run.sh` checks every maximum against `embedded/worst-bounds.txt`.
//!
//! The method and the output format: `worst_harness.rs`. The control-variate
//! estimate is measured by `worst_cv`, a binary of its own for the reason
//! `cost_cv` is one: linked in, its code changes what the optimiser inlines
//! into the default operations (by up to 4 % here).
#![no_std]
#![no_main]

use core::convert::Infallible;
use core::fmt::Write;
use core::hint::black_box;

use cortex_m_rt::entry;
use misalloc::{Batch, Config, Rule, SampleAllocator, Strategy};
use misalloc_support::scenario::Real;
use rand_core::{Rng, SeedableRng, TryRng};
use rand_xorshift::XorShiftRng;

use firmware::worst as harness;

use harness::{config, nothing, typical, unreachable_state, Clock, Name, Sample, Worst, NONE};

/// The seeds of the family of ordinary states `update` is also measured on.
const SEEDS: core::ops::Range<u32> = 100..148;

type Alloc<const N: usize, F> = SampleAllocator<N, F>;

/// A state with the batch it records into.
#[derive(Clone)]
struct WithBatch<const N: usize, F: Real> {
    mis: Alloc<N, F>,
    batch: Batch<N, F>,
}

/// An `Rng` that returns the same bits every time.
#[derive(Clone, Copy)]
struct Fixed(u64);

impl TryRng for Fixed {
    type Error = Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok(self.0 as u32)
    }
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.0)
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        dst.fill(0);
        Ok(())
    }
}

// The operations, each on a copy of the state, and their baselines.

fn copy_only<S: Clone, I>(state: &S, input: &I) {
    let copy = black_box(state.clone());
    black_box(&copy);
    black_box(input);
}

/// The largest floor `1/N` allows, less an ulp's worth (so that `1 − N·floor`
/// is positive: the floor's own branch of the steps).
fn top_floor<const N: usize, F: Real>() -> F {
    F::ONE / F::from_usize(N) * (F::ONE - F::EPSILON - F::EPSILON)
}

fn op_select<const N: usize, F: Real>(s: &Alloc<N, F>, u: &F) {
    black_box(s.select(*u));
}

fn op_select_rng<const N: usize, F: Real>(s: &Alloc<N, F>, rng: &Fixed) {
    let mut rng = *rng;
    black_box(s.select_rng(&mut rng));
}

fn rng_only<const N: usize, F: Real>(s: &Alloc<N, F>, rng: &Fixed) {
    let mut rng = *rng;
    black_box(s);
    black_box(rng.next_u64());
}

fn op_record<const N: usize, F: Real>(s: &Alloc<N, F>, x: &Sample<N, F>) {
    let mut copy = black_box(s.clone());
    let _ = black_box(copy.record(x.technique, x.f, &x.pdfs));
    black_box(&copy);
}

fn op_learn<const N: usize, F: Real>(s: &Alloc<N, F>, x: &Sample<N, F>) {
    let mut copy = black_box(s.clone());
    let _ = black_box(copy.learn(x.technique, x.f, &x.pdfs));
    black_box(&copy);
}

fn op_record_batch<const N: usize, F: Real>(s: &WithBatch<N, F>, x: &Sample<N, F>) {
    let mut copy = black_box(s.clone());
    let WithBatch { mis, batch } = &mut copy;
    let _ = black_box(mis.record_batch(batch, x.technique, x.f, &x.pdfs));
    black_box(&copy);
}

fn op_update<const N: usize, F: Real>(s: &Alloc<N, F>, _: &()) {
    let mut copy = black_box(s.clone());
    black_box(copy.update());
    black_box(&copy);
}

fn op_estimate<const N: usize, F: Real>(s: &Alloc<N, F>, _: &()) {
    black_box(s.estimate());
}

// Inputs.

/// The adversarial samples of `record`, `learn` and `record_batch`, for the
/// last technique unless named otherwise.
fn samples<const N: usize, F: Real>() -> [(&'static str, Sample<N, F>); 18] {
    let last = N - 1;
    let mut rng = XorShiftRng::seed_from_u64(11);
    let tiny = F::MIN_SUBNORMAL;
    let one_hot = |k: usize, p: F| core::array::from_fn(|j| if j == k { p } else { F::ZERO });
    let sample = |technique, f, pdfs| Sample { technique, f, pdfs };
    let mut nan_last = [F::ONE; N];
    nan_last[last] = F::QUIET_NAN;
    let mut negative_last = [F::ONE; N];
    negative_last[last] = -F::ONE;
    let mut own_zero = [F::ONE; N];
    own_zero[last] = F::ZERO;
    let mixed = core::array::from_fn(|k| tiny * F::from_usize(2 * k + 1));
    [
        ("typical-1", typical(&mut rng, last)),
        ("typical-2", typical(&mut rng, last)),
        ("typical-3", typical(&mut rng, 0)),
        // Every pdf the smallest subnormal: the rescaled sums, whose exponents
        // take the longest to find.
        ("subnormal-pdfs", sample(last, tiny, [tiny; N])),
        ("subnormal-mixed", sample(last, tiny * F::from_f64(3.0), mixed)),
        ("subnormal-pdfs-f0", sample(0, F::ZERO, [tiny; N])),
        // q at the smallest normal with f/q near the limit: the gradient terms
        // of Optimal overflow and are saturated.
        (
            "min-normal-big-ratio",
            sample(
                last,
                F::MIN_NORMAL * (F::MAX_ABS / F::from_f64(4.0)),
                [F::MIN_NORMAL; N],
            ),
        ),
        // Pdfs near the largest float: the batch's sum of N_k p_k overflows.
        ("huge-pdfs", sample(last, F::ONE, [F::MAX / F::from_usize(2 * N); N])),
        // f/S and f/p at the limit, f/q beyond it: refused by the estimate.
        ("ratio-over-limit", sample(0, F::MAX_ABS, one_hot(0, F::ONE))),
        ("ratio-at-limit", sample(last, F::MAX_ABS, [F::ONE; N])),
        // Refusals.
        ("f-over-own-overflow", sample(last, F::MAX, [F::ONE; N])),
        ("own-pdf-zero", sample(last, F::ONE, own_zero)),
        ("all-pdfs-zero", sample(last, F::ONE, [F::ZERO; N])),
        ("negative-last-pdf", sample(last, F::ONE, negative_last)),
        ("nan-last-pdf", sample(last, F::ONE, nan_last)),
        ("nan-f", sample(last, F::QUIET_NAN, [F::ONE; N])),
        ("technique-out-of-range", sample(N, F::ONE, [F::ONE; N])),
        // Only the last technique's pdf: q = 0 where α_last = 0.
        ("only-last-pdf", sample(last, F::ONE, one_hot(last, F::ONE))),
    ]
}

// States.

/// `samples` typical samples (techniques in turn), updating every `update_every`.
fn warm<const N: usize, F: Real>(config: Config<N, F>, seed: u64, samples: u32, update_every: u32) -> Alloc<N, F> {
    let fallback = Config::new(config.strategy());
    let mut mis = Alloc::<N, F>::new(config)
        .or_else(|_| Alloc::new(fallback))
        .unwrap_or_else(|_| unreachable_state());
    let mut rng = XorShiftRng::seed_from_u64(seed);
    for j in 0..samples {
        let x = typical::<N, F>(&mut rng, j as usize % N);
        let _ = mis.record(x.technique, x.f, &x.pdfs);
        if update_every > 0 && (j + 1) % update_every == 0 {
            mis.update();
        }
    }
    mis
}

/// `mis` merged with itself until the counts are as large as they go (f32:
/// u32 counts; from 12 samples per technique, 3 · 2^30 of its 2^32 − 1) or
/// 2^40 times larger, one sample recorded and an update after each doubling,
/// so the gradient window of `Strategy::Optimal` stays at one sample: the most
/// halvings of its step where the window cannot be kept empty (N = 1). Then
/// one more sample, unupdated.
fn doubled<const N: usize, F: Real>(mut mis: Alloc<N, F>, seed: u64) -> Alloc<N, F> {
    let mut rng = XorShiftRng::seed_from_u64(seed);
    for j in 0..40 {
        let copy = mis.clone();
        if mis.merge(&copy).is_err() {
            break;
        }
        let x = typical::<N, F>(&mut rng, j % N);
        let _ = mis.record(x.technique, x.f, &x.pdfs);
        mis.update();
    }
    let x = typical::<N, F>(&mut rng, N - 1);
    let _ = mis.record(x.technique, x.f, &x.pdfs);
    mis
}

/// Every technique's `f/S` at the limit, learned only (so the gradient
/// window stays empty), three samples each, then merged with itself until
/// the counts are as large as they go (f32: 3 · 2^30 of a u32's 2^32 − 1)
/// or 2^44 times larger, then one sample recorded: a window of one sample
/// against the most samples, the most halvings (f32: ⌊log2(N · 2^30)⌋, the
/// most a u32 count allows; f64: the cap of 40).
fn extreme_merged<const N: usize, F: Real>(config: Config<N, F>, seed: u64) -> Alloc<N, F> {
    let mut mis = warm(config, seed, 0, 0);
    for k in 0..N {
        let pdfs = core::array::from_fn(|j| if j == k { F::ONE } else { F::ZERO });
        for _ in 0..3 {
            let _ = mis.learn(k, F::MAX_ABS, &pdfs);
        }
    }
    for _ in 0..44 {
        let copy = mis.clone();
        if mis.merge(&copy).is_err() {
            break;
        }
    }
    let mut rng = XorShiftRng::seed_from_u64(seed);
    let x = typical::<N, F>(&mut rng, N - 1);
    let _ = mis.record(x.technique, x.f, &x.pdfs);
    mis
}

/// Every technique's `f/S` at the limit (learned: `f/q` is beyond it), so
/// that `μ = Σ μ_eq` is `N` times the limit and `μ²` overflows from N = 4 on,
/// then typical samples for the gradient window.
fn extreme<const N: usize, F: Real>(config: Config<N, F>, seed: u64) -> Alloc<N, F> {
    let mut mis = warm(config, seed, 0, 0);
    for k in 0..N {
        let pdfs = core::array::from_fn(|j| if j == k { F::ONE } else { F::ZERO });
        for _ in 0..2 {
            let _ = mis.learn(k, F::MAX_ABS, &pdfs);
        }
    }
    let mut rng = XorShiftRng::seed_from_u64(seed);
    for j in 0..(2 * N) {
        let x = typical::<N, F>(&mut rng, j % N);
        let _ = mis.record(x.technique, x.f, &x.pdfs);
    }
    mis
}

/// Technique 0 with a constant `f/p_0` (zero variance: an infinite weight
/// under InverseVariance), the others typical.
fn zero_variance<const N: usize, F: Real>(config: Config<N, F>, seed: u64) -> Alloc<N, F> {
    let mut mis = warm(config, seed, 0, 0);
    let mut rng = XorShiftRng::seed_from_u64(seed);
    for j in 0..(4 * N) {
        let mut x = typical::<N, F>(&mut rng, j % N);
        if x.technique == 0 {
            x.pdfs = [F::ONE; N];
            x.f = F::from_f64(2.0);
        }
        let _ = mis.record(x.technique, x.f, &x.pdfs);
    }
    mis
}

/// A state that has learned no sample of the last technique: update warms up.
fn warming_up<const N: usize, F: Real>(config: Config<N, F>, seed: u64) -> Alloc<N, F> {
    let mut mis = warm(config, seed, 0, 0);
    let mut rng = XorShiftRng::seed_from_u64(seed);
    for j in 0..(4 * N) {
        let x = typical::<N, F>(&mut rng, j % N);
        if x.technique + 1 < N || N == 1 && j == 0 {
            let _ = mis.record(x.technique, x.f, &x.pdfs);
        }
    }
    mis
}

/// The states `update` is measured on, for one strategy.
fn update_states<const N: usize, F: Real>(strategy: Strategy) -> [(&'static str, Alloc<N, F>); 18] {
    let floor = F::from_f64(0.01);
    let c = config::<N, F>(strategy, floor);
    let mut frozen = warm(c, 1, 64, 0);
    frozen.freeze();
    [
        ("warm-1", warm(c, 1, 64, 0)),
        ("warm-2", warm(c, 2, 256, 16)),
        ("warm-3", warm(c, 3, 8 * N as u32, 0)),
        ("warm-4", warm(c, 4, 1024, 64)),
        ("warm-5", warm(c, 5, 96, 4)),
        ("warm-6", warm(c, 6, 32 * N as u32, 1)),
        ("floor-0", warm(config(strategy, F::ZERO), 1, 64, 0)),
        ("top-floor", warm(config(strategy, top_floor::<N, F>()), 1, 64, 0)),
        ("unit-costs", warm(c.with_costs([F::ONE; N]), 1, 64, 0)),
        ("doubled", doubled(warm(c, 7, 12 * N as u32, 0), 8)),
        ("doubled-b", doubled(warm(c, 5, 16 * N as u32, 0), 6)),
        ("extreme-means", extreme(c, 9)),
        ("extreme-doubled", doubled(extreme(c, 9), 10)),
        ("extreme-merged", extreme_merged(c, 15)),
        ("zero-variance", zero_variance(c, 11)),
        ("zero-variance-floor-0", zero_variance(config(strategy, F::ZERO), 11)),
        ("warming-up", warming_up(c, 12)),
        ("frozen", frozen),
    ]
}

/// The states `record`, `learn` and `record_batch` are measured on.
fn record_states<const N: usize, F: Real>(strategy: Strategy) -> [(&'static str, Alloc<N, F>); 7] {
    let c = config::<N, F>(strategy, F::from_f64(0.01));
    [
        ("fresh", warm(c, 1, 0, 0)),
        ("warm", warm(c, 1, 64, 0)),
        ("updated", warm(c, 2, 256, 16)),
        ("doubled", doubled(warm(c, 7, 12 * N as u32, 0), 8)),
        ("doubled-b", doubled(warm(c, 5, 16 * N as u32, 0), 6)),
        ("extreme-means", extreme(c, 9)),
        ("last-alpha-zero", last_alpha_zero(strategy)),
    ]
}

/// Floor 0 and a last technique that sees `f = 0` on its own samples and
/// `p_last = 0` on the others': its `M_eq` and gradient term are 0, and the
/// updates take its `α` to 0 (Optimal: by factors of 16, to underflow).
fn last_alpha_zero<const N: usize, F: Real>(strategy: Strategy) -> Alloc<N, F> {
    let mut mis = warm(config(strategy, F::ZERO), 0, 0, 0);
    let mut rng = XorShiftRng::seed_from_u64(14);
    for j in 0..(300 + 2 * N) {
        let mut x = typical::<N, F>(&mut rng, j % N);
        if N > 1 {
            if x.technique == N - 1 {
                x.f = F::ZERO;
            } else {
                x.pdfs[N - 1] = F::ZERO;
            }
        }
        let _ = mis.learn(x.technique, x.f, &x.pdfs);
        let _ = mis.record(x.technique, x.f, &x.pdfs);
        if j >= 2 * N {
            mis.update();
        }
    }
    mis
}

fn strategies() -> [(&'static str, Strategy); 3] {
    [
        ("rules", Strategy::Rule(Rule::MEq)),
        ("Optimal", Strategy::Optimal),
        ("KleissPittau", Strategy::KleissPittau),
    ]
}

fn measure<W: Write, const N: usize, F: Real>(out: &mut W, clock: &Clock) -> core::fmt::Result {
    let name = F::NAME;
    // select and select_rng: equal α and an updated α; u from 0 to the top.
    let selection_states = [
        (
            "equal",
            warm::<N, F>(config(Rule::MEq.into(), F::from_f64(0.01)), 1, 0, 0),
        ),
        (
            "updated",
            warm::<N, F>(config(Rule::MEq.into(), F::from_f64(0.01)), 2, 256, 16),
        ),
        ("last-alpha-zero", last_alpha_zero::<N, F>(Rule::MEq.into())),
    ];
    let below_one = F::ONE - F::EPSILON / F::from_f64(2.0);
    let uniforms = [
        ("u=0", F::ZERO),
        ("u=0.5", F::from_f64(0.5)),
        ("u=below-1", below_one),
        ("u=1", F::ONE),
        ("u=nan", F::QUIET_NAN),
        ("u=-1", -F::ONE),
    ];
    let mut worst = Worst::new();
    for (state_name, state) in &selection_states {
        for (input_name, u) in &uniforms {
            worst.see(
                clock,
                op_select::<N, F>,
                nothing,
                (Name(state_name, 0), state),
                (Name(input_name, 0), u),
            );
        }
    }
    worst.print(out, name, N, "select")?;
    let bits = [
        ("bits=0", Fixed(0)),
        ("bits=max", Fixed(u64::MAX)),
        ("bits=2^63", Fixed(1 << 63)),
        ("bits=0x5555", Fixed(0x5555_5555_5555_5555)),
        ("bits=random", Fixed(0x9E37_79B9_7F4A_7C15)),
    ];
    let mut worst = Worst::new();
    for (state_name, state) in &selection_states {
        for (input_name, rng) in &bits {
            worst.see(
                clock,
                op_select_rng::<N, F>,
                rng_only::<N, F>,
                (Name(state_name, 0), state),
                (Name(input_name, 0), rng),
            );
        }
    }
    worst.print(out, name, N, "select_rng")?;

    // record, learn, record_batch: one rule (every rule takes the same path), Optimal, KleissPittau.
    let inputs = samples::<N, F>();
    for (strategy_name, strategy) in strategies() {
        let states = record_states::<N, F>(strategy);
        let mut record = Worst::new();
        let mut learn = Worst::new();
        let mut batch = Worst::new();
        for (state_name, state) in &states {
            let with_batch = WithBatch {
                mis: state.clone(),
                batch: state.plan_batch(u32::MAX, 0),
            };
            for (input_name, x) in &inputs {
                record.see(
                    clock,
                    op_record::<N, F>,
                    copy_only,
                    (Name(state_name, 0), state),
                    (Name(input_name, 0), x),
                );
                learn.see(
                    clock,
                    op_learn::<N, F>,
                    copy_only,
                    (Name(state_name, 0), state),
                    (Name(input_name, 0), x),
                );
                batch.see(
                    clock,
                    op_record_batch::<N, F>,
                    copy_only,
                    (Name(state_name, 0), &with_batch),
                    (Name(input_name, 0), x),
                );
            }
        }
        let mut label = Label::new();
        label.set("record/", strategy_name);
        record.print(out, name, N, label.as_str())?;
        label.set("learn/", strategy_name);
        learn.print(out, name, N, label.as_str())?;
        label.set("record_batch/", strategy_name);
        batch.print(out, name, N, label.as_str())?;
    }

    for strategy in Strategy::ALL {
        let mut worst = Worst::new();
        for (state_name, state) in &update_states::<N, F>(strategy) {
            worst.see(
                clock,
                op_update::<N, F>,
                copy_only,
                (Name(state_name, 0), state),
                (NONE, &()),
            );
        }
        // A family of ordinary states: the iteration of MEqEfficient ends in a
        // rounding cycle, and so at its cap, for some of them.
        let c = config::<N, F>(strategy, F::from_f64(0.01));
        for seed in SEEDS {
            let state = warm(c, u64::from(seed), 64, 0);
            worst.see(
                clock,
                op_update::<N, F>,
                copy_only,
                (Name("seed", seed), &state),
                (NONE, &()),
            );
        }
        let mut label = Label::new();
        let _ = write!(label, "update/{strategy:?}");
        worst.print(out, name, N, label.as_str())?;
    }

    let c = config::<N, F>(Rule::MEq.into(), F::from_f64(0.01));
    let mut worst = Worst::new();
    for (state_name, state) in [
        ("fresh", warm(c, 1, 0, 0)),
        ("one-sample", warm(c, 1, 1, 0)),
        ("warm", warm(c, 1, 64, 0)),
        ("doubled", doubled(warm(c, 7, 12 * N as u32, 0), 8)),
        ("extreme-means", extreme(c, 9)),
    ] {
        worst.see(
            clock,
            op_estimate::<N, F>,
            nothing,
            (Name(state_name, 0), &state),
            (NONE, &()),
        );
    }
    worst.print(out, name, N, "estimate")?;

    Ok(())
}

/// A short operation name, formatted without allocation.
struct Label {
    text: [u8; 48],
    len: usize,
}

impl Label {
    const fn new() -> Self {
        Label { text: [0; 48], len: 0 }
    }
    fn set(&mut self, a: &str, b: &str) {
        self.len = 0;
        let _ = self.write_str(a);
        let _ = self.write_str(b);
    }
    fn as_str(&self) -> &str {
        core::str::from_utf8(self.text.get(..self.len).unwrap_or_default()).unwrap_or("?")
    }
}

impl Write for Label {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for &b in s.as_bytes() {
            let slot = self.text.get_mut(self.len).ok_or(core::fmt::Error)?;
            *slot = b;
            self.len += 1;
        }
        Ok(())
    }
}

fn measure_all<W: Write>(out: &mut W, clock: &Clock) -> core::fmt::Result {
    firmware::for_each_size!(measure, out, clock)
}

#[entry]
fn main() -> ! {
    harness::run(measure_all)
}
