//! Validation of one drawn sample: the single place where bad input is caught.

use crate::accumulator::MAX_ABS;
use crate::error::Error;

/// A sample that passed every check, with the ratios the accumulators need.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CheckedSample {
    pub technique: usize,
    /// `f(x) / Σ_k p_k(x)`.
    pub f_over_sum: f64,
    /// `f(x) / p_i(x)` for the drawing technique `i`.
    pub f_over_own: f64,
}

/// Checks a sample of technique `technique` with integrand value `f` and every
/// technique's pdf at `x`, in this order: index in range, `f` finite, each pdf
/// finite and non-negative, not all pdfs zero, own pdf non-zero, and the ratios
/// `f/S`, `f/p_i` at most [`MAX_ABS`] in magnitude (so their squares are finite;
/// this is what catches subnormal pdfs).
pub(crate) fn check<const N: usize>(technique: usize, f: f64, pdfs: &[f64; N]) -> Result<CheckedSample, Error> {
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
        if *p < 0.0 {
            return Err(Error::NegativePdf { technique: k });
        }
    }
    let sum = pdfs.iter().fold(0.0, |s, p| s + p);
    if sum == 0.0 {
        return Err(Error::AllPdfsZero);
    }
    if own == 0.0 {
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

/// `x` if it is finite and at most [`MAX_ABS`] in magnitude, else [`Error::Overflow`].
pub(crate) fn bounded(x: f64) -> Result<f64, Error> {
    if x.abs() <= MAX_ABS {
        Ok(x)
    } else {
        Err(Error::Overflow)
    }
}
