//! A sampling loop that can stop at any sample and resume: counter-based
//! random numbers (sample `k` of a run draws from a hash of the seed and
//! `k`, no generator state), so a run restored from a checkpoint at sample
//! `s` and continued from `s` draws exactly what the uninterrupted run drew.
//! The checkpoint tests of the suite and the `checkpoint` fuzz targets use it.
//!
//! Technique `k` of `N` draws `x = u^(1/(k+1))` on `[0, 1]`, pdf
//! `(k+1) x^k`; the integrand `x² − 0.3 x + 0.1` changes sign.

use misalloc::{unit_interval, Estimator, Memory, SampleAllocator};

use crate::oracle::{lit, OracleFloat};

/// A uniform number in `[0, 1)` for sample `k` of the run seeded `seed`, on
/// `lane` (0 selects the technique, 1 draws `x`, others are free): SplitMix64
/// of the three, then [`unit_interval`].
pub fn uniform(seed: u64, k: u64, lane: u64) -> f64 {
    let mut z = seed ^ k.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ lane.wrapping_mul(0xd1b5_4a32_d192_ed03);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    unit_interval(z ^ (z >> 31))
}

/// A sample of technique `technique` from the uniform `u`: `f(x)` and every
/// technique's pdf at `x`, in `F` (computed in `f64`, then rounded).
pub fn sample_of<const N: usize, F: OracleFloat>(technique: usize, u: f64) -> (F, [F; N]) {
    let x = u.powf(1.0 / (technique + 1) as f64);
    let f = lit::<F>(x * x - 0.3 * x + 0.1);
    let pdfs = core::array::from_fn(|k| lit::<F>((k + 1) as f64 * x.powi(k as i32)));
    (f, pdfs)
}

/// Samples `from..to` of the run seeded `seed`: select, draw, record (every
/// eleventh sample learned instead; refused samples skipped), and an update
/// after every `every`-th sample.
pub fn run<const N: usize, F: OracleFloat, E: Estimator<N, F>, M: Memory<N, F>>(
    mis: &mut SampleAllocator<N, F, E, M>,
    seed: u64,
    from: u64,
    to: u64,
    every: u64,
) {
    for k in from..to {
        let i = mis.select(lit(uniform(seed, k, 0)));
        let (f, pdfs) = sample_of::<N, F>(i, uniform(seed, k, 1));
        let _ = if k % 11 == 5 {
            mis.learn(i, f, &pdfs)
        } else {
            mis.record(i, f, &pdfs).map(|_| ())
        };
        if (k + 1) % every.max(1) == 0 {
            mis.update();
        }
    }
}
