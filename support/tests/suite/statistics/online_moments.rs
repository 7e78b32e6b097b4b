//! The streaming moments a `SampleAllocator` learns from each technique's own
//! samples match SPEC §6's exact moments within 4 standard errors, each
//! standard error computed from the very samples fed to it.

use misalloc::{Config, Rule, SampleAllocator};
use misalloc_support::spec::Example;
use misalloc_support::stats::{self, assert_within, Summary};

/// Samples per technique and example. At this size every standard error is at
/// least ~3e-4 of its quantity (the smallest: μ of Example 3 under p_1, whose
/// v_1 = 4.1 is small), so the 7 significant digits of SPEC's table (rounding
/// ≤ 5e-7 relative, 600× smaller) are exact for the purpose.
const SAMPLES: usize = 200_000;

/// 4 standard errors: a two-sided normal tail of 6.3e-5 per comparison, 0.3 %
/// for the 52 comparisons below together.
const K: f64 = 4.0;

/// Welford's recurrence and the two-pass sums of `Summary` agree to rounding:
/// both accumulate `n` terms, so their relative difference is at most of
/// order `n ε ≈ 4e-11` here; 1e-9 leaves room without hiding a real error.
const ROUNDING: f64 = 1e-9;

fn assert_same(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= ROUNDING * want.abs().max(1e-12),
        "{what}: streaming {got} vs two-pass {want}"
    );
}

#[test]
fn learned_moments_match_the_spec_table() {
    for (e, example) in Example::ALL.into_iter().enumerate() {
        let table = example.moments();
        let mu = stats::exact_mu(example);
        let mut mis = SampleAllocator::<3>::new(Config::new(Rule::Equal)).unwrap();
        for k in 0..3 {
            let mut rng = stats::rng(1000 + 10 * e as u64 + k as u64);
            // F = f/S and G = f/p_k, the two streams of SPEC §2, kept raw so the
            // test can compute their 4th moments.
            let (mut fs, mut gs) = (Vec::with_capacity(SAMPLES), Vec::with_capacity(SAMPLES));
            for _ in 0..SAMPLES {
                let (f, p) = stats::draw(example, k, &mut rng);
                mis.learn(k, f, &p).unwrap();
                fs.push(f / p.iter().sum::<f64>());
                gs.push(f / p[k]);
            }
            assert_eq!(mis.samples()[k], SAMPLES as u64);
            let m = mis.moments(k).unwrap();
            let f = Summary::of(&fs);
            let f2 = Summary::of_map(&fs, |x| x * x);
            let g = Summary::of(&gs);
            let g2 = Summary::of_map(&gs, |x| x * x);
            let what = |q: &str| format!("{example:?} technique {} {q}", k + 1);

            // The accumulator computes what the raw samples say.
            assert_same(m.mu_eq, f.mean, &what("mu_eq"));
            assert_same(m.sigma_eq, f.sd(), &what("sigma_eq"));
            assert_same(m.m_eq, f2.mean.sqrt(), &what("M_eq"));
            assert_same(m.mu, g.mean, &what("mu"));
            assert_same(m.second_moment, g2.mean, &what("m2"));
            assert_same(m.variance, g.var, &what("v"));

            // And what the raw samples say is SPEC's exact value, within 4 SE:
            // SE(mean) = sd/√n; SE(s²) = √((m4 − s⁴)/n); SE(√y) = SE(y)/(2√y).
            let m_eq_se = f2.se_mean() / (2.0 * m.m_eq);
            let mut checks = vec![
                ("mu_eq", m.mu_eq, table[0][k], f.se_mean()),
                ("sigma_eq", m.sigma_eq, table[1][k], f.se_sd()),
                ("M_eq", m.m_eq, table[2][k], m_eq_se),
                // For Example 3, technique 3, G has infinite variance but its
                // tail P(G > g) ∝ g⁻² has index exactly 2: G is in the domain of
                // attraction of the normal law, where the self-normalised mean
                // (Ḡ − μ)/(s/√n) is asymptotically standard normal (Giné, Götze
                // & Mason 1997). So sd/√n is still the honest error bar of μ.
                ("mu", m.mu, mu, g.se_mean()),
            ];
            // m²_3 and v_3 of Example 3 are infinite: nothing to compare with.
            if table[3][k].is_finite() {
                checks.push(("m2", m.second_moment, table[3][k], g2.se_mean()));
                checks.push(("v", m.variance, table[4][k], g.se_var()));
            }
            for (q, got, want, se) in checks {
                println!(
                    "{:>40}: {got:>12.6} vs {want:>12.6}  z = {:+.2}",
                    what(q),
                    (got - want) / se
                );
                assert_within(got, want, se, K, &what(q));
            }
        }
    }
}
