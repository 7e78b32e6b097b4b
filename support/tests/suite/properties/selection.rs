//! Selection: `select` is total and follows α; `select_rng` is `select` of
//! the top bits of one `next_u64`.

use misalloc::{select, select_rng, unit_interval, Mixture};
use misalloc_support::{oracle, spec};
use proptest::collection::vec;
use proptest::prelude::*;
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

use super::config_persisting_to;
use super::float::TestFloat;
use super::values::{floored_mixture, floored_mixture_of};

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/selection.txt"
    ))
}

/// `select` on the stratified grid `u_k = (k + ½)/K`: technique `i` owns the
/// interval `[C_{i−1}, C_i)` of the cumulative sums as computed, which holds
/// either `⌊L K⌋` or `⌈L K⌉` grid points for its length `L`, so
/// `|count_i − L K| < 1`. `L` differs from `α_i` by the rounding of one
/// addition (`≤ 2u`), and the last positive technique also owns `[C_last, 1)`,
/// of length `≤ 4Nε` (the simplex bound). The grid points themselves are
/// rounded once in the type (`k + ½` and `K` are exact, `K < 2^24`): that
/// moves each end of the interval by at most `u`, one more `2uK = εK`. In all
/// `|count_i − α_i K| < 1 + (4N + 2)εK ≤ 1 + 8NεK`, with the type's `ε`.
fn check_grid<const N: usize, F: TestFloat>(m: &Mixture<N, F>, grid: u32) -> Result<(), TestCaseError> {
    let alpha = m.as_array();
    let mut counts = [0u32; N];
    for k in 0..grid {
        let i = oracle::select_checked(m, (F::from_u32(k) + F::from_f64(0.5)) / F::from_u32(grid));
        counts[i] += 1;
    }
    let k = f64::from(grid);
    let slack = 1.0 + 8.0 * N as f64 * F::eps() * k;
    for i in 0..N {
        prop_assert!(
            (f64::from(counts[i]) - alpha[i].to_f64() * k).abs() < slack,
            "technique {i}: {} of {grid} for α {alpha:?}",
            counts[i]
        );
        if alpha[i] == F::ZERO {
            prop_assert_eq!(counts[i], 0);
        }
    }
    Ok(())
}

/// Any value at all selects an index in range with positive weight: the one
/// the documented rule names (the oracle's selection law).
fn select_total<const N: usize, F: TestFloat>(m: &Mixture<N, F>, us: &[F]) -> Result<(), TestCaseError> {
    for &u in us {
        oracle::select_checked(m, u);
    }
    Ok(())
}

/// `select_rng` is `select` of the type's `unit_interval` of one `next_u64`,
/// and that is exactly the top `B` bits over `2^B ∈ [0, 1)` (`B` = 53, 24).
fn select_rng_is_select_of_top_bits<F: TestFloat>(
    m: &Mixture<3, F>,
    seed: u64,
    bits: u64,
) -> Result<(), TestCaseError> {
    oracle::select_rng_checked(m, &[bits]);
    let u = F::unit_interval(bits);
    prop_assert!(u >= F::ZERO && u < F::ONE);
    let top = bits >> (64 - F::UNIT_BITS);
    prop_assert_eq!(u.to_f64() * 2f64.powi(F::UNIT_BITS as i32), top as f64);
    let mut rng = XorShiftRng::seed_from_u64(seed);
    let mut copy = rng.clone();
    for _ in 0..64 {
        let i = select_rng(m, &mut rng);
        prop_assert_eq!(i, select(m, F::unit_interval(copy.next_u64())));
    }
    Ok(())
}

proptest_variants! {
    /// Any value at all selects technique 0 of one.
    fn <F>(m in floored_mixture_of::<1, F>(), u in F::any_u()) {
        prop_assert_eq!(select(&m, u), 0);
    }
    select_is_total_1 = <f64>;
    select_is_total_1_f32 = <f32>;
}

proptest_variants! {
    /// Any value at all selects an index in range with positive weight.
    fn <N, F>(m in floored_mixture_of::<N, F>(), us in vec(F::any_u(), 1..64)) {
        select_total(&m, &us)?;
    }
    select_is_total_3 = <3, f64>;
    select_is_total_8 = <8, f64>;
    select_is_total_3_f32 = <3, f32>;
    select_is_total_8_f32 = <8, f32>;
}

proptest_variants! {
    /// On a stratified grid each technique is chosen `α_i K` times within one
    /// (plus the rounding of the type).
    fn <N, F>(m in floored_mixture_of::<N, F>(), grid in 1u32..5000) {
        check_grid(&m, grid)?;
    }
    select_frequencies_match_alpha_on_a_grid_2 = <2, f64>;
    select_frequencies_match_alpha_on_a_grid_3 = <3, f64>;
    select_frequencies_match_alpha_on_a_grid_8 = <8, f64>;
    select_frequencies_match_alpha_on_a_grid_2_f32 = <2, f32>;
    select_frequencies_match_alpha_on_a_grid_3_f32 = <3, f32>;
    select_frequencies_match_alpha_on_a_grid_8_f32 = <8, f32>;
}

proptest! {
    #![proptest_config(proptest_config())]

    /// `select_rng` is `select` of `unit_interval` of one `next_u64`, and
    /// `unit_interval` is exactly `(bits >> 11) / 2^53 ∈ [0, 1)`.
    #[test]
    fn select_rng_is_select_of_53_bits(m in floored_mixture::<3>(), seed in any::<u64>(), bits in any::<u64>()) {
        prop_assert_eq!(unit_interval(bits).to_bits(), ((bits >> 11) as f64 / (1u64 << 53) as f64).to_bits());
        select_rng_is_select_of_top_bits(&m, seed, bits)?;
    }

    /// In `f32`, `unit_interval` is exactly `(bits >> 40) / 2^24 ∈ [0, 1)`.
    #[test]
    fn select_rng_is_select_of_24_bits_f32(
        m in floored_mixture_of::<3, f32>(), seed in any::<u64>(), bits in any::<u64>()
    ) {
        select_rng_is_select_of_top_bits(&m, seed, bits)?;
    }
}

/// `select_rng` with a seeded RNG: over `n` draws the count of technique `i`
/// is Binomial(n, α_i); every count is within 4 standard errors
/// `4 √(n α_i (1 − α_i))` of `n α_i` (each check fails by chance with
/// probability ≈ 6e-5 under the normal approximation, which is accurate here
/// since every `n α_i (1 − α_i)` is at least 90), and a zero weight is never
/// drawn. In `f32`, `u` takes `2^24` values, so each selection probability is
/// `α_i` within `2^-24 + 2Nε` (the grid and the rounded cumulative sums), a
/// bias of under 0.2 draws in `n = 10^5`, against a `4σ` of at least 38.
fn binomial_frequencies<F: TestFloat>() {
    let mixtures: Vec<[f64; 3]> = spec::table()
        .iter()
        .map(|row| row.alpha)
        .chain([[0.5, 0.0, 0.5], [0.001, 0.998, 0.001], [0.0, 0.0, 1.0]])
        .collect();
    let n = 100_000u32;
    let mut rng = XorShiftRng::seed_from_u64(20_140_517);
    for weights in mixtures {
        let m = Mixture::<3, F>::from_weights(weights.map(F::from_f64)).unwrap();
        let alpha = m.as_array().map(F::to_f64);
        let mut counts = [0u32; 3];
        for _ in 0..n {
            counts[select_rng(&m, &mut rng)] += 1;
        }
        for i in 0..3 {
            let expected = f64::from(n) * alpha[i];
            let se = (expected * (1.0 - alpha[i])).sqrt();
            assert!(
                alpha[i] == 0.0 || alpha[i] == 1.0 || expected * (1.0 - alpha[i]) >= 90.0,
                "normal approximation not justified for {alpha:?}"
            );
            assert!(
                (f64::from(counts[i]) - expected).abs() <= 4.0 * se,
                "technique {i}: {} draws, expected {expected} ± {se} for {alpha:?}",
                counts[i]
            );
        }
    }
}

test_variants! {
    fn <F>() {
        binomial_frequencies::<F>();
    }
    select_rng_frequencies_are_binomial = <f64>;
    select_rng_frequencies_are_binomial_f32 = <f32>;
}
