//! f32 against f64 control variates on problems whose `f` lies in the span
//! of the pdfs, with `α` adapting: the directions each keeps and `N·Var`
//! over seeded runs, beside the f32 rounding floor `N (ε μ)²`.
//!
//! `cargo run --release -p misalloc-support --example span_precision [RUNS]`

use misalloc::{unit_interval, Config, ControlVariates, Rule, SampleAllocator, Strategy};
use misalloc_support::oracle::OracleFloat;
use misalloc_support::spec;
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

const SAMPLES: usize = 10_000;

fn run<const N: usize, F: OracleFloat>(
    strategy: Strategy,
    seed: u64,
    draw: &dyn Fn(usize, f64) -> (f64, [f64; N]),
) -> (f64, usize) {
    let mut rng = XorShiftRng::seed_from_u64(seed);
    let mut mis = SampleAllocator::<N, F, ControlVariates<N, F>>::with_estimator(Config::new(strategy)).unwrap();
    for k in 0..SAMPLES {
        let i = mis.select_rng(&mut rng);
        let (f, pdfs) = draw(i, unit_interval(rng.next_u64()));
        mis.record(i, F::from_f64(f), &pdfs.map(F::from_f64)).unwrap();
        if k % 128 == 127 {
            mis.update();
        }
    }
    let value = mis.estimate().unwrap().value.into_f64();
    (value, mis.estimator().fit().map_or(0, |f| f.retained))
}

fn report<const N: usize>(
    name: &str,
    strategy: Strategy,
    mu: f64,
    runs: u64,
    draw: &dyn Fn(usize, f64) -> (f64, [f64; N]),
) {
    for bits in [32, 64] {
        let (mut sq, mut kept) = (0.0, [0u64; 9]);
        for seed in 0..runs {
            let (v, r) = if bits == 32 {
                run::<N, f32>(strategy, seed, draw)
            } else {
                run::<N, f64>(strategy, seed, draw)
            };
            sq += (v - mu) * (v - mu);
            kept[r] += 1;
        }
        let nvar = SAMPLES as f64 * sq / runs as f64;
        let eps = if bits == 32 { f32::EPSILON as f64 } else { f64::EPSILON };
        let floor = SAMPLES as f64 * (eps * mu).powi(2);
        println!(
            "{name} {strategy:?} f{bits}: N·MSE {nvar:.3e}, floor N(εμ)² {floor:.3e}, ratio {:.1}, directions kept {:?}",
            nvar / floor,
            &kept[..=N]
        );
    }
}

fn main() {
    let runs: u64 = std::env::args().nth(1).map_or(100, |a| a.parse().unwrap());
    let two = |i: usize, u: f64| {
        let x = if i == 0 { u } else { u.sqrt() };
        (1.0 + x, [1.0, 2.0 * x])
    };
    let three = |i: usize, u: f64| {
        let x = spec::sample(i, u);
        (spec::Example::Three.f(x), spec::pdfs(x))
    };
    let mu3 = spec::z1() + spec::z2() + spec::z3();
    for strategy in [Strategy::Rule(Rule::MEq), Strategy::Optimal] {
        report::<2>("p=(1,2x) f=1+x", strategy, 1.5, runs, &two);
        report::<3>("Example 3", strategy, mu3, runs, &three);
    }
}
