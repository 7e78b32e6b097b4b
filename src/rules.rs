//! The allocation rules ([mathematics §3](crate::mathematics)) as pure functions: moments and costs in, `α` out.

use crate::error::Error;
use crate::float::Float;
use crate::mixture::{normalise, spare_mass, Mixture};
use crate::moments::TechniqueMoments;

/// How raw weights `w_i` are computed from a technique's moments and cost `c_i`;
/// `α_i = w_i / Σ_k w_k`, then the defensive floor is applied.
///
/// With equal costs the cost factors cancel and each rule is its cost-free form.
/// What is proven and what is heuristic (paper = Sbert, Havran, Szirmay-Kalos &
/// Elvira 2018, "Multiple importance sampling revisited: breaking the bounds"):
///
/// * [`Rule::MEq`] with equal costs: the one-sample balance heuristic with
///   `α ∝ M_eq` never has more variance than with `α = 1/N` (paper eq. 46 with
///   Veach's Theorem 9.4). Proven.
/// * [`Rule::SigmaEq`] with the multi-sample equal-weight estimator (eq. 19) is
///   its Neyman allocation, of variance `(Σ σ_i,eq)²`. Proven.
/// * Every cost-aware form (`σ/√c`, `M/√c`, `1/(c v)`, `1/(c m²)`) is a heuristic.
///   The paper's Theorem 4 (`M/√c` beats equal counts in efficiency) does not
///   hold in general.
/// * None of the rules is the optimum mixture ([`crate::Strategy::Optimal`] steps
///   towards it).
/// * [`Rule::InverseVariance`] assumes every technique is unbiased (covers the
///   support of `f`); [`Rule::SigmaEq`] and [`Rule::MEq`] do not.
/// * [`Rule::InverseSecondMoment`] is defined for biased techniques (it never
///   uses `μ_i = μ`), but it judges a technique only on its own support. For a
///   technique that covers the support of `f`, Cauchy–Schwarz gives
///   `m²_i ≥ μ²`; a biased one only has `m²_i ≥ μ_i²`, and the less of `f` it
///   sees, the smaller its `m²_i` and the larger its weight. A technique with
///   `p_i = 0` wherever `f ≠ 0` has `m²_i = 0` (and `v_i = 0`): under `1/m²` and
///   `1/v` it takes all the mass above the floor, and the rest of `f` is left to
///   the floor. So `1/m²` is sound when every technique covers the support of
///   `f`, and otherwise only as far as the floor protects the part a favoured
///   technique misses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Rule {
    /// `w_i = 1`.
    Equal,
    /// `w_i = 1 / (c_i v_i)` (Havran & Sbert). A zero variance gives an infinite
    /// weight, an infinite variance a zero weight.
    InverseVariance,
    /// `w_i = σ_i,eq / √c_i` (Sbert et al. 2016; paper §4).
    SigmaEq,
    /// `w_i = M_i,eq / √c_i` (paper §5, eqs. 43, 50–52).
    MEq,
    /// `w_i = 1 / (c_i m²_i)` (paper §6). Defined for biased techniques, but
    /// it favours a technique for the part of `f` it misses (see [`Rule`]).
    InverseSecondMoment,
    /// The fixed point of paper eq. 49 (Theorem 3),
    /// `α_i ∝ M_i,eq / √(c_i V + C_T μ²)` with `C_T = Σ α_k c_k`,
    /// `V = Σ M²_k,eq / α_k − μ²` and `μ = Σ μ_k,eq`, iterated from [`Rule::MEq`]
    /// at most [`MEQ_EFFICIENT_ITERATIONS`] times. A heuristic for efficiency.
    MEqEfficient,
}

impl Rule {
    /// Every rule, in declaration order.
    pub const ALL: [Rule; 6] = [
        Rule::Equal,
        Rule::InverseVariance,
        Rule::SigmaEq,
        Rule::MEq,
        Rule::InverseSecondMoment,
        Rule::MEqEfficient,
    ];
}

/// The iteration cap of [`Rule::MEqEfficient`]. On reference Example 1 ([mathematics §6](crate::mathematics)) the iteration
/// stops changing after about 20 steps; the cap bounds the time of every update.
/// An iteration that settles in a rounding cycle of two ends as soon as the
/// cycle shows, with the `α` the capped loop would have ended at (the same
/// bits).
pub const MEQ_EFFICIENT_ITERATIONS: usize = 64;

/// The parity of the last iteration's index, `MEQ_EFFICIENT_ITERATIONS − 1`.
const LAST_ITERATION_PARITY: usize = (MEQ_EFFICIENT_ITERATIONS - 1) % 2;

/// The mixture a rule assigns to exact or estimated moments, with the defensive
/// floor applied: `α = floor + (1 − N·floor) · ŵ`, `ŵ = w / Σ w`.
///
/// Degenerate cases are defined: an infinite weight (a zero-variance technique
/// under [`Rule::InverseVariance`], say) takes all the mass above the floor,
/// shared equally with any other infinite weight; all weights zero gives
/// [`Error::NoInformation`]. A NaN moment, or a negative one where the rule
/// needs a non-negative one, gives [`Error::InvalidMoments`], so it never
/// reaches `α`. Costs must be finite and positive ([`Error::InvalidCost`]) and
/// `0 ≤ N·floor ≤ 1` ([`Error::InvalidFloor`]). Only cost ratios matter: costs
/// are divided by the largest one before use, so equal costs give exactly the
/// α of unit costs, in any unit.
///
/// Pure: the same arguments give the same bits on every target (only `+ − × ÷`
/// and correctly rounded `sqrt`, in a fixed order).
///
/// ```
/// use misalloc::{allocate, Rule, TechniqueMoments};
/// let m = |m_eq| TechniqueMoments { m_eq, ..Default::default() };
/// let alpha = allocate(Rule::MEq, &[m(1.0), m(3.0)], &[1.0, 1.0], 0.0)?;
/// assert_eq!(alpha.as_array(), &[0.25, 0.75]);
/// # Ok::<(), misalloc::Error>(())
/// ```
///
/// # Errors
///
/// [`Error::InvalidFloor`], then [`Error::InvalidCost`], then
/// [`Error::InvalidMoments`] for the first technique with a moment the rule
/// cannot use, then [`Error::NoInformation`] when every weight is zero.
pub fn allocate<const N: usize, F: Float>(
    rule: Rule,
    moments: &[TechniqueMoments<F>; N],
    costs: &[F; N],
    floor: F,
) -> Result<Mixture<N, F>, Error> {
    let (spare, costs) = checked_floor_and_costs(floor, costs)?;
    let costs = &costs;
    let weights = match rule {
        Rule::MEqEfficient => meq_efficient(moments, costs)?,
        _ => {
            let mut weights = [F::ZERO; N];
            for (technique, (w, (m, &c))) in weights.iter_mut().zip(moments.iter().zip(costs)).enumerate() {
                *w = raw_weight(rule, m, c).ok_or(Error::InvalidMoments { technique })?;
            }
            normalise(weights).ok_or(Error::NoInformation)?
        }
    };
    Ok(weights.floored(floor, spare))
}

/// The checks every rule makes first, in order: the floor
/// ([`Error::InvalidFloor`]), then the costs ([`Error::InvalidCost`]). Returns
/// the spare mass `1 − N·floor` and the costs relative to the largest (only
/// their ratios matter, and relative costs cannot overflow `c · v`).
pub(crate) fn checked_floor_and_costs<const N: usize, F: Float>(
    floor: F,
    costs: &[F; N],
) -> Result<(F, [F; N]), Error> {
    let spare = spare_mass::<N, F>(floor)?;
    check_costs(costs)?;
    Ok((spare, relative_costs(costs)))
}

/// Costs divided by the largest, in `(0, 1]`: only their ratios matter, so
/// `c · v` cannot overflow and equal costs are exactly 1 (the cost-free form).
/// A ratio below the smallest subnormal is kept at it, never 0. The costs must
/// have passed [`check_costs`].
fn relative_costs<const N: usize, F: Float>(costs: &[F; N]) -> [F; N] {
    let max_cost = costs.iter().fold(F::ZERO, |m, &c| m.max(c));
    costs.map(|c| (c / max_cost).max(F::MIN_SUBNORMAL))
}

/// Fails unless every cost is finite and positive.
pub(crate) fn check_costs<const N: usize, F: Float>(costs: &[F; N]) -> Result<(), Error> {
    match costs.iter().position(|c| !(c.is_finite() && *c > F::ZERO)) {
        Some(technique) => Err(Error::InvalidCost { technique }),
        None => Ok(()),
    }
}

fn non_negative<F: Float>(x: F) -> Option<F> {
    (x >= F::ZERO).then_some(x)
}

/// `1 / (c x)`, with `1/0 = +∞` and `1/∞ = 0`.
fn reciprocal<F: Float>(c: F, x: F) -> F {
    if x == F::ZERO {
        F::INFINITY
    } else {
        F::ONE / (c * x)
    }
}

/// The raw weight of a closed-form rule; `None` for an invalid moment.
fn raw_weight<F: Float>(rule: Rule, m: &TechniqueMoments<F>, cost: F) -> Option<F> {
    Some(match rule {
        Rule::Equal => F::ONE,
        Rule::InverseVariance => reciprocal(cost, non_negative(m.variance)?),
        Rule::SigmaEq => non_negative(m.sigma_eq)? / cost.sqrt(),
        Rule::MEq | Rule::MEqEfficient => non_negative(m.m_eq)? / cost.sqrt(),
        Rule::InverseSecondMoment => reciprocal(cost, non_negative(m.second_moment)?),
    })
}

/// Paper eq. 49 by fixed-point iteration from the `M_eq/√c` mixture.
///
/// `√C_T` is common to every technique and cancels in the normalisation, so it
/// is left out. `M` and `μ` are divided by `max M` first: the fixed point is
/// invariant to scaling `f`, and the scaled values cannot overflow.
fn meq_efficient<const N: usize, F: Float>(
    moments: &[TechniqueMoments<F>; N],
    costs: &[F; N],
) -> Result<Mixture<N, F>, Error> {
    let mut start = [F::ZERO; N];
    for (technique, (w, (m, &c))) in start.iter_mut().zip(moments.iter().zip(costs)).enumerate() {
        if !m.mu_eq.is_finite() {
            return Err(Error::InvalidMoments { technique });
        }
        *w = raw_weight(Rule::MEq, m, c).ok_or(Error::InvalidMoments { technique })?;
    }
    let mut alpha = normalise(start).ok_or(Error::NoInformation)?;
    let scale = moments.iter().fold(F::ZERO, |s, m| s.max(m.m_eq));
    if !scale.is_finite() {
        // An infinite M_eq takes all the mass already; there is nothing to iterate.
        return Ok(alpha);
    }
    let m_eq = moments.map(|m| m.m_eq / scale);
    let mu = moments.iter().fold(F::ZERO, |s, m| s + m.mu_eq / scale);
    let mu_sq = mu * mu;
    let mut previous = None;
    for k in 0..MEQ_EFFICIENT_ITERATIONS {
        let Some(next) = meq_efficient_step(&alpha, &m_eq, costs, mu_sq) else {
            break;
        };
        if next == alpha {
            break;
        }
        if previous.as_ref() == Some(&next) {
            // A rounding cycle of two: the remaining iterations would
            // alternate between `next` and `alpha`; the one the cap would have
            // stopped at is chosen by parity, so the result is the capped
            // loop's, bit for bit, in a fraction of its time.
            if k % 2 == LAST_ITERATION_PARITY {
                alpha = next;
            }
            break;
        }
        previous = Some(alpha);
        alpha = next;
    }
    Ok(alpha)
}

/// One step of [`Rule::MEqEfficient`]'s fixed-point iteration from `alpha`,
/// with `M_eq` and `μ` scaled by the largest `M_eq`; `None` where a weight
/// is not finite or every weight is zero (the iteration stops there).
fn meq_efficient_step<const N: usize, F: Float>(
    alpha: &Mixture<N, F>,
    m_eq: &[F; N],
    costs: &[F; N],
    mu_sq: F,
) -> Option<Mixture<N, F>> {
    let a = alpha.as_array();
    let total_cost = a.iter().zip(costs).fold(F::ZERO, |s, (&a, &c)| s + a * c);
    let spread = m_eq
        .iter()
        .zip(a)
        .fold(F::ZERO, |s, (&m, &a)| if a > F::ZERO { s + m * m / a } else { s });
    let variance = (spread - mu_sq).max(F::ZERO);
    let mut weights = [F::ZERO; N];
    for (w, (&m, &c)) in weights.iter_mut().zip(m_eq.iter().zip(costs)) {
        let denominator = (c * variance + total_cost * mu_sq).sqrt();
        *w = if denominator > F::ZERO {
            m / denominator
        } else {
            F::ZERO
        };
    }
    if weights.iter().any(|w| !w.is_finite()) {
        return None;
    }
    normalise(weights)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::arithmetic_side_effects)]
mod tests {
    use super::{allocate, meq_efficient_step, Rule, MEQ_EFFICIENT_ITERATIONS};
    use crate::float::Float;
    use crate::mixture::Mixture;
    use crate::moments::TechniqueMoments;

    /// The iteration without the early end of a two-cycle: every step up to
    /// the cap or a fixed point.
    fn capped<const N: usize, F: Float>(moments: &[TechniqueMoments<F>; N], costs: &[F; N]) -> Mixture<N, F> {
        // `allocate` divides the costs by the largest first.
        let largest = costs.iter().fold(F::ZERO, |s, &c| s.max(c));
        let costs = &costs.map(|c| c / largest);
        let start = allocate(Rule::MEq, moments, costs, F::ZERO).unwrap();
        let scale = moments.iter().fold(F::ZERO, |s, m| s.max(m.m_eq));
        let m_eq = moments.map(|m| m.m_eq / scale);
        let mu = moments.iter().fold(F::ZERO, |s, m| s + m.mu_eq / scale);
        let mut alpha = start;
        for _ in 0..MEQ_EFFICIENT_ITERATIONS {
            match meq_efficient_step(&alpha, &m_eq, costs, mu * mu) {
                Some(next) if next != alpha => alpha = next,
                _ => break,
            }
        }
        alpha
    }

    /// Moments and costs from a fixed pseudo-random sequence (SplitMix64).
    fn draw<const N: usize, F: Float>(state: &mut u64) -> ([TechniqueMoments<F>; N], [F; N]) {
        let mut next = || {
            *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = *state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let moments = core::array::from_fn(|_| {
            let (mu_eq, spread) = (0.1 + 5.0 * next(), 0.1 + 3.0 * next());
            TechniqueMoments {
                mu_eq: F::from_f64(mu_eq),
                m_eq: F::from_f64((mu_eq * mu_eq + spread * spread).sqrt()),
                ..Default::default()
            }
        });
        let costs = core::array::from_fn(|_| F::from_f64(0.5 + 8.0 * next()));
        (moments, costs)
    }

    /// The early end gives the capped loop's bits, and the draws include cycles.
    fn same_as_capped<const N: usize, F: Float>() -> usize {
        let mut state = 7;
        let mut cycles = 0;
        for _ in 0..4000 {
            let (moments, costs) = draw::<N, F>(&mut state);
            let want = capped(&moments, &costs);
            let got = allocate(Rule::MEqEfficient, &moments, &costs, F::ZERO).unwrap();
            assert_eq!(
                want.as_array().map(|a| a.into_f64().to_bits()),
                got.as_array().map(|a| a.into_f64().to_bits()),
                "{moments:?} {costs:?}"
            );
            let largest = costs.iter().fold(F::ZERO, |s, &c| s.max(c));
            let costs = costs.map(|c| c / largest);
            let mut alpha = allocate(Rule::MEq, &moments, &costs, F::ZERO).unwrap();
            let scale = moments.iter().fold(F::ZERO, |s, m| s.max(m.m_eq));
            let m_eq = moments.map(|m| m.m_eq / scale);
            let mu = moments.iter().fold(F::ZERO, |s, m| s + m.mu_eq / scale);
            let mut steps = 0;
            while let Some(next) = meq_efficient_step(&alpha, &m_eq, &costs, mu * mu) {
                if next == alpha || steps == MEQ_EFFICIENT_ITERATIONS {
                    break;
                }
                alpha = next;
                steps += 1;
            }
            cycles += usize::from(steps == MEQ_EFFICIENT_ITERATIONS);
        }
        cycles
    }

    #[test]
    fn a_two_cycle_ends_with_the_capped_result() {
        let cycles = [
            same_as_capped::<2, f32>(),
            same_as_capped::<3, f32>(),
            same_as_capped::<3, f64>(),
            same_as_capped::<8, f64>(),
        ];
        // Not a vacuous check: some draws of each kind run to the cap.
        assert!(cycles.iter().all(|&c| c > 0), "{cycles:?}");
    }
}
