//! Worst-case instructions of `estimate` with `ControlVariates` as the
//! estimator (the control-variate regression) on the Cortex-M4F, f32 and
//! f64, at several technique counts N, over states that reach its longest
//! path: a full-rank fit (every direction kept, every elimination step
//! touching every row), which needs `α` to move between samples (at a fixed
//! `α` the `Z_k` are collinear). Prints the maximum with the state that gave
//! it, and how many directions that fit kept.
//!
//! The method and the output format: `worst_harness.rs`. A binary of its
//! own, as `cost_cv` is: linked into `worst`, the control-variate code
//! changes what the optimiser inlines into the default operations.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::hint::black_box;

use cortex_m_rt::entry;
use misalloc::{Config, ControlVariates, Rule, SampleAllocator};
use misalloc_support::scenario::Real;
use rand_core::SeedableRng;
use rand_xorshift::XorShiftRng;

use firmware::worst as harness;

use harness::{config, nothing, typical, unreachable_state, Clock, Name, Worst, NONE};

type CvAlloc<const N: usize, F> = SampleAllocator<N, F, ControlVariates<N, F>>;

fn op_estimate_cv<const N: usize, F: Real>(s: &CvAlloc<N, F>, _: &()) {
    black_box(s.estimate());
}

/// `samples` typical samples (techniques in turn), updating every `update_every`.
fn cv_warm<const N: usize, F: Real>(config: Config<N, F>, seed: u64, samples: u32, update_every: u32) -> CvAlloc<N, F> {
    let mut mis = CvAlloc::<N, F>::with_estimator(config).unwrap_or_else(|_| unreachable_state());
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

fn measure<W: Write, const N: usize, F: Real>(out: &mut W, clock: &Clock) -> core::fmt::Result {
    let name = F::NAME;
    let c = config::<N, F>(Rule::MEq.into(), F::from_f64(0.01));
    let mut worst = Worst::new();
    let mut retained = 0;
    for (state_name, seed, samples, update_every) in [
        ("fixed-alpha", 1, 16 * N as u32 + 8, 0),
        ("alpha-moving", 2, 16 * N as u32 + 8, 1),
        ("alpha-moving-long", 3, 256, 1),
        ("few-samples", 4, N as u32 + 2, 1),
        ("one-sample", 5, 1, 0),
    ] {
        let state = cv_warm::<N, F>(c, seed, samples, update_every);
        if worst.see(
            clock,
            op_estimate_cv::<N, F>,
            nothing,
            (Name(state_name, 0), &state),
            (NONE, &()),
        ) {
            retained = state.estimator().fit().map_or(0, |fit| fit.retained);
        }
    }
    worst.print(out, name, N, "estimate/ControlVariates")?;
    writeln!(
        out,
        "# {name} N={N} estimate/ControlVariates: the worst fit kept {retained} of {N} directions"
    )
}

fn measure_all<W: Write>(out: &mut W, clock: &Clock) -> core::fmt::Result {
    firmware::for_each_size!(measure, out, clock)
}

#[entry]
fn main() -> ! {
    harness::run(measure_all)
}
