//! The adaptive loop of SPEC Example 1, as a user's sampling loop would run it.
//!
//! `cargo run --release --example adaptive`
//!
//! Three techniques sample `f(x) = x (x² − x/π) sin x` on `[3/(2π), π]`; the
//! allocator learns their moments online and moves α under the `M_eq` rule
//! every 256 samples. It prints α over time beside the α that the exact
//! moments give, and the running one-sample estimate ± its standard error
//! beside the exact μ.

use misalloc_support::spec;

use misalloc::{allocate, unit_interval, Config, Rule, SampleAllocator};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;
use spec::Example;

const SAMPLES: u64 = 1 << 20;
const UPDATE_EVERY: u64 = 256;

fn main() -> Result<(), misalloc::Error> {
    let example = Example::One;
    let rule = Rule::MEq;
    let floor = 0.01;
    let mu = spec::integrate_domain(|x| example.f(x));
    let exact = allocate(rule, &example.technique_moments(), &[1.0; 3], floor)?;

    let mut rng = XorShiftRng::seed_from_u64(2018);
    let mut mis = SampleAllocator::<3>::new(Config::new(rule).with_floor(floor))?;

    println!("SPEC Example 1, rule {rule:?}, floor {floor}, update every {UPDATE_EVERY} samples");
    println!(
        "exact μ = {mu:.6}; α from exact moments = {}",
        fmt_alpha(exact.as_array())
    );
    println!();
    println!(
        "{:>9}  {:<26}  {:>24}  {:>8}",
        "samples", "α", "estimate ± std. error", "|err|/se"
    );
    let mut next_report = 16;
    for step in 1..=SAMPLES {
        let technique = mis.select_rng(&mut rng);
        let x = spec::sample(technique, unit_interval(rng.next_u64()));
        mis.record(technique, example.f(x), &spec::pdfs(x))?;
        if step % UPDATE_EVERY == 0 {
            mis.update();
        }
        if step == next_report {
            next_report *= 4;
            if let Some(est) = mis.estimate() {
                println!(
                    "{step:>9}  {:<26}  {:>12.6} ± {:<9.6}  {:>8.2}",
                    fmt_alpha(mis.alpha()),
                    est.value,
                    est.standard_error,
                    (est.value - mu).abs() / est.standard_error
                );
            }
        }
    }
    let est = mis.estimate().ok_or(misalloc::Error::InvalidEstimate)?;
    println!();
    println!("samples per technique: {:?}", mis.samples());
    println!(
        "final: {:.6} ± {:.6} (exact {mu:.6}); N·Var = {:.3} (SPEC V1 at exact α: 29.076 for M_eq without floor)",
        est.value,
        est.standard_error,
        est.variance() * est.samples as f64
    );
    Ok(())
}

fn fmt_alpha(alpha: &[f64; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", alpha[0], alpha[1], alpha[2])
}
