//! Exact checks of the integer budgets and of the deterministic technique
//! sequence, in `f32` and in `f64`.
//!
//! Every claim is checked in exact arithmetic: each float converted exactly to
//! a rational (`f32` through `f64`, which is exact), never against a float
//! tolerance. Every property runs for both float types and for `N ∈ {1, 2, 3, 8}`.
//!
//! Cases follow `PROPTEST_CASES` (default 256). The RNG seed is fixed unless
//! `PROPTEST_RNG_SEED` is set, so a run is deterministic.

use misalloc::{cost_budget, sample_budget, spent, Error, Float, Mixture, TechniqueSequence};
use num_rational::BigRational;
use num_traits::{Signed, ToPrimitive, Zero};
use proptest::prelude::*;
use proptest::strategy::BoxedStrategy;
use proptest::test_runner::{FileFailurePersistence, RngSeed};

/// `ProptestConfig::default()` (which reads `PROPTEST_CASES` and the other
/// `PROPTEST_*` variables) with a fixed seed unless `PROPTEST_RNG_SEED` chose
/// one, and failures persisted in `proptest-regressions/suite/budget_exact.txt`
/// of the support crate unless persistence was disabled.
fn proptest_config() -> ProptestConfig {
    let default = ProptestConfig::default();
    let rng_seed = match default.rng_seed {
        RngSeed::Random => RngSeed::Fixed(0x6275_6467_6574_7321),
        chosen => chosen,
    };
    let failure_persistence = default.failure_persistence.as_ref().map(|_| {
        Box::new(FileFailurePersistence::Direct(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/proptest-regressions/suite/budget_exact.txt"
        ))) as Box<dyn proptest::test_runner::FailurePersistence>
    });
    ProptestConfig {
        rng_seed,
        failure_persistence,
        ..default
    }
}

// ---------------------------------------------------------------------------
// Exact values
// ---------------------------------------------------------------------------

/// What the tests need of a float type beyond [`Float`].
trait Exact: Float {
    /// The value as an `f64` (exact for both types).
    fn wide(self) -> f64;
    /// The neighbouring floats of a positive finite value: `(below, above)`.
    fn neighbours(self) -> (Self, Self);
    /// Non-negative finite weights for `Mixture::from_weights`.
    fn weight() -> BoxedStrategy<Self>;
    /// Positive finite costs.
    fn cost() -> BoxedStrategy<Self>;
}

impl Exact for f64 {
    fn wide(self) -> f64 {
        self
    }
    fn neighbours(self) -> (Self, Self) {
        (f64::from_bits(self.to_bits() - 1), f64::from_bits(self.to_bits() + 1))
    }
    fn weight() -> BoxedStrategy<Self> {
        prop_oneof![
            2 => Just(0.0),
            6 => 0.0..1.0f64,
            1 => Just(1.0),
            1 => (-300.0..300.0f64).prop_map(|e| 10f64.powf(e)),
            1 => (1u64..0x7ff0_0000_0000_0000).prop_map(f64::from_bits),
        ]
        .boxed()
    }
    fn cost() -> BoxedStrategy<Self> {
        prop_oneof![
            4 => 0.01..100.0f64,
            2 => Just(1.0),
            2 => (-12.0..12.0f64).prop_map(|e| 10f64.powf(e)),
            1 => (-300.0..300.0f64).prop_map(|e| 10f64.powf(e)),
            1 => (1u64..0x7ff0_0000_0000_0000).prop_map(f64::from_bits),
        ]
        .boxed()
    }
}

impl Exact for f32 {
    fn wide(self) -> f64 {
        f64::from(self)
    }
    fn neighbours(self) -> (Self, Self) {
        (f32::from_bits(self.to_bits() - 1), f32::from_bits(self.to_bits() + 1))
    }
    fn weight() -> BoxedStrategy<Self> {
        prop_oneof![
            2 => Just(0.0),
            6 => 0.0..1.0f32,
            1 => Just(1.0),
            1 => (-40.0..38.0f32).prop_map(|e| 10f32.powf(e)),
            1 => (1u32..0x7f80_0000).prop_map(f32::from_bits),
        ]
        .prop_filter("finite", |w| w.is_finite())
        .boxed()
    }
    fn cost() -> BoxedStrategy<Self> {
        prop_oneof![
            4 => 0.01..100.0f32,
            2 => Just(1.0),
            2 => (-12.0..12.0f32).prop_map(|e| 10f32.powf(e)),
            1 => (-40.0..38.0f32).prop_map(|e| 10f32.powf(e)),
            1 => (1u32..0x7f80_0000).prop_map(f32::from_bits),
        ]
        .prop_filter("finite and positive", |c| c.is_finite() && *c > 0.0)
        .boxed()
    }
}

/// A float as an exact rational.
fn rat<F: Exact>(x: F) -> BigRational {
    BigRational::from_float(x.wide()).expect("a finite float")
}

fn int(n: u64) -> BigRational {
    BigRational::from_integer(n.into())
}

fn sum(values: impl IntoIterator<Item = BigRational>) -> BigRational {
    values.into_iter().fold(BigRational::zero(), |s, x| s + x)
}

/// `|n − q| < 1`, exactly.
fn within_one(n: u64, q: &BigRational) -> bool {
    let d = int(n) - q;
    d < int(1) && d > -int(1)
}

/// `⌊2^64 · frac⌋`: the key by which the budgets rank fractional remainders.
fn key(frac: &BigRational) -> u64 {
    (frac * int(1 << 32) * int(1 << 32))
        .floor()
        .to_integer()
        .to_u64()
        .expect("frac < 1")
}

// ---------------------------------------------------------------------------
// Generators
// ---------------------------------------------------------------------------

/// A mixture from weights of every magnitude (zeros included), possibly floored.
fn mixture<const N: usize, F: Exact>() -> impl Strategy<Value = Mixture<N, F>> {
    (
        proptest::array::uniform::<_, N>(F::weight()),
        0..N,
        prop::option::weighted(0.3, 0.0..=1.0f64),
    )
        .prop_map(|(mut w, keep, floor)| {
            if w.iter().all(|w| *w == F::ZERO) {
                w[keep] = F::ONE;
            }
            let m = Mixture::from_weights(w).expect("non-negative finite weights, not all zero");
            floor.map_or(m, |x| m.with_floor(F::from_f64(x / N as f64)).unwrap_or(m))
        })
}

/// Sample budgets from 0 to `u32::MAX`, with weight on the large ones.
fn sample_budget_value() -> impl Strategy<Value = u32> {
    prop_oneof![
        2 => 0u32..20,
        1 => 0u32..10_000,
        3 => any::<u32>(),
        2 => (24u32..32, -3i64..=3).prop_map(|(e, d)| ((1i64 << e) + d) as u32),
        1 => (u32::MAX - 100)..=u32::MAX,
    ]
}

fn minimum() -> impl Strategy<Value = u32> {
    prop_oneof![
        Just(0),
        1u32..5,
        0u32..1000,
        any::<u32>(),
        Just(u32::MAX / 8),
        Just(u32::MAX / 3)
    ]
}

fn costs<const N: usize, F: Exact>() -> impl Strategy<Value = [F; N]> {
    proptest::array::uniform::<_, N>(F::cost())
}

/// Cost budgets as a number of mixture samples times the unit cost (rounded
/// to `F`), so that both sides of the `u32` limit are reached, or arbitrary.
fn cost_case<const N: usize, F: Exact>() -> impl Strategy<Value = (Mixture<N, F>, [F; N], F)> {
    let samples = prop_oneof![
        1 => Just(0.0),
        2 => 0.0..20.0f64,
        3 => (0.0..11.0f64).prop_map(|e| 10f64.powf(e)),
        1 => 4_294_967_000.0..4_294_967_296.0f64,
        1 => Just(4_294_967_295.0),
        1 => (-1e-6..1e-6f64).prop_map(|d| 4_294_967_296.0 * (1.0 + d)),
    ];
    let arbitrary = prop_oneof![F::cost(), Just(F::ZERO)];
    (mixture::<N, F>(), costs::<N, F>(), samples, arbitrary, 0..4u8).prop_map(|(m, c, t, any, pick)| {
        let unit: f64 = m.as_array().iter().zip(&c).map(|(a, c)| a.wide() * c.wide()).sum();
        let budget = if pick == 0 { any } else { F::from_f64(t * unit) };
        let budget = if budget.is_finite() { budget } else { F::MAX };
        (m, c, budget)
    })
}

// ---------------------------------------------------------------------------
// sample_budget
// ---------------------------------------------------------------------------

/// The documented apportionment, in exact arithmetic: `⌊q_i⌋` for every
/// active technique, `q_i = α_i · total / Σ_active α`, then one more sample to
/// each of the `total − Σ ⌊q_i⌋` largest non-zero remainders, ranked by
/// `⌊2^64 · (q_i − ⌊q_i⌋)⌋`, ties to the lower index.
fn apportion(alpha: &[BigRational], active: &[bool], total: u64) -> Vec<u64> {
    let mass = sum(alpha.iter().zip(active).filter(|(_, on)| **on).map(|(a, _)| a.clone()));
    let mut counts = vec![0u64; alpha.len()];
    let mut keys: Vec<Option<u64>> = vec![None; alpha.len()];
    for i in 0..alpha.len() {
        if active[i] {
            let q = &alpha[i] * int(total) / &mass;
            let whole = q.floor();
            counts[i] = whole.to_integer().to_u64().unwrap();
            let frac = q - whole;
            if !frac.is_zero() {
                keys[i] = Some(key(&frac));
            }
        }
    }
    let deficit = total - counts.iter().sum::<u64>();
    for _ in 0..deficit {
        let mut best: Option<usize> = None;
        for (i, k) in keys.iter().enumerate() {
            if let Some(k) = k {
                if best.is_none_or(|b| keys[b].unwrap() < *k) {
                    best = Some(i);
                }
            }
        }
        let i = best.expect("a deficit has a non-zero remainder to take it");
        counts[i] += 1;
        keys[i] = None;
    }
    counts
}

/// The techniques raised to the minimum, in exact arithmetic: rounds in which
/// every free technique whose quota `α_i · left / Σ_free α` is below the
/// minimum is raised, until a round raises none.
fn raised(alpha: &[BigRational], budget: u64, minimum: u64) -> Vec<bool> {
    let n = alpha.len();
    let mut free = vec![true; n];
    for _ in 0..n {
        let mass = sum(alpha.iter().zip(&free).filter(|(_, f)| **f).map(|(a, _)| a.clone()));
        let left = budget - minimum * free.iter().filter(|f| !**f).count() as u64;
        let below: Vec<usize> = (0..n)
            .filter(|&i| free[i] && &alpha[i] * int(left) / &mass < int(minimum))
            .collect();
        if below.is_empty() {
            break;
        }
        for i in below {
            free[i] = false;
        }
    }
    free.iter().map(|f| !f).collect()
}

fn check_sample_budget<const N: usize, F: Exact>(
    m: &Mixture<N, F>,
    budget: u32,
    minimum: u32,
) -> Result<(), TestCaseError> {
    let alpha: Vec<BigRational> = m.as_array().iter().map(|&a| rat(a)).collect();
    let mass = sum(alpha.iter().cloned());
    let b = u64::from(budget);
    let counts = sample_budget(m, budget, minimum);
    let plain = sample_budget(m, budget, 0);
    let total = |c: &[u32; N]| c.iter().map(|&n| u64::from(n)).sum::<u64>();
    prop_assert_eq!(total(&plain), b, "{:?}", plain);
    prop_assert_eq!(total(&counts), b, "{:?}", counts);
    // |N_i − α_i B / Σα| < 1, exactly; α_i = 0 gets nothing.
    for i in 0..N {
        let q = &alpha[i] * int(b) / &mass;
        prop_assert!(
            within_one(u64::from(plain[i]), &q),
            "technique {i}: {} samples for quota {q} (B {budget}, α {:?})",
            plain[i],
            m.as_array()
        );
        if alpha[i].is_zero() {
            prop_assert_eq!(plain[i], 0);
        }
    }
    let plain_reference = apportion(&alpha, &[true; N], b);
    prop_assert_eq!(
        plain.map(u64::from).to_vec(),
        plain_reference,
        "plain counts differ from the reference"
    );

    let fits = u64::from(minimum) * N as u64 <= b;
    if minimum == 0 || !fits {
        prop_assert_eq!(counts, plain, "a minimum the budget cannot give is ignored");
        return Ok(());
    }
    let up = raised(&alpha, b, u64::from(minimum));
    let left = b - u64::from(minimum) * up.iter().filter(|r| **r).count() as u64;
    let free: Vec<bool> = up.iter().map(|r| !r).collect();
    let free_mass = sum(alpha.iter().zip(&free).filter(|(_, f)| **f).map(|(a, _)| a.clone()));
    for i in 0..N {
        prop_assert!(counts[i] >= minimum, "{counts:?} below the minimum {minimum}");
        if up[i] {
            prop_assert_eq!(counts[i], minimum, "a raised technique gets the minimum exactly");
        } else {
            let q = &alpha[i] * int(left) / &free_mass;
            prop_assert!(
                within_one(u64::from(counts[i]), &q),
                "technique {i}: {} samples for renormalised quota {q} ({counts:?}, B {budget}, min {minimum})",
                counts[i]
            );
        }
    }
    let mut reference = apportion(&alpha, &free, left);
    for i in 0..N {
        if up[i] {
            reference[i] = u64::from(minimum);
        }
    }
    prop_assert_eq!(
        counts.map(u64::from).to_vec(),
        reference,
        "counts differ from the reference"
    );
    // Every quota at least the minimum: the minimum changes nothing.
    if alpha.iter().all(|a| a * int(b) / &mass >= int(u64::from(minimum))) {
        prop_assert_eq!(counts, plain);
    }
    Ok(())
}

/// The reported case: `[2^31, 2^31]` for `u32::MAX` in `f32`.
#[test]
fn f32_sample_budget_sums_to_budgets_above_2_pow_24() {
    let m = Mixture::<2, f32>::equal();
    assert_eq!(sample_budget(&m, u32::MAX, 0), [2_147_483_648, 2_147_483_647]);
    for budget in [1 << 24, (1 << 24) + 1, (1 << 25) + 3, 1 << 31, u32::MAX - 1, u32::MAX] {
        check_sample_budget(&m, budget, 0).unwrap();
        check_sample_budget(&Mixture::<3, f32>::equal(), budget, 0).unwrap();
        check_sample_budget(&Mixture::<3, f32>::from_weights([0.5, 0.3, 0.2]).unwrap(), budget, 0).unwrap();
        check_sample_budget(&Mixture::<3, f32>::from_weights([0.5, 0.3, 0.2]).unwrap(), budget, 7).unwrap();
        check_sample_budget(&Mixture::<3, f64>::from_weights([0.5, 0.3, 0.2]).unwrap(), budget, 0).unwrap();
    }
}

/// The quota is `α_i B / Σα`: with `Σα ≠ 1` a quota `α_i B` on an integer
/// is not the quota, and the raise decision is exact at the boundary.
#[test]
fn sample_budget_quota_is_renormalised_and_exact() {
    // f32 thirds sum to just above 1 (3 · fl(1/3) rounds up): exact quotas B/3.
    let m = Mixture::<3, f32>::equal();
    assert_eq!(sample_budget(&m, 3 * 1_000_000_001, 0), [1_000_000_001; 3]);
    check_sample_budget(&m, 3 * 1_000_000_001, 1_000_000_001).unwrap();
    // Quotas exactly at the minimum are not raised.
    let m = Mixture::<2, f64>::from_weights([1.0, 3.0]).unwrap();
    assert_eq!(sample_budget(&m, 8, 2), [2, 6]);
    assert_eq!(sample_budget(&m, 7, 2), [2, 5]);
    check_sample_budget(&m, 7, 2).unwrap();
}

// ---------------------------------------------------------------------------
// cost_budget and spent
// ---------------------------------------------------------------------------

/// `spent` is the exact `Σ N_i c_i` rounded to the nearest float.
fn check_spent<const N: usize, F: Exact>(counts: &[u32; N], costs: &[F; N]) -> Result<(), TestCaseError> {
    let exact = sum(counts.iter().zip(costs).map(|(&n, &c)| int(u64::from(n)) * rat(c)));
    let got = spent(counts, costs);
    if exact.is_zero() {
        prop_assert!(got == F::ZERO, "spent {got:?} for a zero sum");
        return Ok(());
    }
    if !got.is_finite() {
        // Only a sum beyond the largest float rounds to infinity.
        prop_assert!(exact > rat(F::MAX), "spent is {got:?} for {exact}");
        return Ok(());
    }
    let (below, above) = got.neighbours();
    let error = (rat(got) - &exact).abs();
    prop_assert!(
        error <= (rat(below) - &exact).abs(),
        "{got:?} is not the nearest float to {exact}"
    );
    if above.is_finite() {
        prop_assert!(
            error <= (rat(above) - &exact).abs(),
            "{got:?} is not the nearest float to {exact}"
        );
    }
    Ok(())
}

/// `cost_budget`: with `T = C / Σ α_k c_k` (exact), `Σ N_i c_i ≤ C` exactly,
/// `|N_i − α_i T| < 1` for every technique, a count below its quota could not
/// take one more sample within the budget (or is `u32::MAX`), and
/// `BudgetTooLarge` exactly when some quota is at least `2^32`.
fn check_cost_budget<const N: usize, F: Exact>(
    m: &Mixture<N, F>,
    costs: &[F; N],
    budget: F,
) -> Result<(), TestCaseError> {
    let alpha: Vec<BigRational> = m.as_array().iter().map(|&a| rat(a)).collect();
    let c: Vec<BigRational> = costs.iter().map(|&c| rat(c)).collect();
    let cap = rat(budget);
    let unit = sum(alpha.iter().zip(&c).map(|(a, c)| a * c));
    let quota: Vec<BigRational> = alpha.iter().map(|a| a * &cap / &unit).collect();
    let limit = int(1 << 32);
    match cost_budget(m, costs, budget) {
        Ok(counts) => {
            let used = sum(counts.iter().zip(&c).map(|(&n, c)| int(u64::from(n)) * c));
            prop_assert!(used <= cap, "{counts:?} spends {used} > {cap}");
            for i in 0..N {
                prop_assert!(
                    within_one(u64::from(counts[i]), &quota[i]),
                    "technique {i}: {counts:?} for quotas {:?}",
                    quota.iter().map(|q| q.to_f64()).collect::<Vec<_>>()
                );
                if int(u64::from(counts[i])) < quota[i] && counts[i] < u32::MAX {
                    prop_assert!(
                        &used + &c[i] > cap,
                        "technique {i}: {counts:?} below quota {}, yet one more fits",
                        quota[i].to_f64().unwrap()
                    );
                }
            }
            prop_assert!(spent(&counts, costs) <= budget, "spent() above the budget");
            check_spent(&counts, costs)?;
        }
        Err(e) => {
            prop_assert_eq!(e, Error::BudgetTooLarge);
            prop_assert!(
                quota.iter().any(|q| *q >= limit),
                "refused quotas {:?}",
                quota.iter().map(|q| q.to_f64()).collect::<Vec<_>>()
            );
        }
    }
    Ok(())
}

/// The reported case: every count fits, yet `f32` gave `BudgetTooLarge`.
#[test]
fn f32_cost_budget_fits_when_every_count_fits() {
    let m = Mixture::<4, f32>::from_weights([0.2813532, 2.8663532e-9, 0.4185263, 0.30012044]).unwrap();
    let costs = [124.26991, 10.681468, 1.0, 8.032377];
    let budget = 4.9761546e9;
    let counts = cost_budget(&m, &costs, budget).expect("every count fits a u32");
    check_cost_budget(&m, &costs, budget).unwrap();
    assert!(counts.iter().all(|&n| n < u32::MAX));
}

/// A budget the floors spend exactly is spent exactly, in both types.
#[test]
fn cost_budget_spends_an_exact_budget_exactly() {
    let m = Mixture::<2, f32>::from_weights([0.5, 0.5]).unwrap();
    assert_eq!(cost_budget(&m, &[1.0, 3.0], 100.0), Ok([25, 25]));
    assert_eq!(cost_budget(&m, &[1.0, 1.0], 3.0), Ok([2, 1]));
    let m = Mixture::<2, f64>::from_weights([0.5, 0.5]).unwrap();
    assert_eq!(cost_budget(&m, &[1.0, 3.0], 100.0), Ok([25, 25]));
    // Counts near 2^31: f32 resolves 256 samples there, the budget still one.
    let m = Mixture::<2, f32>::from_weights([1.0, 1.0]).unwrap();
    let counts = cost_budget(&m, &[1.0, 1.0], 4.0e9).unwrap();
    assert_eq!(counts, [2_000_000_000; 2]);
    check_cost_budget(&m, &[1.0, 1.0], 4.0e9).unwrap();
    check_cost_budget(&m, &[1.0, 3.0], 4.0e9).unwrap();
}

// ---------------------------------------------------------------------------
// TechniqueSequence
// ---------------------------------------------------------------------------

/// The quantised weights the sequence follows: `w_i = ⌊α_i · 2^62⌋`.
fn quantised<const N: usize, F: Exact>(m: &Mixture<N, F>) -> [u64; N] {
    m.as_array().map(|a| (a.wide() * 2f64.powi(62)) as u64)
}

/// Runs `steps` steps and checks `|n_i(t) − (w_i / W) t| < 1` exactly at
/// every step (as `|n_i W − w_i t| < W` in integers), that a technique with
/// `w_i = 0` is never chosen, and at the end the distance to `α / Σα`.
fn check_sequence<const N: usize, F: Exact>(m: &Mixture<N, F>, steps: u64) -> Result<(), TestCaseError> {
    let w = quantised(m);
    let total: u128 = w.iter().map(|&w| u128::from(w)).sum();
    let mut seq = TechniqueSequence::new(*m);
    let mut counts = [0u64; N];
    for t in 1..=steps {
        let i = seq.next_technique();
        prop_assert!(i < N && w[i] > 0, "step {t}: chose {i}, weights {w:?}");
        counts[i] += 1;
        for k in 0..N {
            let have = u128::from(counts[k]) * total;
            let want = u128::from(w[k]) * u128::from(t);
            prop_assert!(
                have.abs_diff(want) < total,
                "step {t}: technique {k} chosen {} times, (w/W) t = {} ({:?})",
                counts[k],
                want as f64 / total as f64,
                m.as_array()
            );
        }
    }
    prop_assert_eq!(seq.counts(), &counts);
    prop_assert_eq!(seq.steps(), steps);
    // |n_i − α_i t / Σα| < 1 + N t / W.
    let alpha: Vec<BigRational> = m.as_array().iter().map(|&a| rat(a)).collect();
    let mass = sum(alpha.iter().cloned());
    let slack = int(1) + int(N as u64 * steps) / BigRational::from_integer((total).into());
    for k in 0..N {
        let gap = (int(counts[k]) - &alpha[k] * int(steps) / &mass).abs();
        prop_assert!(
            gap < slack,
            "technique {k}: gap {} after {steps} steps",
            gap.to_f64().unwrap()
        );
    }
    Ok(())
}

/// 10^8 steps, every step checked, in `f32` and in `f64`.
#[test]
fn sequence_tracks_its_quantised_mixture_for_1e8_steps() {
    const STEPS: u64 = 100_000_000;
    fn run<F: Exact>(weights: [F; 3]) {
        let m = Mixture::from_weights(weights).unwrap();
        let w = quantised(&m);
        let total: u128 = w.iter().map(|&w| u128::from(w)).sum();
        let mut seq = TechniqueSequence::new(m);
        let mut counts = [0u64; 3];
        for t in 1..=STEPS {
            let i = seq.next_technique();
            counts[i] += 1;
            for k in 0..3 {
                let have = u128::from(counts[k]) * total;
                let want = u128::from(w[k]) * u128::from(t);
                assert!(
                    have.abs_diff(want) < total,
                    "{}: step {t}: technique {k} chosen {} times, (w/W) t = {}",
                    core::any::type_name::<F>(),
                    counts[k],
                    want as f64 / total as f64
                );
            }
        }
        assert_eq!(seq.counts(), &counts);
    }
    run::<f32>([0.3, 0.5, 0.2]);
    run::<f64>([0.3, 0.5, 0.2]);
}

/// The documented first steps, and techniques below `2^-62` are never chosen.
#[test]
fn sequence_first_steps_and_tiny_weights() {
    let mut seq = TechniqueSequence::new(Mixture::from_weights([2.0, 1.0]).unwrap());
    let first: Vec<usize> = (0..6).map(|_| seq.next_technique()).collect();
    assert_eq!(first, [0, 0, 1, 0, 0, 1]);
    let mut seq = TechniqueSequence::new(Mixture::<2, f32>::from_weights([1.0, 1e-20]).unwrap());
    assert!((0..10_000).all(|_| seq.next_technique() == 0));
    let mut seq = TechniqueSequence::new(Mixture::<2, f64>::from_weights([1.0, 1e-20]).unwrap());
    assert!((0..10_000).all(|_| seq.next_technique() == 0));
}

// ---------------------------------------------------------------------------
// Properties, for f32 and f64 and N ∈ {1, 2, 3, 8}
// ---------------------------------------------------------------------------

proptest_variants! {
    fn <N, F>(m in mixture::<N, F>(), b in sample_budget_value(), min in minimum()) {
        check_sample_budget(&m, b, min)?;
    }
    sample_budget_is_exact_f32_1 = <1, f32>;
    sample_budget_is_exact_f32_2 = <2, f32>;
    sample_budget_is_exact_f32_3 = <3, f32>;
    sample_budget_is_exact_f32_8 = <8, f32>;
    sample_budget_is_exact_f64_1 = <1, f64>;
    sample_budget_is_exact_f64_2 = <2, f64>;
    sample_budget_is_exact_f64_3 = <3, f64>;
    sample_budget_is_exact_f64_8 = <8, f64>;
}

proptest_variants! {
    fn <N, F>((m, c, b) in cost_case::<N, F>()) {
        check_cost_budget(&m, &c, b)?;
    }
    cost_budget_is_exact_f32_1 = <1, f32>;
    cost_budget_is_exact_f32_2 = <2, f32>;
    cost_budget_is_exact_f32_3 = <3, f32>;
    cost_budget_is_exact_f32_8 = <8, f32>;
    cost_budget_is_exact_f64_1 = <1, f64>;
    cost_budget_is_exact_f64_2 = <2, f64>;
    cost_budget_is_exact_f64_3 = <3, f64>;
    cost_budget_is_exact_f64_8 = <8, f64>;
}

proptest_variants! {
    fn <N, F>(
        counts in proptest::array::uniform::<_, N>(prop_oneof![0u32..100, any::<u32>()]),
        c in costs::<N, F>(),
    ) {
        check_spent(&counts, &c)?;
    }
    spent_is_rounded_exact_sum_f32_1 = <1, f32>;
    spent_is_rounded_exact_sum_f32_2 = <2, f32>;
    spent_is_rounded_exact_sum_f32_3 = <3, f32>;
    spent_is_rounded_exact_sum_f32_8 = <8, f32>;
    spent_is_rounded_exact_sum_f64_1 = <1, f64>;
    spent_is_rounded_exact_sum_f64_2 = <2, f64>;
    spent_is_rounded_exact_sum_f64_3 = <3, f64>;
    spent_is_rounded_exact_sum_f64_8 = <8, f64>;
}

proptest_variants! {
    fn <N, F>(m in mixture::<N, F>(), steps in 0u64..3000) {
        check_sequence(&m, steps)?;
    }
    sequence_is_exact_f32_1 = <1, f32>;
    sequence_is_exact_f32_2 = <2, f32>;
    sequence_is_exact_f32_3 = <3, f32>;
    sequence_is_exact_f32_8 = <8, f32>;
    sequence_is_exact_f64_1 = <1, f64>;
    sequence_is_exact_f64_2 = <2, f64>;
    sequence_is_exact_f64_3 = <3, f64>;
    sequence_is_exact_f64_8 = <8, f64>;
}
