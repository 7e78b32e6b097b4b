//! The calibrated instruction clock of the measuring firmware, under QEMU
//! with `-icount shift=0`: every guest instruction advances the virtual clock
//! by exactly 1 ns, so the SysTick (clocked by the 25 MHz system clock of
//! mps2-an386) ticks once per 40 instructions. The ratio is not assumed: it is
//! calibrated against a loop of a known instruction count.

use core::fmt::Write;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_semihosting::{debug, hio};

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

/// A measuring firmware's body: takes the SysTick, calibrates it, prints the
/// calibration line, runs `measure` on semihosting's stdout and exits, with
/// success only if everything was written.
pub fn run(measure: impl FnOnce(&mut hio::HostStream, &Clock) -> core::fmt::Result) -> ! {
    let ok = match (cortex_m::Peripherals::take(), hio::hstdout()) {
        (Some(p), Ok(mut out)) => {
            let clock = Clock::new(p.SYST);
            writeln!(
                out,
                "# calibration: {:.3} instructions per SysTick tick",
                clock.instructions_per_tick
            )
            .is_ok()
                && measure(&mut out, &clock).is_ok()
        }
        _ => false,
    };
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    loop {
        cortex_m::asm::wfi();
    }
}

/// Runs `$measure::<_, N, F>(out, clock)` for N = 1, 2, 3, 4, 8, 16 in `f32`,
/// then in `f64`, stopping at the first error.
#[macro_export]
macro_rules! for_each_size {
    ($measure:ident, $out:expr, $clock:expr) => {{
        $measure::<_, 1, f32>($out, $clock)?;
        $measure::<_, 2, f32>($out, $clock)?;
        $measure::<_, 3, f32>($out, $clock)?;
        $measure::<_, 4, f32>($out, $clock)?;
        $measure::<_, 8, f32>($out, $clock)?;
        $measure::<_, 16, f32>($out, $clock)?;
        $measure::<_, 1, f64>($out, $clock)?;
        $measure::<_, 2, f64>($out, $clock)?;
        $measure::<_, 3, f64>($out, $clock)?;
        $measure::<_, 4, f64>($out, $clock)?;
        $measure::<_, 8, f64>($out, $clock)?;
        $measure::<_, 16, f64>($out, $clock)
    }};
}
