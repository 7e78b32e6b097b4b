//! Target `rules`: the pure function [`allocate`] under every rule, on
//! arbitrary moments, costs and floors.
//!
//! Input: technique count byte, floor ([`input::frac`]), N costs
//! ([`input::pos`]), N × 6 moments (`mu_eq`, `mu` as [`input::val`], the other
//! four as [`input::pos`]; each code reaches zeros, infinities, NaN, subnormals
//! and huge values), then a byte `k` (moments are also tried scaled by `2^(k−128)`
//! as `f` would scale them), a byte `j` (costs scaled by `4^(j−128)`), and a
//! byte for a pair of techniques to swap.
//!
//! Generic over the float type: `rules` runs it in `f64`, `rules_f32` in
//! `f32` (where the scale exponents are halved, see
//! [`FuzzFloat::scale_exponent`]).

use crate::check;
use crate::float::{lit, FuzzFloat};
use crate::input::{self, first, Encoder};
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{allocate, optimal_step, Error, Mixture, Rule, TechniqueMoments};
use misalloc_support::oracle;

/// A whole `rules` input.
#[derive(Clone, Debug, PartialEq)]
pub struct RulesInput<F: FuzzFloat = f64> {
    /// The technique count.
    pub n: usize,
    /// The floor.
    pub floor: F,
    /// Costs (first N used).
    pub costs: [F; 8],
    /// Moments (first N used).
    pub moments: [TechniqueMoments<F>; 8],
    /// `f` scaled by `2^k`, `k = scale_exponent(f_scale)` (`f_scale − 128`
    /// in `f64`), for the scale-invariance check.
    pub f_scale: u8,
    /// Costs scaled by `4^scale_exponent(cost_scale)` for the unit-invariance check.
    pub cost_scale: u8,
    /// Techniques `swap % N` and `(swap / 8) % N` are swapped for the
    /// permutation check.
    pub swap: u8,
}

impl<'a, F: FuzzFloat> Arbitrary<'a> for RulesInput<F> {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let n = input::technique_count(u)?;
        let floor = input::frac(u, n)?;
        let costs = input::array8(u, n, input::pos)?;
        let mut moments = [TechniqueMoments::<F>::default(); 8];
        for m in moments.iter_mut().take(n) {
            *m = TechniqueMoments {
                mu_eq: input::val(u)?,
                sigma_eq: input::pos(u)?,
                m_eq: input::pos(u)?,
                mu: input::val(u)?,
                second_moment: input::pos(u)?,
                variance: input::pos(u)?,
            };
        }
        Ok(RulesInput {
            n,
            floor,
            costs,
            moments,
            f_scale: input::byte(u)?,
            cost_scale: input::byte(u)?,
            swap: input::byte(u)?,
        })
    }
}

impl<F: FuzzFloat> RulesInput<F> {
    /// The bytes that decode to this input (for seeds).
    pub fn encode(&self) -> Vec<u8> {
        let mut e = Encoder::new();
        let n = self.n;
        e.technique_count(n).frac(self.floor, n);
        for &c in &self.costs[..n] {
            e.pos(c);
        }
        for m in &self.moments[..n] {
            e.val(m.mu_eq)
                .pos(m.sigma_eq)
                .pos(m.m_eq)
                .val(m.mu)
                .pos(m.second_moment)
                .pos(m.variance);
        }
        e.u8(self.f_scale).u8(self.cost_scale).u8(self.swap);
        e.bytes
    }
}

/// Runs a `rules` input.
pub fn run<F: FuzzFloat>(input: &RulesInput<F>) {
    match input.n {
        1 => run_n::<1, F>(input),
        2 => run_n::<2, F>(input),
        3 => run_n::<3, F>(input),
        _ => run_n::<8, F>(input),
    }
}

fn run_n<const N: usize, F: FuzzFloat>(input: &RulesInput<F>) {
    let moments: [TechniqueMoments<F>; N] = core::array::from_fn(|i| input.moments[i]);
    let costs: [F; N] = first(&input.costs);
    let floor = input.floor;
    optimal_step_checked(&moments, &costs, floor);
    for rule in Rule::ALL {
        let alpha = allocate_checked(rule, &moments, &costs, floor);
        let Ok(alpha) = alpha else { continue };
        equal_costs(rule, &moments, &costs, floor);
        scale_invariance(rule, &moments, &costs, floor, &alpha, input.f_scale);
        unit_invariance(rule, &moments, &costs, floor, &alpha, input.cost_scale);
        permutation(rule, &moments, &costs, floor, &alpha, input.swap);
    }
}

/// The raw weight of a closed-form rule as documented (`1/0 = ∞`,
/// `1/∞ = 0`), `None` for a moment the rule refuses (NaN or negative).
pub fn documented_weight<F: FuzzFloat>(rule: Rule, m: &TechniqueMoments<F>, c: F) -> Option<F> {
    let non_negative = |x: F| (x >= F::ZERO).then_some(x);
    let reciprocal = |x: F| if x == F::ZERO { F::INFINITY } else { F::ONE / (c * x) };
    Some(match rule {
        Rule::Equal => F::ONE,
        Rule::InverseVariance => reciprocal(non_negative(m.variance)?),
        Rule::SigmaEq => non_negative(m.sigma_eq)? / c.sqrt(),
        Rule::MEq | Rule::MEqEfficient => non_negative(m.m_eq)? / c.sqrt(),
        Rule::InverseSecondMoment => reciprocal(non_negative(m.second_moment)?),
    })
}

/// Costs divided by the largest, as `allocate` documents (a ratio that
/// underflows is kept at the smallest subnormal).
pub fn relative_costs<const N: usize, F: FuzzFloat>(costs: &[F; N]) -> [F; N] {
    let max = costs.iter().fold(F::ZERO, |m, &c| m.max(c));
    costs.map(|c| (c / max).max(F::MIN_SUBNORMAL))
}

/// `w / Σ w` with infinite weights sharing all the mass (the documented
/// normalisation), `None` if every weight is zero.
pub fn documented_shares<const N: usize, F: FuzzFloat>(w: &[F; N]) -> Option<[F; N]> {
    let infinite = w.iter().filter(|x| x.is_infinite()).count();
    if infinite > 0 {
        let share = F::ONE / F::from_usize(infinite);
        return Some(w.map(|x| if x.is_infinite() { share } else { F::ZERO }));
    }
    let max = w.iter().fold(F::ZERO, |m, &x| m.max(x));
    if max <= F::ZERO {
        return None;
    }
    let total = w.iter().fold(F::ZERO, |s, &x| s + x / max);
    Some(w.map(|x| x / max / total))
}

/// [`allocate`] against its documentation: the error is the documented one
/// (floor, then first bad cost, then first bad moment, then `NoInformation`
/// when every weight is zero); an `Ok` α is on the simplex, at least the floor,
/// the same bits when called again, and for the closed-form rules within a few
/// ulps of `floor + (1 − N floor) · w / Σ w`.
pub fn allocate_checked<const N: usize, F: FuzzFloat>(
    rule: Rule,
    moments: &[TechniqueMoments<F>; N],
    costs: &[F; N],
    floor: F,
) -> core::result::Result<Mixture<N, F>, Error> {
    let result = allocate(rule, moments, costs, floor);
    let again = allocate(rule, moments, costs, floor);
    assert_eq!(bits(result), bits(again), "allocate is not deterministic");
    let what = || format!("allocate({rule:?}, {moments:?}, {costs:?}, {floor:e})");
    // The documented errors, in order.
    let expected_error = if !oracle::floor_valid(N, floor) {
        Some(Error::InvalidFloor)
    } else if let Some(technique) = costs.iter().position(|c| !(c.is_finite() && *c > F::ZERO)) {
        Some(Error::InvalidCost { technique })
    } else {
        let bad = (0..N).find(|&i| {
            let m = &moments[i];
            documented_weight(rule, m, costs[i]).is_none() || (rule == Rule::MEqEfficient && !m.mu_eq.is_finite())
        });
        bad.map(|technique| Error::InvalidMoments { technique })
    };
    if let Some(e) = expected_error {
        assert_eq!(result, Err(e), "{}", what());
        return result;
    }
    // Costs are divided by the largest first (only ratios matter).
    let relative = relative_costs(costs);
    let weights: [F; N] = core::array::from_fn(|i| documented_weight(rule, &moments[i], relative[i]).expect("valid"));
    let shares = documented_shares(&weights);
    match (result, shares) {
        (Err(e), None) => assert_eq!(e, Error::NoInformation, "{}", what()),
        (Err(e), Some(s)) => panic!("{}: {e:?} though the weights {weights:?} give {s:?}", what()),
        (Ok(m), None) => panic!("{}: {:?} though every weight is zero", what(), m.as_array()),
        (Ok(m), Some(s)) => {
            oracle::mixture(&m, floor);
            let spare = F::ONE - F::from_usize(N) * floor;
            // MEqEfficient with an infinite M_eq stops at its start, the M_eq/√c
            // shares; otherwise it iterates on M_eq / max M_eq, where a weight
            // M_eq/√c that overflowed at the start plays no role.
            let infinite_m_eq = moments.iter().any(|m| m.m_eq.is_infinite());
            if rule != Rule::MEqEfficient || infinite_m_eq {
                for (i, (&a, &share)) in m.as_array().iter().zip(&s).enumerate() {
                    let want = floor + spare * share;
                    assert!(
                        (a.to_f64() - want.to_f64()).abs() <= oracle::simplex_tolerance::<F>(N),
                        "{}: α[{i}] = {a:e}, documented {want:e} (weights {weights:?})",
                        what()
                    );
                }
            }
        }
    }
    result
}

/// "With equal costs the cost factors cancel and each rule is its cost-free
/// form" (doc of [`Rule`]): all costs equal to the first one give exactly the
/// α (or error) of unit costs, whatever that cost is.
fn equal_costs<const N: usize, F: FuzzFloat>(rule: Rule, moments: &[TechniqueMoments<F>; N], costs: &[F; N], floor: F) {
    let c = costs[0];
    if !(c.is_finite() && c > F::ZERO) {
        return;
    }
    let equal = allocate_checked(rule, moments, &[c; N], floor);
    let unit = allocate_checked(rule, moments, &[F::ONE; N], floor);
    assert_eq!(
        bits(equal),
        bits(unit),
        "{rule:?}: costs all {c:e} give {:?}, unit costs {:?} (moments {moments:?})",
        equal.map(|m| *m.as_array()),
        unit.map(|m| *m.as_array())
    );
}

/// The bits of an `allocate` result.
fn bits<const N: usize, F: FuzzFloat>(
    r: core::result::Result<Mixture<N, F>, Error>,
) -> core::result::Result<[u64; N], Error> {
    r.map(|m| m.as_array().map(F::to_bits64))
}

/// `x · 2^k`, exact unless the result overflows or leaves the normal range
/// (then rounded once, or ±∞; [`exact_pair`] tells the two apart).
fn times_pow2<F: FuzzFloat>(x: F, k: i32) -> F {
    if F::pow2_is_normal(k) {
        x * F::pow2(k)
    } else {
        // Two normal factors (|k| ≤ 256 here); the intermediate lies between
        // x and the result, so it is normal whenever both are.
        let half = k / 2;
        x * F::pow2(half) * F::pow2(k - half)
    }
}

/// `a` and its scaled version `b` are both zero, both infinite or both normal:
/// the scaling by a power of two was exact (no underflow, overflow or
/// subnormal on the way).
///
/// "Normal" here means finite and strictly above `MIN_POSITIVE` in magnitude:
/// a result that rounds to exactly `MIN_POSITIVE` may have been rounded at
/// subnormal precision.
fn exact_pair<F: FuzzFloat>(a: F, b: F) -> bool {
    let normal = |x: F| x.is_finite() && x.abs() > F::MIN_POSITIVE;
    (a == F::ZERO && b == F::ZERO) || (a.is_infinite() && b.is_infinite()) || (normal(a) && normal(b))
}

/// The quantities the closed-form rules compute from one technique, to check
/// that a scaling of the input scaled every one of them exactly.
fn intermediates<F: FuzzFloat>(rule: Rule, m: &TechniqueMoments<F>, c: F) -> [F; 11] {
    [
        m.mu_eq,
        m.sigma_eq,
        m.m_eq,
        m.mu,
        m.second_moment,
        m.variance,
        c,
        c.sqrt(),
        c * m.variance,
        c * m.second_moment,
        documented_weight(rule, m, c).unwrap_or(F::NAN),
    ]
}

fn all_exact<const N: usize, F: FuzzFloat>(
    rule: Rule,
    (m1, c1): (&[TechniqueMoments<F>; N], &[F; N]),
    (m2, c2): (&[TechniqueMoments<F>; N], &[F; N]),
) -> bool {
    (0..N).all(|i| {
        c1[i].is_normal()
            && c2[i].is_normal()
            && intermediates(rule, &m1[i], c1[i])
                .iter()
                .zip(&intermediates(rule, &m2[i], c2[i]))
                .all(|(&a, &b)| exact_pair(a, b))
    })
}

/// Scaling `f` by `2^k` scales `μ_eq, σ_eq, M_eq, μ` by `2^k` and `m², v` by
/// `4^k`; α is invariant, and when every input, every product `c·m²`, `c·v`
/// (with `c` the cost relative to the largest) and every weight scaled
/// exactly (see [`exact_pair`]) α is the same bits.
fn scale_invariance<const N: usize, F: FuzzFloat>(
    rule: Rule,
    moments: &[TechniqueMoments<F>; N],
    costs: &[F; N],
    floor: F,
    alpha: &Mixture<N, F>,
    f_scale: u8,
) {
    let k = F::scale_exponent(f_scale);
    if k == 0 {
        return;
    }
    let scaled = moments.map(|m| TechniqueMoments {
        mu_eq: times_pow2(m.mu_eq, k),
        sigma_eq: times_pow2(m.sigma_eq, k),
        m_eq: times_pow2(m.m_eq, k),
        mu: times_pow2(m.mu, k),
        second_moment: times_pow2(m.second_moment, 2 * k),
        variance: times_pow2(m.variance, 2 * k),
    });
    let result = allocate_checked(rule, &scaled, costs, floor);
    let relative = relative_costs(costs);
    if !all_exact(rule, (moments, &relative), (&scaled, &relative)) {
        return;
    }
    if rule == Rule::MEqEfficient && moments.iter().any(|m| m.m_eq.is_infinite()) {
        // Divided by an infinite max M_eq, the finite ones all become 0 either way.
        return;
    }
    assert_eq!(
        bits(result),
        Ok(alpha.as_array().map(F::to_bits64)),
        "{rule:?}: scaling f by 2^{k} changed α from {:?} to {:?}",
        alpha.as_array(),
        result.map(|m| *m.as_array())
    );
}

/// Costs are in any unit: scaling every cost by `4^j` leaves α unchanged, bit
/// for bit whenever every scaled cost is exact (both normal): `allocate`
/// divides the costs by the largest first, so it sees the same ratios.
fn unit_invariance<const N: usize, F: FuzzFloat>(
    rule: Rule,
    moments: &[TechniqueMoments<F>; N],
    costs: &[F; N],
    floor: F,
    alpha: &Mixture<N, F>,
    cost_scale: u8,
) {
    let j = F::scale_exponent(cost_scale);
    if j == 0 {
        return;
    }
    let scaled = costs.map(|c| times_pow2(c, 2 * j));
    let result = allocate_checked(rule, moments, &scaled, floor);
    let normal = |x: F| x.is_finite() && x.abs() > F::MIN_POSITIVE;
    if !costs.iter().zip(&scaled).all(|(&a, &b)| normal(a) && normal(b)) {
        return;
    }
    assert_eq!(
        bits(result),
        Ok(alpha.as_array().map(F::to_bits64)),
        "{rule:?}: scaling costs by 4^{j} changed α from {:?} to {:?}",
        alpha.as_array(),
        result.map(|m| *m.as_array())
    );
}

/// Swapping two techniques swaps their α (within a few ulps: sums are taken in
/// a different order). Not for MEqEfficient, whose capped iteration may stop
/// at a different iterate.
fn permutation<const N: usize, F: FuzzFloat>(
    rule: Rule,
    moments: &[TechniqueMoments<F>; N],
    costs: &[F; N],
    floor: F,
    alpha: &Mixture<N, F>,
    swap: u8,
) {
    let (i, j) = (usize::from(swap) % N, usize::from(swap / 8) % N);
    if i == j || rule == Rule::MEqEfficient {
        return;
    }
    let (mut m2, mut c2) = (*moments, *costs);
    m2.swap(i, j);
    c2.swap(i, j);
    let swapped = allocate_checked(rule, &m2, &c2, floor).expect("the swapped input is as valid");
    let mut back = *swapped.as_array();
    back.swap(i, j);
    let diff = check::max_abs_diff(&back, alpha.as_array());
    assert!(
        diff <= oracle::simplex_tolerance::<F>(N),
        "{rule:?}: swapping {i} and {j} changed α by {diff:e}: {:?} vs {:?}",
        alpha.as_array(),
        back
    );
}

/// `optimal_step` on arbitrary gradients (the moments' second moments), `μ`
/// and costs, from equal weights and from the shares of the M_eq weights:
/// deterministic, and either a valid mixture or one of its documented errors
/// in their order (floor, costs, gradient, `μ`), or `NoInformation`, which
/// the documentation gives "when every gradient term is zero". It may also
/// come from the step itself when every weight above the floor,
/// `ŵ_i = (α_i − floor) / (1 − N floor)` (1 when the spare mass is 0), is so
/// small that `ŵ_i / 16` (the smallest factor, the clipped ratio `1/4`
/// squared) is zero; otherwise the step has a positive weight to normalise.
/// `NoInformation` for any other input, such as a finite gradient with a
/// `μ²` that overflows, is a failure.
pub fn optimal_step_checked<const N: usize, F: FuzzFloat>(
    moments: &[TechniqueMoments<F>; N],
    costs: &[F; N],
    floor: F,
) {
    let gradient: [F; N] = core::array::from_fn(|i| moments[i].second_moment);
    let mu = moments.first().map_or(F::ZERO, |m| m.mu);
    let shares = Mixture::from_weights(core::array::from_fn(|i| moments[i].m_eq)).unwrap_or(Mixture::equal());
    for start in [Mixture::<N, F>::equal(), shares] {
        let result = optimal_step(&start, &gradient, mu, costs, floor);
        let again = optimal_step(&start, &gradient, mu, costs, floor);
        assert_eq!(bits(result), bits(again), "optimal_step is not deterministic");
        let expected = if !oracle::floor_valid(N, floor) {
            Some(Error::InvalidFloor)
        } else if let Some(technique) = costs.iter().position(|c| !(c.is_finite() && *c > F::ZERO)) {
            Some(Error::InvalidCost { technique })
        } else if let Some(technique) = gradient.iter().position(|g| !(g.is_finite() && *g >= F::ZERO)) {
            Some(Error::InvalidMoments { technique })
        } else if !mu.is_finite() {
            Some(Error::InvalidMoments { technique: 0 })
        } else {
            None
        };
        let what = || {
            format!(
                "optimal_step({:?}, {gradient:?}, {mu:e}, {costs:?}, {floor:e})",
                start.as_array()
            )
        };
        match (result, expected) {
            (Ok(m), None) => oracle::mixture(&m, floor),
            (Err(Error::NoInformation), None) => {
                let no_gradient = gradient.iter().all(|&g| g == F::ZERO);
                let spare = F::ONE - F::from_usize(N) * floor;
                let sixteenth = lit::<F>(1.0 / 16.0);
                let no_weight = start.as_array().iter().all(|&a| {
                    let above = if spare > F::ZERO {
                        ((a - floor) / spare).max(F::ZERO)
                    } else {
                        F::ONE
                    };
                    above * sixteenth == F::ZERO
                });
                assert!(
                    no_gradient || no_weight,
                    "{}: NoInformation though a gradient term is positive",
                    what()
                );
            }
            (got, want) => assert_eq!(got.err(), want, "{}", what()),
        }
    }
}
