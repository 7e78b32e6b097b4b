//! Validation of one drawn sample: the single place where bad input is caught.

use crate::error::Error;
use crate::float::Float;

/// A sample that passed every check, with the ratios the accumulators need.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CheckedSample<F> {
    pub technique: usize,
    /// `f(x) / Σ_k p_k(x)`.
    pub f_over_sum: F,
    /// `f(x) / p_i(x)` for the drawing technique `i`.
    pub f_over_own: F,
}

/// Checks a sample of technique `technique` with integrand value `f` and every
/// technique's pdf at `x`, in this order: index in range, `f` finite, each pdf
/// finite and non-negative, not all pdfs zero, own pdf non-zero, and the ratios
/// `f/S`, `f/p_i` at most [`Float::MAX_ABS`] in magnitude (so their squares are
/// finite; this is what catches subnormal pdfs).
///
/// A sample that passes is recognised by a shorter test first, which accepts
/// exactly what the sequence above accepts, with the same ratios: the sum of
/// the pdfs in `(0, MAX]` (so every pdf is finite: a sum with an infinite or
/// NaN term is not), every pdf `≥ 0`, the own pdf non-zero, and both ratios
/// at most `MAX_ABS` (so `f` is finite: an infinite or NaN `f` over a finite
/// non-zero pdf is not). Only a refused sample goes through the sequence, to
/// get its error.
pub(crate) fn check<const N: usize, F: Float>(
    technique: usize,
    f: F,
    pdfs: &[F; N],
) -> Result<CheckedSample<F>, Error> {
    if let Some(&own) = pdfs.get(technique) {
        let (sum, non_negative) = pdfs
            .iter()
            .fold((F::ZERO, true), |(s, ok), &p| (s + p, ok && p >= F::ZERO));
        if non_negative && sum > F::ZERO && sum <= F::MAX && own != F::ZERO {
            let (f_over_sum, f_over_own) = (f / sum, f / own);
            if f_over_sum.abs() <= F::MAX_ABS && f_over_own.abs() <= F::MAX_ABS {
                return Ok(CheckedSample {
                    technique,
                    f_over_sum,
                    f_over_own,
                });
            }
        }
    }
    checked_in_order(technique, f, pdfs)
}

/// [`check`]'s checks one by one, in the documented order: the error of a
/// refused sample. Out of line, so that the common path carries none of it.
#[cold]
#[inline(never)]
fn checked_in_order<const N: usize, F: Float>(
    technique: usize,
    f: F,
    pdfs: &[F; N],
) -> Result<CheckedSample<F>, Error> {
    let own = *pdfs
        .get(technique)
        .ok_or(Error::TechniqueOutOfRange { technique, count: N })?;
    if !f.is_finite() {
        return Err(Error::NonFiniteValue);
    }
    for (k, p) in pdfs.iter().enumerate() {
        if !p.is_finite() {
            return Err(Error::NonFinitePdf { technique: k });
        }
        if *p < F::ZERO {
            return Err(Error::NegativePdf { technique: k });
        }
    }
    let sum = pdfs.iter().fold(F::ZERO, |s, &p| s + p);
    if sum == F::ZERO {
        return Err(Error::AllPdfsZero);
    }
    if own == F::ZERO {
        return Err(Error::ZeroPdf { technique });
    }
    if !sum.is_finite() {
        return Err(Error::Overflow);
    }
    let f_over_sum = bounded(f / sum)?;
    let f_over_own = bounded(f / own)?;
    Ok(CheckedSample {
        technique,
        f_over_sum,
        f_over_own,
    })
}

/// `x` if it is finite and at most [`Float::MAX_ABS`] in magnitude, else [`Error::Overflow`].
pub(crate) fn bounded<F: Float>(x: F) -> Result<F, Error> {
    if x.abs() <= F::MAX_ABS {
        Ok(x)
    } else {
        Err(Error::Overflow)
    }
}

#[cfg(test)]
mod tests {
    use super::{check, checked_in_order, CheckedSample};
    use crate::error::Error;
    use crate::float::Float;

    fn bits<F: Float>(r: Result<CheckedSample<F>, Error>) -> Result<(usize, u64, u64), Error> {
        r.map(|s| {
            (
                s.technique,
                s.f_over_sum.into_f64().to_bits(),
                s.f_over_own.into_f64().to_bits(),
            )
        })
    }

    /// The short test accepts what the checks in order accept, with the same
    /// ratios, and every refusal has the error of the checks in order: over
    /// every combination of special values for `f` and three pdfs.
    fn short_test_is_the_checks_in_order<F: Float>() {
        let special = [
            F::ZERO,
            -F::ZERO,
            F::ONE,
            -F::ONE,
            F::MIN_SUBNORMAL,
            F::MIN_NORMAL,
            F::MAX_ABS,
            F::MAX,
            F::INFINITY,
            -F::INFINITY,
            F::QUIET_NAN,
            F::from_f64(0.3),
        ];
        let mut accepted = 0_u32;
        for &f in &special {
            for &a in &special {
                for &b in &special {
                    for &c in &special {
                        let pdfs = [a, b, c];
                        for technique in 0..4 {
                            let got = bits(check(technique, f, &pdfs));
                            assert_eq!(
                                got,
                                bits(checked_in_order(technique, f, &pdfs)),
                                "{f:?} {pdfs:?} {technique}"
                            );
                            accepted = accepted.saturating_add(u32::from(got.is_ok()));
                        }
                    }
                }
            }
        }
        assert!(accepted > 1000, "{accepted}");
    }

    #[test]
    fn short_test_is_the_checks_in_order_f64() {
        short_test_is_the_checks_in_order::<f64>();
    }

    #[test]
    fn short_test_is_the_checks_in_order_f32() {
        short_test_is_the_checks_in_order::<f32>();
    }
}
