//! Target `moments`: [`RunningMoments`] push / merge and
//! [`TechniqueAccumulator`] pushed / merged, on arbitrary streams.
//!
//! Input: until it ends (at most [`MAX_VALUES`]), triples of a value `x`
//! ([`input::val`]), a second value `y` ([`input::val`]) and a part byte
//! (`% 4`). Every `x` is pushed into one accumulator (`all`) and into the
//! accumulator of its part; `(x, y)` likewise into technique accumulators. At
//! the end the parts are merged (Chan et al.) and compared with `all`.

use crate::check;
use crate::input::{self, Encoder};
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{Error, RunningMoments, TechniqueAccumulator, MAX_ABS};

/// The spacing of subnormals, the absolute rounding error below `MIN_POSITIVE`.
const SUBNORMAL_STEP: f64 = 5e-324;

/// The most values one input runs.
pub const MAX_VALUES: usize = 1024;

/// A whole `moments` input.
#[derive(Clone, Debug, PartialEq)]
pub struct MomentsInput {
    /// `(x, y, part)`.
    pub values: Vec<(f64, f64, u8)>,
}

impl<'a> Arbitrary<'a> for MomentsInput {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let mut values = Vec::new();
        while !u.is_empty() && values.len() < MAX_VALUES {
            values.push((input::val(u)?, input::val(u)?, input::byte(u)? % 4));
        }
        Ok(MomentsInput { values })
    }
}

impl MomentsInput {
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
fn push_checked(r: &mut RunningMoments, x: f64) -> bool {
    let before = *r;
    let bits = check::running_bits(r);
    let pure = r.pushed(x);
    assert_eq!(check::running_bits(r), bits, "pushed changed self");
    let result = r.push(x);
    match result {
        Ok(()) => {
            assert_eq!(pure.map(|p| check::running_bits(&p)), Ok(check::running_bits(r)));
            assert_eq!(r.count(), before.count() + 1);
            check::running(r);
            true
        }
        Err(e) => {
            assert_eq!(pure, Err(e));
            if !x.is_finite() {
                assert_eq!(e, Error::NonFiniteValue);
            } else {
                // Beyond MAX_ABS always; within it only when Σ (x − x̄)² would pass MAX / 2.
                assert_eq!(e, Error::Overflow);
                if x.abs() <= MAX_ABS {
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
fn merge_checked(a: &mut RunningMoments, b: &RunningMoments) -> bool {
    let before = *a;
    let bits = check::running_bits(a);
    let pure = a.merged(b);
    let result = a.merge(b);
    match result {
        Ok(()) => {
            assert_eq!(pure.map(|p| check::running_bits(&p)), Ok(check::running_bits(a)));
            assert_eq!(a.count(), before.count() + b.count());
            check::running(a);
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

/// Runs a `moments` input.
pub fn run(input: &MomentsInput) {
    let mut all = RunningMoments::new();
    let mut parts = [RunningMoments::new(); 4];
    let mut acc = TechniqueAccumulator::new();
    let mut acc_parts = [TechniqueAccumulator::new(); 4];
    let mut clean = true;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y, p) in &input.values {
        let p = usize::from(p);
        let ok_all = push_checked(&mut all, x);
        let ok_part = push_checked(&mut parts[p], x);
        clean &= ok_all && ok_part;
        if ok_all {
            lo = lo.min(x);
            hi = hi.max(x);
            // Welford's mean stays within the values, up to one rounding per step.
            // (Plus one subnormal step per operation: below MIN_POSITIVE rounding is absolute.)
            let tol = 4.0 * all.count() as f64 * (f64::EPSILON * lo.abs().max(hi.abs()) + SUBNORMAL_STEP);
            assert!(
                all.mean() >= lo - tol && all.mean() <= hi + tol,
                "mean {:e} outside [{lo:e}, {hi:e}]",
                all.mean()
            );
        }
        for t in [&mut acc, &mut acc_parts[p]] {
            let before = *t;
            match t.pushed(x, y) {
                Ok(next) => {
                    assert_eq!(next.count(), before.count() + 1);
                    check::technique(&next);
                    *t = next;
                }
                Err(e) => {
                    assert!(matches!(e, Error::NonFiniteValue | Error::Overflow), "{e:?}");
                    assert!(*t == before);
                }
            }
            check::technique(t);
        }
    }
    // Merge the parts in order and compare with the single pass.
    let mut merged = RunningMoments::new();
    for part in &parts {
        clean &= merge_checked(&mut merged, part);
    }
    let mut acc_merged = TechniqueAccumulator::new();
    for part in &acc_parts {
        match acc_merged.merged(part) {
            Ok(next) => {
                assert_eq!(next.count(), acc_merged.count() + part.count());
                check::technique(&next);
                acc_merged = next;
            }
            Err(e) => assert_eq!(e, Error::Overflow),
        }
    }
    // Merging is symmetric in count and (up to rounding) in mean.
    let (ab, ba) = (parts[0].merged(&parts[1]), parts[1].merged(&parts[0]));
    if let (Ok(ab), Ok(ba)) = (ab, ba) {
        assert_eq!(ab.count(), ba.count());
        let scale = parts[0].mean().abs().max(parts[1].mean().abs());
        assert!(
            (ab.mean() - ba.mean()).abs() <= 4.0 * (f64::EPSILON * scale + SUBNORMAL_STEP),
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
        let mean_tol = 8.0 * n * (f64::EPSILON * max + SUBNORMAL_STEP);
        assert!(
            (merged.mean() - all.mean()).abs() <= mean_tol,
            "merged mean {:e} vs sequential {:e}",
            merged.mean(),
            all.mean()
        );
        let ssd_tol = 32.0 * n * (f64::EPSILON * (n * max * max) + SUBNORMAL_STEP);
        assert!(
            (merged.sum_sq_dev() - all.sum_sq_dev()).abs() <= ssd_tol,
            "merged ssd {:e} vs sequential {:e} (tol {ssd_tol:e})",
            merged.sum_sq_dev(),
            all.sum_sq_dev()
        );
    }
}
