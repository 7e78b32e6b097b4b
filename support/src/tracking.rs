//! A switching integrand for the forgetting memory ([`misalloc::Forgetting`]),
//! shared by the test suite's tracking tests and the tracking demonstration.
//!
//! SPEC Example 1 for [`SWITCH_AT`] samples; then the techniques trade
//! places ([`PERMUTATION`]): technique `k` draws from, and reports the pdf of,
//! SPEC's technique `PERMUTATION[k]`. The integrand and `μ` stay; every
//! technique's moments become another's, so the rule's exact `α` after the
//! switch is the permuted one ([`exact_alpha`]). A run selects each
//! technique from its state's own `α` and updates every [`UPDATE_EVERY`]
//! samples, as a one-sample loop does.

use super::par::*;
use super::spec::{self, Example};
use misalloc::{
    allocate, unit_interval, Config, Float, Forgetting, HalfLife, Memory, Rule, RunningMoments, SampleAllocator,
    Strategy,
};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// Samples before the switch.
pub const SWITCH_AT: u64 = 100_000;
/// The half-life of the forgetting runs, in samples.
pub const HALF_LIFE: u64 = 10_000;
/// Samples between updates.
pub const UPDATE_EVERY: u64 = 256;
/// After the switch, technique `k` is SPEC's technique `PERMUTATION[k]`: the
/// best technique under `1/v` (SPEC's second) moves to index 0.
pub const PERMUTATION: [usize; 3] = [1, 2, 0];
/// The example.
pub const EXAMPLE: Example = Example::One;

/// The default floor of a three-technique configuration.
fn floor() -> f64 {
    Config::<3>::new(Rule::MEq).floor()
}

/// The exact `α` of `strategy` before the switch (`switched = false`) or
/// after it, with unit costs: a rule's with the default floor; for
/// [`Strategy::Optimal`] the minimiser of the one-sample variance
/// ([`spec::optimal_iterate`], whose α is above the default floor here).
pub fn exact_alpha(strategy: impl Into<Strategy>, switched: bool) -> [f64; 3] {
    let alpha = match strategy.into() {
        Strategy::Rule(rule) => *allocate(rule, &EXAMPLE.technique_moments(), &[1.0; 3], floor())
            .expect("exact moments are valid")
            .as_array(),
        _ => *spec::optimal_iterate(EXAMPLE, &[1.0; 3], 400).0.as_array(),
    };
    if switched {
        PERMUTATION.map(|k| alpha[k])
    } else {
        alpha
    }
}

/// Technique `technique` at sample `t` draws `x` from `u`; returns `f(x)`
/// and the pdfs as the techniques report them at `t`.
pub fn sample(t: u64, technique: usize, u: f64) -> (f64, [f64; 3]) {
    let switched = t >= SWITCH_AT;
    let drawing = if switched { PERMUTATION[technique] } else { technique };
    let x = spec::sample(drawing, u);
    let p = spec::pdfs(x);
    let pdfs = if switched { PERMUTATION.map(|k| p[k]) } else { p };
    (EXAMPLE.f(x), pdfs)
}

/// One run's `α` at each of `checkpoints` (sample counts, ascending), from
/// the state `mis`, seeded with `seed`.
pub fn alpha_path<F: Float, M: Memory<3, F>>(
    mut mis: SampleAllocator<3, F, RunningMoments<F>, M>,
    seed: u64,
    checkpoints: &[u64],
) -> Vec<[f64; 3]> {
    let mut rng = XorShiftRng::seed_from_u64(seed);
    let mut path = Vec::with_capacity(checkpoints.len());
    let mut next = checkpoints.iter().peekable();
    let end = checkpoints.last().copied().unwrap_or(0);
    for t in 0..end {
        let i = mis.select(F::from_f64(unit_interval(rng.next_u64())));
        let (f, pdfs) = sample(t, i, unit_interval(rng.next_u64()));
        mis.record(i, F::from_f64(f), &pdfs.map(F::from_f64))
            .expect("SPEC samples are valid");
        if (t + 1) % UPDATE_EVERY == 0 {
            mis.update();
        }
        while next.peek() == Some(&&(t + 1)) {
            path.push(mis.alpha().map(F::into_f64));
            next.next();
        }
    }
    path
}

/// How a run remembers: everything, or forgetting with a half-life.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Remembering {
    /// [`misalloc::Cumulative`], the default.
    Everything,
    /// [`misalloc::Forgetting`] with this half-life in samples.
    HalfLife(u64),
}

/// The mean `α` over `runs` seeded runs (seeds `first_seed..`) at each
/// checkpoint, and its standard error per technique.
pub fn mean_alpha_path(
    rule: impl Into<Strategy>,
    remembering: Remembering,
    first_seed: u64,
    runs: u64,
    checkpoints: &[u64],
) -> Vec<([f64; 3], [f64; 3])> {
    let config = Config::<3>::new(rule);
    let paths: Vec<Vec<[f64; 3]>> = (first_seed..first_seed + runs)
        .into_par_iter()
        .map(|seed| match remembering {
            Remembering::Everything => alpha_path(SampleAllocator::new(config).expect("valid"), seed, checkpoints),
            Remembering::HalfLife(h) => alpha_path(
                SampleAllocator::with_memory(config, Forgetting::new(HalfLife::new(h).expect("h ≥ 1"))).expect("valid"),
                seed,
                checkpoints,
            ),
        })
        .collect();
    (0..checkpoints.len())
        .map(|c| {
            let mut mean = [0.0; 3];
            let mut se = [0.0; 3];
            for k in 0..3 {
                let values: Vec<f64> = paths.iter().map(|p| p[c][k]).collect();
                let summary = super::stats::Summary::of(&values);
                mean[k] = summary.mean;
                se[k] = summary.se_mean();
            }
            (mean, se)
        })
        .collect()
}

/// `max_k |a_k − b_k|`.
pub fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// What [`f32_against_f64`] found.
#[derive(Clone, Copy, Debug)]
pub struct PrecisionReport {
    /// Samples per state.
    pub samples: u64,
    /// `max_k |α_f32 − α_f64|` at the end.
    pub final_alpha_difference: f64,
    /// The largest such difference seen at any update after the first frame.
    pub max_alpha_difference: f64,
    /// Samples where the two states selected different techniques from the
    /// same uniform number (their `α` differ by rounding).
    pub divergent_selections: u64,
    /// The last frame's estimate of the `f32` state ([`SampleAllocator::take_estimate`]).
    pub frame_f32: misalloc::Estimate<f32>,
    /// The same of the `f64` state.
    pub frame_f64: misalloc::Estimate<f64>,
}

/// An `f32` and an `f64` state with forgetting (half-life [`HALF_LIFE`]),
/// rule `rule`, side by side for `samples` samples of the switching
/// integrand: each selects from its own `α` with the same uniform number,
/// and where both select the same technique they see the same sample
/// (rounded to `f32` for the `f32` state). Frames of `frame` samples:
/// [`SampleAllocator::take_estimate`] at each frame's end, of which the last
/// is reported.
pub fn f32_against_f64(rule: Rule, samples: u64, frame: u64, seed: u64) -> PrecisionReport {
    let half_life = HalfLife::new(HALF_LIFE).expect("h ≥ 1");
    let mut narrow =
        SampleAllocator::with_memory(Config::<3, f32>::new(rule), Forgetting::new(half_life)).expect("valid");
    let mut wide = SampleAllocator::with_memory(Config::<3>::new(rule), Forgetting::new(half_life)).expect("valid");
    let mut rng = XorShiftRng::seed_from_u64(seed);
    let (mut divergent, mut max_difference) = (0u64, 0.0f64);
    let (mut frame_f32, mut frame_f64) = (None, None);
    for t in 0..samples {
        let (u, v) = (unit_interval(rng.next_u64()), unit_interval(rng.next_u64()));
        let (i, j) = (narrow.select(u as f32), wide.select(u));
        let (f, pdfs) = sample(t, j, v);
        wide.record(j, f, &pdfs).expect("SPEC samples are valid");
        let (f, pdfs) = if i == j { (f, pdfs) } else { sample(t, i, v) };
        divergent += u64::from(i != j);
        narrow
            .record(i, f as f32, &pdfs.map(|p| p as f32))
            .expect("SPEC samples are valid in f32");
        if (t + 1) % UPDATE_EVERY == 0 {
            narrow.update();
            wide.update();
            if t + 1 > frame {
                let a32 = narrow.alpha().map(f64::from);
                max_difference = max_difference.max(distance(&a32, wide.alpha()));
            }
        }
        if (t + 1) % frame == 0 {
            frame_f32 = narrow.take_estimate();
            frame_f64 = wide.take_estimate();
        }
    }
    PrecisionReport {
        samples,
        final_alpha_difference: distance(&narrow.alpha().map(f64::from), wide.alpha()),
        max_alpha_difference: max_difference,
        divergent_selections: divergent,
        frame_f32: frame_f32.expect("at least one frame"),
        frame_f64: frame_f64.expect("at least one frame"),
    }
}
