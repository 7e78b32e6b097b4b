//! Validation of one drawn sample: the single place where bad input is caught.

use crate::error::Error;
use crate::float::Float;
use crate::scale::Scale;

/// A sample that passed every check, with the ratios the accumulators need,
/// in the unit of the state it goes to ([`Scale`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct CheckedSample<F: Float> {
    pub technique: usize,
    /// `f(x)` in the state's unit, `f · 2^−e`.
    pub f: F,
    /// `f(x) / Σ_k p_k(x)` in the state's unit.
    pub f_over_sum: F,
    /// `f(x) / p_i(x)` for the drawing technique `i`, in the state's unit.
    pub f_over_own: F,
    /// The state's unit, fixed by this sample if it was not yet.
    pub scale: Scale<F>,
}

/// Checks a sample of technique `technique` with integrand value `f` and every
/// technique's pdf at `x`, in this order: index in range, `f` finite, each pdf
/// finite and non-negative, not all pdfs zero, own pdf non-zero, and the ratios
/// `f/S`, `f/p_i` at most [`Float::MAX_ABS`] in magnitude (so their squares are
/// finite; this is what catches subnormal pdfs). The ratios are those of
/// `f` in the unit `scale` (or, before it is fixed, the unit this sample fixes:
/// [`Scale::or_fixed_by`]); the bound applies to them.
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
    scale: Scale<F>,
) -> Result<CheckedSample<F>, Error> {
    if let Some(&own) = pdfs.get(technique) {
        let (sum, non_negative) = pdfs
            .iter()
            .fold((F::ZERO, true), |(s, ok), &p| (s + p, ok && p >= F::ZERO));
        if non_negative && sum > F::ZERO && sum <= F::MAX && own != F::ZERO {
            let sample = in_unit(technique, f, sum, own, scale);
            if sample.f_over_sum.abs() <= F::MAX_ABS && sample.f_over_own.abs() <= F::MAX_ABS {
                return Ok(sample);
            }
        }
    }
    checked_in_order(technique, f, pdfs, scale)
}

/// The sample's `f` and ratios in the unit `scale`, or in the one it fixes.
#[inline]
fn in_unit<F: Float>(technique: usize, f: F, sum: F, own: F, scale: Scale<F>) -> CheckedSample<F> {
    let scale = scale.or_fixed_by(f, sum);
    let f = scale.stored(f);
    CheckedSample {
        technique,
        f,
        f_over_sum: f / sum,
        f_over_own: f / own,
        scale,
    }
}

/// [`check`]'s checks one by one, in the documented order: the error of a
/// refused sample. Out of line, so that the common path carries none of it.
#[cold]
#[inline(never)]
fn checked_in_order<const N: usize, F: Float>(
    technique: usize,
    f: F,
    pdfs: &[F; N],
    scale: Scale<F>,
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
    let sample = in_unit(technique, f, sum, own, scale);
    bounded(sample.f_over_sum)?;
    bounded(sample.f_over_own)?;
    Ok(sample)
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
    use crate::scale::Scale;

    type Bits = (usize, u64, u64, u64, Option<i32>);

    fn bits<F: Float>(r: Result<CheckedSample<F>, Error>) -> Result<Bits, Error> {
        r.map(|s| {
            (
                s.technique,
                s.f.into_f64().to_bits(),
                s.f_over_sum.into_f64().to_bits(),
                s.f_over_own.into_f64().to_bits(),
                s.scale.exponent(),
            )
        })
    }

    /// The short test accepts what the checks in order accept, with the same
    /// ratios and unit, and every refusal has the error of the checks in
    /// order: over every combination of special values for `f` and three
    /// pdfs, in a unit not yet fixed and in fixed ones.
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
                            for scale in units::<F>() {
                                let got = bits(check(technique, f, &pdfs, scale));
                                assert_eq!(
                                    got,
                                    bits(checked_in_order(technique, f, &pdfs, scale)),
                                    "{f:?} {pdfs:?} {technique} {scale:?}"
                                );
                                accepted = accepted.saturating_add(u32::from(got.is_ok()));
                            }
                        }
                    }
                }
            }
        }
        assert!(accepted > 4000, "{accepted}");
    }

    fn units<F: Float>() -> [Scale<F>; 4] {
        let e = F::MAX_SCALE_EXPONENT;
        [
            Scale::UNSET,
            Scale::ONE,
            Scale::fixed(e.saturating_neg()).unwrap_or(Scale::ONE),
            Scale::fixed(e).unwrap_or(Scale::ONE),
        ]
    }

    /// A sample far from 1 fixes a unit in which its ratio is near 1, and is
    /// accepted where it would overflow as it comes.
    fn a_first_sample_fixes_its_unit<F: Float>() {
        let huge = F::MAX_ABS * F::from_f64(1024.0);
        let sample = check(0, huge, &[F::ONE, F::ONE], Scale::UNSET);
        assert!(sample.is_ok(), "{sample:?}");
        let Ok(sample) = sample else { return };
        assert!(sample.f_over_sum.abs() < F::from_f64(2.0), "{sample:?}");
        assert_eq!(sample.scale.reported(sample.f, 1), huge);
        assert_eq!(
            check(0, huge, &[F::ONE, F::ONE], Scale::ONE).err(),
            Some(Error::Overflow)
        );
    }

    #[test]
    fn a_first_sample_fixes_its_unit_f64() {
        a_first_sample_fixes_its_unit::<f64>();
    }

    #[test]
    fn a_first_sample_fixes_its_unit_f32() {
        a_first_sample_fixes_its_unit::<f32>();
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
