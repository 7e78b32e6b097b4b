//! Control variates (SPEC §7): `ControlVariates` as the estimator of a
//! `SampleAllocator` and as the pooled co-moments of a controlled `Batch`,
//! `fit_control_variates` on its own, and `PrecisionWeighted`.
//!
//! * States: after any stream of operations (valid and invalid samples, under
//!   every strategy) every invariant of the oracle holds, every refused call
//!   left the allocator and the batch bit for bit as they were, the estimate
//!   is never NaN, its standard error is `≥ 0` or `+∞`, and a fit that keeps
//!   no control variate is the plain mean of the contributions bit for bit.
//! * Merge: a fork merged back gives the co-moments of one sequential pass
//!   within the rounding of Welford and Chan, and the same fitted estimate
//!   within the rounding of the fit where the fit is well-conditioned.
//! * Symmetry: permuting the techniques (pdfs and weights together) changes
//!   the fitted estimate by rounding only.
//! * Exactness: for `f = Σ_k c_k p_k` the estimate is `Σ_k c_k` to rounding
//!   once there are more samples than techniques + 1, at every α.
//! * `PrecisionWeighted`: refused calls change nothing, the count is the
//!   number of accepted samples, the estimate is never NaN, merged forks add
//!   their counts.
//!
//! Tolerances of fitted values are derived below ([`fit_rounding`],
//! [`intercept_gain`], [`null_noise`]) from the float type's ε and the
//! magnitudes of the samples, and from how well the control variates are
//! conditioned, which the tests measure in `f64` on the state's own
//! co-moments ([`Conditioning`]). They are first-order worst cases, far above
//! the typical error (the largest seen is a few percent of them) and far
//! below a wrong combination or a wrongly kept direction. Where the data do
//! not decide which directions the fit keeps (a pivot or a spread within a
//! factor 16 of the fit's thresholds, or `n − 2` too few for every direction
//! the samples span, when rounding picks among them), the comparison of
//! fitted values is skipped; everything else is still checked.

use std::fmt::Debug;

use approx::assert_abs_diff_eq;
use misalloc::{
    fit_control_variates, select, Batch, CoMoments, Config, ControlVariates, Error, Mixture, PrecisionWeighted, Rule,
    SampleAllocator, Update,
};
use misalloc_support::oracle::{self, assert_same, assert_same_state, estimate_bits, same_bits, OracleFloat};
use proptest::collection::vec;
use proptest::prelude::*;

use super::config_persisting_to;
use super::float::TestFloat;
use super::stream::{clean_raw_of, raw_of, Corrupt, Raw};
use super::values::{config_of, floored_mixture_of, open_unit};

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/control_variates.txt"
    ))
}

// ---------------------------------------------------------------------------
// Samples
// ---------------------------------------------------------------------------

/// The pdfs of the techniques on `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Family {
    /// `p_k(x) = (k + 1) x^k`: distinct, so the `Z_k` span `N − 1` dimensions.
    Powers,
    /// `p_k(x) = 2x` for every technique: every `Z_k` is zero but for rounding.
    Identical,
}

/// The integrand.
#[derive(Clone, Copy, Debug)]
enum Integrand {
    /// `c_0 + c_1 x + c_2 x²` (zero when every coefficient is).
    Quadratic([f64; 3]),
    /// `Σ_k c_k p_k(x)` of the pdfs as passed: in their span.
    Span([f64; 8]),
}

/// Where the samples come from: the pdfs, the integrand, and the scales of
/// both (`f_scale` may be zero, negative, near `MAX_ABS` or tiny; `pdf_scale`
/// may make the pdfs subnormal or huge). Values are computed in `f64` and
/// rounded to the state's type once, as a caller with `f64` samplers would.
#[derive(Clone, Copy, Debug)]
struct Source {
    family: Family,
    integrand: Integrand,
    f_scale: f64,
    pdf_scale: f64,
}

impl Source {
    /// The point technique `k` draws from `u ∈ (0, 1)` (inverse CDF).
    fn point(&self, k: usize, u: f64) -> f64 {
        match self.family {
            Family::Powers => u.powf(1.0 / (k as f64 + 1.0)),
            Family::Identical => u.sqrt(),
        }
    }

    /// The pdfs at `x`, in the state's type.
    fn pdfs<const N: usize, F: TestFloat>(&self, x: f64) -> [F; N] {
        core::array::from_fn(|k| {
            let p = match self.family {
                Family::Powers => (k as f64 + 1.0) * x.powi(k as i32),
                Family::Identical => 2.0 * x,
            };
            F::from_f64(self.pdf_scale * p)
        })
    }

    /// `f` at `x`, with the pdfs as passed (the span integrand is formed from
    /// them, exactly in `f64`, then rounded once).
    fn f<const N: usize, F: TestFloat>(&self, x: f64, pdfs: &[F; N]) -> F {
        let f = match self.integrand {
            Integrand::Quadratic([c0, c1, c2]) => c0 + c1 * x + c2 * x * x,
            Integrand::Span(c) => pdfs.iter().zip(&c).map(|(p, c)| c * p.to_f64()).sum(),
        };
        F::from_f64(self.f_scale * f)
    }

    /// A sample as drawn (technique, `f`, pdfs), with its corruption applied.
    fn realise<const N: usize, F: TestFloat>(&self, raw: &Raw<F>) -> (usize, F, [F; N]) {
        let x = self.point(raw.technique, raw.u);
        let mut pdfs = self.pdfs::<N, F>(x);
        let mut f = self.f(x, &pdfs);
        let mut technique = raw.technique;
        match raw.corrupt {
            None => {}
            Some(Corrupt::F(v)) => f = v,
            Some(Corrupt::Pdf(k, v)) => pdfs[k % N] = v,
            Some(Corrupt::Index(i)) => technique = i,
        }
        (technique, f, pdfs)
    }

    /// A sample drawn from the mixture `α` with `u` (the technique) and `v`
    /// (the point), uncorrupted.
    fn draw<const N: usize, F: TestFloat>(&self, alpha: &Mixture<N, F>, u: F, v: f64) -> (usize, F, [F; N]) {
        let technique = select(alpha, u);
        self.realise(&Raw {
            technique,
            u: v,
            corrupt: None,
        })
    }
}

fn coefficient() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 4 => -4.0..4.0f64]
}

fn integrand() -> impl Strategy<Value = Integrand> {
    prop_oneof![
        2 => proptest::array::uniform3(coefficient()).prop_map(Integrand::Quadratic),
        1 => proptest::array::uniform8(coefficient()).prop_map(Integrand::Span),
    ]
}

fn family() -> impl Strategy<Value = Family> {
    prop_oneof![4 => Just(Family::Powers), 1 => Just(Family::Identical)]
}

/// Any source: `f` zero, negative, tiny or near the magnitude limit
/// ([`TestFloat::edge_scale`]); pdfs normal, subnormal (the smallest normal
/// over `2^k`) or near `MAX_ABS`.
fn source_of<F: TestFloat>() -> impl Strategy<Value = Source> {
    let f_scale = prop_oneof![
        6 => Just(1.0),
        1 => Just(-1.0),
        1 => Just(0.0),
        1 => (-40i32..40).prop_map(|e| 2f64.powi(e)),
        1 => F::edge_scale(),
    ];
    let small = F::MIN_NORMAL.to_f64();
    let big = F::MAX_ABS.to_f64();
    let pdf_scale = prop_oneof![
        6 => Just(1.0),
        1 => (-30i32..30).prop_map(|e| 2f64.powi(e)),
        1 => (1i32..24).prop_map(move |k| small * 2f64.powi(-k)),
        1 => (0i32..8).prop_map(move |k| big * 2f64.powi(-k)),
    ];
    (family(), integrand(), f_scale, pdf_scale).prop_map(|(family, integrand, f_scale, pdf_scale)| Source {
        family,
        integrand,
        f_scale,
        pdf_scale,
    })
}

/// A source far from the magnitude limits (`f` and the pdfs of order one), of
/// distinct or identical pdfs.
fn moderate_source() -> impl Strategy<Value = Source> {
    (family(), integrand()).prop_map(|(family, integrand)| Source {
        family,
        integrand,
        f_scale: 1.0,
        pdf_scale: 1.0,
    })
}

/// A source whose integrand is in the span of the pdfs, `f = Σ_k c_k p_k`,
/// with the pdfs scaled by a power of two (exactly).
fn span_source(n: usize) -> impl Strategy<Value = ([f64; 8], Source)> {
    let scale = prop_oneof![3 => Just(1.0), 1 => (-20i32..20).prop_map(|e| 2f64.powi(e))];
    (proptest::array::uniform8(coefficient()), family(), scale).prop_map(move |(mut c, family, pdf_scale)| {
        c[n..].fill(0.0);
        (
            c,
            Source {
                family,
                integrand: Integrand::Span(c),
                f_scale: 1.0,
                pdf_scale,
            },
        )
    })
}

// ---------------------------------------------------------------------------
// The conditioning of a fit, measured in f64
// ---------------------------------------------------------------------------

/// `ε` of the type, as an `f64`.
fn eps<F: TestFloat>() -> f64 {
    F::eps()
}

/// The fit's rank tolerance over `n` samples, as documented at
/// `fit_control_variates`: `min(2^7 √n ε, 2^-26)` in `f64`, `min(2^7 √n ε,
/// 2^-7)` in `f32`.
fn rank_tolerance<F: TestFloat>(n: u64) -> f64 {
    let cap = if F::NAME == "f32" {
        2f64.powi(-7)
    } else {
        2f64.powi(-26)
    };
    (128.0 * eps::<F>() * (n as f64).sqrt()).min(cap)
}

/// How a fit of these co-moments is conditioned, from the exact `f64`
/// widening of them: the elimination of `fit_control_variates` repeated in
/// `f64` along every order it could take (the first pivots are all 1, so
/// which direction comes first is decided by rounding: every direction whose
/// pivot is within `2^-10` of the largest is followed).
#[derive(Clone, Debug)]
struct Conditioning {
    /// The number of directions the fit keeps, the same along every order,
    /// when every pivot it keeps is at least 16 times the rank tolerance and
    /// the next one, if any, at most a sixteenth of it; `None` when the data
    /// leave it undecided.
    kept: Option<usize>,
    /// The smallest pivot kept, along any order (1 with none kept).
    smallest_pivot: f64,
    /// The largest `z̄ᵀ S_K⁻¹ z̄` over the kept set `K`, along any order.
    leverage: f64,
    /// The square roots of the sums of squared deviations of the `Z_k`.
    z_scale: Vec<f64>,
}

/// Every order of elimination the fit could take for `steps` steps from the
/// correlation matrix `a` and the scaled means `c` (of the directions `live`,
/// those of non-zero variance): for each, the pivots met (the last one
/// possibly not positive, where the elimination stops) and the leverage
/// `z̄ᵀ S_K⁻¹ z̄` of the directions taken, computed as the fit computes it.
fn orders(a: &[Vec<f64>], c: &[f64], live: &[bool], steps: usize) -> Vec<(Vec<f64>, f64)> {
    struct Walk<'a> {
        c0: &'a [f64],
        live: &'a [bool],
        steps: usize,
        out: Vec<(Vec<f64>, f64)>,
    }
    fn go(w: &mut Walk, a: Vec<Vec<f64>>, c: Vec<f64>, taken: Vec<usize>, pivots: Vec<f64>) {
        let n = a.len();
        let open: Vec<usize> = (0..n).filter(|&k| w.live[k] && !taken.contains(&k)).collect();
        let leverage = taken
            .iter()
            .zip(&pivots)
            .map(|(&k, &p)| w.c0[k] * c[k] / p)
            .sum::<f64>();
        if taken.len() == w.steps || open.is_empty() {
            w.out.push((pivots, leverage));
            return;
        }
        let best = open.iter().map(|&k| a[k][k]).fold(f64::NEG_INFINITY, f64::max);
        for &p in open.iter().filter(|&&k| a[k][k] >= best - best.abs() * 2f64.powi(-10)) {
            let pivot = a[p][p];
            let mut met = pivots.clone();
            met.push(pivot);
            if pivot.is_nan() || pivot <= 0.0 {
                w.out.push((met, leverage));
                continue;
            }
            let (mut a2, mut c2) = (a.clone(), c.clone());
            for i in (0..n).filter(|&i| i != p) {
                let factor = a[i][p] / pivot;
                for (t, r) in a2[i].iter_mut().zip(&a[p]) {
                    *t -= factor * r;
                }
                c2[i] -= factor * c[p];
            }
            let mut t2 = taken.clone();
            t2.push(p);
            go(w, a2, c2, t2, met);
        }
    }
    let mut w = Walk {
        c0: c,
        live,
        steps,
        out: Vec::new(),
    };
    go(&mut w, a.to_vec(), c.to_vec(), vec![], vec![]);
    w.out
}

impl Conditioning {
    fn of<const N: usize, F: TestFloat>(m: &CoMoments<N, F>) -> Self {
        let s: Vec<f64> = (0..N).map(|k| m.z_sum_sq_dev[k][k].to_f64().max(0.0).sqrt()).collect();
        // The fit leaves out a Z_k whose spread is rounding alone: a standard
        // deviation of at most `2 (N + 2) ε (1 + |z̄_k|)`. Within a factor 16
        // of that, which it does is decided by rounding.
        let noise: Vec<f64> = (0..N)
            .map(|k| 2.0 * (N as f64 + 2.0) * eps::<F>() * (1.0 + m.z_mean[k].to_f64().abs()) * (m.count as f64).sqrt())
            .collect();
        let live: Vec<bool> = s.iter().zip(&noise).map(|(&x, &floor)| x > 0.0 && x > floor).collect();
        let noise_decided = s
            .iter()
            .zip(&noise)
            .all(|(&x, &floor)| x == 0.0 || x >= 16.0 * floor || x <= floor / 16.0);
        let a: Vec<Vec<f64>> = (0..N)
            .map(|j| {
                (0..N)
                    .map(|k| {
                        if live[j] && live[k] {
                            m.z_sum_sq_dev[j.min(k)][j.max(k)].to_f64() / s[j] / s[k]
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        let c: Vec<f64> = (0..N)
            .map(|k| if live[k] { m.z_mean[k].to_f64() / s[k] } else { 0.0 })
            .collect();
        let most = (m.count.saturating_sub(2) as usize).min(N);
        let tolerance = rank_tolerance::<F>(m.count);
        let y_scale = m.y_sum_sq_dev.to_f64().max(0.0).sqrt();
        let paths = if y_scale > 0.0 {
            orders(&a, &c, &live, N)
        } else {
            vec![(vec![], 0.0)]
        };
        // The fit keeps the leading pivots above the tolerance, at most `most`
        // of them (`n − 2`). It is decided by the data when those are clearly
        // above it and the next one, if any, clearly below: then it keeps
        // every direction the samples span (whichever of several collinear
        // ones it drops). Where `n − 2` cuts it short of a further direction,
        // which ones it keeps is decided by rounding (the first pivots are all
        // 1), and so is its value.
        let mut kept: Option<usize> = None;
        let mut decided = true;
        let (mut smallest_pivot, mut leverage) = (1.0f64, 0.0f64);
        for (pivots, _) in &paths {
            let r = pivots.iter().take_while(|&&p| p > tolerance).count().min(most);
            let sure = pivots[..r].iter().all(|&p| p >= 16.0 * tolerance)
                && pivots.get(r).is_none_or(|&p| p <= tolerance / 16.0);
            decided &= sure && kept.is_none_or(|k| k == r);
            kept = Some(r);
        }
        // The leverage and the smallest pivot of the kept directions.
        if let (Some(r), true) = (kept, y_scale > 0.0) {
            for (pivots, l) in orders(&a, &c, &live, r) {
                smallest_pivot = pivots.iter().copied().fold(smallest_pivot, f64::min);
                leverage = leverage.max(l);
            }
        }
        // Without a spread of `Y` or a degree of freedom the fit keeps nothing,
        // whatever the rounding.
        let plain = y_scale == 0.0 || most == 0;
        Conditioning {
            kept: if plain {
                Some(0)
            } else if decided && noise_decided {
                kept
            } else {
                None
            },
            smallest_pivot,
            leverage: leverage.max(0.0),
            z_scale: s,
        }
    }
}

/// The largest magnitudes of `Y = f/q` and of each `Z_k = p_k/q − 1` over
/// the samples a state took, computed in `f64` from the values passed (the
/// state's own differ from them by rounding, which the bounds allow for).
#[derive(Clone, Debug, Default)]
struct Magnitudes {
    n: u64,
    y: f64,
    z: Vec<f64>,
    /// The largest `Σ_k |c_k| (p_k/q + 1)` for the coefficients of a span
    /// integrand (0 otherwise).
    span: f64,
}

impl Magnitudes {
    fn new(n: usize) -> Self {
        Magnitudes {
            z: vec![0.0; n],
            ..Magnitudes::default()
        }
    }

    fn add<const N: usize, F: TestFloat>(&mut self, f: F, weights: &[F; N], pdfs: &[F; N], c: Option<&[f64; 8]>) {
        let q: f64 = weights.iter().zip(pdfs).map(|(w, p)| w.to_f64() * p.to_f64()).sum();
        self.n += 1;
        self.y = self.y.max((f.to_f64() / q).abs());
        for (z, p) in self.z.iter_mut().zip(pdfs) {
            *z = z.max((p.to_f64() / q - 1.0).abs());
        }
        if let Some(c) = c {
            let s: f64 = pdfs.iter().zip(c).map(|(p, c)| c.abs() * (p.to_f64() / q + 1.0)).sum();
            self.span = self.span.max(s);
        }
    }
}

/// How far rounding can move the value `ȳ − β·z̄` of a fit of `N` control
/// variates over `n` samples, beyond what the samples themselves differ by:
///
/// * **accumulation**: Welford's recurrence and Chan's merge leave `ȳ` and
///   `z̄` within `8 n ε` of their largest magnitudes and the sums of products
///   within `16 n² ε` of the products of the largest magnitudes (the bounds
///   of the merge properties, `merge.rs`, for each entry). `ȳ − β·z̄` moves by
///   `8 n ε (M_y + Σ |β_k| M_k)` with the means; with the sums, `β` moves by
///   `S_K⁻¹ (ΔS_ZY − ΔS_ZZ β)`, and `z̄ · S_K⁻¹ v` is at most
///   `√(z̄ᵀ S_K⁻¹ z̄) · |D⁻¹ v| · √‖A_K⁻¹‖` in the correlation form
///   `S = D A D` (Cauchy–Schwarz), where the fit's diagonal pivoting (its
///   multipliers at most 1) gives `‖A_K⁻¹‖ ≤ 4^r / p_min` for `r` kept
///   directions of smallest pivot `p_min`;
/// * **the solve**: the elimination and the final sums, a few roundings of
///   each term, `(N + 1) ε (|ȳ| + Σ |β_k z̄_k|)`, amplified in `β` by at most
///   `4^r N / p_min`.
fn fit_rounding<F: TestFloat>(m: &Magnitudes, cond: &Conditioning, beta: &[f64], y_mean: f64, z_mean: &[f64]) -> f64 {
    let (n, e) = (m.n as f64, eps::<F>());
    let r = cond.kept.unwrap_or(0) as i32;
    let inverse = 4f64.powi(r) / cond.smallest_pivot;
    let weighted: f64 = m.y + beta.iter().zip(&m.z).map(|(b, z)| b.abs() * z).sum::<f64>();
    let means = 8.0 * n * e * weighted;
    let sums: f64 =
        m.z.iter()
            .zip(&cond.z_scale)
            .filter(|(_, &s)| s > 0.0)
            .map(|(z, s)| (16.0 * n * n * e * z * weighted / s).powi(2))
            .sum::<f64>()
            .sqrt();
    let accumulation = means + cond.leverage.sqrt() * sums * inverse.sqrt();
    let terms = y_mean.abs() + beta.iter().zip(z_mean).map(|(b, z)| (b * z).abs()).sum::<f64>();
    let solve = (beta.len() as f64 + 1.0) * e * terms * (1.0 + inverse * beta.len() as f64);
    accumulation + solve
}

/// `1 + √(n · z̄ᵀ S_K⁻¹ z̄)`: how much the intercept `ȳ − β·z̄` of a
/// least-squares fit can move when every sample's `Y − β·Z` moves by at most
/// one (the mean moves by one; `β` by `S_K⁻¹ Z_cᵀ v`, and
/// `|z̄ᵀ S_K⁻¹ Z_cᵀ v| ≤ √(z̄ᵀ S_K⁻¹ z̄) · |v|₂ ≤ √(n z̄ᵀ S_K⁻¹ z̄)` by
/// Cauchy–Schwarz, `Z_c S_K⁻¹ Z_cᵀ` being a projection).
fn intercept_gain(m: &Magnitudes, cond: &Conditioning) -> f64 {
    1.0 + (m.n as f64 * cond.leverage).sqrt()
}

fn co_moments_f64<const N: usize, F: TestFloat>(cv: &ControlVariates<N, F>) -> (f64, Vec<f64>) {
    let m = cv.co_moments();
    (m.y_mean.to_f64(), m.z_mean.iter().map(|z| z.to_f64()).collect())
}

fn beta_f64<const N: usize, F: TestFloat>(cv: &ControlVariates<N, F>) -> Vec<f64> {
    cv.fit()
        .map_or(vec![0.0; N], |f| f.coefficients.iter().map(|b| b.to_f64()).collect())
}

// ---------------------------------------------------------------------------
// States: operation streams
// ---------------------------------------------------------------------------

type CvAllocator<const N: usize, F> = SampleAllocator<N, F, ControlVariates<N, F>>;
type CvBatch<const N: usize, F> = Batch<N, F, ControlVariates<N, F>>;

#[derive(Clone, Debug)]
enum Op<F> {
    Record(Raw<F>),
    Learn(Raw<F>),
    /// `record_batch` into the controlled batch.
    RecordBatch(Raw<F>),
    /// `Batch::record` into the controlled batch alone.
    BatchRecord(Raw<F>),
    /// The batch becomes `plan_controlled_batch(budget, minimum)`.
    Plan(u32, u32),
    Update,
    /// A fork that records these samples, merged back.
    MergeFork(Vec<Raw<F>>),
    /// The state merged with a copy of itself.
    MergeItself,
}

fn op<F: TestFloat>(n: usize) -> impl Strategy<Value = Op<F>> {
    prop_oneof![
        10 => raw_of::<F>(n, 0.3).prop_map(Op::Record),
        3 => raw_of::<F>(n, 0.3).prop_map(Op::Learn),
        3 => raw_of::<F>(n, 0.3).prop_map(Op::RecordBatch),
        2 => raw_of::<F>(n, 0.3).prop_map(Op::BatchRecord),
        1 => (0u32..24, 0u32..4).prop_map(|(b, m)| Op::Plan(b, m)),
        3 => Just(Op::Update),
        1 => vec(raw_of::<F>(n, 0.2), 0..12).prop_map(Op::MergeFork),
        1 => Just(Op::MergeItself),
    ]
}

fn ops<F: TestFloat>(n: usize) -> impl Strategy<Value = Vec<Op<F>>> {
    vec(op::<F>(n), 0..96)
}

struct World<const N: usize, F: TestFloat> {
    mis: CvAllocator<N, F>,
    batch: CvBatch<N, F>,
    source: Source,
    /// The contributions `record` accepted, counted here.
    recorded: u64,
}

/// Every invariant of a controlled batch: its co-moments a valid state
/// (`oracle::control_variates`), counting the samples recorded, and
/// `controlled()` exactly when the batch is complete and not empty, then the
/// estimate of its co-moments.
fn check_batch<const N: usize, F: TestFloat>(batch: &CvBatch<N, F>) -> Result<(), TestCaseError> {
    let cv = batch.control_variates();
    oracle::control_variates(cv);
    let recorded: u64 = (0..N).map(|i| batch.recorded(i)).sum();
    prop_assert_eq!(cv.count(), recorded);
    match batch.controlled() {
        Ok(e) => {
            prop_assert!(batch.is_complete() && recorded > 0);
            prop_assert!(same_bits(&Some(e), &cv.estimate()));
        }
        Err(Error::BatchIncomplete) => prop_assert!(!batch.is_complete()),
        Err(Error::InvalidEstimate) => prop_assert!(batch.is_complete() && recorded == 0),
        Err(e) => prop_assert!(false, "controlled(): {e:?}"),
    }
    Ok(())
}

impl<const N: usize, F: TestFloat> World<N, F> {
    fn new(config: Config<N, F>, source: Source) -> Self {
        let mis = CvAllocator::<N, F>::with_estimator(config).expect("valid config");
        World {
            batch: mis.plan_controlled_batch(2 * N as u32, 1),
            mis,
            source,
            recorded: 0,
        }
    }

    /// Applies one operation, checking what it promises: a refused call
    /// changes neither the state nor the batch, bit for bit; then every
    /// invariant.
    fn apply(&mut self, op: &Op<F>) -> Result<(), TestCaseError> {
        let before = self.mis.clone();
        let batch_before = self.batch.clone();
        let unchanged = |w: &Self, what: &str| -> Result<(), TestCaseError> {
            assert_same_state(&before, &w.mis, what);
            prop_assert!(same_bits(&batch_before, &w.batch), "{what} changed the batch");
            Ok(())
        };
        match op {
            Op::Record(raw) => {
                let (t, f, p) = self.source.realise::<N, F>(raw);
                match self.mis.record(t, f, &p) {
                    Ok(c) => {
                        prop_assert!(c.is_finite());
                        self.recorded += 1;
                        prop_assert_eq!(self.mis.samples()[t], before.samples()[t] + 1);
                        // The estimator's ratio stream took exactly the
                        // contribution returned, in the state's unit (exact
                        // unless what was returned is subnormal).
                        let unit = self.mis.scale_exponent().unwrap_or(0);
                        if unit == 0 || c.abs() >= F::MIN_NORMAL {
                            let kept = F::from_f64(c.to_f64() * 2f64.powi(-unit));
                            let pushed = before.estimator().ratio_stream().pushed(kept).expect("accepted");
                            prop_assert!(same_bits(self.mis.estimator().ratio_stream(), &pushed));
                        }
                    }
                    Err(_) => unchanged(self, "record error")?,
                }
            }
            Op::Learn(raw) => {
                let (t, f, p) = self.source.realise::<N, F>(raw);
                match self.mis.learn(t, f, &p) {
                    Ok(()) => {
                        prop_assert_eq!(self.mis.samples()[t], before.samples()[t] + 1);
                        prop_assert!(
                            same_bits(self.mis.estimator(), before.estimator()),
                            "learn changed the estimator"
                        );
                    }
                    Err(e) => {
                        prop_assert_ne!(e, Error::ZeroMixtureDensity);
                        unchanged(self, "learn error")?;
                    }
                }
            }
            Op::RecordBatch(raw) => {
                let (t, f, p) = self.source.realise::<N, F>(raw);
                match self.mis.record_batch(&mut self.batch, t, f, &p) {
                    Ok(()) => {
                        prop_assert_eq!(self.batch.recorded(t), batch_before.recorded(t) + 1);
                        prop_assert!(same_bits(self.mis.estimator(), before.estimator()));
                    }
                    Err(_) => unchanged(self, "record_batch error")?,
                }
            }
            Op::BatchRecord(raw) => {
                let (t, f, p) = self.source.realise::<N, F>(raw);
                match self.batch.record(t, f, &p) {
                    Ok(()) => prop_assert_eq!(self.batch.recorded(t), batch_before.recorded(t) + 1),
                    Err(_) => unchanged(self, "Batch::record error")?,
                }
            }
            Op::Plan(budget, minimum) => {
                self.batch = self.mis.plan_controlled_batch(*budget, *minimum);
                prop_assert_eq!(self.batch.planned(), &self.mis.sample_budget(*budget, *minimum));
                prop_assert_eq!(self.batch.control_variates().count(), 0);
            }
            Op::Update => {
                if self.mis.update() != Update::Updated {
                    unchanged(self, "update without change")?;
                }
                prop_assert!(
                    same_bits(self.mis.estimator(), before.estimator()),
                    "update changed the estimator"
                );
            }
            Op::MergeFork(raws) => {
                let mut fork = self.mis.fork();
                prop_assert_eq!(fork.estimator().count(), 0);
                let mut forked = 0;
                for raw in raws {
                    let (t, f, p) = self.source.realise::<N, F>(raw);
                    forked += u64::from(fork.record(t, f, &p).is_ok());
                }
                self.merge(&before, &fork, forked, &batch_before)?;
            }
            Op::MergeItself => {
                let copy = self.mis.clone();
                let n = self.recorded;
                self.merge(&before, &copy, n, &batch_before)?;
            }
        }
        oracle::allocator_with(&self.mis);
        oracle::control_variates(self.mis.estimator());
        prop_assert_eq!(self.mis.estimator().count(), self.recorded);
        check_batch(&self.batch)?;
        Ok(())
    }

    fn merge(
        &mut self,
        before: &CvAllocator<N, F>,
        other: &CvAllocator<N, F>,
        recorded: u64,
        batch_before: &CvBatch<N, F>,
    ) -> Result<(), TestCaseError> {
        match self.mis.merge(other) {
            Ok(()) => {
                self.recorded += recorded;
                for i in 0..N {
                    prop_assert_eq!(self.mis.samples()[i], before.samples()[i] + other.samples()[i]);
                }
                prop_assert_eq!(oracle::bits(self.mis.alpha()), oracle::bits(before.alpha()));
                if other.estimator().count() == 0 {
                    prop_assert!(same_bits(self.mis.estimator(), before.estimator()), "merging no sample");
                }
            }
            Err(e) => {
                prop_assert_eq!(e, Error::Overflow);
                assert_same_state(before, &self.mis, "merge error");
            }
        }
        prop_assert!(same_bits(batch_before, &self.batch));
        Ok(())
    }
}

fn run_ops<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    source: Source,
    ops: &[Op<F>],
) -> Result<(), TestCaseError> {
    let mut world = World::new(config, source);
    oracle::allocator_with(&world.mis);
    check_batch(&world.batch)?;
    for op in ops {
        world.apply(op)?;
    }
    Ok(())
}

/// One plain run of the operations, to show that the streams reach what the
/// property checks (a fit that keeps control variates, a complete controlled
/// batch, merges, refusals): otherwise its invariants could hold vacuously.
fn reach_a_fit<F: TestFloat>() {
    let source = Source {
        family: Family::Powers,
        integrand: Integrand::Quadratic([1.0, -0.5, 2.0]),
        f_scale: 1.0,
        pdf_scale: 1.0,
    };
    let mut world = World::<3, F>::new(Config::new(Rule::MEq), source);
    let ok = |t: usize, u: f64| Raw::<F> {
        technique: t,
        u,
        corrupt: None,
    };
    for k in 0..12 {
        world.apply(&Op::Record(ok(k % 3, 0.05 + 0.075 * k as f64))).unwrap();
    }
    assert_eq!(world.mis.estimator().fit().unwrap().retained, 2);
    world.apply(&Op::Plan(3, 1)).unwrap();
    for t in 0..3 {
        world.apply(&Op::RecordBatch(ok(t, 0.3 + 0.2 * t as f64))).unwrap();
    }
    assert!(world.batch.controlled().is_ok());
    let before = world.mis.clone();
    world
        .apply(&Op::Record(Raw {
            corrupt: Some(Corrupt::Pdf(1, F::nan())),
            ..ok(0, 0.5)
        }))
        .unwrap();
    assert!(same_bits(&before, &world.mis));
    world.apply(&Op::MergeFork(vec![ok(0, 0.3), ok(2, 0.6)])).unwrap();
    world.apply(&Op::MergeItself).unwrap();
    assert_eq!(world.mis.estimator().count(), 28);
}

test_variants! {
    fn <F>() {
        reach_a_fit::<F>();
    }
    control_variate_operations_reach_a_fit = <f64>;
    control_variate_operations_reach_a_fit_f32 = <f32>;
}

proptest_variants! {
    /// After any sequence of operations on a state with control variates and
    /// a controlled batch, under any strategy, from any source (zero,
    /// negative, huge and tiny `f`; identical pdfs; subnormal and huge pdfs),
    /// every invariant holds, every refused call of `record`, `learn`,
    /// `record_batch`, `Batch::record` and `merge` changed nothing bit for
    /// bit, the estimate is never NaN with a standard error `≥ 0` or `+∞`,
    /// and a fit that keeps no control variate is the plain mean.
    fn <N, F>(config in config_of::<N, F>(), source in source_of::<F>(), ops in ops::<F>(N)) {
        run_ops(config, source, &ops)?;
    }
    control_variate_states_stay_valid_1 = <1, f64>;
    control_variate_states_stay_valid_2 = <2, f64>;
    control_variate_states_stay_valid_3 = <3, f64>;
    control_variate_states_stay_valid_1_f32 = <1, f32>;
    control_variate_states_stay_valid_2_f32 = <2, f32>;
    control_variate_states_stay_valid_3_f32 = <3, f32>;
}

// ---------------------------------------------------------------------------
// Merge, symmetry and exactness of the fitted estimate
// ---------------------------------------------------------------------------

/// `(N + 3) ε + |1 − Σ α_k|`: how far the computed `Σ_k α_k Z_k` of one sample
/// can be from its exact value `1 − Σ α_k` (each `Z_k = p_k/q − 1` rounds
/// three times, relative to `p_k/q`, and `Σ_k α_k p_k / q = 1`), plus the
/// constant itself. `α` is exactly collinear with the `Z_k` up to that
/// constant, which the intercept absorbs, so moving `β` along `α` by `t`
/// moves the fitted value by `t` times it.
fn null_noise<const N: usize, F: TestFloat>(alpha: &[F; N]) -> f64 {
    let sum: f64 = alpha.iter().map(|a| a.to_f64()).sum();
    (N as f64 + 3.0) * eps::<F>() + (1.0 - sum).abs()
}

/// `t` with `β_a − β_b ≈ t α` (least squares): how far apart along the null
/// direction two fits are (they may keep different ones of the collinear
/// directions).
fn along_alpha<const N: usize, F: TestFloat>(alpha: &[F; N], a: &[f64], b: &[f64]) -> f64 {
    let norm: f64 = alpha.iter().map(|x| x.to_f64().powi(2)).sum();
    alpha
        .iter()
        .zip(a.iter().zip(b))
        .map(|(x, (a, b))| x.to_f64() * (a - b))
        .sum::<f64>()
        / norm
}

/// The Welford/Chan bounds of `merge.rs` for one entry: a mean within
/// `8 n ε M`, a sum of products within `16 n² ε M_a M_b`, each with `8 n s`
/// for results in the subnormal range.
fn mean_bound<F: TestFloat>(n: u64, m: f64) -> f64 {
    let n = n as f64;
    8.0 * n * eps::<F>() * m + 8.0 * n * F::subnormal_step()
}

fn sum_bound<F: TestFloat>(n: u64, a: f64, b: f64) -> f64 {
    let n = n as f64;
    16.0 * n * n * eps::<F>() * a * b + 8.0 * n * F::subnormal_step()
}

fn assert_close(what: &str, a: f64, b: f64, tolerance: f64) -> Result<(), TestCaseError> {
    prop_assert!(
        (a - b).abs() <= tolerance,
        "{what}: {a:e} vs {b:e} (tolerance {tolerance:e})"
    );
    Ok(())
}

/// Two halves of a stream recorded into a state and its fork, merged, against
/// one sequential pass: the same count, co-moments within the Welford/Chan
/// bounds, and (where the fit is decided by the data) the same number of
/// control variates kept and the same fitted value within [`fit_rounding`]
/// of each, plus the null-direction slack: `|t| (|Σ α_k z̄_k| + (1 + √(n L))
/// h)`, `t` how far apart the two `β` are along `α`, `h` the
/// [`null_noise`].
fn merge_matches_one_pass<const N: usize, F: TestFloat>(
    source: Source,
    raws: &[Raw<F>],
    split: usize,
) -> Result<(), TestCaseError> {
    let split = split % (raws.len() + 1);
    let fresh = CvAllocator::<N, F>::with_estimator(Config::new(Rule::Equal)).expect("valid config");
    let (mut sequential, mut first) = (fresh.clone(), fresh);
    let mut second = first.fork();
    let alpha = *first.alpha();
    let mut mags = Magnitudes::new(N);
    for (k, raw) in raws.iter().enumerate() {
        let (t, f, p) = source.realise::<N, F>(raw);
        let half = if k < split { &mut first } else { &mut second };
        let a = sequential.record(t, f, &p);
        let b = half.record(t, f, &p);
        prop_assert_eq!(a.map(|c| c.to_bits64()), b.map(|c| c.to_bits64()));
        if a.is_ok() {
            mags.add(f, &alpha, &p, None);
        }
    }
    let mut merged = first.clone();
    merged.merge(&second)?;
    let (s, m) = (sequential.estimator(), merged.estimator());
    oracle::control_variates(m);
    prop_assert_eq!(s.count(), m.count());
    let n = s.count();
    let (cs, cm) = (s.co_moments(), m.co_moments());
    let w = |x: F| x.to_f64();
    assert_close("ȳ", w(cs.y_mean), w(cm.y_mean), mean_bound::<F>(n, mags.y))?;
    assert_close(
        "Σ(y − ȳ)²",
        w(cs.y_sum_sq_dev),
        w(cm.y_sum_sq_dev),
        sum_bound::<F>(n, mags.y, mags.y),
    )?;
    for j in 0..N {
        assert_close("z̄", w(cs.z_mean[j]), w(cm.z_mean[j]), mean_bound::<F>(n, mags.z[j]))?;
        let zy = sum_bound::<F>(n, mags.z[j], mags.y);
        assert_close("S_ZY", w(cs.zy_sum_dev[j]), w(cm.zy_sum_dev[j]), zy)?;
        for k in j..N {
            let zz = sum_bound::<F>(n, mags.z[j], mags.z[k]);
            assert_close("S_ZZ", w(cs.z_sum_sq_dev[j][k]), w(cm.z_sum_sq_dev[j][k]), zz)?;
        }
    }
    // Merging the empty fork of a state changes nothing.
    let mut again = sequential.clone();
    again.merge(&sequential.fork())?;
    assert_same_state(&sequential, &again, "merging an empty fork");
    let (Some(fs), Some(fm)) = (s.fit(), m.fit()) else {
        prop_assert_eq!(n, 0);
        return Ok(());
    };
    let (cond_s, cond_m) = (Conditioning::of(&cs), Conditioning::of(&cm));
    let (Some(r), Some(r_m)) = (cond_s.kept, cond_m.kept) else {
        return Ok(());
    };
    prop_assert_eq!((fs.retained, fm.retained), (r, r_m));
    prop_assert_eq!(r, r_m);
    let (bs, bm) = (beta_f64(s), beta_f64(m));
    let (ys, zs) = co_moments_f64(s);
    let (ym, zm) = co_moments_f64(m);
    let t = along_alpha(&alpha, &bm, &bs);
    let alpha_z: f64 = alpha.iter().zip(&zs).map(|(a, z)| a.to_f64() * z).sum();
    let gain = intercept_gain(&mags, &cond_s).max(intercept_gain(&mags, &cond_m));
    let null = t.abs() * (alpha_z.abs() + gain * null_noise(&alpha));
    let tolerance = 2.0
        * (fit_rounding::<F>(&mags, &cond_s, &bs, ys, &zs) + fit_rounding::<F>(&mags, &cond_m, &bm, ym, &zm) + null);
    assert_close("fitted value", w(fs.estimate.value), w(fm.estimate.value), tolerance)
}

proptest_variants! {
    /// A state and its fork, each recording part of a stream, merged, give
    /// the co-moments of one sequential pass within the rounding of Welford
    /// and Chan, and the same fitted estimate within the rounding of the fit
    /// where the fit is well-conditioned.
    fn <N, F>(
        source in moderate_source(),
        raws in vec(clean_raw_of::<F>(N), 0..120),
        split in any::<usize>(),
    ) {
        merge_matches_one_pass::<N, F>(source, &raws, split)?;
    }
    merged_control_variates_match_one_pass_2 = <2, f64>;
    merged_control_variates_match_one_pass_3 = <3, f64>;
    merged_control_variates_match_one_pass_2_f32 = <2, f32>;
    merged_control_variates_match_one_pass_3_f32 = <3, f32>;
}

/// A draw: the uniform number that selects the technique and the one that
/// places the point.
fn draws<F: TestFloat>(len: std::ops::Range<usize>) -> impl Strategy<Value = Vec<(F, f64)>> {
    vec(((0.0..1.0f64).prop_map(F::from_f64), open_unit()), len)
}

/// The same samples pushed with the techniques in another order (pdfs and
/// weights permuted together) give the same fitted value, within the
/// rounding of each fit, the null-direction slack, and the rounding that the
/// order of `q = Σ α_k p_k` changes in every `Y` and `Z_k`: `N ε (|Y| + Σ_k
/// |β_k| (|Z_k| + 1))` per sample, through [`intercept_gain`].
fn order_does_not_matter<const N: usize, F: TestFloat>(
    alpha: Mixture<N, F>,
    source: Source,
    draws: &[(F, f64)],
    perm: &[usize],
) -> Result<(), TestCaseError> {
    let permute = |x: &[F; N]| -> [F; N] { core::array::from_fn(|i| x[perm[i]]) };
    let a = alpha.as_array();
    let b = permute(a);
    let (mut cv_a, mut cv_b) = (ControlVariates::<N, F>::new(), ControlVariates::<N, F>::new());
    let mut mags = Magnitudes::new(N);
    for &(u, v) in draws {
        let (_, f, p) = source.draw(&alpha, u, v);
        let ya = cv_a.push(f, a, &p);
        let yb = cv_b.push(f, &b, &permute(&p));
        prop_assert_eq!(ya.is_ok(), yb.is_ok(), "{:?} vs {:?}", ya, yb);
        if ya.is_ok() {
            mags.add(f, a, &p, None);
        }
    }
    oracle::control_variates(&cv_a);
    oracle::control_variates(&cv_b);
    let (Some(fa), Some(fb)) = (cv_a.fit(), cv_b.fit()) else {
        prop_assert_eq!(cv_a.count(), 0);
        return Ok(());
    };
    let (ca, cb) = (
        Conditioning::of(&cv_a.co_moments()),
        Conditioning::of(&cv_b.co_moments()),
    );
    let (Some(r), Some(r_b)) = (ca.kept, cb.kept) else {
        return Ok(());
    };
    prop_assert_eq!((fa.retained, fb.retained), (r, r_b));
    let ba = beta_f64(&cv_a);
    // b's coefficients back in a's order.
    let bb_raw = beta_f64(&cv_b);
    let mut bb = vec![0.0; N];
    for (i, &k) in perm.iter().enumerate() {
        bb[k] = bb_raw[i];
    }
    let (ya, za) = co_moments_f64(&cv_a);
    let (yb, zb) = co_moments_f64(&cv_b);
    let mags_b = Magnitudes {
        z: perm.iter().map(|&k| mags.z[k]).collect(),
        ..mags.clone()
    };
    let gain = intercept_gain(&mags, &ca).max(intercept_gain(&mags, &cb));
    let t = along_alpha(a, &ba, &bb);
    let alpha_z: f64 = a.iter().zip(&za).map(|(a, z)| a.to_f64() * z).sum();
    let null = t.abs() * (alpha_z.abs() + gain * null_noise(a));
    let spread: f64 = mags.y + ba.iter().zip(&mags.z).map(|(b, z)| b.abs() * (z + 1.0)).sum::<f64>();
    let input = N as f64 * eps::<F>() * spread * gain;
    let tolerance = 2.0
        * (fit_rounding::<F>(&mags, &ca, &ba, ya, &za)
            + fit_rounding::<F>(&mags_b, &cb, &bb_raw, yb, &zb)
            + null
            + input);
    assert_close(
        "fitted value",
        fa.estimate.value.to_f64(),
        fb.estimate.value.to_f64(),
        tolerance,
    )?;
    prop_assert_eq!(fa.estimate.samples, fb.estimate.samples);
    Ok(())
}

proptest_variants! {
    /// Permuting the techniques (pdfs and mixture weights together, zero
    /// weights included) changes the fitted estimate by rounding only.
    fn <N, F>(
        alpha in floored_mixture_of::<N, F>(),
        source in moderate_source(),
        draws in draws::<F>(0..64),
        perm in Just((0..N).collect::<Vec<_>>()).prop_shuffle(),
    ) {
        order_does_not_matter(alpha, source, &draws, &perm)?;
    }
    fitted_estimate_does_not_depend_on_the_order_of_techniques_3 = <3, f64>;
    fitted_estimate_does_not_depend_on_the_order_of_techniques_3_f32 = <3, f32>;
}

/// `f = Σ_k c_k p_k`: then `Y = Σ_k c_k + Σ_k c_k Z_k` exactly, and once the
/// fit keeps the `N − 1` directions the `Z_k` span (more than `N + 1`
/// samples, conditioning decided by the data), its value is `Σ_k c_k` but
/// for rounding, at every α (zero weights and a floor included):
///
/// * each sample's `Y − Σ c_k − c·Z` is not zero but within
///   `(N + 2) ε Σ_k |c_k| (p_k/q + 1)` (the rounding of `f`, of `q`, of the
///   quotients and of the subtraction of 1), and the fit's `β` is `c + t α`
///   for the `t` that zeroes a dropped coefficient, so its residual
///   `Y − β·Z` also carries `t` times the [`null_noise`]; through
///   [`intercept_gain`] that bounds the value's distance from `Σ c_k`;
/// * plus [`fit_rounding`].
///
/// With identical pdfs every `Z_k` is zero but for rounding: the value is
/// `ȳ − β·z̄` with `ȳ = Σ c_k / Σ α_k` to `2 (N + 2) ε`, so within that
/// and `Σ |β_k z̄_k|` of `Σ c_k`.
fn span_is_exact<const N: usize, F: TestFloat>(
    alpha: Mixture<N, F>,
    (c, source): ([f64; 8], Source),
    draws: &[(F, f64)],
) -> Result<(), TestCaseError> {
    let a = alpha.as_array();
    let mut cv = ControlVariates::<N, F>::new();
    let mut mags = Magnitudes::new(N);
    for &(u, v) in draws {
        let (_, f, p) = source.draw(&alpha, u, v);
        let y = cv.push(f, a, &p);
        prop_assert!(y.is_ok(), "push({f:e}, {a:?}, {p:?}): {y:?}");
        mags.add(f, a, &p, Some(&c));
    }
    oracle::control_variates(&cv);
    let fit = cv.fit().expect("samples were pushed");
    let cond = Conditioning::of(&cv.co_moments());
    let Some(r) = cond.kept else {
        return Ok(());
    };
    prop_assert_eq!(fit.retained, r, "the fit keeps what the data decide: {:?}", cond);
    let exact: f64 = c[..N].iter().sum();
    let value = fit.estimate.value.to_f64();
    let beta = beta_f64(&cv);
    let (y_mean, z_mean) = co_moments_f64(&cv);
    let rounding = fit_rounding::<F>(&mags, &cond, &beta, y_mean, &z_mean);
    let e = eps::<F>();
    let tolerance = match source.family {
        Family::Identical => {
            let sum: f64 = a.iter().map(|x| x.to_f64()).sum();
            let shift: f64 = beta.iter().zip(&z_mean).map(|(b, z)| (b * z).abs()).sum();
            2.0 * (exact.abs() * ((1.0 / sum - 1.0).abs() + 2.0 * (N as f64 + 2.0) * e) + shift + rounding)
        }
        Family::Powers if r + 1 == N => {
            let t = along_alpha(a, &beta, &c[..N]);
            let off: f64 = (0..N).map(|k| (beta[k] - c[k] - t * a[k].to_f64()).abs()).sum();
            let largest = a.iter().map(|x| x.to_f64()).fold(0.0, f64::max);
            let residual = (N as f64 + 2.0) * e * mags.span + (t.abs() + off / largest) * null_noise(a);
            2.0 * (residual * intercept_gain(&mags, &cond) + rounding)
        }
        // The data do not show the span: nothing is claimed.
        Family::Powers => return Ok(()),
    };
    assert_close("Σ c_k", value, exact, tolerance)
}

proptest_variants! {
    /// For `f` in the span of the pdfs the control-variate estimate is
    /// `Σ_k c_k` within rounding, with more samples than techniques + 1, at
    /// every α tried.
    fn <N, F>(
        alpha in floored_mixture_of::<N, F>(),
        span in span_source(N),
        draws in draws::<F>(N + 2..48),
    ) {
        span_is_exact(alpha, span, &draws)?;
    }
    control_variates_are_exact_in_the_span_of_the_pdfs_1 = <1, f64>;
    control_variates_are_exact_in_the_span_of_the_pdfs_2 = <2, f64>;
    control_variates_are_exact_in_the_span_of_the_pdfs_3 = <3, f64>;
    control_variates_are_exact_in_the_span_of_the_pdfs_1_f32 = <1, f32>;
    control_variates_are_exact_in_the_span_of_the_pdfs_2_f32 = <2, f32>;
    control_variates_are_exact_in_the_span_of_the_pdfs_3_f32 = <3, f32>;
}

// ---------------------------------------------------------------------------
// fit_control_variates on any co-moments
// ---------------------------------------------------------------------------

/// A co-moment value: mostly ordinary (non-negative where it is a sum of
/// squares), sometimes anything a caller could pass.
fn co_moment<F: TestFloat>() -> impl Strategy<Value = F> {
    prop_oneof![4 => (-10.0..10.0f64).prop_map(F::from_f64), 1 => F::wild()]
}

fn co_moments_of<const N: usize, F: TestFloat>() -> impl Strategy<Value = CoMoments<N, F>> {
    let count = prop_oneof![Just(0u64), Just(1), Just(2), Just(3), 4u64..1000, Just(u64::MAX)];
    let square = prop_oneof![4 => (0.0..10.0f64).prop_map(F::from_f64), 1 => F::wild()];
    (
        count,
        co_moment::<F>(),
        square.clone(),
        proptest::array::uniform::<_, N>(co_moment::<F>()),
        proptest::array::uniform::<_, N>(proptest::array::uniform::<_, N>(co_moment::<F>())),
        proptest::array::uniform::<_, N>(square),
        proptest::array::uniform::<_, N>(co_moment::<F>()),
    )
        .prop_map(
            |(count, y_mean, y_sum_sq_dev, z_mean, mut z_sum_sq_dev, diagonal, zy_sum_dev)| {
                for (k, d) in diagonal.into_iter().enumerate() {
                    z_sum_sq_dev[k][k] = d;
                }
                CoMoments {
                    count,
                    y_mean,
                    y_sum_sq_dev,
                    z_mean,
                    z_sum_sq_dev,
                    zy_sum_dev,
                }
            },
        )
}

proptest_variants! {
    /// `fit_control_variates` on any co-moments (NaN, infinite, negative,
    /// subnormal and huge entries, inconsistent ones, counts 0 to
    /// `u64::MAX`): never a panic, `InvalidEstimate` exactly for what it
    /// documents, otherwise a finite value with a standard error `≥ 0` or
    /// `+∞` ([`oracle::fit_checked`]).
    fn <N, F>(m in co_moments_of::<N, F>()) {
        let _ = oracle::fit_checked(&m);
    }
    fit_of_any_co_moments_is_total_1 = <1, f64>;
    fit_of_any_co_moments_is_total_3 = <3, f64>;
    fit_of_any_co_moments_is_total_1_f32 = <1, f32>;
    fit_of_any_co_moments_is_total_3_f32 = <3, f32>;
}

// ---------------------------------------------------------------------------
// PrecisionWeighted
// ---------------------------------------------------------------------------

type PwAllocator<const N: usize, F> = SampleAllocator<N, F, PrecisionWeighted<F>>;

#[derive(Clone, Debug)]
enum PwOp<F> {
    Record(Raw<F>),
    Learn(Raw<F>),
    Update,
    MergeFork(Vec<Raw<F>>),
    MergeItself,
}

fn pw_ops<F: TestFloat>(n: usize) -> impl Strategy<Value = Vec<PwOp<F>>> {
    let op = prop_oneof![
        12 => raw_of::<F>(n, 0.2).prop_map(PwOp::Record),
        2 => raw_of::<F>(n, 0.3).prop_map(PwOp::Learn),
        2 => Just(PwOp::Update),
        1 => vec(raw_of::<F>(n, 0.1), 0..40).prop_map(PwOp::MergeFork),
        1 => Just(PwOp::MergeItself),
    ];
    vec(op, 0..120)
}

/// `PrecisionWeighted` as the estimator of a state: every refused call
/// changes nothing, the count is the number of contributions `record`
/// accepted (merges add theirs), the estimate is never NaN with a standard
/// error `≥ 0` or `+∞`, and merging a fork adds its count to its parent's.
fn precision_weighted_ops<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    source: Source,
    ops: &[PwOp<F>],
) -> Result<(), TestCaseError> {
    let mut mis = PwAllocator::<N, F>::with_estimator(config).expect("valid config");
    let mut accepted = 0u64;
    for op in ops {
        let before = mis.clone();
        match op {
            PwOp::Record(raw) => {
                let (t, f, p) = source.realise::<N, F>(raw);
                match mis.record(t, f, &p) {
                    Ok(c) => {
                        prop_assert!(c.is_finite());
                        accepted += 1;
                    }
                    Err(_) => assert_same_state(&before, &mis, "record error"),
                }
            }
            PwOp::Learn(raw) => {
                let (t, f, p) = source.realise::<N, F>(raw);
                match mis.learn(t, f, &p) {
                    Ok(()) => prop_assert!(same_bits(mis.estimator(), before.estimator())),
                    Err(_) => assert_same_state(&before, &mis, "learn error"),
                }
            }
            PwOp::Update => {
                if mis.update() != Update::Updated {
                    assert_same_state(&before, &mis, "update without change");
                }
            }
            PwOp::MergeFork(raws) => {
                let mut fork = mis.fork();
                let mut forked = 0;
                for raw in raws {
                    let (t, f, p) = source.realise::<N, F>(raw);
                    forked += u64::from(fork.record(t, f, &p).is_ok());
                }
                prop_assert_eq!(fork.estimator().count(), forked);
                match mis.merge(&fork) {
                    Ok(()) => {
                        accepted += forked;
                        prop_assert_eq!(mis.estimator().count(), before.estimator().count() + forked);
                    }
                    Err(e) => {
                        prop_assert_eq!(e, Error::Overflow);
                        assert_same_state(&before, &mis, "merge error");
                    }
                }
            }
            PwOp::MergeItself => {
                let copy = mis.clone();
                match mis.merge(&copy) {
                    Ok(()) => accepted *= 2,
                    Err(e) => {
                        prop_assert_eq!(e, Error::Overflow);
                        assert_same_state(&before, &mis, "merge error");
                    }
                }
            }
        }
        oracle::allocator_with(&mis);
        oracle::precision_weighted::<N, F>(mis.estimator());
        prop_assert_eq!(mis.estimator().count(), accepted);
        prop_assert_eq!(mis.estimate().map_or(0, |e| e.samples), accepted);
    }
    Ok(())
}

proptest_variants! {
    /// `PrecisionWeighted`: refused calls change nothing, the count is the
    /// number of accepted samples, the estimate is never NaN, and a merged
    /// fork adds its count.
    fn <N, F>(config in config_of::<N, F>(), source in source_of::<F>(), ops in pw_ops::<F>(N)) {
        precision_weighted_ops(config, source, &ops)?;
    }
    precision_weighted_states_stay_valid_1 = <1, f64>;
    precision_weighted_states_stay_valid_3 = <3, f64>;
    precision_weighted_states_stay_valid_1_f32 = <1, f32>;
    precision_weighted_states_stay_valid_3_f32 = <3, f32>;
}

// ---------------------------------------------------------------------------
// Named cases
// ---------------------------------------------------------------------------

/// Eight samples of three techniques (`p = 1, 2x, 3x²`) at `x ∈ [0.5, 0.51]`,
/// where `Z_2` and `Z_3` have correlation 0.9998: the pivot of the second
/// direction is `4.0 · 10⁻⁴`. For `f = p_1 − 2 p_2 + 3 p_3` (`∫ f = 2`) the
/// regression must keep both directions and give 2 to rounding. In `f32` the
/// fit once dropped the second direction (its fixed rank tolerance was
/// `2^-7`) and gave 1.671.
///
/// The tolerance: `f` and the pdfs are rounded to the type, so `Y − Σc − c·Z`
/// is not zero but of order `(N + 2)ε` relative to `Σ |c_k| p_k/q ≤ 6 · 3`;
/// the fit amplifies that by at most the inverse of its smallest pivot,
/// `1 / (4 · 10⁻⁴)`; twice that is the bound.
fn strongly_correlated_controls_are_kept<F: OracleFloat>() {
    let mut mis = SampleAllocator::<3, F, ControlVariates<3, F>>::with_estimator(Config::new(Rule::Equal)).unwrap();
    for j in 0..8u32 {
        let x = F::from_f64(0.5) + F::from_f64(0.01) * F::from_u32(j) / F::from_u32(7);
        let p = [F::ONE, F::from_f64(2.0) * x, F::from_f64(3.0) * x * x];
        let f = p[0] - F::from_f64(2.0) * p[1] + F::from_f64(3.0) * p[2];
        mis.record(j as usize % 3, f, &p).unwrap();
    }
    let fit = mis.estimator().fit().unwrap();
    assert_eq!(fit.retained, 2, "{fit:?}");
    let tolerance = 2.0 * 5.0 * F::eps() * 18.0 / 4.0e-4;
    assert_abs_diff_eq!(fit.estimate.value.to_f64(), 2.0, epsilon = tolerance);
    assert_eq!(mis.estimate(), Some(fit.estimate));
}

test_variants! {
    fn <F>() {
        strongly_correlated_controls_are_kept::<F>();
    }
    strongly_correlated_control_variates_are_kept = <f64>;
    strongly_correlated_control_variates_are_kept_f32 = <f32>;
}

/// One technique: `Z_1 = p/q − 1 = 0`, so no control variate can be kept and
/// the control-variate estimate is the plain mean of the contributions, value
/// and standard error bit for bit. With `f32` samples 0.3 and 3.1 it once was
/// not: the fit folded the Kahan compensation of the ratio stream into `ȳ`
/// and gave 1.6999999 where the plain estimate (and `ratio_stream().mean()`)
/// is 1.7.
fn without_controls_the_estimate_is_the_plain_one<F: OracleFloat>() {
    let mut cv = SampleAllocator::<1, F, ControlVariates<1, F>>::with_estimator(Config::new(Rule::Equal)).unwrap();
    let mut plain = SampleAllocator::<1, F>::new(Config::new(Rule::Equal)).unwrap();
    for f in [0.3, 3.1, 1.4, 8.8, 1.9, 6.2, -2.7, 0.0] {
        let f = F::from_f64(f);
        assert_eq!(cv.record(0, f, &[F::ONE]), plain.record(0, f, &[F::ONE]));
        let fit = cv.estimator().fit().unwrap();
        assert_eq!(fit.retained, 0);
        assert_eq!(
            fit.estimate.value.to_bits64(),
            cv.estimator().ratio_stream().mean().to_bits64()
        );
        assert_eq!(estimate_bits(cv.estimate()), estimate_bits(plain.estimate()));
    }
}

test_variants! {
    fn <F>() {
        without_controls_the_estimate_is_the_plain_one::<F>();
    }
    without_control_variates_the_estimate_is_the_plain_one = <f64>;
    without_control_variates_the_estimate_is_the_plain_one_f32 = <f32>;
}

/// `ControlVariates::push` refuses a non-finite `f` with `NonFiniteValue`, as
/// documented, and changes nothing; it once answered `Overflow` (the ratio
/// `f/q` was checked before `f`).
fn push_refuses_a_non_finite_value<F: OracleFloat>() {
    let mut cv = ControlVariates::<2, F>::new();
    let half = F::from_f64(0.5);
    cv.push(F::ONE, &[half, half], &[F::ONE, F::from_f64(2.0)]).unwrap();
    let before = cv.clone();
    for f in [F::QUIET_NAN, F::INFINITY, -F::INFINITY] {
        assert_eq!(cv.push(f, &[half, half], &[F::ONE, F::ONE]), Err(Error::NonFiniteValue));
        assert_same(&before, &cv, "push of a non-finite f");
        // Before the density too: a zero density does not hide it.
        assert_eq!(
            cv.push(f, &[F::ONE, F::ZERO], &[F::ZERO, F::ONE]),
            Err(Error::NonFiniteValue)
        );
    }
    assert_eq!(
        cv.push(F::ONE, &[F::ONE, F::ZERO], &[F::ZERO, F::ONE]),
        Err(Error::ZeroMixtureDensity)
    );
    assert_same(&before, &cv, "push of a sample outside the mixture");
}

test_variants! {
    fn <F>() {
        push_refuses_a_non_finite_value::<F>();
    }
    push_refuses_a_non_finite_value_with_non_finite_value = <f64>;
    push_refuses_a_non_finite_value_with_non_finite_value_f32 = <f32>;
}

/// An `f32` state counts at most `u32::MAX` samples, and
/// `PrecisionWeighted::pushed` refuses a sample beyond that total. A merge
/// must refuse it too: two states of 4 278 190 080 and 2 130 706 432 samples
/// (closed epochs of `2^31` and 0 samples, open ones of `127 · 2^24` each),
/// spread over two techniques so that no technique's own count overflows,
/// once merged into a state of 6.4 · 10⁹ samples, which then refused every
/// further sample. `merge` is `Overflow` now, and changes nothing.
#[test]
fn precision_weighted_merge_refuses_a_total_beyond_the_f32_count() {
    let state = |samples: usize| {
        let mut s =
            SampleAllocator::<2, f32, PrecisionWeighted<f32>>::with_estimator(Config::new(Rule::Equal)).unwrap();
        for k in 0..samples {
            s.record(k % 2, 1.0 + (k % 3) as f32, &[1.0, 1.0]).unwrap();
        }
        for _ in 0..24 {
            let copy = s.clone();
            s.merge(&copy).unwrap();
        }
        s
    };
    let (mut a, b) = (state(255), state(127));
    assert_eq!(a.estimator().count(), 255 << 24);
    assert_eq!(b.estimator().count(), 127 << 24);
    assert!(a
        .samples()
        .iter()
        .zip(b.samples())
        .all(|(x, y)| x + y <= u64::from(u32::MAX)));
    let before = a.clone();
    assert_eq!(a.merge(&b), Err(Error::Overflow));
    assert_same(&before, &a, "merge beyond the count");
    // A merge whose total fits still succeeds.
    let mut c = state(127);
    c.merge(&state(1)).unwrap();
    assert_eq!(c.estimator().count(), 128 << 24);
}

/// `fit_control_variates` refuses exactly what it documents: a negative
/// diagonal entry of `z_sum_sq_dev` (a sum of squares) is `InvalidEstimate`
/// (it was once taken as a direction of zero variance), and the lower
/// triangle, which it does not read, may hold anything (a NaN there was once
/// `InvalidEstimate`).
fn fit_refuses_what_it_documents<F: OracleFloat>() {
    let f = F::from_f64;
    let m = CoMoments::<2, F> {
        count: 10,
        y_mean: f(1.0),
        y_sum_sq_dev: f(8.0),
        z_mean: [f(0.1), f(-0.2)],
        z_sum_sq_dev: [[f(2.0), f(0.5)], [F::ZERO, f(3.0)]],
        zy_sum_dev: [f(1.0), f(-1.5)],
    };
    let fit = fit_control_variates(&m).unwrap();
    let mut lower = m;
    lower.z_sum_sq_dev[1][0] = F::QUIET_NAN;
    assert!(same_bits(&fit_control_variates(&lower).unwrap(), &fit));
    lower.z_sum_sq_dev[1][0] = F::INFINITY;
    assert!(same_bits(&fit_control_variates(&lower).unwrap(), &fit));
    for (j, k) in [(0, 0), (1, 1)] {
        let mut negative = m;
        negative.z_sum_sq_dev[j][k] = f(-1.0);
        assert_eq!(fit_control_variates(&negative), Err(Error::InvalidEstimate));
        negative.z_sum_sq_dev[j][k] = -F::ZERO;
        assert!(fit_control_variates(&negative).is_ok());
    }
    let mut upper = m;
    upper.z_sum_sq_dev[0][1] = F::QUIET_NAN;
    assert_eq!(fit_control_variates(&upper), Err(Error::InvalidEstimate));
}

test_variants! {
    fn <F>() {
        fit_refuses_what_it_documents::<F>();
    }
    fit_refuses_exactly_what_it_documents = <f64>;
    fit_refuses_exactly_what_it_documents_f32 = <f32>;
}

/// Three techniques with the same pdf `p = 2x`: every `Z_k = p/q − 1` is zero
/// but for the rounding of `p/q`, which the fit must not take for a control
/// variate (its documentation says identical pdfs are never kept). It once
/// did: the correlation form made the rounding noise look like any other
/// direction, and over 1000 stratified samples of `f = 1 + x` (`∫ f = 1.5`,
/// plain mean 1.490 with standard error 0.035) `β_1` came out at `−6.5 ·
/// 10^14` and the estimate at 1.542 in `f64` (`β_1 = 1.2 · 10^6`, 1.519 in
/// `f32`). Now no control variate is kept and the estimate is the plain one,
/// bit for bit.
fn identical_pdfs_give_no_control_variate<F: OracleFloat>() {
    let config = Config::<3, F>::new(Rule::Equal);
    let mut cv = SampleAllocator::<3, F, ControlVariates<3, F>>::with_estimator(config).unwrap();
    let mut plain = SampleAllocator::<3, F>::new(config).unwrap();
    for j in 0..1000u32 {
        let x = ((F::from_u32(j) + F::from_f64(0.5)) / F::from_u32(1000)).sqrt();
        let p = [F::from_f64(2.0) * x; 3];
        let f = F::ONE + x;
        assert_eq!(cv.record(j as usize % 3, f, &p), plain.record(j as usize % 3, f, &p));
    }
    let fit = cv.estimator().fit().unwrap();
    assert_eq!(fit.retained, 0, "{fit:?}");
    assert_eq!(estimate_bits(cv.estimate()), estimate_bits(plain.estimate()));
}

test_variants! {
    fn <F>() {
        identical_pdfs_give_no_control_variate::<F>();
    }
    identical_pdfs_are_no_control_variates = <f64>;
    identical_pdfs_are_no_control_variates_f32 = <f32>;
}

/// Where a plain state or batch accepts a sample, its control-variate twin
/// may refuse it with `Overflow`: when a share `p_k/q` is beyond `MAX_ABS`
/// (a technique the mixture, or the batch's plan, gives no weight, whose pdf
/// is huge at the sample), the control variate `Z_k` cannot be formed. The
/// refusal changes nothing, and the state goes on accepting other samples.
fn huge_shares_are_overflow<F: OracleFloat>() {
    let huge = F::MAX_ABS * F::from_f64(4.0);
    // A batch planning no sample of technique 1: `q_N = p_1`.
    let mut plain = Batch::<2, F>::new([1, 0]);
    let mut controlled = Batch::<2, F, ControlVariates<2, F>>::with_controls([1, 0]);
    assert_eq!(plain.record(0, F::ONE, &[F::ONE, huge]), Ok(()));
    let before = controlled.clone();
    assert_eq!(controlled.record(0, F::ONE, &[F::ONE, huge]), Err(Error::Overflow));
    assert!(same_bits(&before, &controlled));
    assert_eq!(controlled.record(0, F::ONE, &[F::ONE, F::ONE]), Ok(()));
    // A state whose `1/v` mixture left technique 1 no weight (floor 0: technique
    // 0's ratios are constant, so its weight is infinite).
    let config = Config::<2, F>::new(Rule::InverseVariance)
        .with_floor(F::ZERO)
        .with_warmup(misalloc::Warmup::new(2).unwrap());
    let mut plain = SampleAllocator::<2, F>::new(config).unwrap();
    let mut cv = SampleAllocator::<2, F, ControlVariates<2, F>>::with_estimator(config).unwrap();
    let half = F::from_f64(0.5);
    for (t, f, p) in [
        (0, F::ONE, [F::ONE, half]),
        (0, F::ONE, [F::ONE, F::from_f64(1.5)]),
        (1, F::ONE, [F::ONE, half]),
        (1, F::from_f64(3.0), [F::ONE, F::ONE]),
    ] {
        plain.record(t, f, &p).unwrap();
        cv.record(t, f, &p).unwrap();
    }
    assert_eq!((plain.update(), cv.update()), (Update::Updated, Update::Updated));
    assert_eq!(oracle::bits(cv.alpha()), oracle::bits(&[F::ONE, F::ZERO]));
    assert!(plain.record(0, F::ONE, &[F::ONE, huge]).is_ok());
    let before = cv.clone();
    assert_eq!(cv.record(0, F::ONE, &[F::ONE, huge]), Err(Error::Overflow));
    assert_same_state(&before, &cv, "record of a huge share");
    // Learning needs no control variate.
    assert_eq!(cv.learn(0, F::ONE, &[F::ONE, huge]), Ok(()));
    assert!(same_bits(cv.estimator(), before.estimator()));
}

test_variants! {
    fn <F>() {
        huge_shares_are_overflow::<F>();
    }
    shares_beyond_max_abs_are_overflow_with_control_variates = <f64>;
    shares_beyond_max_abs_are_overflow_with_control_variates_f32 = <f32>;
}
