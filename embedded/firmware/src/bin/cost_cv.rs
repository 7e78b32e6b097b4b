//! Instructions per operation on the Cortex-M4F, for N = 3, f32 and f64, of
//! the opt-in paths: with `ControlVariates` as the estimator, `record` under
//! MEq and under `Strategy::Optimal` (whose `record` reads the fitted `β`),
//! `estimate` (the regression) and `update` under Optimal (which reads
//! `Σ β_k`); with `Forgetting` as the memory (half-life 10⁴ samples),
//! `record` and `update` under MEq and under Optimal.
//!
//! The method, the clock and the sample pool are `cost`'s (see there), copied:
//! a binary of its own, so that the figures of `cost` are those of a firmware
//! without control variates (linked into one binary, the control-variate code
//! changes what the optimiser inlines into the default `record` and `update`),
//! and a copy rather than a shared crate, which changes it too.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::hint::black_box;

use cortex_m_rt::entry;
use firmware::clock::Clock;
use firmware::cost::{pool, Sample, POOL, REPS, UPDATE_REPS};
use misalloc::{Config, ControlVariates, Estimator, Forgetting, HalfLife, Memory, Rule, SampleAllocator, Strategy};
use misalloc_support::scenario::{Real, COSTS};

/// `cost`'s configuration: SPEC's costs, floor 0.01.
fn config<F: Real>(strategy: Strategy) -> Config<3, F> {
    Config::new(strategy)
        .with_costs(COSTS.map(F::from_f64))
        .with_floor(F::from_f64(0.01))
}

/// A state that has recorded [`REPS`] samples of the pool.
fn warmed<F: Real>(
    strategy: Strategy,
    samples: &[Sample<F>; POOL],
) -> Option<SampleAllocator<3, F, ControlVariates<3, F>>> {
    let mut state = SampleAllocator::<3, F, ControlVariates<3, F>>::with_estimator(config(strategy)).ok()?;
    for j in 0..REPS {
        let s = &samples[j as usize % POOL];
        let _ = state.record(s.technique, s.f, &s.pdfs);
    }
    Some(state)
}

fn measure<W: Write, F: Real>(out: &mut W, clock: &Clock) -> core::fmt::Result {
    let samples = pool::<F>();
    let get = |j: u32| &samples[j as usize % POOL];
    let touch = |j: u32| {
        let s = get(j);
        black_box((s.technique, s.f, &s.pdfs));
    };
    for strategy in [Strategy::Rule(Rule::MEq), Strategy::Optimal] {
        let Some(mut state) = warmed(strategy, &samples) else {
            return out.write_str("config error\n");
        };
        let warm = state.clone();
        let record = clock.per_op(
            REPS,
            |j| {
                let s = get(j);
                let _ = black_box(state.record(black_box(s.technique), black_box(s.f), black_box(&s.pdfs)));
            },
            touch,
        );
        writeln!(out, "{} record cv {:?}: {:.0} instructions", F::NAME, strategy, record)?;
        if strategy == Strategy::Optimal {
            // As in `cost`: a fresh copy of the warmed state per repetition,
            // the copy made in the baseline too.
            let update = update_instructions(clock, &warm);
            writeln!(out, "{} update cv {:?}: {:.0} instructions", F::NAME, strategy, update)?;
        } else {
            let estimate = clock.per_op(
                REPS,
                |_| {
                    black_box(black_box(&warm).estimate());
                },
                |_| {
                    black_box(&warm);
                },
            );
            writeln!(out, "{} estimate cv: {:.0} instructions", F::NAME, estimate)?;
        }
    }
    Ok(())
}

/// `record` and `update` with the forgetting memory.
fn measure_forgetting<W: Write, F: Real>(out: &mut W, clock: &Clock) -> core::fmt::Result {
    let samples = pool::<F>();
    let get = |j: u32| &samples[j as usize % POOL];
    let touch = |j: u32| {
        let s = get(j);
        black_box((s.technique, s.f, &s.pdfs));
    };
    for strategy in [Strategy::Rule(Rule::MEq), Strategy::Optimal] {
        let Ok(half_life) = HalfLife::new(10_000) else {
            return out.write_str("config error\n");
        };
        let Ok(mut state) = SampleAllocator::with_memory(config::<F>(strategy), Forgetting::new(half_life)) else {
            return out.write_str("config error\n");
        };
        for j in 0..REPS {
            let s = get(j);
            let _ = state.record(s.technique, s.f, &s.pdfs);
        }
        let warm = state.clone();
        let record = clock.per_op(
            REPS,
            |j| {
                let s = get(j);
                let _ = black_box(state.record(black_box(s.technique), black_box(s.f), black_box(&s.pdfs)));
            },
            touch,
        );
        writeln!(
            out,
            "{} record forgetting {:?}: {:.0} instructions",
            F::NAME,
            strategy,
            record
        )?;
        let update = update_instructions(clock, &warm);
        writeln!(
            out,
            "{} update forgetting {:?}: {:.0} instructions",
            F::NAME,
            strategy,
            update
        )?;
    }
    Ok(())
}

/// Instructions of `update` on a fresh copy of `warm` (as in `cost`: the
/// copy is made in the baseline too).
fn update_instructions<F: Real, E: Estimator<3, F>, M: Memory<3, F>>(
    clock: &Clock,
    warm: &SampleAllocator<3, F, E, M>,
) -> f64 {
    clock.per_op(
        UPDATE_REPS,
        |_| {
            let mut copy = black_box(warm.clone());
            black_box(copy.update());
            black_box(&copy);
        },
        |_| {
            let copy = black_box(warm.clone());
            black_box(copy.is_frozen());
            black_box(&copy);
        },
    )
}

#[entry]
fn main() -> ! {
    firmware::clock::run(|out, clock| {
        measure::<_, f32>(out, clock)?;
        measure::<_, f64>(out, clock)?;
        measure_forgetting::<_, f32>(out, clock)?;
        measure_forgetting::<_, f64>(out, clock)
    })
}
