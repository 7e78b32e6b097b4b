//! With many samples the adaptive α of every rule converges to the α that
//! `allocate` gives SPEC's exact moments, within 4 standard errors of the α
//! estimate (delta method from the sampling error of the moments); and the
//! whole adaptive process is deterministic: the same seed gives the same bits.

use misalloc::{allocate, Config, Estimate, Rule, RunningEstimate, SampleAllocator, TechniqueMoments};
use misalloc_support::oracle::estimate_bits;
use misalloc_support::spec::{self, Example};
use misalloc_support::stats::{self, Summary};

const SAMPLES: u64 = 300_000;
const UPDATE_EVERY: u64 = 1000;
const FLOOR: f64 = 0.01;
const K: f64 = 4.0;

/// The six fields of `TechniqueMoments`, in a fixed order, for perturbing them.
fn fields(m: &TechniqueMoments) -> [f64; 6] {
    [m.mu_eq, m.sigma_eq, m.m_eq, m.mu, m.second_moment, m.variance]
}

fn with_field(m: &TechniqueMoments, field: usize, value: f64) -> TechniqueMoments {
    let mut f = fields(m);
    f[field] = value;
    TechniqueMoments {
        mu_eq: f[0],
        sigma_eq: f[1],
        m_eq: f[2],
        mu: f[3],
        second_moment: f[4],
        variance: f[5],
    }
}

/// `∂α_i / ∂θ_{k,field}` of `allocate` by central differences. The step is
/// 1e-6 relative: truncation error O(h²) ~1e-12, rounding ~1e-16/1e-6 = 1e-10
/// relative, both negligible next to the ~1e-3 standard errors they scale.
fn jacobian(rule: Rule, moments: &[TechniqueMoments; 3], costs: &[f64; 3]) -> [[[f64; 6]; 3]; 3] {
    let mut j = [[[0.0; 6]; 3]; 3];
    for (k, technique) in moments.iter().enumerate() {
        for (field, &x) in fields(technique).iter().enumerate() {
            let h = 1e-6 * x.abs().max(1e-3);
            let at = |v: f64| {
                let mut m = *moments;
                m[k] = with_field(technique, field, v);
                *allocate(rule, &m, costs, FLOOR).unwrap().as_array()
            };
            let (plus, minus) = (at(x + h), at(x - h));
            for (row, (p, m)) in j.iter_mut().zip(plus.iter().zip(&minus)) {
                row[k][field] = (p - m) / (2.0 * h);
            }
        }
    }
    j
}

/// The raw ratios one technique drew: `F = f/S`, `G = f/p_k`.
#[derive(Default)]
struct Raw {
    f: Vec<f64>,
    g: Vec<f64>,
}

/// Standard errors of the adaptive α by the delta method. Technique k's
/// moments are smooth functions of sample means over its own n_k iid samples,
/// so `θ̂_k − θ_k ≈ (1/n_k) Σ_j IF_k(x_j)` with influence functions
/// `F − μ_eq`, `((F − μ_eq)² − σ²_eq)/(2σ_eq)`, `(F² − M²_eq)/(2M_eq)`,
/// `G − μ`, `G² − m²`, `(G − μ)² − v`; and `α̂_i − α_i ≈ Σ_k J_ik · (θ̂_k − θ_k)`.
/// The techniques' samples are independent, so
/// `Var(α̂_i) ≈ Σ_k Var_j(J_ik · IF_k(x_j)) / n_k`.
fn alpha_standard_errors(j: &[[[f64; 6]; 3]; 3], moments: &[TechniqueMoments; 3], raw: &[Raw; 3]) -> [f64; 3] {
    let mut var = [0.0; 3];
    for (k, (m, r)) in moments.iter().zip(raw).enumerate() {
        for i in 0..3 {
            let influence: Vec<f64> =
                r.f.iter()
                    .zip(&r.g)
                    .map(|(&f, &g)| {
                        let phi = [
                            f - m.mu_eq,
                            ((f - m.mu_eq).powi(2) - m.sigma_eq.powi(2)) / (2.0 * m.sigma_eq),
                            (f * f - m.m_eq.powi(2)) / (2.0 * m.m_eq),
                            g - m.mu,
                            g * g - m.second_moment,
                            (g - m.mu).powi(2) - m.variance,
                        ];
                        phi.iter().zip(&j[i][k]).map(|(p, d)| p * d).sum()
                    })
                    .collect();
            var[i] += Summary::of(&influence).var / r.f.len() as f64;
        }
    }
    var.map(f64::sqrt)
}

/// One adaptive one-sample run of `SAMPLES`, with an update after the last
/// sample so that α is the rule applied to the final moments.
fn adaptive_run(example: Example, rule: Rule, costs: [f64; 3], seed: u64) -> (SampleAllocator<3>, [Raw; 3]) {
    let mut mis = SampleAllocator::<3>::new(Config::new(rule).with_costs(costs).with_floor(FLOOR)).unwrap();
    let mut raw: [Raw; 3] = Default::default();
    let mut rng = stats::rng(seed);
    for step in 1..=SAMPLES {
        let i = mis.select_rng(&mut rng);
        let (f, p) = stats::draw(example, i, &mut rng);
        mis.record(i, f, &p).unwrap();
        raw[i].f.push(f / p.iter().sum::<f64>());
        raw[i].g.push(f / p[i]);
        if step % UPDATE_EVERY == 0 {
            mis.update();
        }
    }
    mis.update();
    (mis, raw)
}

#[test]
fn adaptive_alpha_converges_to_the_exact_moment_alpha() {
    let mut settings = Vec::new();
    for rule in Rule::ALL {
        for costs in [[1.0; 3], spec::COSTS] {
            if rule != Rule::Equal || costs == [1.0; 3] {
                settings.push((Example::One, rule, costs));
            }
        }
    }
    // Example 3: the rules whose moments are finite there (1/v and 1/m² see an
    // infinite m²_3 and converge only logarithmically, see the heavy_tail module).
    for rule in [Rule::SigmaEq, Rule::MEq, Rule::MEqEfficient] {
        for costs in [[1.0; 3], spec::COSTS] {
            settings.push((Example::Three, rule, costs));
        }
    }
    for (n, (example, rule, costs)) in settings.into_iter().enumerate() {
        let (mis, raw) = adaptive_run(example, rule, costs, 9000 + n as u64);
        let estimated: [TechniqueMoments; 3] = [0, 1, 2].map(|k| mis.moments(k).unwrap());
        // SPEC's moments have 7 significant digits: α moves by ~1e-7, far
        // below the standard errors (~1e-3) it is compared at.
        let exact = *allocate(rule, &example.technique_moments(), &costs, FLOOR)
            .unwrap()
            .as_array();
        let se = alpha_standard_errors(&jacobian(rule, &estimated, &costs), &estimated, &raw);
        let alpha = mis.alpha();
        let what = format!("{example:?} {rule:?} costs {:?}", costs != [1.0; 3]);
        println!(
            "{what:>40}: α {:.4?} vs {:.4?}, SE {:?}, z {:+.2?}",
            alpha,
            exact,
            se.map(|s| format!("{s:.1e}")),
            [0, 1, 2].map(|i| (alpha[i] - exact[i]) / se[i])
        );
        for i in 0..3 {
            if rule == Rule::Equal {
                // No sampling error at all: the same bits as `allocate`.
                assert_eq!(alpha[i], exact[i], "{what}");
            } else {
                stats::assert_within(alpha[i], exact[i], se[i], K, &format!("{what} α_{}", i + 1));
            }
        }
    }
}

/// A mixed adaptive run: one-sample records with updates, then adaptive
/// batches; returns every α it used, the final state and both estimates.
fn mixed_run(rule: misalloc::Strategy, seed: u64) -> (Vec<[f64; 3]>, SampleAllocator<3>, Estimate, Estimate) {
    let config = Config::new(rule).with_costs(spec::COSTS).with_floor(0.02);
    let mut mis = SampleAllocator::<3>::new(config).unwrap();
    let mut rng = stats::rng(seed);
    let mut alphas = Vec::new();
    for step in 1..=5000 {
        let i = mis.select_rng(&mut rng);
        let (f, p) = stats::draw(Example::Three, i, &mut rng);
        mis.record(i, f, &p).unwrap();
        if step % 100 == 0 {
            mis.update();
            alphas.push(*mis.alpha());
        }
    }
    let mut running = RunningEstimate::new();
    for _ in 0..20 {
        let mut batch = mis.plan_batch(250, 2);
        let counts = *batch.planned();
        for (i, &n) in counts.iter().enumerate() {
            for _ in 0..n {
                let (f, p) = stats::draw(Example::Three, i, &mut rng);
                mis.record_batch(&mut batch, i, f, &p).unwrap();
            }
        }
        running.add(&batch.balance().unwrap()).unwrap();
        mis.update();
        alphas.push(*mis.alpha());
    }
    (
        alphas,
        mis.clone(),
        mis.estimate().unwrap(),
        running.estimate().unwrap(),
    )
}

#[test]
fn the_same_seed_gives_the_same_bits() {
    for rule in misalloc::Strategy::ALL {
        let (alphas_a, state_a, one_a, batches_a) = mixed_run(rule, 42);
        let (alphas_b, state_b, one_b, batches_b) = mixed_run(rule, 42);
        let to_bits = |v: &[[f64; 3]]| v.iter().map(|a| a.map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(to_bits(&alphas_a), to_bits(&alphas_b), "{rule:?}");
        assert_eq!(state_a, state_b, "{rule:?}");
        assert_eq!(estimate_bits(Some(one_a)), estimate_bits(Some(one_b)), "{rule:?}");
        assert_eq!(
            estimate_bits(Some(batches_a)),
            estimate_bits(Some(batches_b)),
            "{rule:?}"
        );
        // And the test can tell runs apart: another seed gives other numbers.
        let (_, _, one_c, batches_c) = mixed_run(rule, 43);
        assert_ne!(estimate_bits(Some(one_a)), estimate_bits(Some(one_c)), "{rule:?}");
        assert_ne!(
            estimate_bits(Some(batches_a)),
            estimate_bits(Some(batches_c)),
            "{rule:?}"
        );
        if rule != Rule::Equal.into() {
            // α itself moved during the run (it starts equal).
            assert!(alphas_a.iter().any(|a| *a != [1.0 / 3.0; 3]), "{rule:?}");
        }
    }
}
