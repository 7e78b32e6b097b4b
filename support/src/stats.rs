//! Monte Carlo support for the statistical tests: seeded uniforms, draws from
//! the SPEC §6 techniques, and sample statistics with honest standard errors.

use super::spec::{self, Example};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// A seeded generator; distinct seeds give independent-looking streams.
pub fn rng(seed: u64) -> XorShiftRng {
    XorShiftRng::seed_from_u64(seed)
}

/// A uniform `u ∈ [0, 1)` from 53 random bits, as the crate's selection uses.
pub fn uniform(rng: &mut XorShiftRng) -> f64 {
    misalloc::unit_interval(rng.next_u64())
}

/// One sample of technique `k` for `example`: `(f(x), [p_1(x), p_2(x), p_3(x)])`,
/// with `x` drawn by the inverse-CDF sampler of `p_k`.
pub fn draw(example: Example, k: usize, rng: &mut XorShiftRng) -> (f64, [f64; 3]) {
    let x = spec::sample(k, uniform(rng));
    (example.f(x), spec::pdfs(x))
}

/// `∫ f` by quadrature (256 panels × 20 nodes: far below any Monte Carlo error here).
pub fn exact_mu(example: Example) -> f64 {
    spec::integrate_domain(|x| example.f(x))
}

/// Sample statistics of a slice: mean, unbiased variance, central 4th moment.
#[derive(Clone, Copy, Debug)]
pub struct Summary {
    /// Number of values.
    pub n: f64,
    /// Sample mean.
    pub mean: f64,
    /// Sample variance, `n − 1` denominator.
    pub var: f64,
    /// Central fourth moment, `n` denominator.
    pub m4: f64,
}

impl Summary {
    /// Two-pass statistics of `xs` (at least two values).
    pub fn of(xs: &[f64]) -> Summary {
        let n = xs.len() as f64;
        assert!(xs.len() >= 2);
        let mean = xs.iter().sum::<f64>() / n;
        let (mut s2, mut s4) = (0.0, 0.0);
        for x in xs {
            let d = (x - mean) * (x - mean);
            s2 += d;
            s4 += d * d;
        }
        Summary {
            n,
            mean,
            var: s2 / (n - 1.0),
            m4: s4 / n,
        }
    }

    /// Statistics of `g(x)` over `xs`.
    pub fn of_map(xs: &[f64], g: impl Fn(f64) -> f64) -> Summary {
        Summary::of(&xs.iter().map(|&x| g(x)).collect::<Vec<_>>())
    }

    /// Sample standard deviation.
    pub fn sd(&self) -> f64 {
        self.var.sqrt()
    }

    /// Standard error of the mean, `s / √n`.
    pub fn se_mean(&self) -> f64 {
        (self.var / self.n).sqrt()
    }

    /// Standard error of the sample variance, `√((m4 − s⁴) / n)` (its large-n form).
    pub fn se_var(&self) -> f64 {
        ((self.m4 - self.var * self.var).max(0.0) / self.n).sqrt()
    }

    /// Sample kurtosis `m4 / s⁴`.
    pub fn kurtosis(&self) -> f64 {
        self.m4 / (self.var * self.var)
    }

    /// Standard error of the sample variance if the true variance is `null`:
    /// `null · √((κ̂ − 1) / n)` with `κ̂` the sample kurtosis.
    ///
    /// For tests of a variance against a stated value with few values this is
    /// the better calibrated form: `se_var` is self-normalised, and a low `s²`
    /// comes with a low `m4`, so it overstates low outliers. Simulated with
    /// 300 normal values, `(s² − σ²)/se_var` falls below −4 with probability
    /// 7e-4 (nominal 3e-5), the form here in either tail with ≤ 2.4e-4; with
    /// ≥ 2000 values both tails are ≈ 4e-5, near nominal, also for Laplace values.
    pub fn se_var_at(&self, null: f64) -> f64 {
        null * ((self.kurtosis() - 1.0).max(0.0) / self.n).sqrt()
    }

    /// Standard error of the sample standard deviation, by the delta method:
    /// `SE(s) = SE(s²) / (2 s)`.
    pub fn se_sd(&self) -> f64 {
        self.se_var() / (2.0 * self.sd())
    }
}

/// `|got − want| ≤ k · se`, with a message that shows the distance in standard errors.
#[track_caller]
pub fn assert_within(got: f64, want: f64, se: f64, k: f64, what: &str) {
    assert!(
        got.is_finite() && se.is_finite() && se > 0.0,
        "{what}: got {got}, se {se}"
    );
    let z = (got - want) / se;
    assert!(
        z.abs() <= k,
        "{what}: {got} vs {want}, off by {z:.2} standard errors ({se:.3e}); bound {k}"
    );
}

/// Asserts that the reported standard errors of independent run estimates are
/// honest: the mean reported `SE²` equals the realised variance `s²` of the
/// estimates within `k` standard errors of their difference.
///
/// Both have expectation `Var(estimate)` when each `SE²` is unbiased. The
/// error of `s²` is [`Summary::se_var_at`] the mean `SE²` (the null value),
/// that of the mean `SE²` is `sd(SE²)/√R`; they are combined as independent
/// (exactly so for normal estimates, where `s²` is independent of the means).
/// Returns `(mean SE² / s², z)` for the log.
#[track_caller]
pub fn assert_honest_errors(estimates: &[misalloc::Estimate], k: f64, what: &str) -> (f64, f64) {
    let values = Summary::of(&estimates.iter().map(|e| e.value).collect::<Vec<_>>());
    let reported = Summary::of(&estimates.iter().map(|e| e.variance()).collect::<Vec<_>>());
    let se = values.se_var_at(reported.mean).hypot(reported.se_mean());
    let z = (values.var - reported.mean) / se;
    assert!(
        z.abs() <= k,
        "{what}: mean SE² {} vs realised variance {}, off by {z:.2} standard errors ({se:.3e}); bound {k}",
        reported.mean,
        values.var
    );
    (reported.mean / values.var, z)
}
