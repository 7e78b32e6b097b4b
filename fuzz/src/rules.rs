//! Target `rules`: the pure function [`allocate`] under every rule, on
//! arbitrary moments, costs and floors.
//!
//! Input: technique count byte, floor ([`input::frac`]), N costs
//! ([`input::pos`]), N × 6 moments (`mu_eq`, `mu` as [`input::val`], the other
//! four as [`input::pos`]; each code reaches zeros, infinities, NaN, subnormals
//! and huge values), then a byte `k` (moments are also tried scaled by `2^(k−128)`
//! as `f` would scale them), a byte `j` (costs scaled by `4^(j−128)`), and a
//! byte for a pair of techniques to swap.

use crate::check;
use crate::input::{self, first, Encoder};
use arbitrary::{Arbitrary, Result, Unstructured};
use misalloc::{allocate, optimal_step, Error, Mixture, Rule, TechniqueMoments};

/// A whole `rules` input.
#[derive(Clone, Debug, PartialEq)]
pub struct RulesInput {
    /// The technique count.
    pub n: usize,
    /// The floor.
    pub floor: f64,
    /// Costs (first N used).
    pub costs: [f64; 8],
    /// Moments (first N used).
    pub moments: [TechniqueMoments; 8],
    /// `f` scaled by `2^(f_scale − 128)` for the scale-invariance check.
    pub f_scale: u8,
    /// Costs scaled by `4^(cost_scale − 128)` for the unit-invariance check.
    pub cost_scale: u8,
    /// Techniques `swap % N` and `(swap / 8) % N` are swapped for the
    /// permutation check.
    pub swap: u8,
}

impl<'a> Arbitrary<'a> for RulesInput {
    fn arbitrary(u: &mut Unstructured<'a>) -> Result<Self> {
        let n = input::technique_count(u)?;
        let floor = input::frac(u, n)?;
        let costs = input::array8(u, n, input::pos)?;
        let mut moments = [TechniqueMoments::default(); 8];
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

impl RulesInput {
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
pub fn run(input: &RulesInput) {
    match input.n {
        1 => run_n::<1>(input),
        2 => run_n::<2>(input),
        3 => run_n::<3>(input),
        _ => run_n::<8>(input),
    }
}

fn run_n<const N: usize>(input: &RulesInput) {
    let moments: [TechniqueMoments; N] = core::array::from_fn(|i| input.moments[i]);
    let costs: [f64; N] = first(&input.costs);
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
pub fn documented_weight(rule: Rule, m: &TechniqueMoments, c: f64) -> Option<f64> {
    let non_negative = |x: f64| (x >= 0.0).then_some(x);
    let reciprocal = |x: f64| if x == 0.0 { f64::INFINITY } else { 1.0 / (c * x) };
    Some(match rule {
        Rule::Equal => 1.0,
        Rule::InverseVariance => reciprocal(non_negative(m.variance)?),
        Rule::SigmaEq => non_negative(m.sigma_eq)? / c.sqrt(),
        Rule::MEq | Rule::MEqEfficient => non_negative(m.m_eq)? / c.sqrt(),
        Rule::InverseSecondMoment => reciprocal(non_negative(m.second_moment)?),
        // Not a function of moments; `allocate_checked` expects RequiresSamples.
        Rule::Optimal => 1.0,
    })
}

/// Costs divided by the largest, as `allocate` documents (a ratio that
/// underflows is kept at the smallest subnormal).
pub fn relative_costs<const N: usize>(costs: &[f64; N]) -> [f64; N] {
    let max = costs.iter().fold(0.0_f64, |m, &c| m.max(c));
    costs.map(|c| (c / max).max(f64::from_bits(1)))
}

/// `w / Σ w` with infinite weights sharing all the mass (the documented
/// normalisation), `None` if every weight is zero.
pub fn documented_shares<const N: usize>(w: &[f64; N]) -> Option<[f64; N]> {
    let infinite = w.iter().filter(|x| x.is_infinite()).count();
    if infinite > 0 {
        return Some(w.map(|x| if x.is_infinite() { 1.0 / infinite as f64 } else { 0.0 }));
    }
    let max = w.iter().fold(0.0_f64, |m, &x| m.max(x));
    if max <= 0.0 {
        return None;
    }
    let total: f64 = w.iter().map(|x| x / max).sum();
    Some(w.map(|x| x / max / total))
}

/// [`allocate`] against its documentation: the error is the documented one
/// (floor, then first bad cost, then first bad moment, then `NoInformation`
/// when every weight is zero); an `Ok` α is on the simplex, at least the floor,
/// the same bits when called again, and for the closed-form rules within a few
/// ulps of `floor + (1 − N floor) · w / Σ w`.
pub fn allocate_checked<const N: usize>(
    rule: Rule,
    moments: &[TechniqueMoments; N],
    costs: &[f64; N],
    floor: f64,
) -> core::result::Result<Mixture<N>, Error> {
    let result = allocate(rule, moments, costs, floor);
    let again = allocate(rule, moments, costs, floor);
    assert_eq!(
        result.map(|m| m.as_array().map(f64::to_bits)),
        again.map(|m| m.as_array().map(f64::to_bits)),
        "allocate is not deterministic"
    );
    let what = || format!("allocate({rule:?}, {moments:?}, {costs:?}, {floor:e})");
    // The documented errors, in order.
    let expected_error = if !check::floor_valid(N, floor) {
        Some(Error::InvalidFloor)
    } else if let Some(technique) = costs.iter().position(|c| !(c.is_finite() && *c > 0.0)) {
        Some(Error::InvalidCost { technique })
    } else if rule == Rule::Optimal {
        Some(Error::RequiresSamples)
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
    let weights: [f64; N] = core::array::from_fn(|i| documented_weight(rule, &moments[i], relative[i]).expect("valid"));
    let shares = documented_shares(&weights);
    match (result, shares) {
        (Err(e), None) => assert_eq!(e, Error::NoInformation, "{}", what()),
        (Err(e), Some(s)) => panic!("{}: {e:?} though the weights {weights:?} give {s:?}", what()),
        (Ok(m), None) => panic!("{}: {:?} though every weight is zero", what(), m.as_array()),
        (Ok(m), Some(s)) => {
            check::mixture(&m, floor);
            let spare = 1.0 - N as f64 * floor;
            // MEqEfficient with an infinite M_eq stops at its start, the M_eq/√c
            // shares; otherwise it iterates on M_eq / max M_eq, where a weight
            // M_eq/√c that overflowed at the start plays no role.
            let infinite_m_eq = moments.iter().any(|m| m.m_eq.is_infinite());
            if rule != Rule::MEqEfficient || infinite_m_eq {
                for (i, (&a, &share)) in m.as_array().iter().zip(&s).enumerate() {
                    let want = floor + spare * share;
                    assert!(
                        (a - want).abs() <= check::simplex_tolerance(N),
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
fn equal_costs<const N: usize>(rule: Rule, moments: &[TechniqueMoments; N], costs: &[f64; N], floor: f64) {
    let c = costs[0];
    if !(c.is_finite() && c > 0.0) {
        return;
    }
    let bits = |r: core::result::Result<Mixture<N>, Error>| r.map(|m| m.as_array().map(f64::to_bits));
    let equal = allocate_checked(rule, moments, &[c; N], floor);
    let unit = allocate_checked(rule, moments, &[1.0; N], floor);
    assert_eq!(
        bits(equal),
        bits(unit),
        "{rule:?}: costs all {c:e} give {:?}, unit costs {:?} (moments {moments:?})",
        equal.map(|m| *m.as_array()),
        unit.map(|m| *m.as_array())
    );
}

/// `2^k` as an exact float, for `|k| ≤ 1000`.
fn pow2(k: i32) -> f64 {
    f64::from_bits(((1023 + k) as u64) << 52)
}

/// `a` and its scaled version `b` are both zero, both infinite or both normal:
/// the scaling by a power of two was exact (no underflow, overflow or
/// subnormal on the way).
///
/// "Normal" here means finite and strictly above `MIN_POSITIVE` in magnitude:
/// a result that rounds to exactly `MIN_POSITIVE` may have been rounded at
/// subnormal precision.
fn exact_pair(a: f64, b: f64) -> bool {
    let normal = |x: f64| x.is_finite() && x.abs() > f64::MIN_POSITIVE;
    (a == 0.0 && b == 0.0) || (a.is_infinite() && b.is_infinite()) || (normal(a) && normal(b))
}

/// The quantities the closed-form rules compute from one technique, to check
/// that a scaling of the input scaled every one of them exactly.
fn intermediates(rule: Rule, m: &TechniqueMoments, c: f64) -> [f64; 11] {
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
        documented_weight(rule, m, c).unwrap_or(f64::NAN),
    ]
}

fn all_exact<const N: usize>(
    rule: Rule,
    (m1, c1): (&[TechniqueMoments; N], &[f64; N]),
    (m2, c2): (&[TechniqueMoments; N], &[f64; N]),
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
fn scale_invariance<const N: usize>(
    rule: Rule,
    moments: &[TechniqueMoments; N],
    costs: &[f64; N],
    floor: f64,
    alpha: &Mixture<N>,
    f_scale: u8,
) {
    let k = i32::from(f_scale) - 128;
    if k == 0 {
        return;
    }
    let (s, s2) = (pow2(k), pow2(2 * k));
    let scaled = moments.map(|m| TechniqueMoments {
        mu_eq: m.mu_eq * s,
        sigma_eq: m.sigma_eq * s,
        m_eq: m.m_eq * s,
        mu: m.mu * s,
        second_moment: m.second_moment * s2,
        variance: m.variance * s2,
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
        result.map(|m| m.as_array().map(f64::to_bits)),
        Ok(alpha.as_array().map(f64::to_bits)),
        "{rule:?}: scaling f by 2^{k} changed α from {:?} to {:?}",
        alpha.as_array(),
        result.map(|m| *m.as_array())
    );
}

/// Costs are in any unit: scaling every cost by `4^j` leaves α unchanged, bit
/// for bit whenever every scaled cost is exact (both normal): `allocate`
/// divides the costs by the largest first, so it sees the same ratios.
fn unit_invariance<const N: usize>(
    rule: Rule,
    moments: &[TechniqueMoments; N],
    costs: &[f64; N],
    floor: f64,
    alpha: &Mixture<N>,
    cost_scale: u8,
) {
    let j = i32::from(cost_scale) - 128;
    if j == 0 {
        return;
    }
    let scaled = costs.map(|c| c * pow2(2 * j));
    let result = allocate_checked(rule, moments, &scaled, floor);
    let normal = |x: f64| x.is_finite() && x.abs() > f64::MIN_POSITIVE;
    if !costs.iter().zip(&scaled).all(|(&a, &b)| normal(a) && normal(b)) {
        return;
    }
    assert_eq!(
        result.map(|m| m.as_array().map(f64::to_bits)),
        Ok(alpha.as_array().map(f64::to_bits)),
        "{rule:?}: scaling costs by 4^{j} changed α from {:?} to {:?}",
        alpha.as_array(),
        result.map(|m| *m.as_array())
    );
}

/// Swapping two techniques swaps their α (within a few ulps: sums are taken in
/// a different order). Not for MEqEfficient, whose capped iteration may stop
/// at a different iterate.
fn permutation<const N: usize>(
    rule: Rule,
    moments: &[TechniqueMoments; N],
    costs: &[f64; N],
    floor: f64,
    alpha: &Mixture<N>,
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
        diff <= check::simplex_tolerance(N),
        "{rule:?}: swapping {i} and {j} changed α by {diff:e}: {:?} vs {:?}",
        alpha.as_array(),
        back
    );
}

/// `optimal_step` on arbitrary gradients (the moments' second moments), `μ`
/// and costs, from equal weights and from the shares of the M_eq weights:
/// deterministic, and either a valid mixture or one of its documented errors
/// in their order (floor, costs, gradient, `μ`, else `NoInformation`).
pub fn optimal_step_checked<const N: usize>(moments: &[TechniqueMoments; N], costs: &[f64; N], floor: f64) {
    let gradient: [f64; N] = core::array::from_fn(|i| moments[i].second_moment);
    let mu = moments.first().map_or(0.0, |m| m.mu);
    let shares = Mixture::from_weights(core::array::from_fn(|i| moments[i].m_eq)).unwrap_or(Mixture::equal());
    for start in [Mixture::<N>::equal(), shares] {
        let result = optimal_step(&start, &gradient, mu, costs, floor);
        let again = optimal_step(&start, &gradient, mu, costs, floor);
        assert_eq!(
            result.map(|m| m.as_array().map(f64::to_bits)),
            again.map(|m| m.as_array().map(f64::to_bits)),
            "optimal_step is not deterministic"
        );
        let expected = if !check::floor_valid(N, floor) {
            Some(Error::InvalidFloor)
        } else if let Some(technique) = costs.iter().position(|c| !(c.is_finite() && *c > 0.0)) {
            Some(Error::InvalidCost { technique })
        } else if let Some(technique) = gradient.iter().position(|g| !(g.is_finite() && *g >= 0.0)) {
            Some(Error::InvalidMoments { technique })
        } else if !mu.is_finite() {
            Some(Error::InvalidMoments { technique: 0 })
        } else {
            None
        };
        match (result, expected) {
            (Ok(m), None) => check::mixture(&m, floor),
            (Err(Error::NoInformation), None) => {}
            (got, want) => assert_eq!(
                got.err(),
                want,
                "optimal_step({gradient:?}, {mu:e}, {costs:?}, {floor:e})"
            ),
        }
    }
}
