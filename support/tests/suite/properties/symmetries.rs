//! Symmetries of the rules: permuting the techniques, scaling `f`.

use std::fmt::Debug;

use misalloc::{allocate, Config, Error, Rule, SampleAllocator, TechniqueMoments, MEQ_EFFICIENT_ITERATIONS};
use misalloc_support::oracle::bits;
use proptest::collection::vec;
use proptest::prelude::*;

use super::config_persisting_to;
use super::stream::{clean_raw, moderate_stream, Raw, Stream};
use super::values::{config, costs};
use super::EPS;

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/symmetries.txt"
    ))
}

fn permutation(n: usize) -> impl Strategy<Value = Vec<usize>> {
    Just((0..n).collect::<Vec<_>>()).prop_shuffle()
}

fn permute<T: Copy, const N: usize>(x: &[T; N], perm: &[usize]) -> [T; N] {
    core::array::from_fn(|i| x[perm[i]])
}

/// A technique whose every rule weight is a power of two `2^e` (cost `4^j`),
/// or zero, or infinite: sums of such weights are exact, so no rule's result
/// can depend on the order of summation.
#[derive(Clone, Copy, Debug)]
enum Dyadic {
    Power(i32, i32),
    Zero(i32),
    Infinite(i32),
}

fn dyadic() -> impl Strategy<Value = Dyadic> {
    prop_oneof![
        8 => (-20i32..=20, -5i32..=5).prop_map(|(e, j)| Dyadic::Power(e, j)),
        1 => (-5i32..=5).prop_map(Dyadic::Zero),
        1 => (-5i32..=5).prop_map(Dyadic::Infinite),
    ]
}

/// Moments and cost giving the weight `2^e` under every closed-form rule:
/// `M_eq/√c = σ_eq/√c = 2^(e+j)/2^j` and `1/(c v) = 1/(c m²) = 1/(4^j 2^(−e−2j))`.
fn dyadic_technique(d: Dyadic) -> (TechniqueMoments, f64) {
    let p = |k: i32| 2f64.powi(k);
    let (j, m, v) = match d {
        Dyadic::Power(e, j) => (j, p(e + j), p(-e - 2 * j)),
        Dyadic::Zero(j) => (j, 0.0, f64::INFINITY),
        Dyadic::Infinite(j) => (j, f64::INFINITY, 0.0),
    };
    let moments = TechniqueMoments {
        mu_eq: m / 2.0,
        sigma_eq: m,
        m_eq: m,
        mu: 0.0,
        second_moment: v,
        variance: v,
    };
    (moments, p(2 * j))
}

/// Ordinary positive moments, consistent (`|μ_eq| ≤ M_eq`), over six decades.
fn positive_moments() -> impl Strategy<Value = TechniqueMoments> {
    let magnitude = || (-3.0..3.0f64).prop_map(|e| 10f64.powf(e));
    (magnitude(), magnitude(), -1.0..1.0f64, magnitude(), magnitude()).prop_map(|(sigma, m, r, m2, v)| {
        TechniqueMoments {
            mu_eq: r * m,
            sigma_eq: sigma,
            m_eq: m,
            mu: 0.0,
            second_moment: m2,
            variance: v,
        }
    })
}

pub(super) fn floor_for(n: usize) -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), (0.0..=1.0f64).prop_map(move |x| x / n as f64)]
}

/// Permuting the techniques permutes α, bit for bit, when the rule weights are
/// powers of two (every sum exact).
fn permutation_exact<const N: usize>(techniques: [Dyadic; N], perm: &[usize], floor: f64) -> Result<(), TestCaseError> {
    let pairs = techniques.map(dyadic_technique);
    let moments = pairs.map(|p| p.0);
    let costs = pairs.map(|p| p.1);
    for rule in Rule::ALL {
        if rule == Rule::MEqEfficient {
            continue; // iterates with inexact sums: see `permutation_within_rounding`
        }
        let direct = allocate(rule, &moments, &costs, floor);
        let permuted = allocate(rule, &permute(&moments, perm), &permute(&costs, perm), floor);
        match (direct, permuted) {
            (Ok(a), Ok(b)) => prop_assert_eq!(bits(&permute(a.as_array(), perm)), bits(b.as_array()), "{:?}", rule),
            (Err(Error::NoInformation), Err(Error::NoInformation)) => {}
            (a, b) => prop_assert!(false, "{rule:?}: {a:?} vs {b:?}"),
        }
    }
    Ok(())
}

/// For general inputs the sums change order. For the closed-form rules
/// `α_i = fl(s_i / T)` with `s_i` the same either way and `T` off by at most
/// `2(N − 1)u` relative between orders; the division and the floor step
/// `fl(floor + fl(spare · α_i))` add `3u`: `|α_i − α'_i| ≤ (2N + 1) u α_i ≤ (N + 1) ε α_i`.
/// MEqEfficient iterates eq. 49 at most [`MEQ_EFFICIENT_ITERATIONS`] = 64
/// times; one step (three sums of `N` terms, square roots, a normalisation) is
/// evaluated with at most `(4N + 8) u` relative error, and near the fixed point
/// the step does not amplify earlier differences, so the two orders differ by
/// at most `64 (4N + 8) u = 64 (2N + 4) ε` relative (observed: under `20 ε`).
fn permutation_within_rounding<const N: usize>(
    moments: [TechniqueMoments; N],
    costs: [f64; N],
    perm: &[usize],
    floor: f64,
) -> Result<(), TestCaseError> {
    for rule in Rule::ALL {
        let a = allocate(rule, &moments, &costs, floor)?;
        let b = allocate(rule, &permute(&moments, perm), &permute(&costs, perm), floor)?;
        let a = permute(a.as_array(), perm);
        let tolerance = if rule == Rule::MEqEfficient {
            MEQ_EFFICIENT_ITERATIONS as f64 * (2.0 * N as f64 + 4.0) * EPS
        } else {
            (N as f64 + 1.0) * EPS
        };
        for i in 0..N {
            prop_assert!(
                (a[i] - b.as_array()[i]).abs() <= tolerance * a[i],
                "{rule:?} technique {i}: {a:?} vs {:?} ({:e} relative)",
                b.as_array(),
                (a[i] - b.as_array()[i]).abs() / a[i]
            );
        }
    }
    Ok(())
}

proptest_variants! {
    /// Permuting the techniques permutes α bit for bit when every rule weight
    /// is a power of two.
    fn <N, F>(t in proptest::array::uniform::<_, N>(dyadic()), perm in permutation(N), floor in floor_for(N)) {
        permutation_exact(t, &perm, floor)?;
    }
    permuting_techniques_permutes_alpha_exactly_2 = <2, f64>;
    permuting_techniques_permutes_alpha_exactly_3 = <3, f64>;
    permuting_techniques_permutes_alpha_exactly_8 = <8, f64>;
}

proptest_variants! {
    /// Permuting the techniques permutes α within the rounding of the sums.
    fn <N, F>(
        m in proptest::array::uniform::<_, N>(positive_moments()),
        c in costs::<N>(),
        perm in permutation(N),
        floor in floor_for(N),
    ) {
        permutation_within_rounding(m, c, &perm, floor)?;
    }
    permuting_techniques_permutes_alpha_within_rounding_3 = <3, f64>;
    permuting_techniques_permutes_alpha_within_rounding_8 = <8, f64>;
}

/// Runs the same clean samples (and updates, `None`) through two states, the
/// second seeing each sample through `transform`; compares them after every step.
fn paired_runs<const N: usize>(
    configs: (Config<N>, Config<N>),
    stream: Stream,
    steps: &[Option<Raw>],
    transform: impl Fn(usize, f64, [f64; N]) -> (usize, f64, [f64; N]),
    mut compare: impl FnMut(&SampleAllocator<N>, &SampleAllocator<N>) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    let mut a = SampleAllocator::new(configs.0).expect("valid config");
    let mut b = SampleAllocator::new(configs.1).expect("valid config");
    for step in steps {
        match step {
            Some(raw) => {
                let (t, f, p) = stream.realise::<N>(raw);
                let (u, g, q) = transform(t, f, p);
                let x = a.record(t, f, &p);
                let y = b.record(u, g, &q);
                prop_assert_eq!(x.is_ok(), y.is_ok(), "{:?} vs {:?}", x, y);
            }
            None => prop_assert_eq!(a.update(), b.update()),
        }
        compare(&a, &b)?;
    }
    Ok(())
}

/// Runs the same samples through two states, the second with `f` times `scale`.
fn scaled_runs<const N: usize>(
    config: Config<N>,
    stream: Stream,
    scale: f64,
    steps: &[Option<Raw>],
    compare: impl FnMut(&SampleAllocator<N>, &SampleAllocator<N>) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    paired_runs((config, config), stream, steps, |t, f, p| (t, f * scale, p), compare)
}

pub(super) fn steps(n: usize) -> impl Strategy<Value = Vec<Option<Raw>>> {
    vec(prop::option::weighted(0.9, clean_raw(n)), 0..200)
}

/// Scaling `f` by `2^k` scales every stream value `f/S`, `f/p_i`, `f/q_α`
/// exactly (in the state's unit, a power of two of its own), hence (Welford
/// uses only `+ − × ÷`, each commuting with exact power-of-two scaling, and
/// `sqrt(4^k x) = 2^k sqrt(x)` exactly) every mean by `2^k`, every sum of
/// squared deviations by `4^k`, and every rule weight by a common power of
/// two that the normalisation removes: α is bit-identical, and the reported
/// moments scale by `2^k` and `4^k`. `|k| ≤ 60` keeps every value far from
/// overflow and from the subnormal range (the whole range, over every
/// estimator and memory and in `f32`: `properties::scale`).
fn scaling_by_power_of_two<const N: usize>(
    config: Config<N>,
    stream: Stream,
    k: i32,
    steps: &[Option<Raw>],
) -> Result<(), TestCaseError> {
    let scale = 2f64.powi(k);
    scaled_runs(config, stream, scale, steps, |a, b| {
        prop_assert_eq!(bits(a.alpha()), bits(b.alpha()));
        for i in 0..N {
            if let (Some(x), Some(y)) = (a.moments(i), b.moments(i)) {
                for (s, t) in [
                    (x.mu_eq, y.mu_eq),
                    (x.sigma_eq, y.sigma_eq),
                    (x.m_eq, y.m_eq),
                    (x.mu, y.mu),
                ] {
                    prop_assert_eq!((s * scale).to_bits(), t.to_bits());
                }
                for (s, t) in [(x.second_moment, y.second_moment), (x.variance, y.variance)] {
                    prop_assert_eq!((s * scale * scale).to_bits(), t.to_bits());
                }
            }
        }
        prop_assert_eq!(
            a.estimate().map(|e| (e.value * scale).to_bits()),
            b.estimate().map(|e| e.value.to_bits())
        );
        Ok(())
    })
}

/// Scaling `f` by any `c > 0` rounds each stream value once more (`≤ 2u`
/// relative), which moves a sum of squared deviations `S` by `≤ 4u Σx² = 4u κ S`
/// with `κ = 1 + n x̄² / S` (the squared condition number of the variance);
/// Welford's own rounding, different in the two runs, adds `≲ 3 n u κ S`.
/// Every rule weight is a square root or a reciprocal of such a moment, so
/// its relative error is at most that, and `α_i = w_i / Σ w` at most twice
/// that: `≤ (6n + 8) κ u ≤ 8 n κ ε`. We allow `64 n κ ε` relative on each
/// `α_i − floor` (MEqEfficient, a smooth fixed point of these weights, stays
/// within it too: observed `≤ n κ ε`), plus `4ε` absolute for the rounding of
/// the floor step `fl(floor + fl(spare · α))` in each run.
/// `64 n κ ε`, the relative tolerance of the doc comment above, from the
/// largest count `n` and condition number `κ` of any stream of `s`.
fn rounding_tolerance<const N: usize>(s: &SampleAllocator<N>) -> f64 {
    let mut kappa = 1.0_f64;
    let mut n = 1.0_f64;
    for i in 0..N {
        let t = s.technique(i).expect("in range");
        for stream in [t.balance_stream(), t.own_stream()] {
            n = n.max(stream.count() as f64);
            if stream.sum_sq_dev() > 0.0 {
                kappa = kappa.max(1.0 + stream.count() as f64 * stream.mean() * stream.mean() / stream.sum_sq_dev());
            }
        }
    }
    64.0 * n * kappa * EPS
}

/// `α_i − floor` of `a` and `b` within `tolerance` relative plus `4ε` absolute.
fn assert_alpha_close<const N: usize>(
    a: &[f64; N],
    b: &[f64; N],
    floor: f64,
    tolerance: f64,
) -> Result<(), TestCaseError> {
    for i in 0..N {
        let (x, y) = (a[i] - floor, b[i] - floor);
        prop_assert!(
            (x - y).abs() <= tolerance * x.max(y) + 4.0 * EPS,
            "technique {i}: {a:?} vs {b:?} (tolerance {tolerance:e})"
        );
    }
    Ok(())
}

fn scaling_by_any_constant<const N: usize>(
    config: Config<N>,
    stream: Stream,
    scale: f64,
    steps: &[Option<Raw>],
) -> Result<(), TestCaseError> {
    scaled_runs(config, stream, scale, steps, |a, b| {
        assert_alpha_close(a.alpha(), b.alpha(), a.config().floor(), rounding_tolerance(a))
    })
}

/// Permuting the techniques of a stream (each sample's pdfs and technique
/// index, and the costs) permutes α. Only the order of the sums `Σ p_k` and
/// `Σ α_k p_k` changes, which perturbs each `f/S` by `≤ 2(N − 1)u` relative:
/// the same kind of perturbation as a non-power-of-two scaling of `f`, with
/// the same tolerance, plus the summation-order tolerance of MEqEfficient's
/// iteration (`permutation_within_rounding`).
fn permutation_in_the_stream<const N: usize>(
    config: Config<N>,
    stream: Stream,
    perm: &[usize],
    steps: &[Option<Raw>],
) -> Result<(), TestCaseError> {
    // Technique `j` of the permuted run is technique `perm[j]` of the original.
    let mut inverse = [0usize; N];
    for (j, &i) in perm.iter().enumerate() {
        inverse[i] = j;
    }
    let permuted = config.with_costs(permute(config.costs(), perm));
    paired_runs(
        (config, permuted),
        stream,
        steps,
        |t, f, p| (inverse[t], f, permute(&p, perm)),
        |a, b| {
            for (j, &from) in perm.iter().enumerate() {
                prop_assert_eq!(b.samples()[j], a.samples()[from]);
            }
            let iteration = MEQ_EFFICIENT_ITERATIONS as f64 * (2.0 * N as f64 + 4.0) * EPS;
            let tolerance = rounding_tolerance(a) + iteration;
            let expected = permute(a.alpha(), perm);
            assert_alpha_close(&expected, b.alpha(), a.config().floor(), tolerance)
        },
    )
}

proptest_variants! {
    /// Scaling `f` by `2^k` keeps α bit for bit.
    fn <N, F>(config in config::<N>(), stream in moderate_stream(), k in -60i32..=60, steps in steps(N)) {
        scaling_by_power_of_two(config, stream, k, &steps)?;
    }
    scaling_f_by_a_power_of_two_keeps_alpha_bits_3 = <3, f64>;
    scaling_f_by_a_power_of_two_keeps_alpha_bits_8 = <8, f64>;
}

proptest_variants! {
    /// Permuting the techniques of a stream permutes α within rounding.
    fn <N, F>(config in config::<N>(), stream in moderate_stream(), perm in permutation(N), steps in steps(N)) {
        permutation_in_the_stream(config, stream, &perm, &steps)?;
    }
    permuting_techniques_in_the_stream_permutes_alpha_3 = <3, f64>;
    permuting_techniques_in_the_stream_permutes_alpha_8 = <8, f64>;
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn scaling_f_by_any_constant_keeps_alpha_within_rounding_3(
        config in config::<3>(), stream in moderate_stream(), c in 0.1..10.0f64, steps in steps(3)
    ) {
        scaling_by_any_constant(config, stream, c, &steps)?;
    }
}
