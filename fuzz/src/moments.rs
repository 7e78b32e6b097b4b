//! Target `moments`: [`RunningMoments`] push / merge and
//! [`TechniqueAccumulator`] pushed / merged, on arbitrary streams.
//!
//! Input: until it ends (at most [`MAX_VALUES`]), triples of a value `x`
//! ([`input::val`]), a second value `y` ([`input::val`]) and a part byte
//! (`% 4`). Every `x` is pushed into one accumulator (`all`) and into the
//! accumulator of its part; `(x, y)` likewise into technique accumulators. At
//! the end the parts are merged (Chan et al.) and compared with `all`.

//!
//! Generic over the float type (`moments` in `f64`, `moments_f32` in `f32`,
//! whose `RunningMoments` carries Kahan-compensated sums; the bounds below
//! hold for plain Welford and so for the compensated one too). Tolerances
//! are computed in `f64` from the type's `ε` and subnormal spacing.

use crate::check;
use crate::float::FuzzFloat;
use crate::input::{self, Encoder};
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{Error, RunningMoments, TechniqueAccumulator};
use misalloc_support::oracle;

/// The most values one input runs.
pub const MAX_VALUES: usize = 1024;

/// A whole `moments` input.
#[derive(Clone, Debug, PartialEq)]
pub struct MomentsInput<F: FuzzFloat = f64> {
    /// `(x, y, part)`.
    pub values: Vec<(F, F, u8)>,
}

impl<'a, F: FuzzFloat> Arbitrary<'a> for MomentsInput<F> {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let mut values = Vec::new();
        while !u.is_empty() && values.len() < MAX_VALUES {
            values.push((input::val(u)?, input::val(u)?, input::byte(u)? % 4));
        }
        Ok(MomentsInput { values })
    }
}

impl<F: FuzzFloat> MomentsInput<F> {
    /// The bytes that decode to this input (for seeds).
    pub fn encode(&self) -> Vec<u8> {
        let mut e = Encoder::new();
        for &(x, y, p) in &self.values {
            e.val(x).val(y).u8(p);
        }
        e.bytes
    }
}

/// `push`: `NonFiniteValue` for NaN or ±∞, `Overflow` beyond `MAX_ABS` (and
/// possibly for a sum of squares that would pass `MAX / 2`); an error changes
/// nothing; `pushed` agrees with `push` and changes nothing.
fn push_checked<F: FuzzFloat>(r: &mut RunningMoments<F>, x: F) -> bool {
    let before = r.clone();
    let bits = check::running_bits(r);
    let pure = r.pushed(x);
    assert_eq!(check::running_bits(r), bits, "pushed changed self");
    let result = r.push(x);
    match result {
        Ok(()) => {
            assert_eq!(pure.map(|p| check::running_bits(&p)), Ok(check::running_bits(r)));
            assert_eq!(r.count(), before.count() + 1);
            oracle::running(r);
            true
        }
        Err(e) => {
            assert_eq!(pure, Err(e));
            if !x.is_finite() {
                assert_eq!(e, Error::NonFiniteValue);
            } else {
                // Beyond MAX_ABS always; within it only when Σ (x − x̄)² would pass MAX / 2.
                assert_eq!(e, Error::Overflow);
                if x.abs() <= F::MAX_ABS {
                    assert!(before.count() > 0, "push({x:e}) into an empty accumulator overflowed");
                }
            }
            assert!(*r == before);
            assert_eq!(check::running_bits(r), bits, "push error changed the accumulator");
            false
        }
    }
}

/// `merge`: counts add; merging an empty accumulator (either way round) is the
/// identity, bit for bit; an error (`Overflow`) changes nothing.
fn merge_checked<F: FuzzFloat>(a: &mut RunningMoments<F>, b: &RunningMoments<F>) -> bool {
    let before = a.clone();
    let bits = check::running_bits(a);
    let pure = a.merged(b);
    let result = a.merge(b);
    match result {
        Ok(()) => {
            assert_eq!(pure.map(|p| check::running_bits(&p)), Ok(check::running_bits(a)));
            assert_eq!(a.count(), before.count() + b.count());
            oracle::running(a);
            if b.count() == 0 {
                assert_eq!(check::running_bits(a), bits, "merging an empty accumulator changed it");
            }
            if before.count() == 0 {
                assert_eq!(
                    check::running_bits(a),
                    check::running_bits(b),
                    "merging into an empty one"
                );
            }
            true
        }
        Err(e) => {
            assert_eq!(pure, Err(e));
            assert_eq!(e, Error::Overflow);
            assert_eq!(check::running_bits(a), bits, "merge error changed the accumulator");
            false
        }
    }
}

/// The tolerance `k · n · (ε · scale + subnormal step)` of the bounds below, in `f64`.
fn rounding<F: FuzzFloat>(k: f64, n: f64, scale: f64) -> f64 {
    k * n * (F::eps() * scale + F::subnormal_step())
}

/// Runs a `moments` input.
pub fn run<F: FuzzFloat>(input: &MomentsInput<F>) {
    let mut all = RunningMoments::<F>::new();
    let mut parts: [RunningMoments<F>; 4] = core::array::from_fn(|_| RunningMoments::new());
    let mut acc = TechniqueAccumulator::<F>::new();
    let mut acc_parts: [TechniqueAccumulator<F>; 4] = core::array::from_fn(|_| TechniqueAccumulator::new());
    let mut clean = true;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y, p) in &input.values {
        let p = usize::from(p);
        let ok_all = push_checked(&mut all, x);
        let ok_part = push_checked(&mut parts[p], x);
        clean &= ok_all && ok_part;
        if ok_all {
            lo = lo.min(x.to_f64());
            hi = hi.max(x.to_f64());
            // Welford's mean stays within the values, up to one rounding per step.
            // (Plus one subnormal step per operation: below MIN_POSITIVE rounding is absolute.)
            let tol = rounding::<F>(4.0, all.count() as f64, lo.abs().max(hi.abs()));
            let mean = all.mean().to_f64();
            assert!(
                mean >= lo - tol && mean <= hi + tol,
                "mean {mean:e} outside [{lo:e}, {hi:e}]"
            );
        }
        for t in [&mut acc, &mut acc_parts[p]] {
            let before = *t;
            match t.pushed(x, y) {
                Ok(next) => {
                    assert_eq!(next.count(), before.count() + 1);
                    oracle::technique(&next);
                    *t = next;
                }
                Err(e) => {
                    assert!(matches!(e, Error::NonFiniteValue | Error::Overflow), "{e:?}");
                    assert!(*t == before);
                }
            }
            oracle::technique(t);
        }
    }
    // Merge the parts in order and compare with the single pass.
    let mut merged = RunningMoments::<F>::new();
    for part in &parts {
        clean &= merge_checked(&mut merged, part);
    }
    let mut acc_merged = TechniqueAccumulator::<F>::new();
    for part in &acc_parts {
        match acc_merged.merged(part) {
            Ok(next) => {
                assert_eq!(next.count(), acc_merged.count() + part.count());
                oracle::technique(&next);
                acc_merged = next;
            }
            Err(e) => assert_eq!(e, Error::Overflow),
        }
    }
    // Merging is symmetric in count and (up to rounding) in mean.
    let (ab, ba) = (parts[0].merged(&parts[1]), parts[1].merged(&parts[0]));
    if let (Ok(ab), Ok(ba)) = (ab, ba) {
        assert_eq!(ab.count(), ba.count());
        let scale = parts[0].mean().to_f64().abs().max(parts[1].mean().to_f64().abs());
        assert!(
            (ab.mean().to_f64() - ba.mean().to_f64()).abs() <= rounding::<F>(4.0, 1.0, scale),
            "{ab:?} vs {ba:?}"
        );
    }
    if !clean {
        return;
    }
    assert_eq!(merged.count(), all.count());
    let n = all.count() as f64;
    let max = lo.abs().max(hi.abs());
    if all.count() > 0 {
        let mean_tol = rounding::<F>(8.0, n, max);
        assert!(
            (merged.mean().to_f64() - all.mean().to_f64()).abs() <= mean_tol,
            "merged mean {:e} vs sequential {:e}",
            merged.mean(),
            all.mean()
        );
        let ssd_tol = rounding::<F>(32.0, n, n * max * max);
        assert!(
            (merged.sum_sq_dev().to_f64() - all.sum_sq_dev().to_f64()).abs() <= ssd_tol,
            "merged ssd {:e} vs sequential {:e} (tol {ssd_tol:e})",
            merged.sum_sq_dev(),
            all.sum_sq_dev()
        );
    }
}
