//! The measuring harness of the `worst` and `worst_cv` firmware: the
//! calibrated SysTick clock, the exact per-call count of one input, the
//! maximum over inputs, and the typical samples and configuration, in the
//! firmware crate's library, which both binaries use.
//!
//! Method: QEMU with `-icount shift=0` (one instruction per nanosecond, the
//! SysTick once per 40 instructions, calibrated as in `cost`). Each input is
//! timed as `reps` calls of one out-of-line function that copies the state
//! and runs the operation on the copy, less `reps` calls of one that only
//! makes the copy, both through the same timing loop (a function pointer, so
//! that the loop is the same code for both). The state and input are the same
//! at every call, so every call executes the same instructions: the
//! difference over `reps` calls is exact to within two ticks, `80 / reps`
//! instructions per call (256 repetitions: under a third of an instruction,
//! so the rounded figure is exact; 32 above 40 000 instructions: within
//! 3). The figure includes the call of the operation (its prologue and
//! epilogue) but not the copy.
//!
//! Output, one line per operation, float type and N:
//! `<f32|f64> N=<n> <operation> <instructions> state=<state> input=<input>`.

use core::fmt::Write;
use core::hint::black_box;

use cortex_m_semihosting::{debug, hio};
use misalloc::{Config, Strategy, Warmup};
use misalloc_support::scenario::{Real, COSTS};
use rand_core::Rng;
use rand_xorshift::XorShiftRng;

/// Repetitions of one input: exact per-call counts below this cost.
pub const REPS: u32 = 256;
/// Repetitions of an input that costs more than [`COSTLY`] instructions.
pub const COSTLY_REPS: u32 = 32;
pub const COSTLY: u32 = 40_000;

pub use crate::clock::Clock;

/// Ticks of `reps` calls of `f(state, input)`. Out of line and through a
/// function pointer: the same loop code for the operation and for its baseline.
#[inline(never)]
pub fn ticks<S, I>(clock: &Clock, reps: u32, f: fn(&S, &I), state: &S, input: &I) -> u32 {
    let f = black_box(f);
    let start = clock.now();
    for _ in 0..reps {
        f(black_box(state), black_box(input));
    }
    clock.since(start)
}

/// Instructions of one call of `op`, less one of `base`, over `reps` calls each.
pub fn per_call<S, I>(clock: &Clock, reps: u32, op: fn(&S, &I), base: fn(&S, &I), state: &S, input: &I) -> u32 {
    let full = ticks(clock, reps, op, state, input);
    let bare = ticks(clock, reps, base, state, input);
    let instructions = (f64::from(full) - f64::from(bare)) * clock.instructions_per_tick / f64::from(reps);
    // Rounded to the nearest instruction; never negative.
    (instructions + 0.5).max(0.0) as u32
}

/// A state's or input's name, and a number for one of a family (0: none).
#[derive(Clone, Copy)]
pub struct Name(pub &'static str, pub u32);

impl core::fmt::Display for Name {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.1 {
            0 => f.write_str(self.0),
            k => write!(f, "{}-{k}", self.0),
        }
    }
}

/// The maximum over the inputs of one operation, and which input gave it.
pub struct Worst {
    instructions: u32,
    state: Name,
    input: Name,
    /// Whether any input has been measured.
    seen: bool,
}

impl Default for Worst {
    fn default() -> Self {
        Self::new()
    }
}

impl Worst {
    pub const fn new() -> Self {
        Worst {
            instructions: 0,
            state: Name("-", 0),
            input: Name("-", 0),
            seen: false,
        }
    }

    /// Measures one input and keeps the maximum. A pilot of 4 calls (to
    /// within 20 instructions) picks the repetitions and skips the exact
    /// measurement of an input that cannot be the maximum. Returns whether
    /// this input is the new maximum.
    pub fn see<S, I>(
        &mut self,
        clock: &Clock,
        op: fn(&S, &I),
        base: fn(&S, &I),
        (state_name, state): (Name, &S),
        (input_name, input): (Name, &I),
    ) -> bool {
        let pilot = per_call(clock, 4, op, base, state, input);
        if self.seen && pilot.saturating_add(PILOT_MARGIN) < self.instructions {
            return false;
        }
        let reps = if pilot > COSTLY { COSTLY_REPS } else { REPS };
        let instructions = per_call(clock, reps, op, base, state, input);
        if !self.seen || instructions > self.instructions {
            *self = Worst {
                instructions,
                state: state_name,
                input: input_name,
                seen: true,
            };
            return true;
        }
        false
    }

    pub fn print<W: Write>(&self, out: &mut W, float: &str, n: usize, operation: &str) -> core::fmt::Result {
        writeln!(
            out,
            "{float} N={n} {operation} {} state={} input={}",
            self.instructions, self.state, self.input
        )
    }
}

/// Twice the pilot's uncertainty (two ticks over four calls), and then some.
pub const PILOT_MARGIN: u32 = 64;

pub const NONE: Name = Name("-", 0);

/// One sample as the hot path takes it.
#[derive(Clone, Copy)]
pub struct Sample<const N: usize, F> {
    pub technique: usize,
    pub f: F,
    pub pdfs: [F; N],
}

pub fn nothing<S, I>(state: &S, input: &I) {
    black_box(state);
    black_box(input);
}

/// SPEC's costs, cycled over the N techniques.
pub fn costs<const N: usize, F: Real>() -> [F; N] {
    core::array::from_fn(|k| F::from_f64(COSTS[k % COSTS.len()]))
}

pub fn config<const N: usize, F: Real>(strategy: Strategy, floor: F) -> Config<N, F> {
    let warmup = Warmup::new(2).unwrap_or_default();
    Config::new(strategy)
        .with_costs(costs())
        .with_floor(floor)
        .with_warmup(warmup)
}

/// A sample of technique `technique`: pdfs in [0.1, 2.1), f in [−0.5, 2.5) times a
/// factor of the technique (so that the techniques' moments differ).
pub fn typical<const N: usize, F: Real>(rng: &mut XorShiftRng, technique: usize) -> Sample<N, F> {
    let mut u = || F::unit_interval(rng.next_u64());
    let pdfs = core::array::from_fn(|_| F::from_f64(0.1) + F::from_f64(2.0) * u());
    let scale = F::from_usize(technique % 5 + 1);
    let f = (F::from_f64(3.0) * u() - F::from_f64(0.5)) * scale;
    Sample { technique, f, pdfs }
}

/// Only reached if the default configuration is refused, which it is not.
pub fn unreachable_state<T>() -> T {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

/// The firmware's body ([`crate::clock::run`]): the calibration and
/// precision lines, `measure_all`, and `# done`.
pub fn run(measure_all: fn(&mut hio::HostStream, &Clock) -> core::fmt::Result) -> ! {
    crate::clock::run(|out, clock| {
        writeln!(
            out,
            "# precision: exact at {REPS} repetitions; within {} instructions above {COSTLY} (at {COSTLY_REPS})",
            // Two ticks over the repetitions, and the rounding.
            80_u32.div_ceil(COSTLY_REPS)
        )?;
        measure_all(out, clock)?;
        writeln!(out, "# done")
    })
}
