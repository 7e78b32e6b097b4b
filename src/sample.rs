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
pub(crate) fn check<const N: usize, F: Float>(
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
