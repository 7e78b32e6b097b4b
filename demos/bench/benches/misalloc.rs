//! `cargo bench`: the cost of the crate's hot calls, each beside a baseline
//! measured in the same run. See BENCHMARKS.md for results and how to read them.
//!
//! * `record/N`: [`SampleAllocator::record`] over a stream of 1024 pre-drawn
//!   samples, beside `baseline/N`: the bare minimum a balance-heuristic loop
//!   does anyway, `q = Σ α_k p_k` and `sum += f / q`, over the same stream;
//!   `record/N` runs under `Rule::MEq`, `record_optimal/N` under `misalloc::Strategy::Optimal`,
//!   which also keeps the gradient window (the rule's extra bookkeeping).
//! * `update/N/rule` for every rule, each on a fresh copy of a state whose
//!   `misalloc::Strategy::Optimal` gradient window holds 1024 samples (so `Optimal` takes its
//!   step rather than return at an empty window), `select` (from `u` and from
//!   an RNG), `sample_budget` and `cost_budget`, and `merge`, for N = 3 and 16.
//!
//! Measurement times are short (0.2 s warm-up, 1 s measurement) so a full run
//! takes a couple of minutes; pass criterion's own flags to change them.

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use misalloc::{cost_budget, sample_budget, select, Config, Mixture, Rule, SampleAllocator};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;
use std::hint::black_box;
use std::time::Duration;

/// Samples per benchmark iteration.
const STREAM: usize = 1024;

/// One pre-drawn sample: technique, `f(x)` and every pdf at `x`.
#[derive(Clone, Copy)]
struct Sample<const N: usize> {
    technique: usize,
    f: f64,
    pdfs: [f64; N],
}

fn uniform(rng: &mut XorShiftRng) -> f64 {
    misalloc::unit_interval(rng.next_u64())
}

/// A seeded stream of valid samples: pdfs in [0.1, 2.1), f in [0, 10).
fn stream<const N: usize>() -> Vec<Sample<N>> {
    let mut rng = XorShiftRng::seed_from_u64(N as u64);
    (0..STREAM)
        .map(|k| Sample {
            technique: k % N,
            f: 10.0 * uniform(&mut rng),
            pdfs: core::array::from_fn(|_| 0.1 + 2.0 * uniform(&mut rng)),
        })
        .collect()
}

/// A state that has learned from the stream (so every rule has moments).
fn warm<const N: usize>(rule: impl Into<misalloc::Strategy>, samples: &[Sample<N>]) -> SampleAllocator<N> {
    let costs = core::array::from_fn(|i| 1.0 + i as f64);
    let mut mis = SampleAllocator::new(Config::new(rule).with_costs(costs)).unwrap();
    for s in samples {
        mis.record(s.technique, s.f, &s.pdfs).unwrap();
    }
    mis.update();
    mis
}

fn record_n<const N: usize>(c: &mut Criterion) {
    let samples = stream::<N>();
    let mut group = c.benchmark_group("record");
    group.throughput(Throughput::Elements(STREAM as u64));
    let alpha = *warm(Rule::MEq, &samples).alpha();
    group.bench_function(BenchmarkId::new("baseline", N), |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for s in black_box(&samples[..]) {
                let q = alpha.iter().zip(&s.pdfs).fold(0.0, |q, (a, p)| q + a * p);
                sum += s.f / q;
            }
            black_box(sum)
        })
    });
    for (name, rule) in [
        ("record", Rule::MEq.into()),
        ("record_optimal", misalloc::Strategy::Optimal),
    ] {
        let mut mis = warm(rule, &samples);
        group.bench_function(BenchmarkId::new(name, N), |b| {
            b.iter(|| {
                for s in black_box(&samples[..]) {
                    let _ = black_box(mis.record(s.technique, s.f, &s.pdfs));
                }
            })
        });
    }
    group.finish();
}

fn record(c: &mut Criterion) {
    record_n::<2>(c);
    record_n::<3>(c);
    record_n::<4>(c);
    record_n::<8>(c);
    record_n::<16>(c);
}

fn update_n<const N: usize>(c: &mut Criterion) {
    let samples = stream::<N>();
    let mut group = c.benchmark_group(format!("update/{N}"));
    for rule in misalloc::Strategy::ALL {
        // After warm's update the window is empty: refill it, and update a
        // fresh copy each time (the copy is made outside the timing).
        let mut primed = warm(rule, &samples);
        for s in &samples {
            primed.record(s.technique, s.f, &s.pdfs).unwrap();
        }
        group.bench_function(format!("{rule:?}"), |b| {
            b.iter_batched_ref(|| primed.clone(), |mis| black_box(mis).update(), BatchSize::SmallInput)
        });
    }
    group.finish();
}

fn update(c: &mut Criterion) {
    update_n::<3>(c);
    update_n::<16>(c);
}

fn select_n<const N: usize>(c: &mut Criterion) {
    let samples = stream::<N>();
    let mis = warm(Rule::MEq, &samples);
    let mixture = *mis.mixture();
    let mut group = c.benchmark_group(format!("select/{N}"));
    group.throughput(Throughput::Elements(STREAM as u64));
    let mut rng = XorShiftRng::seed_from_u64(1);
    let us: Vec<f64> = (0..STREAM).map(|_| uniform(&mut rng)).collect();
    group.bench_function("from_u", |b| {
        b.iter(|| {
            let mut acc = 0;
            for &u in black_box(&us[..]) {
                acc += select(&mixture, u);
            }
            black_box(acc)
        })
    });
    group.bench_function("from_rng", |b| {
        b.iter(|| {
            let mut acc = 0;
            for _ in 0..STREAM {
                acc += mis.select_rng(&mut rng);
            }
            black_box(acc)
        })
    });
    group.bench_function("rng_alone", |b| {
        b.iter(|| {
            let mut acc = 0u64;
            for _ in 0..STREAM {
                acc ^= rng.next_u64();
            }
            black_box(acc)
        })
    });
    group.finish();
}

fn selection(c: &mut Criterion) {
    select_n::<3>(c);
    select_n::<16>(c);
}

fn budget_n<const N: usize>(c: &mut Criterion) {
    let mis = warm(Rule::MEq, &stream::<N>());
    let mixture: Mixture<N> = *mis.mixture();
    let costs: [f64; N] = *mis.config().costs();
    let mut group = c.benchmark_group(format!("budget/{N}"));
    group.bench_function("sample_budget_1000", |b| {
        b.iter(|| sample_budget(black_box(&mixture), black_box(1000), 0))
    });
    group.bench_function("sample_budget_1000_min_4", |b| {
        b.iter(|| sample_budget(black_box(&mixture), black_box(1000), 4))
    });
    group.bench_function("cost_budget_1000", |b| {
        b.iter(|| cost_budget(black_box(&mixture), black_box(&costs), black_box(1000.0)))
    });
    group.finish();
}

fn budget(c: &mut Criterion) {
    budget_n::<3>(c);
    budget_n::<16>(c);
}

fn merge_n<const N: usize>(c: &mut Criterion) {
    let samples = stream::<N>();
    let a = warm(Rule::MEq, &samples[..STREAM / 2]);
    let b_state = warm(Rule::MEq, &samples[STREAM / 2..]);
    c.benchmark_group("merge")
        .bench_function(BenchmarkId::from_parameter(N), |b| {
            b.iter(|| {
                let mut merged = black_box(a.clone());
                let _ = merged.merge(black_box(&b_state));
                merged
            })
        });
}

fn merge(c: &mut Criterion) {
    merge_n::<3>(c);
    merge_n::<16>(c);
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_secs(1))
        .sample_size(30);
    targets = record, update, selection, budget, merge
}
criterion_main!(benches);
