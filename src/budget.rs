//! Fixed budgets for the multi-sample model: integer counts from a mixture ([mathematics §5](crate::mathematics)).

use crate::error::Error;
use crate::exact;
use crate::float::Float;
use crate::mixture::Mixture;
use crate::rules::check_costs;

/// Integer counts for a sample budget `B`: `Σ N_i = B` exactly.
///
/// Largest-remainder apportionment of the quotas `q_i = α_i B / Σ_k α_k`
/// (the stored `α` sums to 1 only within a few ulps), so
/// `|N_i − q_i| < 1` for every technique when `min_per_technique` is 0, and
/// `α_i = 0` gets nothing. When `B ≥ N · min_per_technique`, every technique
/// gets at least the minimum: techniques whose quota is below it are raised to
/// it and the others share what is left in proportion to their `α` (so the
/// quota bound then holds against those renormalised quotas,
/// `α_i L / Σ_{k free} α_k` with `L` the budget left after the raised ones).
/// When every quota is at least the minimum, the counts are those of
/// `min_per_technique = 0`. When the budget cannot give every technique the
/// minimum, the minimum is ignored.
///
/// Everything is exact, for every `B ≤ u32::MAX`, in `f32` as in `f64`: the
/// weights are taken as the dyadic rationals they are and the quotas computed
/// in integer arithmetic, so `⌊q_i⌋`, whether `q_i` is an integer, and the
/// decision to raise a technique (`q_i <` the minimum) are exact. Each
/// technique with a non-zero remainder `q_i − ⌊q_i⌋` may get one more sample,
/// the largest remainders first, compared by their first 64 bits
/// (`⌊2^64 (q_i − ⌊q_i⌋)⌋`; ties to the lower index).
///
/// Time is at most quadratic in `N`; no allocation, no panic; the stack holds
/// two fixed-width integers at a time (152 bytes each for `f64`, 32 for `f32`).
///
/// ```
/// use misalloc::{sample_budget, Mixture};
/// let m = Mixture::from_weights([0.5, 0.3, 0.2])?;
/// assert_eq!(sample_budget(&m, 10, 0), [5, 3, 2]);
/// assert_eq!(sample_budget(&m, 7, 0), [4, 2, 1]);
/// assert_eq!(sample_budget(&m, 7, 2), [3, 2, 2]);
/// let half = Mixture::<2, f32>::equal();
/// assert_eq!(sample_budget(&half, u32::MAX, 0), [2_147_483_648, 2_147_483_647]);
/// # Ok::<(), misalloc::Error>(())
/// ```
pub fn sample_budget<const N: usize, F: Float>(
    mixture: &Mixture<N, F>,
    budget: u32,
    min_per_technique: u32,
) -> [u32; N] {
    let alpha = mixture.as_array();
    let minimum = min_per_technique;
    let fits_minimum = u64::from(minimum).saturating_mul(N as u64) <= u64::from(budget);
    if minimum == 0 || !fits_minimum {
        return largest_remainder(alpha, &[true; N], budget);
    }
    // Raise the techniques whose quota falls below the minimum, one round at a
    // time: renormalising the rest can push another one below it. At most N
    // rounds. Some free technique always keeps its quota (the free quotas sum
    // to `left ≥ free · minimum`), so the free set never empties.
    let mut free = [true; N];
    for _ in 0..N {
        let mass = active_mass(alpha, &free);
        let left = budget.saturating_sub(raised_total(&free, minimum));
        let mut changed = false;
        for (f, &a) in free.iter_mut().zip(alpha) {
            if *f {
                let mut quota = F::QUOTA_ZERO;
                exact::add_scaled(quota.as_mut(), a, u64::from(left), 0);
                if exact::divide(quota.as_mut(), mass.as_ref(), false).is_some_and(|(whole, _)| whole < minimum) {
                    *f = false;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let left = budget.saturating_sub(raised_total(&free, minimum));
    let mut counts = largest_remainder(alpha, &free, left);
    for (n, f) in counts.iter_mut().zip(&free) {
        if !*f {
            *n = minimum;
        }
    }
    counts
}

/// `minimum ×` the number of techniques not free (at most the budget).
fn raised_total<const N: usize>(free: &[bool; N], minimum: u32) -> u32 {
    let raised = free.iter().filter(|f| !**f).count();
    minimum.saturating_mul(u32::try_from(raised).unwrap_or(u32::MAX))
}

/// `Σ_{k active} α_k · 2^SUBNORMAL_SHIFT`, exactly.
fn active_mass<const N: usize, F: Float>(alpha: &[F; N], active: &[bool; N]) -> F::QuotaLimbs {
    let mut mass = F::QUOTA_ZERO;
    for (&a, _) in alpha.iter().zip(active).filter(|(_, on)| **on) {
        exact::add_scaled(mass.as_mut(), a, 1, 0);
    }
    mass
}

/// Largest-remainder apportionment of `total` among the techniques marked
/// `active`, in proportion to their `α` renormalised over the active ones.
fn largest_remainder<const N: usize, F: Float>(alpha: &[F; N], active: &[bool; N], total: u32) -> [u32; N] {
    let mass = active_mass(alpha, active);
    let mut counts = [0u32; N];
    let mut remainders: [Option<u64>; N] = [None; N];
    let mut assigned = 0u32;
    for ((n, r), (&a, _)) in counts
        .iter_mut()
        .zip(remainders.iter_mut())
        .zip(alpha.iter().zip(active))
        .filter(|(_, (_, on))| **on)
    {
        let mut quota = F::QUOTA_ZERO;
        exact::add_scaled(quota.as_mut(), a, u64::from(total), 0);
        // `q_i ≤ total < 2^32`: only a zero mass (no active weight) has no share.
        if let Some((whole, remainder)) = exact::divide(quota.as_mut(), mass.as_ref(), true) {
            (*n, *r) = (whole, remainder);
            assigned = assigned.saturating_add(whole);
        }
    }
    // The quotas sum to `total` exactly, so the deficit `Σ (q_i − ⌊q_i⌋)` is
    // an integer below the number of non-zero remainders: one sample each to
    // the largest of them covers it.
    let mut deficit = total.saturating_sub(assigned);
    hand_out(&mut counts, remainders, |_| {
        let give = deficit > 0;
        deficit = deficit.saturating_sub(1);
        give
    });
    // Only reachable with no active weight at all, which the callers never
    // pass; keeps the sum exact regardless.
    if let Some(n) = counts.first_mut() {
        *n = n.saturating_add(deficit);
    }
    counts
}

/// Integer counts for a cost budget `C`: `Σ N_i c_i ≤ C` exactly, with `N_i`
/// proportional to `α`.
///
/// The number of mixture samples the budget buys is `T = C / Σ_k α_k c_k`;
/// each count is `⌊α_i T⌋`, and then each technique whose quota `α_i T` is not
/// an integer gets one more sample while that still fits the budget, the
/// largest remainders first (compared by the first 64 bits of `α_i T − ⌊α_i T⌋`;
/// ties to the lower index). Everything is computed exactly, in `f32` as in
/// `f64`, on the stored values taken as the dyadic rationals they are, so:
///
/// * `Σ N_i c_i ≤ C` holds exactly, as real numbers (the floors alone spend
///   `Σ ⌊α_i T⌋ c_i ≤ Σ α_i T c_i = C`), and so does
///   [`spent`]`(&counts, costs) ≤ C`, that sum rounded to nearest;
/// * `|N_i − α_i T| < 1` for every technique, exactly;
/// * a technique left below its quota could not take one more sample:
///   `Σ_k N_k c_k + c_i > C` (or its count is already `u32::MAX`).
///
/// Time is linear in `N` (with a 96-step long division per technique); no
/// allocation, no panic; the stack holds three fixed-width integers at a time
/// (416 bytes each for `f64`, 72 for `f32`).
///
/// ```
/// use misalloc::{cost_budget, Mixture};
/// let m = Mixture::from_weights([0.5, 0.5])?;
/// let counts = cost_budget(&m, &[1.0, 3.0], 100.0)?;
/// assert_eq!(counts, [25, 25]);
/// # Ok::<(), misalloc::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InvalidBudget`] for a NaN, infinite or negative budget,
/// [`Error::InvalidCost`] for a cost that is not finite and positive,
/// [`Error::BudgetTooLarge`] exactly when some quota `α_i T` is at least
/// `2^32`, so that its count cannot fit a `u32`.
pub fn cost_budget<const N: usize, F: Float>(
    mixture: &Mixture<N, F>,
    costs: &[F; N],
    budget: F,
) -> Result<[u32; N], Error> {
    if !(budget.is_finite() && budget >= F::ZERO) {
        return Err(Error::InvalidBudget);
    }
    check_costs(costs)?;
    let alpha = mixture.as_array();
    // Everything below is scaled by 2^(2 SUBNORMAL_SHIFT), so that the
    // products α_k c_k and α_i C are integers.
    let shift = F::SUBNORMAL_SHIFT;
    let mut unit = F::COST_ZERO;
    for (&a, &c) in alpha.iter().zip(costs) {
        exact::add_product(unit.as_mut(), a, c);
    }
    let mut counts = [0u32; N];
    let mut remainders: [Option<u64>; N] = [None; N];
    for ((n, r), &a) in counts.iter_mut().zip(remainders.iter_mut()).zip(alpha) {
        let mut quota = F::COST_ZERO;
        exact::add_product(quota.as_mut(), a, budget);
        // `Σ α_k c_k > 0` (some α_k, and every c_k, is positive), so there is
        // no share only for a quota of at least 2^32.
        (*n, *r) = exact::divide(quota.as_mut(), unit.as_ref(), true).ok_or(Error::BudgetTooLarge)?;
    }
    // What the floors leave of the budget, never negative (see above).
    let mut left = F::COST_ZERO;
    exact::add_scaled(left.as_mut(), budget, 1, shift);
    for (&n, &c) in counts.iter().zip(costs) {
        exact::sub_scaled(left.as_mut(), c, u64::from(n), shift);
    }
    // One more sample each, largest remainder first, while it still fits.
    hand_out(&mut counts, remainders, |i| {
        let Some(&c) = costs.get(i) else { return false };
        let over = exact::sub_scaled(left.as_mut(), c, 1, shift);
        if over {
            // It does not fit: put the budget back as it was.
            exact::add_scaled(left.as_mut(), c, 1, shift);
        }
        !over
    });
    Ok(counts)
}

/// Offers one more sample to each technique with a remainder, the largest
/// remainders first (ties to the lower index), giving it when `take` says so
/// and the count is below `u32::MAX`.
fn hand_out<const N: usize>(
    counts: &mut [u32; N],
    mut remainders: [Option<u64>; N],
    mut take: impl FnMut(usize) -> bool,
) {
    for _ in 0..N {
        let best = remainders
            .iter()
            .enumerate()
            .fold(None, |best: Option<(usize, u64)>, (i, r)| match (best, *r) {
                (Some((_, b)), Some(r)) if r > b => Some((i, r)),
                (None, Some(r)) => Some((i, r)),
                _ => best,
            });
        let Some((i, _)) = best else { break };
        if let (Some(n), Some(r)) = (counts.get_mut(i), remainders.get_mut(i)) {
            *r = None;
            if *n < u32::MAX && take(i) {
                *n = n.saturating_add(1);
            }
        }
    }
}

/// `Σ N_i c_i`: the exact sum rounded to the nearest `F` (ties to even, `+∞`
/// beyond the largest finite value). Rounding is monotone, so the counts of
/// [`cost_budget`], whose exact cost is at most the budget, have
/// `spent(&counts, costs) ≤ C` too.
///
/// With a cost that is NaN, infinite or negative, the sum is taken in `F` in
/// index order instead, NaN and `±∞` propagating as in float arithmetic.
pub fn spent<const N: usize, F: Float>(counts: &[u32; N], costs: &[F; N]) -> F {
    if costs.iter().any(|c| !(c.is_finite() && *c >= F::ZERO)) {
        return counts
            .iter()
            .zip(costs)
            .fold(F::ZERO, |s, (&n, &c)| s + F::from_u32(n) * c);
    }
    let mut total = F::COST_ZERO;
    for (&n, &c) in counts.iter().zip(costs) {
        exact::add_scaled(total.as_mut(), c, u64::from(n), 0);
    }
    exact::to_float(total.as_ref(), F::SUBNORMAL_SHIFT)
}
