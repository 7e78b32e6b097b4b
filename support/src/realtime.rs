//! The interrupt-driven sampling loop of `embedded/realtime`, as two pieces of
//! deterministic logic that the firmware and the host share: the interrupt's
//! step ([`Sampler::tick`]) and the main loop's ([`Recorder::record`]), with
//! [`replay`], the host's run of the same two pieces without the interrupt.
//!
//! The firmware's SysTick handler calls [`Sampler::tick`] once per interrupt:
//! it draws the technique from the published `α` ([`misalloc::select_rng`]),
//! then `x` by that technique's inverse CDF, evaluates `f` and the three pdfs
//! of SPEC Example 1 ([`Example1`]), and returns the [`Sample`], which the
//! handler pushes into a `heapless::spsc::Queue`. The main loop pops each
//! sample and hands it to [`Recorder::record`], which records it
//! ([`SampleAllocator::record`]) and, every [`EPOCH`] samples, updates `α`
//! and returns the next [`Published`] `α` for the handler.
//!
//! **Each sample is recorded with the `α` it was drawn with.** `record` takes
//! `q_α` from the allocator's current mixture, so a sample drawn with `α_e`
//! and recorded after the update to `α_{e+1}` would be weighted by the wrong
//! density, and the one-sample estimate would be biased. The protocol rules
//! that out: `α` is published with an epoch number and a quota of [`EPOCH`]
//! samples; the handler tags each sample with the epoch it was drawn in and
//! draws at most the quota, then waits ([`Tick::Waiting`]) until the next
//! epoch is published; the main loop updates only after it has recorded the
//! quota of the current epoch, that is every sample drawn with the current
//! `α`, and only then publishes. So when `update` runs no sample of the old
//! `α` is left in the queue and none of the new one has been drawn. The
//! recorder checks every sample's epoch (a mismatch is counted as `stale`, not
//! recorded; the protocol makes it 0).
//!
//! The sample stream therefore does not depend on when interrupts happen: the
//! `k`-th sample is drawn from the generator's `k`-th pair of numbers with the
//! `α` of epoch `k / EPOCH`, whatever the interrupt rate, the queue's depth or the
//! main loop's speed. A full queue makes the handler skip its tick
//! ([`Tick::Full`], before drawing: no number is consumed, no sample is lost);
//! the sample is drawn at a later tick. That is what lets the host [`replay`]
//! the same stream bit for bit, and [`Digest`] hash it to show that it did.

use core::fmt::{self, Write};

use misalloc::{Config, Mixture, SampleAllocator, Strategy, Warmup};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

use crate::scenario::{write_alpha, write_estimate, Example1, Real, COSTS};

/// Samples per run.
pub const SAMPLES: u32 = crate::scenario::ONE_SAMPLE_DRAWS;
/// Samples per epoch: `α` is updated and published after every this many.
pub const EPOCH: u32 = crate::scenario::UPDATE_EVERY;
/// The seed of the handler's xorshift generator.
pub const SEED: u64 = crate::scenario::SEED ^ 0x1A7E;
/// The strategy of the main loop's allocator.
pub const STRATEGY: Strategy = Strategy::Rule(misalloc::Rule::MEq);

/// One sample as the handler draws it and the main loop records it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<F> {
    /// The epoch of the `α` it was drawn with.
    pub epoch: u32,
    /// The technique that drew it.
    pub technique: u8,
    /// `f(x)`.
    pub f: F,
    /// `[p_1(x), p_2(x), p_3(x)]`.
    pub pdfs: [F; 3],
}

/// What the main loop publishes to the handler: `α` for an epoch, and how many
/// samples the handler may draw with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Published<F: Real> {
    /// Counts from 0, one per update.
    pub epoch: u32,
    /// `α` of this epoch, as the allocator holds it.
    pub mixture: Mixture<3, F>,
    /// Samples the handler may draw in this epoch.
    pub quota: u32,
}

/// What one interrupt did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tick<F> {
    /// A sample was drawn; the handler must push it (there is room: it said so).
    Drawn(Sample<F>),
    /// The queue was full: nothing drawn, no random number consumed.
    Full,
    /// No `α` published yet, or this epoch's quota is drawn and the next `α`
    /// is not published yet: nothing drawn.
    Waiting,
}

/// The interrupt's state: the example, the generator, the `α` it draws with
/// and what is left of the epoch's quota. No allocation; time bounded (one
/// selection over 3 techniques, one inverse CDF with at most 64 Newton steps,
/// `f` and 3 pdfs).
#[derive(Clone, Debug)]
pub struct Sampler<F: Real> {
    example: Example1<F>,
    rng: XorShiftRng,
    current: Option<Published<F>>,
    remaining: u32,
}

impl<F: Real> Sampler<F> {
    /// Nothing published yet; the generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Sampler {
            example: Example1::new(),
            rng: XorShiftRng::seed_from_u64(seed),
            current: None,
            remaining: 0,
        }
    }

    /// One interrupt: adopts `published` if its epoch is new, then draws a
    /// sample unless the quota is spent ([`Tick::Waiting`]) or there is no
    /// `room` in the queue ([`Tick::Full`]).
    pub fn tick(&mut self, published: Option<Published<F>>, room: bool) -> Tick<F> {
        if let Some(p) = published {
            if self.current.map(|c| c.epoch) != Some(p.epoch) {
                self.current = Some(p);
                self.remaining = p.quota;
            }
        }
        let Some(current) = self.current else {
            return Tick::Waiting;
        };
        if self.remaining == 0 {
            return Tick::Waiting;
        }
        if !room {
            return Tick::Full;
        }
        self.remaining -= 1;
        Tick::Drawn(self.draw(current.epoch, &current.mixture))
    }

    /// The sample: technique from `mixture`, then `x`, `f(x)` and the pdfs.
    fn draw(&mut self, epoch: u32, mixture: &Mixture<3, F>) -> Sample<F> {
        let technique = misalloc::select_rng(mixture, &mut self.rng);
        let x = self.example.sample(technique, F::unit_interval(self.rng.next_u64()));
        Sample {
            epoch,
            technique: technique as u8,
            f: self.example.f(x),
            pdfs: self.example.pdfs(x),
        }
    }
}

/// FNV-1a (64 bits) over each sample's epoch, technique and the bits of `f`
/// and the pdfs, in the order recorded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Digest(u64);

impl Digest {
    const PRIME: u64 = 0x0000_0100_0000_01B3;

    /// The FNV offset basis.
    pub const fn new() -> Self {
        Digest(0xCBF2_9CE4_8422_2325)
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(Self::PRIME);
        }
    }

    /// Adds one sample.
    pub fn add<F: Real>(&mut self, s: &Sample<F>) {
        self.bytes(&s.epoch.to_le_bytes());
        self.bytes(&[s.technique]);
        self.bytes(&s.f.bits().to_le_bytes());
        for p in &s.pdfs {
            self.bytes(&p.bits().to_le_bytes());
        }
    }

    /// The hash so far.
    pub const fn value(&self) -> u64 {
        self.0
    }
}

impl Default for Digest {
    fn default() -> Self {
        Self::new()
    }
}

/// What the main loop does after recording a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum After<F: Real> {
    /// Nothing: the epoch goes on.
    Continue,
    /// The epoch's quota is recorded and `α` updated: publish this.
    Publish(Published<F>),
    /// [`SAMPLES`] recorded (and the last update made): the run is over.
    Done,
}

/// The main loop's state: the allocator, the epoch it records, the stream's
/// digest and counts.
#[derive(Clone, Debug)]
pub struct Recorder<F: Real> {
    mis: SampleAllocator<3, F>,
    epoch: u32,
    in_epoch: u32,
    recorded: u32,
    stale: u32,
    rejected: u32,
    digest: Digest,
}

impl<F: Real> Recorder<F> {
    /// A fresh allocator ([`STRATEGY`], SPEC's costs, floor 0.01, the default
    /// warm-up: the scenario's configuration).
    ///
    /// # Errors
    ///
    /// Those of [`SampleAllocator::new`] (none for this configuration).
    pub fn new() -> Result<Self, misalloc::Error> {
        let config = Config::new(STRATEGY)
            .with_costs(COSTS.map(F::from_f64))
            .with_floor(F::from_f64(0.01))
            .with_warmup(Warmup::DEFAULT);
        Ok(Recorder {
            mis: SampleAllocator::new(config)?,
            epoch: 0,
            in_epoch: 0,
            recorded: 0,
            stale: 0,
            rejected: 0,
            digest: Digest::new(),
        })
    }

    /// What to publish before the first sample: epoch 0, the initial `α`.
    pub fn first(&self) -> Published<F> {
        self.published()
    }

    fn published(&self) -> Published<F> {
        Published {
            epoch: self.epoch,
            mixture: *self.mis.mixture(),
            quota: EPOCH.min(SAMPLES - self.recorded),
        }
    }

    /// Records one popped sample (a sample of another epoch is counted as
    /// stale and not recorded), and after the epoch's quota updates `α`.
    pub fn record(&mut self, s: &Sample<F>) -> After<F> {
        self.digest.add(s);
        if s.epoch != self.epoch {
            self.stale += 1;
        } else if self.mis.record(usize::from(s.technique), s.f, &s.pdfs).is_err() {
            self.rejected += 1;
        }
        self.recorded += 1;
        self.in_epoch += 1;
        if self.in_epoch < EPOCH && self.recorded < SAMPLES {
            return After::Continue;
        }
        self.mis.update();
        self.epoch += 1;
        self.in_epoch = 0;
        if self.recorded >= SAMPLES {
            After::Done
        } else {
            After::Publish(self.published())
        }
    }

    /// The allocator.
    pub const fn allocator(&self) -> &SampleAllocator<3, F> {
        &self.mis
    }

    /// Samples recorded (stale ones included).
    pub const fn recorded(&self) -> u32 {
        self.recorded
    }

    /// The result line: `<f32|f64> realtime <run> alpha=… estimate=… se=…
    /// digest=… samples=… epochs=… stale=… rejected=…` (floats as hex bits).
    pub fn write_line<W: Write>(&self, out: &mut W, run: &str) -> fmt::Result {
        write!(out, "{} realtime {run}", F::NAME)?;
        write_alpha(out, self.mis.alpha())?;
        write_estimate(out, &self.mis)?;
        writeln!(
            out,
            " digest={:016x} samples={} epochs={} stale={} rejected={}",
            self.digest.value(),
            self.recorded,
            self.epoch,
            self.stale,
            self.rejected
        )
    }
}

/// A run of the firmware: its name (in the result line), its float type and
/// the SysTick period, in ticks of the 25 MHz system clock (QEMU `-icount
/// shift=0`: 40 instructions per tick).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    /// `nominal` or `stress`.
    pub name: &'static str,
    /// `"f32"` or `"f64"` ([`Real::NAME`]).
    pub float: &'static str,
    /// SysTick period in system-clock ticks.
    pub period: u32,
}

/// The firmware's runs, in order: each float type at a rate the main loop
/// keeps up with (`nominal`: the queue never fills), and `f32` at a rate it
/// cannot (`stress`: the queue fills and the handler skips ticks), which must
/// give the same stream and the same line.
pub const RUNS: [Run; 3] = [
    Run {
        name: "nominal",
        float: "f32",
        period: 250,
    },
    Run {
        name: "stress",
        float: "f32",
        period: 80,
    },
    Run {
        name: "nominal",
        float: "f64",
        period: 4000,
    },
];

/// The host's run: [`Sampler::tick`] and [`Recorder::record`] in turn, with no
/// interrupt and no queue (always room), publishing each `α` at once. At most
/// `2 · SAMPLES` ticks (the stream needs `SAMPLES`).
///
/// # Errors
///
/// Those of [`Recorder::new`].
pub fn replay<F: Real>() -> Result<Recorder<F>, misalloc::Error> {
    let mut sampler = Sampler::<F>::new(SEED);
    let mut recorder = Recorder::<F>::new()?;
    let mut published = Some(recorder.first());
    for _ in 0..2 * SAMPLES {
        if let Tick::Drawn(s) = sampler.tick(published, true) {
            match recorder.record(&s) {
                After::Continue => {}
                After::Publish(p) => published = Some(p),
                After::Done => break,
            }
        }
    }
    Ok(recorder)
}

/// The host's lines for [`RUNS`], in order (a run's line does not depend on
/// its period).
pub fn replay_lines<W: Write>(out: &mut W) -> fmt::Result {
    for run in RUNS {
        let line = if run.float == f32::NAME {
            replay::<f32>().map(|r| r.write_line(out, run.name))
        } else {
            replay::<f64>().map(|r| r.write_line(out, run.name))
        };
        match line {
            Ok(written) => written?,
            Err(_) => out.write_str("config error\n")?,
        }
    }
    Ok(())
}
