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

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use misalloc::{Config, ControlVariates, Forgetting, HalfLife, Rule, SampleAllocator, Strategy};
use misalloc_support::scenario::{Example1, Real, COSTS};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// Distinct precomputed samples, cycled through.
const POOL: usize = 256;
/// Repetitions of `record` and the other cheap operations.
const REPS: u32 = 4096;
/// Repetitions of `update`.
const UPDATE_REPS: u32 = 64;

struct Clock {
    /// Owned, so that nothing else reconfigures it.
    _syst: SYST,
    instructions_per_tick: f64,
}

impl Clock {
    fn now(&self) -> u32 {
        SYST::get_current()
    }

    /// Ticks since `start` (the counter counts down; one wrap at most).
    fn since(&self, start: u32) -> u32 {
        start.wrapping_sub(self.now()) & 0x00FF_FFFF
    }

    fn new(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00FF_FFFF);
        syst.clear_current();
        syst.enable_counter();
        let mut clock = Clock {
            _syst: syst,
            instructions_per_tick: 1.0,
        };
        // `subs; bne` per iteration: exactly 2 instructions each.
        let iterations: u32 = 1_000_000;
        let start = clock.now();
        unsafe {
            core::arch::asm!("1:", "subs {0}, #1", "bne 1b", inout(reg) iterations => _, options(nomem, nostack));
        }
        let ticks = clock.since(start);
        clock.instructions_per_tick = 2.0 * f64::from(iterations) / f64::from(ticks.max(1));
        clock
    }

    /// Instructions per repetition of `op`, less those of `baseline`.
    fn per_op(&self, reps: u32, mut op: impl FnMut(u32), mut baseline: impl FnMut(u32)) -> f64 {
        let start = self.now();
        for j in 0..reps {
            baseline(j);
        }
        let base = self.since(start);
        let start = self.now();
        for j in 0..reps {
            op(j);
        }
        let full = self.since(start);
        (f64::from(full) - f64::from(base)) * self.instructions_per_tick / f64::from(reps)
    }
}

struct Sample<F> {
    technique: usize,
    f: F,
    pdfs: [F; 3],
}

fn pool<F: Real>() -> [Sample<F>; POOL] {
    let example = Example1::<F>::new();
    let mut rng = XorShiftRng::seed_from_u64(7);
    core::array::from_fn(|j| {
        let technique = j % 3;
        let x = example.sample(technique, F::unit_interval(rng.next_u64()));
        Sample {
            technique,
            f: example.f(x),
            pdfs: example.pdfs(x),
        }
    })
}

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
            let update = clock.per_op(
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
            );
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
        let update = clock.per_op(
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
        );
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

#[entry]
fn main() -> ! {
    let ok = match (cortex_m::Peripherals::take(), hio::hstdout()) {
        (Some(p), Ok(mut out)) => {
            let clock = Clock::new(p.SYST);
            writeln!(
                out,
                "# calibration: {:.3} instructions per SysTick tick",
                clock.instructions_per_tick
            )
            .is_ok()
                && measure::<_, f32>(&mut out, &clock).is_ok()
                && measure::<_, f64>(&mut out, &clock).is_ok()
                && measure_forgetting::<_, f32>(&mut out, &clock).is_ok()
                && measure_forgetting::<_, f64>(&mut out, &clock).is_ok()
        }
        _ => false,
    };
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    if let Ok(mut out) = hio::hstderr() {
        let _ = writeln!(out, "panic: {info}");
    }
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
