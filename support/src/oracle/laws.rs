//! Checked calls of the functions that take a [`Mixture`]: each calls the
//! public function and asserts its documented contract. Shared by the fuzz
//! targets and the property tests.
//!
//! Quotas and counts are compared in `f64` ([`OracleFloat::to_f64`] is exact), so
//! that an `f32` count above `2^24` is not rounded by the check itself; the
//! tolerances are the crate's own rounding, in multiples of its `ε`.

use super::exact::within_one;
use super::fed_rng::FedRng;
use super::float::OracleFloat;
use super::state;
use misalloc::{cost_budget, sample_budget, select, select_rng, spent, Error, Mixture, TechniqueSequence};

/// [`select`]: returns a technique in range with `α_i > 0`, the one the
/// documented rule names (smallest `i` with `u < Σ_{k≤i} α_k`, summing only
/// positive weights in index order; `u < 0` and NaN act as 0; `u` at or above
/// the top returns the last technique with positive weight).
pub fn select_checked<const N: usize, F: OracleFloat>(m: &Mixture<N, F>, u: F) -> usize {
    let i = select(m, u);
    let a = m.as_array();
    assert!(i < N, "select({u:e}) = {i} out of range");
    assert!(a[i] > F::ZERO, "select({u:e}) = {i} with α = 0: {a:?}");
    let v = if u.is_nan() || u < F::ZERO { F::ZERO } else { u };
    let mut cumulative = F::ZERO;
    let mut expected = None;
    let mut last_positive = 0;
    for (k, &x) in a.iter().enumerate() {
        if x > F::ZERO {
            cumulative += x;
            last_positive = k;
            if expected.is_none() && v < cumulative {
                expected = Some(k);
            }
        }
    }
    assert_eq!(i, expected.unwrap_or(last_positive), "select({u:e}) on {a:?}");
    i
}

/// [`select_rng`]: draws exactly one `u64` and selects with the documented
/// `unit_interval` of it (the top 53 bits over `2^53` for `f64`, the top 24
/// over `2^24` for `f32`).
pub fn select_rng_checked<const N: usize, F: OracleFloat>(m: &Mixture<N, F>, words: &[u64]) -> usize {
    let mut rng = FedRng::new(words.to_vec());
    let i = select_rng(m, &mut rng);
    assert_eq!(rng.draws, 1, "select_rng drew {} words", rng.draws);
    let bits = words.first().copied().unwrap_or(0);
    let u = F::unit_interval(bits);
    assert!(u >= F::ZERO && u < F::ONE, "unit_interval({bits:#x}) = {u:e}");
    assert_eq!(u.to_bits64(), F::documented_unit(bits).to_bits64());
    assert_eq!(i, select_checked(m, u));
    i
}

/// [`sample_budget`]: `Σ N_i = B` exactly; with no minimum (or one the budget
/// cannot give) `|N_i − α_i B| < 1` (so `α_i = 0` gets 0); with a minimum the
/// budget allows, every `N_i` is at least it, and the counts are those without
/// a minimum when every quota is at least the minimum.
pub fn sample_budget_checked<const N: usize, F: OracleFloat>(m: &Mixture<N, F>, budget: u32, min: u32) -> [u32; N] {
    let counts = sample_budget(m, budget, min);
    let a = m.as_array();
    let total = |c: &[u32; N]| c.iter().map(|&n| u64::from(n)).sum::<u64>();
    assert_eq!(
        total(&counts),
        u64::from(budget),
        "sample_budget({budget}, {min}) = {counts:?} on {a:?}"
    );
    let b = f64::from(budget);
    // The crate apportions the quotas q_i = α_i B / Σα exactly; Σα is within
    // the simplex tolerance of 1, so q_i is within 4Nε·B of α_i B (computed
    // here in f64: one rounding, none for f32 inputs).
    let tol = state::simplex_tolerance::<F>(N) * b;
    let plain = sample_budget(m, budget, 0);
    assert_eq!(
        total(&plain),
        u64::from(budget),
        "sample_budget({budget}, 0) = {plain:?} on {a:?}"
    );
    // Largest remainder leaves every count within (N − 1)/N of its quota (plus
    // 2⁻⁶⁴ for the remainders compared by their first 64 bits): a technique
    // rounded down has a remainder no larger than the k rounded up, which sum
    // with it to at most k; one rounded up, no smaller than the others. So
    // when tol < 1/(2N) the count is within one of α_i B itself, exactly (in
    // f64 for every budget; in f32 for budgets below about 2²³/(4N²)).
    let exact = tol < 0.5 / N as f64;
    for (i, (&n, &x)) in plain.iter().zip(a).enumerate() {
        let quota = x.to_f64() * b;
        assert!(
            (f64::from(n) - quota).abs() < 1.0 + tol,
            "technique {i}: N = {n}, α B = {quota} (budget {budget}) on {a:?}"
        );
        if exact {
            assert!(
                within_one(u64::from(n), x.to_f64(), u64::from(budget)),
                "technique {i}: N = {n} is not within one of α B = {quota} (budget {budget}) on {a:?}"
            );
        }
        if x == F::ZERO {
            assert_eq!(n, 0, "technique {i} with α = 0 got samples: {plain:?} on {a:?}");
        }
    }
    let fits = u64::from(min) * N as u64 <= u64::from(budget);
    if min == 0 || !fits {
        assert_eq!(counts, plain, "the minimum must be ignored when it does not fit");
    } else {
        for (i, &n) in counts.iter().enumerate() {
            assert!(
                n >= min,
                "technique {i}: {n} below the minimum {min}: {counts:?} on {a:?}"
            );
        }
        // The crate raises a technique when its exact quota q_i is below the
        // minimum. α_i B ≥ min (1 + 4Nε) here, rounded once, puts q_i at or
        // above it: Σα is within (N + 2)ε of 1, which leaves (3N − 2)ε ≥ ε for
        // that rounding.
        let all_above = a
            .iter()
            .all(|&x| x.to_f64() * b >= f64::from(min) * (1.0 + state::simplex_tolerance::<F>(N)));
        if all_above {
            assert_eq!(
                counts, plain,
                "every quota is above the minimum: counts must not change"
            );
        }
    }
    counts
}

/// [`cost_budget`]: `InvalidBudget` exactly for a NaN, infinite or negative
/// budget, `InvalidCost` for the first bad cost; otherwise `Σ N_i c_i ≤ C`,
/// `N_i < α_i T + 1` (`T = C / Σ α_i c_i`) and `N_i > α_i T − 1` unless one
/// more sample of technique `i` does not fit (`Σ N_k c_k ≤ C` summed in index
/// order, the documented test). `BudgetTooLarge` only when some quota `α_i T`
/// is at least `2^32` (or NaN); a zero budget gives zero counts.
pub fn cost_budget_checked<const N: usize, F: OracleFloat>(
    m: &Mixture<N, F>,
    costs: &[F; N],
    budget: F,
) -> Result<[u32; N], Error> {
    let result = cost_budget(m, costs, budget);
    let a = m.as_array();
    if !(budget.is_finite() && budget >= F::ZERO) {
        assert_eq!(result, Err(Error::InvalidBudget), "budget {budget:e}");
        return result;
    }
    if let Some(technique) = costs.iter().position(|c| !(c.is_finite() && *c > F::ZERO)) {
        assert_eq!(result, Err(Error::InvalidCost { technique }), "costs {costs:?}");
        return result;
    }
    if budget == F::ZERO {
        // Nothing to spend: no sample, whatever the costs (Σ N_i c_i ≤ 0 forces N = 0).
        assert_eq!(result, Ok([0; N]), "zero budget, α {a:?}, costs {costs:?}");
        return result;
    }
    // The quotas as the crate forms them, in F and in the same order.
    let unit = a.iter().zip(costs).fold(F::ZERO, |s, (&x, &c)| s + x * c);
    let samples = budget / unit;
    let quota = |i: usize| a[i] * samples;
    // The crate's quotas are exact; these are rounded: the N products and the
    // N − 1 additions of the unit cost, the division and the product, (N + 2)u
    // relative, doubled for margin; up to half the smallest subnormal absolute
    // on each product α_k c_k that underflows, which is relative to the unit
    // cost; and half of it absolute on a quota that is itself subnormal.
    let relative = (N as f64 + 2.0) * F::eps() + N as f64 * F::MIN_SUBNORMAL.to_f64() / unit.to_f64();
    let tolerance = |q: f64| relative * q.abs() + F::subnormal_step();
    match result {
        Ok(counts) => {
            let used = spent(&counts, costs);
            assert!(used <= budget, "spent {used:e} > budget {budget:e}: {counts:?}");
            // spent() is the exact Σ N_i c_i rounded once to F (within ε_F/2 of
            // it); the index-order f64 sum of exact conversions here is within
            // (N + 1) ε_64 of that sum.
            let sum = counts
                .iter()
                .zip(costs)
                .fold(0.0, |s, (&n, c)| s + f64::from(n) * c.to_f64());
            let tol = ((N as f64 + 2.0) * f64::EPSILON + F::EPSILON.to_f64()) * sum;
            let used_wide = used.to_f64();
            assert!(
                (used_wide - sum).abs() <= tol,
                "spent() is not Σ N_i c_i: {used_wide:e}, index order {sum:e}"
            );
            for (i, &n) in counts.iter().enumerate() {
                let q = quota(i).to_f64();
                let tol = tolerance(q);
                // `n ± 1` is exact (n < 2^33), so these compare `n − q` with ±1
                // without rounding `q ± 1`: a tiny quota with one sample is in bound.
                let n = f64::from(n);
                assert!(
                    n - 1.0 < q + tol,
                    "technique {i}: N = {n} ≥ α T + 1 = {} ({counts:?}, α {a:?}, c {costs:?}, C {budget:e})",
                    q + 1.0
                );
                if n + 1.0 <= q - tol {
                    let mut more = counts;
                    more[i] += 1;
                    assert!(
                        spent(&more, costs) > budget,
                        "technique {i}: N = {n} ≤ α T − 1 = {} but one more fits ({counts:?}, α {a:?}, c {costs:?}, C {budget:e})",
                        q - 1.0
                    );
                }
            }
        }
        Err(Error::BudgetTooLarge) => {
            let big = (0..N).any(|i| {
                let q = quota(i);
                q.is_nan() || q.to_f64() + tolerance(q.to_f64()) >= 4_294_967_295.0
            });
            assert!(
                big,
                "BudgetTooLarge for quotas {:?} (α {a:?}, c {costs:?}, C {budget:e})",
                (0..N).map(quota).collect::<Vec<_>>()
            );
        }
        Err(e) => panic!("cost_budget: unexpected error {e:?} (α {a:?}, c {costs:?}, C {budget:e})"),
    }
    result
}

/// [`TechniqueSequence`]: never picks `α_i = 0`, and after every step `t`,
/// `|n_i(t) − α_i t| < 1` for every technique (plus the crate's rounding of
/// `α_i t` in its type, `4Nε·t`; `α_i t` is exact here in `f64` for `f32`).
pub fn sequence_checked<const N: usize, F: OracleFloat>(m: &Mixture<N, F>, steps: u32) {
    let a = m.as_array();
    let mut seq = TechniqueSequence::new(*m);
    assert_eq!(seq.steps(), 0);
    assert_eq!(seq.counts(), &[0; N]);
    assert!(seq.mixture() == m);
    let mut counts = [0u64; N];
    for t in 1..=u64::from(steps) {
        let mut twin = seq.clone();
        let i = seq.next_technique();
        if t <= 16 {
            assert_eq!(twin.next(), Some(i), "Iterator::next differs from next_technique");
        }
        assert!(i < N, "sequence chose {i}");
        assert!(a[i] > F::ZERO, "sequence chose technique {i} with α = 0: {a:?}");
        counts[i] += 1;
        assert_eq!(seq.counts(), &counts);
        assert_eq!(seq.steps(), t);
        let tf = t as f64;
        let tol = state::simplex_tolerance::<F>(N) * tf;
        for (k, (&n, &x)) in counts.iter().zip(a).enumerate() {
            let gap = n as f64 - x.to_f64() * tf;
            assert!(
                gap.abs() < 1.0 + tol,
                "step {t}: technique {k} chosen {n} times, α t = {} (gap {gap}) on {a:?}",
                x.to_f64() * tf
            );
        }
    }
    let mut restarted = seq;
    restarted.restart(*m);
    assert!(restarted == TechniqueSequence::new(*m));
}

/// [`Mixture::from_weights`]: `InvalidMixture` exactly for a NaN, infinite or
/// negative weight, or all zero; otherwise on the simplex, zero weights stay
/// zero, and `α_i ≈ w_i / Σ w` within a few ulps.
pub fn from_weights_checked<const N: usize, F: OracleFloat>(w: [F; N]) -> Result<Mixture<N, F>, Error> {
    let result = Mixture::from_weights(w);
    let invalid = w.iter().any(|x| !(x.is_finite() && *x >= F::ZERO)) || w.iter().all(|x| *x == F::ZERO);
    match result {
        Err(e) => {
            assert_eq!(e, Error::InvalidMixture);
            assert!(invalid, "from_weights({w:?}) refused valid weights");
        }
        Ok(m) => {
            assert!(
                !invalid,
                "from_weights({w:?}) accepted invalid weights: {:?}",
                m.as_array()
            );
            state::mixture(&m, F::ZERO);
            let max = w.iter().fold(F::ZERO, |m, &x| m.max(x));
            let scaled = w.map(|x| x / max);
            let total = scaled.iter().fold(F::ZERO, |s, &x| s + x);
            for (i, (&x, &s)) in m.as_array().iter().zip(&scaled).enumerate() {
                if w[i] == F::ZERO {
                    assert_eq!(x, F::ZERO, "zero weight {i} got mass: {:?}", m.as_array());
                }
                let want = s / total;
                assert!(
                    (x.to_f64() - want.to_f64()).abs() <= state::simplex_tolerance::<F>(N),
                    "α[{i}] = {x:e}, w/Σw = {want:e} for {w:?}"
                );
            }
        }
    }
    result
}

/// [`Mixture::with_floor`]: `InvalidFloor` exactly unless the floor is valid
/// ([`state::floor_valid`]); otherwise on the simplex, every weight at least the floor,
/// and equal to `floor + (1 − N floor) α_i` within a few ulps.
pub fn with_floor_checked<const N: usize, F: OracleFloat>(m: &Mixture<N, F>, floor: F) -> Result<Mixture<N, F>, Error> {
    let result = m.with_floor(floor);
    let valid = state::floor_valid(N, floor);
    match result {
        Err(e) => {
            assert_eq!(e, Error::InvalidFloor);
            assert!(!valid, "with_floor({floor:e}) refused a valid floor");
        }
        Ok(f) => {
            assert!(valid, "with_floor({floor:e}) accepted an invalid floor");
            state::mixture(&f, floor);
            let spare = F::ONE - F::from_usize(N) * floor;
            for (x, a) in f.as_array().iter().zip(m.as_array()) {
                let want = floor + spare * *a;
                assert!((x.to_f64() - want.to_f64()).abs() <= state::simplex_tolerance::<F>(N));
            }
        }
    }
    result
}
