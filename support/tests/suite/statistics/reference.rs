//! The pure rule function on SPEC §6's exact moments reproduces SPEC's α
//! table, and the shared quadrature reproduces SPEC's moments and variances.

#![allow(clippy::needless_range_loop)]

use misalloc::{allocate, Rule};
use misalloc_support::spec::{self, Example};

/// SPEC prints α with three decimals, so a correct α is within half a unit of
/// the last digit, 5e-4, of the printed one.
const PRINTED_ALPHA: f64 = 5e-4;

#[test]
fn every_rule_reproduces_the_alpha_table() {
    for row in spec::table() {
        let costs = if row.with_costs { spec::COSTS } else { [1.0; 3] };
        let alpha = allocate(row.rule, &row.example.technique_moments(), &costs, 0.0).unwrap();
        for (got, want) in alpha.as_array().iter().zip(&row.alpha) {
            assert!(
                (got - want).abs() <= PRINTED_ALPHA,
                "{:?} {:?} costs={}: {:?} vs {:?}",
                row.example,
                row.rule,
                row.with_costs,
                alpha.as_array(),
                row.alpha
            );
        }
    }
}

#[test]
fn meq_efficient_reproduces_the_eq_49_fixed_point() {
    let alpha = allocate(Rule::MEqEfficient, &Example::One.technique_moments(), &spec::COSTS, 0.0).unwrap();
    // SPEC prints four decimals.
    for (got, want) in alpha.as_array().iter().zip(&spec::MEQ_EFFICIENT_EXAMPLE_1) {
        assert!((got - want).abs() <= 5e-5, "{:?}", alpha.as_array());
    }
}

#[test]
fn heavy_tail_moments_put_technique_3_on_the_floor() {
    // Example 3: m²_3 = v_3 = +∞, so 1/v and 1/m² give technique 3 zero weight.
    for rule in [Rule::InverseVariance, Rule::InverseSecondMoment] {
        let alpha = allocate(rule, &Example::Three.technique_moments(), &[1.0; 3], 0.01).unwrap();
        assert_eq!(alpha.as_array()[2], 0.01, "{rule:?}");
        assert!(alpha.as_array().iter().all(|a| a.is_finite()));
    }
}

/// SPEC's moments are printed to seven significant digits.
fn assert_close(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= 1e-6 * want.abs().max(1.0),
        "{what}: {got} vs {want}"
    );
}

#[test]
#[allow(clippy::needless_range_loop)] // i indexes rows of the table and the pdfs alike
fn quadrature_reproduces_the_spec_moments() {
    let s = |x: f64| spec::pdfs(x).iter().sum::<f64>();
    for ex in Example::ALL {
        let table = ex.moments();
        let mu = spec::integrate_domain(|x| ex.f(x));
        assert_close(mu, ex.mu(), "mu");
        // `i` indexes a column of the 5×3 table and the pdf array alike.
        for i in 0..3 {
            let mu_eq = spec::integrate_domain(|x| spec::pdfs(x)[i] * ex.f(x) / s(x));
            let m2_eq = spec::integrate_domain(|x| spec::pdfs(x)[i] * (ex.f(x) / s(x)).powi(2));
            assert_close(mu_eq, table[0][i], "mu_eq");
            assert_close((m2_eq - mu_eq * mu_eq).sqrt(), table[1][i], "sigma_eq");
            assert_close(m2_eq.sqrt(), table[2][i], "M_eq");
            if table[3][i].is_finite() {
                let m2 = spec::integrate_domain(|x| ex.f(x).powi(2) / spec::pdfs(x)[i]);
                assert_close(m2, table[3][i], "m2");
                assert_close(m2 - mu * mu, table[4][i], "v");
            }
        }
    }
}

#[test]
fn quadrature_reproduces_the_spec_variances() {
    // Variances are printed to five significant digits; α to three decimals is
    // recomputed exactly from the rule so the comparison is not blurred by it.
    for row in spec::table() {
        let costs = if row.with_costs { spec::COSTS } else { [1.0; 3] };
        let alpha = *allocate(row.rule, &row.example.technique_moments(), &costs, 0.0)
            .unwrap()
            .as_array();
        for (got, want, what) in [
            (spec::v1_one_sample(row.example, &alpha), row.v1_one, "V1one"),
            (spec::v1_multi_balance(row.example, &alpha), row.v1_mb, "V1mb"),
            (spec::v1_equal_weights(row.example, &alpha), row.v1_ew, "V1ew"),
        ] {
            assert!(
                (got - want).abs() <= 5e-5 * want + 1e-9,
                "{:?} {:?} costs={} {what}: {got} vs {want}",
                row.example,
                row.rule,
                row.with_costs
            );
        }
    }
}

#[test]
fn samplers_invert_their_cdfs() {
    // The empirical mean of each sampler over a stratified grid of u matches
    // ∫ x p_k(x) dx; the midpoint rule in u has error O(1/n²) ≈ 1e-8 here.
    for k in 0..3 {
        let n = 20_000;
        let mean = (0..n)
            .map(|j| spec::sample(k, (j as f64 + 0.5) / n as f64))
            .sum::<f64>()
            / n as f64;
        let exact = spec::integrate_domain(|x| x * spec::pdfs(x)[k]);
        assert!((mean - exact).abs() < 1e-6, "technique {k}: {mean} vs {exact}");
        for j in 0..=100 {
            let x = spec::sample(k, j as f64 / 100.0 * 0.999_999);
            assert!((spec::A..=spec::B).contains(&x));
        }
    }
}
