//! Interrupt-driven adaptive sampling on a Cortex-M4F (QEMU mps2-an386), the
//! way a firmware is built: the SysTick interrupt is the sampler, the main
//! loop the learner.
//!
//! - The SysTick handler runs [`Sampler::tick`] (shared with the host in
//!   `misalloc_support::realtime`): it reads the published `α` from a
//!   critical-section cell, draws the technique and the sample of SPEC
//!   Example 1, evaluates `f` and the pdfs, and pushes the sample, tagged with
//!   its `α` epoch, into a `heapless::spsc::Queue`.
//! - The main loop pops, runs [`Recorder::record`] (`record`, and every
//!   `EPOCH` samples `update`), and publishes the new `α` into the cell.
//!   With the queue empty it sleeps (`wfi`) until the next interrupt.
//!
//! Why a cell for `α` and not a second queue: the handler only ever needs the
//! latest `α`, so a one-slot mailbox that the main loop overwrites is the
//! natural shape; a queue would make the handler drain old values to find the
//! newest. Why no sample is recorded with a stale `α`: the epoch quota
//! (`misalloc_support::realtime`'s module documentation): the handler draws
//! at most one epoch's quota with an `α` and then waits; the main loop updates
//! only once it has recorded the whole quota, so no sample of the old `α` is
//! queued when `α` changes.
//!
//! A full queue is not a lost sample: the handler sees that there is no room
//! before drawing, counts the tick (`full`) and draws at a later one. A push
//! that fails even so is counted too (`dropped`; the single producer makes it
//! impossible for the samples it checked room for). Both are printed, with
//! the ticks the handler waited for `α`.
//!
//! The handler's work is measured in place, on a second timer: it reads
//! TIMER0 (a free-running 32-bit counter on the 25 MHz system clock) on entry
//! and after the push, and sums the differences over the samples drawn, with
//! the largest by technique. Under QEMU `-icount shift=0` a tick is 40
//! instructions; the ratio is calibrated at start-up, for TIMER0 and SysTick,
//! as in `firmware`'s `cost`.
//!
//! Prints one result line per run (`RUNS`), which the host test
//! (`realtime_replay`) compares bit for bit with its replay, and `#` lines with
//! the figures. No global allocator and no `alloc` crate.
#![no_std]
#![no_main]

use core::cell::{Cell, RefCell};
use core::fmt::Write;
use core::ptr::addr_of_mut;

use cortex_m::interrupt::{self, CriticalSection, Mutex};
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hio};
use heapless::spsc::{Producer, Queue};
use misalloc_support::realtime::{After, Published, Recorder, Run, Sample, Sampler, Tick, RUNS, SEED};
use misalloc_support::scenario::Real;

// The panic handler: print the message over semihosting, exit with a failure code.
use firmware as _;

/// The queue's slots; a `heapless::spsc::Queue` of `SLOTS` holds `SLOTS − 1`.
const SLOTS: usize = 16;

static mut QUEUE_F32: Queue<Sample<f32>, SLOTS> = Queue::new();
static mut QUEUE_F64: Queue<Sample<f64>, SLOTS> = Queue::new();

type Mailbox<F> = Mutex<Cell<Option<Published<F>>>>;

/// The latest `α`, written by the main loop, read by the handler.
static ALPHA_F32: Mailbox<f32> = Mutex::new(Cell::new(None));
static ALPHA_F64: Mailbox<f64> = Mutex::new(Cell::new(None));

/// What the handler counts.
#[derive(Clone, Copy, Default)]
struct Counters {
    /// Interrupts taken.
    ticks: u32,
    /// Samples drawn and pushed.
    drawn: u32,
    /// Ticks with the queue full (nothing drawn).
    full: u32,
    /// Ticks waiting for the next `α` (nothing drawn).
    waiting: u32,
    /// Samples drawn whose push failed.
    dropped: u32,
    /// SysTick ticks spent in the handler over the drawn samples.
    handler_ticks: u64,
    /// The most ticks one drawn sample took, by technique.
    max_ticks: [u32; 3],
}

/// The handler's state for one run.
struct Irq<F: Real + 'static> {
    sampler: Sampler<F>,
    producer: Producer<'static, Sample<F>>,
    alpha: &'static Mailbox<F>,
    counters: Counters,
}

impl<F: Real> Irq<F> {
    /// One interrupt; the technique of the sample drawn, if one was.
    fn tick(&mut self, cs: &CriticalSection) -> Option<u8> {
        self.counters.ticks += 1;
        match self.sampler.tick(self.alpha.borrow(cs).get(), self.producer.ready()) {
            Tick::Drawn(sample) => {
                if self.producer.enqueue(sample).is_ok() {
                    self.counters.drawn += 1;
                } else {
                    self.counters.dropped += 1;
                }
                Some(sample.technique)
            }
            Tick::Full => {
                self.counters.full += 1;
                None
            }
            Tick::Waiting => {
                self.counters.waiting += 1;
                None
            }
        }
    }
}

enum Active {
    F32(Irq<f32>),
    F64(Irq<f64>),
}

impl Active {
    fn counters(&mut self) -> &mut Counters {
        match self {
            Active::F32(irq) => &mut irq.counters,
            Active::F64(irq) => &mut irq.counters,
        }
    }
}

/// The handler's state, installed by the main loop for a run.
static ACTIVE: Mutex<RefCell<Option<Active>>> = Mutex::new(RefCell::new(None));

/// The board's CMSDK APB TIMER0 (`0x4000_0000`), a 32-bit down-counter on the
/// 25 MHz system clock, free-running from `0xFFFF_FFFF`: the handler's clock.
/// A second timer, not SysTick, so that a handler that runs longer than the
/// SysTick period (the stress run) is still measured right; it wraps after
/// 2³² ticks (172 s of virtual time), far beyond a run.
struct Timer0;

impl Timer0 {
    const CTRL: *mut u32 = 0x4000_0000 as *mut u32;
    const VALUE: *mut u32 = 0x4000_0004 as *mut u32;
    const RELOAD: *mut u32 = 0x4000_0008 as *mut u32;

    /// Starts it from `0xFFFF_FFFF`, interrupt off.
    fn start() {
        // SAFETY: TIMER0's registers on mps2-an386; nothing else uses TIMER0.
        unsafe {
            Self::CTRL.write_volatile(0);
            Self::RELOAD.write_volatile(u32::MAX);
            Self::VALUE.write_volatile(u32::MAX);
            Self::CTRL.write_volatile(1);
        }
    }

    fn now() -> u32 {
        // SAFETY: a read of TIMER0's counter, which has no side effect.
        unsafe { Self::VALUE.read_volatile() }
    }
}

#[exception]
fn SysTick() {
    let entry = Timer0::now();
    // The only interrupt of this firmware: the critical section masks nothing
    // else, and makes ACTIVE and the mailbox safe to share with the main loop.
    interrupt::free(|cs| {
        if let Some(active) = ACTIVE.borrow(cs).borrow_mut().as_mut() {
            let drew = match active {
                Active::F32(irq) => irq.tick(cs),
                Active::F64(irq) => irq.tick(cs),
            };
            if let Some(technique) = drew {
                // Counts down.
                let spent = entry.wrapping_sub(Timer0::now());
                let c = active.counters();
                c.handler_ticks += u64::from(spent);
                if let Some(max) = c.max_ticks.get_mut(usize::from(technique)) {
                    *max = (*max).max(spent);
                }
            }
        }
    });
}

/// Instructions per tick of each timer.
#[derive(Clone, Copy)]
struct Calibration {
    systick: f64,
    timer0: f64,
}

/// Instructions per tick of SysTick and of TIMER0, each against a `subs; bne`
/// loop of 2 000 000 instructions (SysTick free-running, its interrupt off).
fn calibrate(syst: &mut SYST) -> Calibration {
    syst.disable_interrupt();
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    syst.enable_counter();
    Timer0::start();
    let iterations: u32 = 1_000_000;
    let (start, start0) = (SYST::get_current(), Timer0::now());
    // SAFETY: a register-only countdown loop.
    unsafe {
        core::arch::asm!("1:", "subs {0}, #1", "bne 1b", inout(reg) iterations => _, options(nomem, nostack));
    }
    let ticks0 = start0.wrapping_sub(Timer0::now());
    let ticks = start.wrapping_sub(SYST::get_current()) & 0x00FF_FFFF;
    syst.disable_counter();
    let per = |t: u32| 2.0 * f64::from(iterations) / f64::from(t.max(1));
    Calibration {
        systick: per(ticks),
        timer0: per(ticks0),
    }
}

/// One run: installs the handler's state, starts SysTick at the run's
/// period, records until the recorder is done, stops SysTick, prints.
fn run<F: Real, W: Write>(
    out: &mut W,
    syst: &mut SYST,
    run: &Run,
    queue: &'static mut Queue<Sample<F>, SLOTS>,
    alpha: &'static Mailbox<F>,
    install: fn(Irq<F>) -> Active,
    calibration: Calibration,
) -> core::fmt::Result {
    let Ok(mut recorder) = Recorder::<F>::new() else {
        return out.write_str("config error\n");
    };
    let (producer, mut consumer) = queue.split();
    let capacity = consumer.capacity();
    interrupt::free(|cs| {
        alpha.borrow(cs).set(Some(recorder.first()));
        ACTIVE.borrow(cs).replace(Some(install(Irq {
            sampler: Sampler::new(SEED),
            producer,
            alpha,
            counters: Counters::default(),
        })));
    });
    syst.set_reload(run.period - 1);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
    let mut deepest = 0;
    loop {
        deepest = deepest.max(consumer.len());
        let Some(sample) = consumer.dequeue() else {
            cortex_m::asm::wfi();
            continue;
        };
        match recorder.record(&sample) {
            After::Continue => {}
            After::Publish(next) => interrupt::free(|cs| alpha.borrow(cs).set(Some(next))),
            After::Done => break,
        }
    }
    syst.disable_interrupt();
    syst.disable_counter();
    let counters = interrupt::free(|cs| {
        alpha.borrow(cs).set(None);
        ACTIVE.borrow(cs).take().map(|mut a| *a.counters())
    })
    .unwrap_or_default();
    recorder.write_line(out, run.name)?;
    let per_sample = counters.handler_ticks as f64 * calibration.timer0 / f64::from(counters.drawn.max(1));
    writeln!(
        out,
        "# {} {}: period {} ticks = {:.0} instructions between interrupts; queue capacity {}; \
         samples {}; ticks {} drawn {} waiting {} full {} dropped {} left {}; deepest queue {}; \
         handler {:.0} instructions per sample (mean), {:.0} (max); max by technique {:.0} {:.0} {:.0}",
        F::NAME,
        run.name,
        run.period,
        f64::from(run.period) * calibration.systick,
        capacity,
        recorder.recorded(),
        counters.ticks,
        counters.drawn,
        counters.waiting,
        counters.full,
        counters.dropped,
        consumer.len(),
        deepest,
        per_sample,
        f64::from(counters.max_ticks.into_iter().max().unwrap_or(0)) * calibration.timer0,
        f64::from(counters.max_ticks[0]) * calibration.timer0,
        f64::from(counters.max_ticks[1]) * calibration.timer0,
        f64::from(counters.max_ticks[2]) * calibration.timer0,
    )
}

fn main_result<W: Write>(out: &mut W, syst: &mut SYST) -> core::fmt::Result {
    let calibration = calibrate(syst);
    writeln!(
        out,
        "# calibration: {:.3} instructions per SysTick tick",
        calibration.systick
    )?;
    writeln!(
        out,
        "# calibration: {:.3} instructions per TIMER0 tick",
        calibration.timer0
    )?;
    for r in &RUNS {
        if r.float == f32::NAME {
            // SAFETY: each run splits the queue anew; the previous run's
            // producer (taken back from ACTIVE) and consumer are dropped, the
            // handler is off, so no other reference to the queue is alive.
            let queue = unsafe { &mut *addr_of_mut!(QUEUE_F32) };
            run(out, syst, r, queue, &ALPHA_F32, Active::F32, calibration)?;
        } else {
            // SAFETY: as above.
            let queue = unsafe { &mut *addr_of_mut!(QUEUE_F64) };
            run(out, syst, r, queue, &ALPHA_F64, Active::F64, calibration)?;
        }
    }
    writeln!(out, "# done")
}

#[entry]
fn main() -> ! {
    let ok = match (cortex_m::Peripherals::take(), hio::hstdout()) {
        (Some(mut p), Ok(mut out)) => main_result(&mut out, &mut p.SYST).is_ok(),
        _ => false,
    };
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    loop {
        cortex_m::asm::wfi();
    }
}
