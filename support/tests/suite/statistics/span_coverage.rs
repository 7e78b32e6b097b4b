//! Honest control-variate error bars where `f` lies in the span of the pdfs:
//! the least-squares residual vanishes, and the reported standard error must
//! still cover the value's error (its rounding), in `f32` and `f64`.
//!
//! Two problems, each run `RUNS` times with its own seed:
//! * `p = (1, 2x)` on `[0, 1]`, `f = 1 + x` (`μ = 3/2`), `Rule::Equal`;
//! * SPEC's Example 3 (`f = p_1 Z_1 + p_2 Z_2 + p_3 Z_3`, `μ = Z_1 + Z_2 + Z_3`),
//!   `Rule::MEq` with an update every 500 samples (the pooled samples are
//!   drawn under different `α`).
//!
//! The claim is coverage: `|value − μ| ≤ 3 SE` in at least 99 % of the runs.
//! With `RUNS = 200` that allows two misses; a standard error of exactly 0
//! beside a non-zero error (what a vanishing residual gave before the
//! rounding floor) misses in most runs.

use misalloc::{unit_interval, Config, ControlVariates, Rule, SampleAllocator};
use misalloc_support::oracle::OracleFloat;
use misalloc_support::spec;
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

const RUNS: u64 = 200;
const SAMPLES: usize = 10_000;

/// The fraction of runs whose 3-SE interval covers `mu`, and the largest
/// `|error| / SE` seen (with every SE positive).
fn coverage<const N: usize, F: OracleFloat>(
    config: Config<N, F>,
    mu: f64,
    update_every: usize,
    draw: impl Fn(usize, f64) -> (f64, [f64; N]),
) -> (f64, f64) {
    let mut covered = 0u64;
    let mut worst = 0.0f64;
    for seed in 0..RUNS {
        let mut rng = XorShiftRng::seed_from_u64(seed);
        let mut mis = SampleAllocator::<N, F, ControlVariates<N, F>>::with_estimator(config).unwrap();
        for k in 0..SAMPLES {
            let i = mis.select_rng(&mut rng);
            let (f, pdfs) = draw(i, unit_interval(rng.next_u64()));
            mis.record(i, F::from_f64(f), &pdfs.map(F::from_f64)).unwrap();
            if update_every > 0 && k % update_every == update_every - 1 {
                mis.update();
            }
        }
        let e = mis.estimate().unwrap();
        let (error, se) = ((e.value.into_f64() - mu).abs(), e.standard_error.into_f64());
        assert!(se > 0.0, "seed {seed}: standard error 0 beside an error of {error:e}");
        worst = worst.max(error / se);
        covered += u64::from(error <= 3.0 * se);
    }
    (covered as f64 / RUNS as f64, worst)
}

fn two_techniques<F: OracleFloat>() {
    let draw = |i: usize, u: f64| {
        let x = if i == 0 { u } else { u.sqrt() };
        (1.0 + x, [1.0, 2.0 * x])
    };
    let (share, worst) = coverage::<2, F>(Config::new(Rule::Equal), 1.5, 0, draw);
    assert!(
        share >= 0.99,
        "{}: 3-SE coverage {share} (worst |error|/SE {worst})",
        F::NAME
    );
}

fn example_three<F: OracleFloat>() {
    let mu = spec::z1() + spec::z2() + spec::z3();
    let draw = |i: usize, u: f64| {
        let x = spec::sample(i, u);
        (spec::Example::Three.f(x), spec::pdfs(x))
    };
    let (share, worst) = coverage::<3, F>(Config::new(Rule::MEq), mu, 500, draw);
    assert!(
        share >= 0.99,
        "{}: 3-SE coverage {share} (worst |error|/SE {worst})",
        F::NAME
    );
}

#[test]
fn span_problem_of_two_techniques_is_covered_f64() {
    two_techniques::<f64>();
}

#[test]
fn span_problem_of_two_techniques_is_covered_f32() {
    two_techniques::<f32>();
}

#[test]
fn example_three_under_adaptation_is_covered_f64() {
    example_three::<f64>();
}

#[test]
fn example_three_under_adaptation_is_covered_f32() {
    example_three::<f32>();
}

/// What the floor is for: the error bars of a vanishing residual are never 0.
#[test]
fn a_vanishing_residual_reports_the_rounding_floor() {
    let mut mis = SampleAllocator::<2, f64, ControlVariates<2>>::with_estimator(Config::new(Rule::Equal)).unwrap();
    for k in 0..1000 {
        let x = (k as f64 + 0.5) / 1000.0;
        mis.record(k % 2, 1.0 + x, &[1.0, 2.0 * x]).unwrap();
    }
    let e = mis.estimate().unwrap();
    let fit = mis.estimator().fit().unwrap();
    // Σ α_k Z_k = 0 at fixed α: one direction.
    assert_eq!(fit.retained, 1);
    // ε √n (|ȳ| + Σ |β_k| (1 + |z̄_k|)) with ȳ ≈ 1.5, β·(1 + |z̄|) ≈ 1.5: about 3ε√n.
    let floor = f64::EPSILON * 1000f64.sqrt();
    assert!(e.standard_error >= floor && e.standard_error <= 10.0 * floor, "{e:?}");
    assert!((e.value - 1.5).abs() <= 3.0 * e.standard_error, "{e:?}");
}
