//! SPEC §6 Example 3, the heavy tail: `f(π) ≠ 0` while `p_3(π) = 0`, so
//! `m²_3 = ∫ f²/p_3` diverges. 10⁶ adaptive one-sample samples under `1/v` and
//! `1/m²` never produce a non-finite number, and `α_3` is driven towards the
//! floor as fast as the mathematics lets it, which is slowly.
//!
//! # What "α_3 goes to the floor" means at finite n
//!
//! Near `π`, `p_3(x) ≈ (π − x)/Z_3` and `f ≈ π²`, so `G = f/p_3` has the tail
//! `P(G² > s) ≈ λ/s` with `λ = π⁴ Z_3 / 2 ≈ 92`. The online `m̂²_3` is the mean
//! of `n_3` iid copies of `G²`, which has an infinite mean: it grows like
//! `λ ln n_3`, but with fluctuations of the same order `λ` (the domain of
//! attraction of a totally skewed 1-stable law): one sample near `π` lifts it
//! by hundreds, after which it decays like `1/n_3` until the drift catches up.
//! So `α_3 − floor` shrinks like `1/ln n_3`, and not monotonically. Observed
//! (seeds 1-3, floor 0.01, n = 10³, 10⁴, 10⁵, 10⁶): under `1/m²`, α_3 went e.g.
//! 0.082, 0.122, 0.098, 0.110 and 0.212, 0.176, 0.127, 0.099; under `1/v`,
//! 0.0128, 0.0135, 0.0169, 0.0134. Under `1/m²` α_3 is still ten times the
//! floor at 10⁶ samples, since `m̂²_3 ≈ 1100` is only ~4× `m²_1, m²_2`; under
//! `1/v` it is near the floor already because `v_1 = 4.1` dominates. Even the
//! bound below only reaches `B ≈ 0.067` (1/m²) and `0.012` (1/v) at n_3 = 10⁹.
//!
//! Hence what is asserted, instead of a monotone decrease that does not hold:
//!
//! * nothing is ever non-finite (every contribution, α, every moment, the
//!   estimate), α stays on the simplex and at or above the floor, and the
//!   floor keeps technique 3 sampled (`n_3` at least the binomial bound);
//! * at each decade `n = 10³ … 10⁶`, `m̂²_3 ≥ L(n_3)`, a one-sided 4σ lower bound
//!   that grows like `λ ln n_3` (below), so the estimate does see the divergence;
//! * and therefore `α_3 ≤ B(n_3)`, the rule's `α_3` with `m̂²_3` replaced by
//!   `L(n_3)` (the other techniques' moments as the allocator has them). `B`
//!   decreases strictly in `n_3` and tends to the floor: that is the honest
//!   finite-n form of "α_3 goes to the floor".
//!
//! `L(n_3)`: for any level `y`, `mean G² ≥ mean min(G², y)`, and `Y = min(G², y)`
//! has finite variance, so `L = E[Y] − 4 sd(Y)/√n_3` is a 4σ lower bound (the
//! normal approximation is conservative in the lower tail of a mean of the
//! right-skewed `Y ≥ 0`). `E[Y]`, `E[Y²]` are computed by quadrature; `y = c·n_3`
//! with `c` maximising `L` over a fixed grid (a function of `n_3` only, not of the data).

use misalloc::{Config, Rule, SampleAllocator, Update};
use misalloc_support::spec::{self, Example, A, B};
use misalloc_support::stats;

const SAMPLES: u64 = 1_000_000;
const UPDATE_EVERY: u64 = 1000;
const FLOOR: f64 = 0.01;
const DECADES: [u64; 4] = [1_000, 10_000, 100_000, 1_000_000];
/// One-sided bounds at 4 standard errors.
const K: f64 = 4.0;

/// `G(x) = f(x)/p_3(x)` for Example 3; increasing on `[A, π)` (checked below).
fn g(x: f64) -> f64 {
    Example::Three.f(x) / spec::pdfs(x)[2]
}

/// `E[min(G², y)]` and `sd(min(G², y))` for `x ~ p_3`.
fn truncated_moments(y: f64) -> (f64, f64) {
    // The crossing G(x*)² = y, by bisection (G is increasing).
    let (mut lo, mut hi) = (A, B);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) * g(mid) < y {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let crossing = 0.5 * (lo + hi);
    // Below x*, Y = G²: ∫ p_3 G² = ∫ f²/p_3 and ∫ p_3 G⁴ = ∫ f⁴/p_3³, integrated
    // in s = ln(π − x), where the 1/(π − x) growth becomes smooth. Above x*,
    // Y = y with probability P(X > x*) = (cos x* + 1)/Z_3.
    let in_s = |h: &dyn Fn(f64) -> f64| {
        spec::integrate(
            |s| {
                let x = B - s.exp();
                h(x) * s.exp()
            },
            (B - crossing).ln(),
            (B - A).ln(),
            256,
        )
    };
    let p3 = |x: f64| spec::pdfs(x)[2];
    let tail = (crossing.cos() + 1.0) / spec::z3();
    let mean = in_s(&|x| p3(x) * g(x).powi(2)) + y * tail;
    let square = in_s(&|x| p3(x) * g(x).powi(4)) + y * y * tail;
    (mean, (square - mean * mean).sqrt())
}

/// `L(n_3)`, the 4σ lower bound on the online `m̂²_3` after `n_3` samples.
fn second_moment_lower_bound(n3: f64) -> f64 {
    [1.0, 2.0, 5.0, 10.0, 20.0, 50.0]
        .iter()
        .map(|c| {
            let (mean, sd) = truncated_moments(c * n3);
            mean - K * sd / n3.sqrt()
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn g_is_increasing_and_the_truncated_moments_are_right() {
    // The bisection above needs G increasing on [A, π).
    let grid: Vec<f64> = (0..=100_000)
        .map(|j| A + (B - A) * (j as f64 / 100_000.0) * 0.999_999)
        .collect();
    assert!(grid.windows(2).all(|w| g(w[0]) < g(w[1])));
    // The s-substitution agrees with plain quadrature in x, split at the
    // crossing, for a crossing in the bulk (x* = 1) and one near π (x* = π − 0.01,
    // where 4096 panels of width 6.5e-4 resolve the 1/(π − x) growth): to 1e-12,
    // both being accurate to ~1e-14.
    for crossing in [1.0, B - 0.01] {
        let y = g(crossing).powi(2);
        let (mean, sd) = truncated_moments(y);
        let tail = (crossing.cos() + 1.0) / spec::z3();
        let p3 = |x: f64| spec::pdfs(x)[2];
        let direct = spec::integrate(|x| p3(x) * g(x).powi(2), A, crossing, 4096) + y * tail;
        let square = spec::integrate(|x| p3(x) * g(x).powi(4), A, crossing, 4096) + y * y * tail;
        assert!((mean - direct).abs() <= 1e-12 * direct, "{mean} vs {direct}");
        let direct_sd = (square - direct * direct).sqrt();
        assert!((sd - direct_sd).abs() <= 1e-10 * direct_sd, "{sd} vs {direct_sd}");
    }
}

/// The rule's α_3 (unit costs) for technique weights `w1, w2` and an upper bound
/// `w3` on the third: `α_3 = floor + (1 − 3 floor) w3/(w1 + w2 + w3)`, increasing in `w3`.
fn alpha3_bound(w1: f64, w2: f64, w3: f64) -> f64 {
    FLOOR + (1.0 - 3.0 * FLOOR) * w3 / (w1 + w2 + w3)
}

fn assert_finite_state(mis: &SampleAllocator<3>, what: &str) {
    let alpha = mis.alpha();
    assert!(
        alpha.iter().all(|a| a.is_finite() && *a >= FLOOR),
        "{what}: α {alpha:?}"
    );
    assert!((alpha.iter().sum::<f64>() - 1.0).abs() <= 1e-12, "{what}: α {alpha:?}");
    for i in 0..3 {
        if let Some(m) = mis.moments(i) {
            let fields = [m.mu_eq, m.sigma_eq, m.m_eq, m.mu, m.second_moment, m.variance];
            assert!(fields.iter().all(|v| v.is_finite()), "{what}: technique {i} {m:?}");
        }
    }
    if let Some(e) = mis.estimate() {
        // The documented +∞ standard error of a single sample is the only infinity.
        let se_ok = e.standard_error.is_finite() || (e.samples < 2 && e.standard_error == f64::INFINITY);
        assert!(e.value.is_finite() && se_ok, "{what}: {e:?}");
    }
}

fn heavy_tail_run(rule: Rule, seed: u64) {
    let mut mis = SampleAllocator::<3>::new(Config::new(rule).with_floor(FLOOR)).unwrap();
    let mut rng = stats::rng(seed);
    let mut previous_bound = f64::INFINITY;
    for step in 1..=SAMPLES {
        let i = mis.select_rng(&mut rng);
        let (f, p) = stats::draw(Example::Three, i, &mut rng);
        let contribution = mis.record(i, f, &p).unwrap();
        assert!(contribution.is_finite(), "{rule:?} step {step}");
        if step % UPDATE_EVERY == 0 {
            // Every technique has hundreds of samples by now: no warm-up left.
            assert_eq!(mis.update(), Update::Updated, "{rule:?} step {step}");
        }
        assert_finite_state(&mis, &format!("{rule:?} step {step}"));
        if !DECADES.contains(&step) {
            continue;
        }
        let n3 = mis.samples()[2] as f64;
        let m = [0, 1, 2].map(|k| mis.moments(k).unwrap());
        let lower = second_moment_lower_bound(n3);
        // The weights the rule gives techniques 1 and 2, and an upper bound on
        // technique 3's: 1/m̂² ≤ 1/L; 1/v̂ with v̂ = n/(n−1)(m̂² − μ̂²) ≥ L − μ̂².
        let (w1, w2, w3) = match rule {
            Rule::InverseSecondMoment => (1.0 / m[0].second_moment, 1.0 / m[1].second_moment, 1.0 / lower),
            _ => {
                let excess = lower - m[2].mu * m[2].mu;
                let w3 = if excess > 0.0 { 1.0 / excess } else { f64::INFINITY };
                (1.0 / m[0].variance, 1.0 / m[1].variance, w3)
            }
        };
        // A vacuous bound (L below μ̂², possible at n_3 ≈ 300) is 1; the 1e-12
        // is rounding slack for the same formula evaluated in another order.
        let bound = if w3.is_finite() { alpha3_bound(w1, w2, w3) } else { 1.0 };
        let alpha3 = mis.alpha()[2];
        println!(
            "{rule:?} n {step:>8}: n_3 {n3:>7}, m̂²_3 {:>8.1} ≥ L {lower:>7.1}; α_3 {alpha3:.5} ≤ B {bound:.5}",
            m[2].second_moment
        );
        assert!(
            m[2].second_moment >= lower,
            "{rule:?} n {step}: m̂²_3 below its 4σ lower bound"
        );
        assert!(
            alpha3 <= bound + 1e-12,
            "{rule:?} n {step}: α_3 {alpha3} above its bound {bound}"
        );
        // B is a function of n_3 (and of the other techniques' moments, which
        // have converged to ~1e-3 by n = 10³), so it must not grow with n_3.
        assert!(
            bound <= previous_bound,
            "{rule:?} n {step}: the bound must shrink as n_3 grows"
        );
        previous_bound = bound;
        // α_3 ≥ floor at every step, so n_3 dominates a Binomial(n, floor);
        // its 4σ lower bound is n·floor − 4·√(n·floor·(1 − floor)).
        let n = step as f64;
        assert!(
            n3 >= n * FLOOR - K * (n * FLOOR * (1.0 - FLOOR)).sqrt(),
            "{rule:?} n {step}: n_3 {n3}"
        );
    }
    // At 10⁶ samples the bound is not vacuous under either rule.
    assert!(previous_bound < 1.0, "{rule:?}: vacuous final bound");
    // The floor keeps q_α ≥ 0.01 (p_1 + p_2) > 0, so the contributions have a
    // finite variance and the one-sample estimate has an honest error bar.
    let e = mis.estimate().unwrap();
    println!(
        "{rule:?}: estimate {} ± {}, α {:?}",
        e.value,
        e.standard_error,
        mis.alpha()
    );
    stats::assert_within(
        e.value,
        stats::exact_mu(Example::Three),
        e.standard_error,
        K,
        "estimate",
    );
}

#[test]
fn inverse_variance_survives_the_heavy_tail() {
    heavy_tail_run(Rule::InverseVariance, 1);
}

#[test]
fn inverse_second_moment_survives_the_heavy_tail() {
    heavy_tail_run(Rule::InverseSecondMoment, 1);
}
