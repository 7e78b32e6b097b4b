//! How far an `f32` state drifts from an `f64` state over a long run.
//!
//! `cargo run --release --example f32_drift [SAMPLES]` (default 10⁸; about a
//! minute per 10⁸ on one core)
//!
//! One stream of SPEC Example 1 (seed 2018), chosen by an `f64` state under
//! `MEq` with updates every 4096 samples; an `f32` state records the same
//! samples rounded to `f32` and updates on the same schedule. At each power of
//! ten it prints, against the `f64` state: the largest `|α_f32 − α_f64|`, the
//! largest relative error of the technique moments `μ_eq` and `M_eq` (plain
//! Welford in `f32`), and, for the one-sample estimate, the relative error of an
//! `f32` `RunningMoments` (Kahan-compensated, as in `SampleAllocator<_, f32>`)
//! fed the `f64` state's contributions rounded to `f32`, with the `f64`
//! estimate's distance from the exact μ in its standard errors beside it. (The
//! `f32` state's own estimate is not compared: its samples come from the `f64`
//! state's α, so once the two α differ it weighs them by the wrong density.)
//! This is one seeded stream: it shows the size of the rounding drift, not a
//! statistical average.

use misalloc_support::spec;

use misalloc::{unit_interval, Config, Rule, RunningMoments, SampleAllocator};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;
use spec::Example;

fn relative(narrow: f32, wide: f64) -> f64 {
    ((f64::from(narrow) - wide) / wide).abs()
}

fn main() -> Result<(), misalloc::Error> {
    let samples: u64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("SAMPLES must be a whole number"))
        .unwrap_or(100_000_000);
    let example = Example::One;
    let mut wide = SampleAllocator::<3>::new(Config::new(Rule::MEq))?;
    let mut narrow = SampleAllocator::<3, f32>::new(Config::new(Rule::MEq))?;
    let mu = spec::integrate_domain(|x| example.f(x));
    let mut estimate = RunningMoments::<f32>::new();
    let mut rng = XorShiftRng::seed_from_u64(2018);
    println!(
        "| samples | max abs. error of α | max rel. error μ_eq | max rel. error M_eq | rel. error of the f32 estimate stream | f64 (estimate − μ)/SE |"
    );
    println!("|---:|---:|---:|---:|---:|---:|");
    let mut checkpoint = 100_000;
    for step in 1..=samples {
        let i = wide.select_rng(&mut rng);
        let x = spec::sample(i, unit_interval(rng.next_u64()));
        let (f, pdfs) = (example.f(x), spec::pdfs(x));
        let contribution = wide.record(i, f, &pdfs)?;
        estimate.push(contribution as f32)?;
        narrow.record(i, f as f32, &pdfs.map(|p| p as f32))?;
        if step % 4096 == 0 {
            wide.update();
            narrow.update();
        }
        if step == checkpoint || step == samples {
            let mut alpha: f64 = 0.0;
            let (mut mu_eq, mut m_eq): (f64, f64) = (0.0, 0.0);
            for t in 0..3 {
                alpha = alpha.max((f64::from(narrow.alpha()[t]) - wide.alpha()[t]).abs());
                let (w, n) = (wide.moments(t).expect("warm"), narrow.moments(t).expect("warm"));
                mu_eq = mu_eq.max(relative(n.mu_eq, w.mu_eq));
                m_eq = m_eq.max(relative(n.m_eq, w.m_eq));
            }
            let w = wide.estimate().expect("recorded");
            println!(
                "| {step:.0e} | {alpha:.1e} | {mu_eq:.1e} | {m_eq:.1e} | {:.1e} | {:+.2} |",
                relative(estimate.mean(), w.value),
                (w.value - mu) / w.standard_error,
            );
            checkpoint = checkpoint.saturating_mul(10);
        }
    }
    Ok(())
}
