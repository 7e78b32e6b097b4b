//! What `cost` and `cost_cv` measure on: a pool of precomputed samples of
//! SPEC Example 1, cycled through, and the repetitions of each operation.

use misalloc_support::scenario::{Example1, Real};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// Distinct precomputed samples, cycled through.
pub const POOL: usize = 256;
/// Repetitions of `record` and the other cheap operations.
pub const REPS: u32 = 4096;
/// Repetitions of `update`.
pub const UPDATE_REPS: u32 = 64;

/// One precomputed sample: the technique that drew it, `f` and the pdfs.
pub struct Sample<F> {
    pub technique: usize,
    pub f: F,
    pub pdfs: [F; 3],
}

/// [`POOL`] samples, each technique in turn, seeded.
pub fn pool<F: Real>() -> [Sample<F>; POOL] {
    let example = Example1::<F>::new();
    let mut rng = XorShiftRng::seed_from_u64(7);
    core::array::from_fn(|j| {
        let technique = j % 3;
        let x = example.sample(technique, F::unit_interval(rng.next_u64()));
        Sample {
            technique,
            f: example.f(x),
            pdfs: example.pdfs(x),
        }
    })
}
