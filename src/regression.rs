//! The control-variate regression, a pure function: from the co-moments of
//! `Y = f/q` and `Z_k = p_k/q − 1` to the coefficients `β`, the estimate
//! `ȳ − β·z̄` and its standard error ([mathematics §8](crate::mathematics)).

use crate::error::Error;
use crate::estimators::Estimate;
use crate::float::Float;

/// The sample co-moments of `(Y, Z_1, …, Z_N)` over `count` samples: the
/// means and the sums of products of deviations from them (Welford-style
/// sums, not divided by the count).
///
/// ```
/// use misalloc::{fit_control_variates, CoMoments};
/// // Y = 2 + 3 Z exactly, over z = −1, 0, 1: the fit recovers β = 3 and the
/// // estimate ȳ − β z̄ = 2 with no residual; the standard error is the
/// // rounding floor ε √n (|ȳ| + |β| (1 + |z̄|)) = 5 ε √3.
/// let m = CoMoments { count: 3, y_mean: 2.0, y_sum_sq_dev: 18.0,
///     z_mean: [0.0], z_sum_sq_dev: [[2.0]], zy_sum_dev: [6.0] };
/// let fit = fit_control_variates(&m)?;
/// assert_eq!(fit.coefficients, [3.0]);
/// assert_eq!(fit.estimate.value, 2.0);
/// assert_eq!(fit.estimate.standard_error, f64::EPSILON * 3f64.sqrt() * 5.0);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoMoments<const N: usize, F = f64> {
    /// The number of samples.
    pub count: u64,
    /// `ȳ`, the mean of `Y`.
    pub y_mean: F,
    /// `Σ (y − ȳ)²`.
    pub y_sum_sq_dev: F,
    /// `z̄_k`, the means of the `Z_k`.
    pub z_mean: [F; N],
    /// `Σ (z_j − z̄_j)(z_k − z̄_k)`; only the upper triangle `j ≤ k` is read.
    pub z_sum_sq_dev: [[F; N]; N],
    /// `Σ (z_k − z̄_k)(y − ȳ)`.
    pub zy_sum_dev: [F; N],
}

/// What [`fit_control_variates`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlVariateFit<const N: usize, F = f64> {
    /// `β`, zero for every direction left out.
    pub coefficients: [F; N],
    /// `ȳ − β·z̄` with its standard error.
    pub estimate: Estimate<F>,
    /// How many of the `N` control variates the fit kept.
    pub retained: usize,
}

/// The least-squares fit of `Y` on the `Z_k` with an intercept, from their
/// co-moments: `β` minimises the residual sum of squares, the estimate is
/// the intercept `ȳ − β·z̄`, and its standard error is the ordinary
/// least-squares one, `s √(1/n + z̄ᵀ S_ZZ⁻¹ z̄)` with `s² = RSS / (n − 1 − r)`
/// for `r` retained directions, which accounts for the fitted coefficients,
/// but never below the rounding of the value, `ε √n (|ȳ| + Σ_k |β_k| (1 +
/// |z̄_k|))` (3.5 standard deviations of the rounding of the running means
/// under the model of independent rounding errors; a heuristic, which a
/// worst case of same-signed roundings exceeds). The floor is what an `f` in
/// the span of the pdfs gets, whose residual vanishes: its least-squares
/// error is 0 beside a value a few ulps off.
///
/// **Collinearity.** At a fixed mixture the `Z_k` are exactly collinear
/// (`Σ α_k Z_k = 0`), so `S_ZZ` is singular and `β` is unique only up to a
/// multiple of `α`; with `α` varying they are nearly so. The fit works on the
/// correlation form of `S_ZZ` (unit diagonal, so the test is scale-free) and
/// eliminates with diagonal pivoting: at each step it takes the direction with
/// the largest remaining pivot, the part of that `Z_k` not explained by the
/// ones already taken, and stops when that part is at most the rank
/// tolerance of the direction's variance: `2^7 √n ε` for `n` samples (a
/// margin over the `√n ε` that rounding leaves of an exactly collinear
/// direction), at most [`Float::RANK_TOLERANCE`] (`2^-26` in `f64`, `2^-7` in
/// `f32`). The directions left
/// out get `β_k = 0`; since they are (nearly) combinations of the kept ones,
/// dropping them changes the fitted values by at most the square root of that
/// tolerance times the direction's spread. At most
/// `n − 2` directions are kept, so that the residual variance has a degree of
/// freedom. A `Z_k` that does not vary beyond the rounding of its values
/// (standard deviation at most `2 (N + 2) ε (1 + |z̄_k|)`: a technique whose
/// pdf is the same multiple of `q` at every sample, or identical pdfs) is
/// never kept: regressing on rounding noise would give a coefficient of order
/// `1/ε` and move the estimate by far more than its rounding.
///
/// **Bias.** For a fixed `β` the estimate is unbiased; the fitted `β` is
/// correlated with `z̄`, which makes `E[ȳ − β̂·z̄] − μ` of order `1/n`,
/// negligible beside the standard error (of order `1/√n`) once `n` is large.
///
/// Pure and deterministic; time `O(N³)`.
///
/// # Errors
///
/// [`Error::InvalidEstimate`] for `count == 0`, a non-finite value among
/// those read (the lower triangle of `z_sum_sq_dev` is not), or a negative sum
/// of squares (`y_sum_sq_dev` or a diagonal entry of `z_sum_sq_dev`).
pub fn fit_control_variates<const N: usize, F: Float>(
    moments: &CoMoments<N, F>,
) -> Result<ControlVariateFit<N, F>, Error> {
    let n = moments.count;
    let upper_valid = moments.z_sum_sq_dev.iter().enumerate().all(|(j, row)| {
        row.iter()
            .enumerate()
            .skip(j)
            .all(|(k, z)| z.is_finite() && (k != j || *z >= F::ZERO))
    });
    let finite = moments.y_mean.is_finite()
        && moments.y_sum_sq_dev.is_finite()
        && moments.y_sum_sq_dev >= F::ZERO
        && moments.z_mean.iter().all(|z| z.is_finite())
        && moments.zy_sum_dev.iter().all(|z| z.is_finite())
        && upper_valid;
    if n == 0 || !finite {
        return Err(Error::InvalidEstimate);
    }
    let plain = plain_fit(moments);
    let syy = moments.y_sum_sq_dev;
    let max_retained = usize::try_from(n.saturating_sub(2)).unwrap_or(usize::MAX).min(N);
    if syy == F::ZERO || max_retained == 0 {
        return Ok(plain);
    }
    // Scales: the square roots of the sums of squared deviations of each Z_k
    // and of Y. Zero for a Z_k that does not vary beyond the rounding of its
    // values, which is never kept: each `p_k/q − 1` is rounded by up to
    // `(N + 2)u (1 + |Z_k|)`, so a standard deviation of at most
    // `2 (N + 2) ε (1 + |z̄_k|)` (four times that) is rounding alone.
    let root_n = F::from_u64(n).sqrt();
    let noise = F::from_usize(N.saturating_add(2)) * (F::MACHINE_EPSILON + F::MACHINE_EPSILON);
    let mut scale = [F::ZERO; N];
    for (k, s) in scale.iter_mut().enumerate() {
        let d = upper(&moments.z_sum_sq_dev, k, k);
        let floor = noise * (F::ONE + at(&moments.z_mean, k).abs()) * root_n;
        if d > F::ZERO && d.sqrt() > floor {
            *s = d.sqrt();
        }
    }
    let y_scale = syy.sqrt();
    // The correlation matrix, the correlations with Y and the scaled means;
    // every entry of the first two is within [−1, 1] up to rounding.
    let mut a = [[F::ZERO; N]; N];
    let mut b = [F::ZERO; N];
    let mut c = [F::ZERO; N];
    for j in 0..N {
        let sj = at(&scale, j);
        if sj == F::ZERO {
            continue;
        }
        for k in 0..N {
            let sk = at(&scale, k);
            if sk > F::ZERO {
                set(&mut a, j, k, upper(&moments.z_sum_sq_dev, j, k) / sj / sk);
            }
        }
        set_at(&mut b, j, at(&moments.zy_sum_dev, j) / sj / y_scale);
        set_at(&mut c, j, at(&moments.z_mean, j) / sj);
    }
    // Gauss–Jordan elimination with diagonal pivoting on [A | b | c]; the
    // pivot of a direction not yet taken is its Schur complement, the part
    // of it the directions taken do not explain.
    let tolerance = rank_tolerance::<F>(n);
    let mut taken = [false; N];
    let mut retained = 0;
    while retained < max_retained {
        let mut best: Option<(usize, F)> = None;
        for k in 0..N {
            let pivot = get(&a, k, k);
            if !at_bool(&taken, k) && at(&scale, k) > F::ZERO && best.is_none_or(|(_, p)| pivot > p) {
                best = Some((k, pivot));
            }
        }
        let Some((p, pivot)) = best else { break };
        // NaN never passes: `pivot <= tolerance` would let it through.
        if pivot.partial_cmp(&tolerance) != Some(core::cmp::Ordering::Greater) {
            break;
        }
        set_bool(&mut taken, p);
        retained = retained.saturating_add(1);
        let row = a.get(p).copied().unwrap_or([F::ZERO; N]);
        let (bp, cp) = (at(&b, p), at(&c, p));
        for i in (0..N).filter(|&i| i != p) {
            let factor = get(&a, i, p) / pivot;
            if factor == F::ZERO {
                continue;
            }
            if let Some(target) = a.get_mut(i) {
                for (t, &r) in target.iter_mut().zip(&row) {
                    *t = *t - factor * r;
                }
            }
            let (bi, ci) = (at(&b, i), at(&c, i));
            set_at(&mut b, i, bi - factor * bp);
            set_at(&mut c, i, ci - factor * cp);
        }
    }
    if retained == 0 {
        return Ok(plain);
    }
    // Back out β = β̃ · s_y / s_k, the explained share Σ β̃_k b̃_k of Σ(y − ȳ)²
    // and the quadratic form z̄ᵀ S_ZZ⁻¹ z̄ (the original b̃ and c̃ are needed:
    // recompute them from the inputs).
    let mut coefficients = [F::ZERO; N];
    let mut explained = F::ZERO;
    let mut leverage = F::ZERO;
    for k in (0..N).filter(|&k| at_bool(&taken, k)) {
        let (pivot, sk) = (get(&a, k, k), at(&scale, k));
        let beta_scaled = at(&b, k) / pivot;
        let original_b = at(&moments.zy_sum_dev, k) / sk / y_scale;
        let original_c = at(&moments.z_mean, k) / sk;
        explained += beta_scaled * original_b;
        leverage += original_c * (at(&c, k) / pivot);
        set_at(&mut coefficients, k, beta_scaled * y_scale / sk);
    }
    let shift = coefficients
        .iter()
        .zip(&moments.z_mean)
        .fold(F::ZERO, |s, (&beta, &z)| s + beta * z);
    let value = moments.y_mean - shift;
    let dof = n.saturating_sub(1).saturating_sub(retained as u64);
    let residual = syy * (F::ONE - explained).max(F::ZERO);
    let count = F::from_u64(n);
    let variance = residual / F::from_u64(dof) * (F::ONE / count + leverage.max(F::ZERO));
    if !(value.is_finite() && variance.is_finite() && coefficients.iter().all(|b| b.is_finite())) {
        return Ok(plain);
    }
    let floor = rounding_floor(n, moments, &coefficients);
    Ok(ControlVariateFit {
        coefficients,
        estimate: Estimate {
            value,
            standard_error: variance.sqrt().max(floor),
            samples: n,
        },
        retained,
    })
}

/// The least standard error a fit reports: the rounding of its value.
///
/// The value `ȳ − Σ β_k z̄_k` is formed from running means, each updated once
/// per sample: update `j` rounds the mean by up to `u = ε/2` of its size, and
/// later updates shrink that error by `(1 − 1/j)` each, so the error left of
/// update `j` is at most `u (j/n)` of its size. Under the usual model of
/// independent rounding errors (Higham, *Accuracy and Stability of Numerical
/// Algorithms*, §2.8) the accumulated error has standard deviation
/// `u √(Σ (j/n)²) ≤ u √(n/3)` times the size of the means, which for `Y` is
/// about `|ȳ|` and for each `Z_k` at most `1 + |z̄_k|` (a share `p_k/q` is
/// rounded to `u` of it, and `z = p_k/q − 1`). The floor is `2√3 ≈ 3.5`
/// times that standard deviation, summed over `Y` and every `β_k Z_k`:
/// `ε √n (|ȳ| + Σ_k |β_k| (1 + |z̄_k|))`, so that an interval of three
/// standard errors spans more than ten standard deviations of the rounding
/// (which also covers the few roundings of the final combination). It matters only
/// where the residual vanishes (an `f` in the span of the pdfs), where the
/// least-squares standard error is itself rounding. A worst case of
/// same-signed roundings, `√(3n)/2` times larger, is not covered.
fn rounding_floor<const N: usize, F: Float>(n: u64, moments: &CoMoments<N, F>, coefficients: &[F; N]) -> F {
    let size = coefficients
        .iter()
        .zip(&moments.z_mean)
        .fold(moments.y_mean.abs(), |s, (&beta, &z)| {
            s + beta.abs() * (F::ONE + z.abs())
        });
    let floor = F::MACHINE_EPSILON * F::from_u64(n).sqrt() * size;
    if floor.is_finite() {
        floor
    } else {
        F::ZERO
    }
}

/// The relative pivot at or below which a direction counts as collinear over
/// `n` samples: `min(RANK_NOISE · √n, RANK_TOLERANCE)` ([`Float::RANK_TOLERANCE`]).
fn rank_tolerance<F: Float>(n: u64) -> F {
    let noise = F::RANK_NOISE * F::from_u64(n).sqrt();
    if noise < F::RANK_TOLERANCE {
        noise
    } else {
        F::RANK_TOLERANCE
    }
}

/// The fit with no control variate: `ȳ` and `s/√n`.
fn plain_fit<const N: usize, F: Float>(moments: &CoMoments<N, F>) -> ControlVariateFit<N, F> {
    let n = moments.count;
    let standard_error = if n < 2 {
        F::INFINITY
    } else {
        (moments.y_sum_sq_dev / F::from_u64(n.saturating_sub(1)) / F::from_u64(n)).sqrt()
    };
    ControlVariateFit {
        coefficients: [F::ZERO; N],
        estimate: Estimate {
            value: moments.y_mean,
            standard_error,
            samples: n,
        },
        retained: 0,
    }
}

/// Entry `(j, k)` of a symmetric matrix stored in its upper triangle.
fn upper<const N: usize, F: Float>(m: &[[F; N]; N], j: usize, k: usize) -> F {
    get(m, j.min(k), j.max(k))
}

fn get<const N: usize, F: Float>(m: &[[F; N]; N], j: usize, k: usize) -> F {
    m.get(j).and_then(|r| r.get(k)).copied().unwrap_or(F::ZERO)
}

fn set<const N: usize, F: Float>(m: &mut [[F; N]; N], j: usize, k: usize, value: F) {
    if let Some(slot) = m.get_mut(j).and_then(|r| r.get_mut(k)) {
        *slot = value;
    }
}

fn at<const N: usize, F: Float>(v: &[F; N], k: usize) -> F {
    v.get(k).copied().unwrap_or(F::ZERO)
}

fn set_at<const N: usize, F: Float>(v: &mut [F; N], k: usize, value: F) {
    if let Some(slot) = v.get_mut(k) {
        *slot = value;
    }
}

fn at_bool<const N: usize>(v: &[bool; N], k: usize) -> bool {
    v.get(k).copied().unwrap_or(true)
}

fn set_bool<const N: usize>(v: &mut [bool; N], k: usize) {
    if let Some(slot) = v.get_mut(k) {
        *slot = true;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::{fit_control_variates, CoMoments};

    #[test]
    fn exactly_collinear_directions_are_dropped() {
        // Z_2 = −Z_1 (two techniques at α = (1/2, 1/2)): one direction kept.
        let m = CoMoments {
            count: 10,
            y_mean: 1.0_f64,
            y_sum_sq_dev: 8.0,
            z_mean: [0.1, -0.1],
            z_sum_sq_dev: [[2.0, -2.0], [-2.0, 2.0]],
            zy_sum_dev: [4.0, -4.0],
        };
        let fit = fit_control_variates(&m).unwrap();
        assert_eq!(fit.retained, 1);
        // Y is exactly linear in Z_1 with slope 2: the estimate is ȳ − 2 z̄_1.
        let beta = fit.coefficients[0] - fit.coefficients[1];
        assert!((beta - 2.0).abs() < 1e-15);
        assert!((fit.estimate.value - 0.8).abs() < 1e-15);
        // The explained share 1 − RSS/Σ(y − ȳ)² is 1 only to a few roundings,
        // so the standard error is at most √(8ε · Σ(y − ȳ)² / dof).
        assert!(fit.estimate.standard_error <= (8.0 * f64::EPSILON * 8.0 / 8.0).sqrt());
    }

    #[test]
    fn constant_control_variates_leave_the_plain_estimate() {
        let m = CoMoments {
            count: 5,
            y_mean: 3.0,
            y_sum_sq_dev: 4.0,
            z_mean: [0.0; 2],
            z_sum_sq_dev: [[0.0; 2]; 2],
            zy_sum_dev: [0.0; 2],
        };
        let fit = fit_control_variates(&m).unwrap();
        assert_eq!((fit.retained, fit.coefficients), (0, [0.0; 2]));
        assert_eq!(fit.estimate.value, 3.0);
        assert_eq!(fit.estimate.standard_error, (4.0f64 / 4.0 / 5.0).sqrt());
    }
}
