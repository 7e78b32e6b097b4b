//! The calibrated instruction clock of the measuring firmware, under QEMU
//! with `-icount shift=0`: every guest instruction advances the virtual clock
//! by exactly 1 ns, so the SysTick (clocked by the 25 MHz system clock of
//! mps2-an386) ticks once per 40 instructions. The ratio is not assumed: it is
//! calibrated against a loop of a known instruction count.

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;

/// The SysTick as a down-counting instruction clock.
pub struct Clock {
    /// Owned, so that nothing else reconfigures it.
    _syst: SYST,
    /// Instructions per SysTick tick, as calibrated.
    pub instructions_per_tick: f64,
}

impl Clock {
    /// The counter now.
    pub fn now(&self) -> u32 {
        SYST::get_current()
    }

    /// Ticks since `start` (the counter counts down; one wrap at most).
    pub fn since(&self, start: u32) -> u32 {
        start.wrapping_sub(self.now()) & 0x00FF_FFFF
    }

    /// Takes the SysTick, starts it free-running and calibrates it.
    pub fn new(mut syst: SYST) -> Self {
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
    pub fn per_op(&self, reps: u32, mut op: impl FnMut(u32), mut baseline: impl FnMut(u32)) -> f64 {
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
