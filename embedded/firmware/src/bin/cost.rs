//! Instructions per operation on the Cortex-M4F, for N = 3, f32 and f64.
//!
//! Run under QEMU with `-icount shift=0`: every guest instruction then advances
//! the virtual clock by exactly 1 ns, so the SysTick (clocked by the 25 MHz
//! system clock of mps2-an386) ticks once per 40 instructions. The ratio is not
//! assumed: it is calibrated against a loop of a known instruction count. Each
//! operation is timed over many repetitions, less an identical loop without the
//! operation (the loop and input overhead), so the figure is the instructions
//! the operation itself executes. Instructions, not cycles: QEMU does not model
//! the M4's pipeline, wait states or the FPU's latencies.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::hint::black_box;

use cortex_m_rt::entry;
use firmware::clock::Clock;
use firmware::cost::{pool, POOL, REPS, UPDATE_REPS};
use misalloc::{Config, Rule, SampleAllocator};
use misalloc_support::scenario::{Real, COSTS};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

fn measure<W: Write, F: Real>(out: &mut W, clock: &Clock) -> core::fmt::Result {
    let samples = pool::<F>();
    let get = |j: u32| &samples[j as usize % POOL];
    let config = |rule| {
        Config::new(rule)
            .with_costs(COSTS.map(F::from_f64))
            .with_floor(F::from_f64(0.01))
    };
    let Ok(mut mis) = SampleAllocator::<3, F>::new(config(Rule::MEq.into())) else {
        return out.write_str("config error\n");
    };
    // Warm the state so that record takes its usual path.
    for j in 0..REPS {
        let s = get(j);
        let _ = mis.record(s.technique, s.f, &s.pdfs);
    }
    let touch = |j: u32| {
        let s = get(j);
        black_box((s.technique, s.f, &s.pdfs));
    };
    let record = clock.per_op(
        REPS,
        |j| {
            let s = get(j);
            let _ = black_box(mis.record(black_box(s.technique), black_box(s.f), black_box(&s.pdfs)));
        },
        touch,
    );
    writeln!(out, "{} record: {:.0} instructions", F::NAME, record)?;
    let mut learner = mis.clone();
    let learn = clock.per_op(
        REPS,
        |j| {
            let s = get(j);
            let _ = black_box(learner.learn(black_box(s.technique), black_box(s.f), black_box(&s.pdfs)));
        },
        touch,
    );
    writeln!(out, "{} learn: {:.0} instructions", F::NAME, learn)?;
    let mut rng = XorShiftRng::seed_from_u64(9);
    let mut rng2 = XorShiftRng::seed_from_u64(9);
    let select = clock.per_op(
        REPS,
        |_| {
            black_box(mis.select_rng(&mut rng));
        },
        |_| {
            black_box(rng2.next_u64());
        },
    );
    writeln!(out, "{} select_rng: {:.0} instructions", F::NAME, select)?;
    for rule in misalloc::Strategy::ALL {
        let Ok(mut state) = SampleAllocator::<3, F>::new(config(rule)) else {
            return out.write_str("config error\n");
        };
        for j in 0..REPS {
            let s = get(j);
            let _ = state.record(s.technique, s.f, &s.pdfs);
        }
        // Every repetition updates a fresh copy of the warmed state: the first
        // update of a state is the one a loop pays for (under misalloc::Strategy::Optimal a
        // second one finds an empty gradient window and returns at once). The
        // baseline makes the same copy, so its cost cancels.
        let warmed = state;
        let update = clock.per_op(
            UPDATE_REPS,
            |_| {
                let mut copy = black_box(warmed.clone());
                black_box(copy.update());
                black_box(&copy);
            },
            |_| {
                let copy = black_box(warmed.clone());
                black_box(copy.is_frozen());
                black_box(&copy);
            },
        );
        writeln!(out, "{} update {:?}: {:.0} instructions", F::NAME, rule, update)?;
    }
    let mut batch = mis.plan_batch(u32::MAX, 0);
    let record_batch = clock.per_op(
        REPS,
        |j| {
            let s = get(j);
            let _ = black_box(mis.record_batch(&mut batch, black_box(s.technique), black_box(s.f), black_box(&s.pdfs)));
        },
        touch,
    );
    writeln!(out, "{} record_batch: {:.0} instructions", F::NAME, record_batch)?;
    Ok(())
}

#[entry]
fn main() -> ! {
    firmware::clock::run(|out, clock| {
        measure::<_, f32>(out, clock)?;
        measure::<_, f64>(out, clock)
    })
}
