//! The state invariants: α on the simplex and at least the floor, every
//! stored statistic finite and within its documented range, every derived
//! statistic defined exactly when documented, estimates a caller may use.

use super::float::{lit, OracleFloat};
use misalloc::{
    ControlVariates, DecayingAccumulator, Estimate, Estimator, Forgetting, Mixture, PrecisionWeighted, RunningMoments,
    SampleAllocator, TechniqueAccumulator, TechniqueMoments,
};

/// The simplex tolerance: `|Σ α − 1| ≤ SUM_ULPS · N · ε`, with `Σ α` summed in
/// index order as a caller would, in the crate's float type.
///
/// Why 4·N·ε is enough (ε = 2u, u the unit roundoff: 2⁻⁵³ in `f64`, 2⁻²⁴ in
/// `f32`): `normalise` divides by the maximum (exact up to u per weight, and a
/// common factor that cancels), sums N terms (relative error ≤ (N−1)u) and
/// divides each by the sum (u each), so its `Σ ŵ` is within about N·u of 1.
/// The floor step `α = f + (1 − N f) ŵ` adds ≤ 3u per weight relative to the
/// result and 2u on the spare mass. Summing the α again here costs another
/// (N−1)u. In all ≤ (2N + 4)u = (N + 2)ε ≤ 3Nε for N ≥ 1; 4Nε leaves margin
/// for the second-order terms (`(N u)²`, below 10⁻¹¹ even in `f32`).
/// `Mixture::uniform` (N roundings of 1/N) is within N·u.
pub const SUM_ULPS: f64 = 4.0;

/// Whether a floor is valid for `N` techniques as documented: `0 ≤ floor` and
/// `N · floor ≤ 1`, checked as `floor ≤ 1/N` in `f64` (so the equal weights
/// `1/N` are never below the floor; see the suite's fuzz_regressions), as the
/// documentation of `Error::InvalidFloor` says.
///
/// The floor is widened to `f64` first (exactly). For an `f32` floor (24
/// significant bits) and `N ≤ 8`, `N · floor` is then exact and the test is
/// the real-arithmetic condition `N · floor ≤ 1`: `fl32(1/3) = 0.33333334` is
/// *above* 1/3, so it is refused for N = 3, and `0.3333333`, the largest `f32`
/// below 1/3, is the largest valid floor. For `f64` floors it is the check the
/// crate makes, equal to the real condition for N = 1, 2, 3, 8 (`fl(1/N) ≤ 1/N`).
pub fn floor_valid<F: OracleFloat>(n: usize, floor: F) -> bool {
    let floor = floor.to_f64();
    floor >= 0.0 && floor <= 1.0 / n as f64 && n as f64 * floor <= 1.0
}

/// `4 · N · ε` of the float type.
pub fn simplex_tolerance<F: OracleFloat>(n: usize) -> f64 {
    SUM_ULPS * n as f64 * F::eps()
}

/// α is on the simplex and at least `floor`: every α_i finite, `α_i ≥ floor`,
/// `α_i ≥ 0`, `|Σ α − 1| ≤ 4 N ε` (Σ in `F`, in index order).
pub fn mixture<const N: usize, F: OracleFloat>(m: &Mixture<N, F>, floor: F) {
    let a = m.as_array();
    let tol = simplex_tolerance::<F>(N);
    let mut sum = F::ZERO;
    for (i, &x) in a.iter().enumerate() {
        assert!(x.is_finite(), "α[{i}] = {x:e} not finite: {a:?}");
        assert!(x >= F::ZERO, "α[{i}] = {x:e} negative: {a:?}");
        assert!(x >= floor, "α[{i}] = {x:e} below the floor {floor:e}: {a:?}");
        assert!(x.to_f64() <= 1.0 + tol, "α[{i}] = {x:e} above 1: {a:?}");
        sum += x;
    }
    let excess = sum.to_f64() - 1.0;
    assert!(excess.abs() <= tol, "Σα − 1 = {excess:e} (bound {tol:e}): {a:?}");
    assert_eq!(m.get(N), None);
    for (i, &x) in a.iter().enumerate() {
        assert_eq!(m.get(i).map(F::to_bits64), Some(x.to_bits64()));
    }
}

/// A valid [`RunningMoments`]: mean finite and at most `MAX_ABS`, sum of squared
/// deviations finite, non-negative and at most `MAX / 2`, and every derived
/// statistic defined exactly when documented and never NaN.
pub fn running<F: OracleFloat>(r: &RunningMoments<F>) {
    let (n, mean, ssd) = (r.count(), r.mean(), r.sum_sq_dev());
    assert!(n <= F::MAX_COUNT, "count {n} beyond the {} limit", F::NAME);
    assert!(mean.is_finite() && mean.abs() <= F::MAX_ABS, "mean {mean:e}");
    assert!(ssd >= F::ZERO && ssd <= F::MAX / lit(2.0), "ssd {ssd:e}");
    if n == 0 {
        assert_eq!(mean.to_bits64(), 0, "empty mean {mean:e}");
        assert_eq!(ssd.to_bits64(), 0, "empty ssd {ssd:e}");
    }
    match r.variance() {
        None => assert!(n < 2),
        Some(v) => {
            assert!(n >= 2);
            assert!(v.is_finite() && v >= F::ZERO, "variance {v:e}");
        }
    }
    match r.mean_square() {
        None => assert_eq!(n, 0),
        Some(m2) => assert!(n > 0 && m2.is_finite() && m2 >= F::ZERO, "mean square {m2:e}"),
    }
    match r.standard_error() {
        None => assert!(n < 2),
        Some(se) => assert!(n >= 2 && se.is_finite() && se >= F::ZERO, "standard error {se:e}"),
    }
}

/// Estimated moments of one technique: defined from two samples on, every field
/// finite, and the ones rules need to be non-negative are.
pub fn technique<F: OracleFloat>(t: &TechniqueAccumulator<F>) {
    let (eq, own) = (t.balance_stream(), t.own_stream());
    assert_eq!(eq.count(), t.count());
    assert_eq!(own.count(), t.count());
    running(&eq);
    running(&own);
    match t.moments() {
        None => assert!(t.count() < 2),
        Some(m) => {
            assert!(t.count() >= 2);
            moments_valid(&m);
        }
    }
}

/// The moments a state reports are those it keeps, in its unit `2^e`, times
/// `2^e` (the means, `σ_eq`, `M_eq`) and `2^2e` (`m²`, `v`): exactly where the
/// product is a normal number, never NaN.
fn reported_moments<F: OracleFloat>(
    reported: Option<TechniqueMoments<F>>,
    kept: Option<TechniqueMoments<F>>,
    unit: Option<i32>,
) {
    assert_eq!(reported.is_some(), kept.is_some(), "{reported:?} vs {kept:?}");
    let (Some(r), Some(k)) = (reported, kept) else { return };
    let e = unit.unwrap_or(0);
    let pairs = [
        (r.mu_eq, k.mu_eq, 1),
        (r.sigma_eq, k.sigma_eq, 1),
        (r.m_eq, k.m_eq, 1),
        (r.mu, k.mu, 1),
        (r.second_moment, k.second_moment, 2),
        (r.variance, k.variance, 2),
    ];
    for (got, kept, degree) in pairs {
        assert!(!got.is_nan(), "reported moment NaN from {kept:e}");
        let want = kept.into_f64() * 2f64.powi(degree * e);
        let normal = want == 0.0 || (want.abs() >= F::MIN_NORMAL.into_f64() && want.abs() <= F::MAX.into_f64());
        if normal && want.abs() >= 2f64.powi(-1000) && want.abs() <= 2f64.powi(1000) {
            assert_eq!(
                got.into_f64(),
                F::from_f64(want).into_f64(),
                "{kept:e} · 2^{}",
                degree * e
            );
        }
    }
}

/// What accumulated moments must satisfy to be fed to a rule: all finite, all
/// but the means non-negative.
pub fn moments_valid<F: OracleFloat>(m: &TechniqueMoments<F>) {
    for (name, x) in [("mu_eq", m.mu_eq), ("mu", m.mu)] {
        assert!(x.is_finite(), "{name} = {x:e}");
    }
    for (name, x) in [
        ("sigma_eq", m.sigma_eq),
        ("m_eq", m.m_eq),
        ("second_moment", m.second_moment),
        ("variance", m.variance),
    ] {
        assert!(x.is_finite() && x >= F::ZERO, "{name} = {x:e}");
    }
}

/// An estimate a caller may use: value finite, at least one sample, standard
/// error (and variance) never NaN and never negative.
pub fn estimate<F: OracleFloat>(e: &Estimate<F>) {
    assert!(e.value.is_finite(), "estimate value {:e}", e.value);
    assert!(!e.standard_error.is_nan(), "standard error NaN");
    assert!(e.standard_error >= F::ZERO, "standard error {:e}", e.standard_error);
    assert!(e.samples > 0);
    assert!(!e.variance().is_nan());
}

/// Every invariant of a [`SampleAllocator`] with the default estimator: those
/// of [`allocator_with`], and its estimate in the state's unit, the mean of
/// contributions each at most `MAX_ABS` there, is at most `MAX_ABS` too.
pub fn allocator<const N: usize, F: OracleFloat>(s: &SampleAllocator<N, F>) {
    allocator_with(s);
    if let Some(e) = Estimator::<N, F>::estimate(s.estimator()) {
        assert!(e.value.abs() <= F::MAX_ABS, "one-sample mean {:e}", e.value);
    }
}

/// Every invariant of a [`SampleAllocator`] whatever its estimator: the
/// configuration valid, α on the simplex and at least the floor, every
/// technique's accumulator valid, and the estimate, if any, one a caller may
/// use ([`estimate`]) with at most the type's count of samples and a standard
/// error that is infinite exactly below two samples.
pub fn allocator_with<const N: usize, F: OracleFloat, E: Estimator<N, F>>(s: &SampleAllocator<N, F, E>) {
    let config = s.config();
    assert!(config.validate().is_ok(), "a live state holds an invalid config");
    mixture(s.mixture(), config.floor());
    assert_eq!(s.alpha(), s.mixture().as_array());
    let samples = s.samples();
    for (i, n) in samples.iter().enumerate() {
        let t = s.technique(i).expect("technique in range");
        assert_eq!(t.count(), *n);
        technique(t);
        reported_moments(s.moments(i), t.moments(), s.scale_exponent());
    }
    if let Some(e) = s.scale_exponent() {
        assert!(e.abs() <= if F::NAME == "f64" { 1022 } else { 126 }, "unit 2^{e}");
    }
    assert!(s.technique(N).is_none());
    assert!(s.moments(N).is_none());
    // The counts and the finiteness of the error in the state's unit (in
    // the user's, an error beyond the float range is `+∞`).
    if let (Some(_), Some(e)) = (reported_estimate(s), s.estimator().estimate()) {
        assert!(e.samples <= F::MAX_COUNT, "{} one-sample contributions", e.samples);
        if e.samples >= 2 {
            assert!(
                e.standard_error.is_finite(),
                "se {:e} with {} samples",
                e.standard_error,
                e.samples
            );
        } else {
            assert_eq!(e.standard_error, F::INFINITY);
        }
    }
}

/// Every invariant of a [`SampleAllocator`] that forgets ([`Forgetting`]):
/// the configuration valid, α on the simplex and at least the floor, every
/// technique's [`decaying`] accumulator valid for the memory's retention, and
/// the estimate, if any, one a caller may use.
pub fn forgetting_allocator<const N: usize, F: OracleFloat, E: Estimator<N, F>>(
    s: &SampleAllocator<N, F, E, Forgetting<N, F>>,
) {
    merged_forgetting_allocator(s, 1.0);
}

/// [`forgetting_allocator`] for a state that merges may have combined from
/// up to `streams` streams (1 for a state that never merged; a merge adds the
/// two states' figures): `SampleAllocator::merge` adds the weights of the two
/// states, so each technique's weight is then bounded by `streams` times the
/// geometric series, not by the series ([`merged_decaying`]).
pub fn merged_forgetting_allocator<const N: usize, F: OracleFloat, E: Estimator<N, F>>(
    s: &SampleAllocator<N, F, E, Forgetting<N, F>>,
    streams: f64,
) {
    let config = s.config();
    assert!(config.validate().is_ok(), "a live state holds an invalid config");
    mixture(s.mixture(), config.floor());
    let retention = s.memory().retention();
    assert!(retention > F::ZERO && retention <= F::ONE, "retention {retention:e}");
    // The steps of the stream, saturating (merges can take every count near
    // `u64::MAX`).
    let steps = s.samples().iter().fold(0u64, |t, &n| t.saturating_add(n));
    for (i, n) in s.samples().iter().enumerate() {
        let t = s.technique(i).expect("technique in range");
        assert_eq!(t.count(), *n);
        merged_decaying(t, retention, steps, streams);
        reported_moments(s.moments(i), t.moments(), s.scale_exponent());
    }
    assert!(s.technique(N).is_none());
    assert!(s.moments(N).is_none());
    reported_estimate(s);
}

/// The estimate a state reports: its estimator's, one a caller may use
/// ([`estimate`]), in the state's unit, times `2^e` (value and standard
/// error; exactly where the product is a normal number, `±∞` only where it
/// is beyond the float range).
fn reported_estimate<const N: usize, F: OracleFloat, E: Estimator<N, F>, M: misalloc::Memory<N, F>>(
    s: &SampleAllocator<N, F, E, M>,
) -> Option<Estimate<F>> {
    let kept = s.estimator().estimate();
    let reported = s.estimate();
    assert_eq!(kept.is_some(), reported.is_some());
    let (Some(k), Some(r)) = (kept, reported) else {
        return None;
    };
    estimate(&k);
    assert_eq!(k.samples, r.samples);
    let e = s.scale_exponent().unwrap_or(0);
    for (kept, got) in [(k.value, r.value), (k.standard_error, r.standard_error)] {
        assert!(!got.is_nan(), "reported {got:e} of {kept:e}");
        let want = kept.into_f64() * 2f64.powi(e);
        if want.is_infinite() || want.abs() > F::MAX.into_f64() {
            assert!(
                got.is_infinite() && (got > F::ZERO) == (want > 0.0),
                "{kept:e} · 2^{e}: {got:e}"
            );
        } else if want == 0.0 || want.abs() >= F::MIN_NORMAL.into_f64() {
            assert_eq!(got.into_f64(), F::from_f64(want).into_f64(), "{kept:e} · 2^{e}");
        }
    }
    Some(r)
}

/// A [`DecayingAccumulator`] of retention `λ`: its weights finite and
/// non-negative, the total weight at most the geometric series `1/(1 − λ)`
/// (and the count) to rounding, the effective count `W²/W₂` between the
/// weight (every weight is at most 1, so `W₂ ≤ W`) and the count while the
/// squared weights are normal numbers, and the moments defined (and valid)
/// only where a variance is.
///
/// Rounding: `W` and `W₂` are each within `T ε` relative after `T` steps of
/// the stream (`steps`: a rounded multiplication per step, an addition per
/// own sample), so `W²/W₂` is within `(3T + 1) ε`; its bounds are checked
/// with `4(1 + T) ε`.
pub fn decaying<F: OracleFloat>(t: &DecayingAccumulator<F>, retention: F, steps: u64) {
    merged_decaying(t, retention, steps, 1.0);
}

/// [`decaying`] for an accumulator merged from up to `streams` streams: the
/// weight at most `streams / (1 − λ)` (each stream's at most the series,
/// and a merge adds them), with the same relative margin.
pub fn merged_decaying<F: OracleFloat>(t: &DecayingAccumulator<F>, retention: F, steps: u64, streams: f64) {
    let (w, ess) = (t.weight().to_f64(), t.effective_samples().to_f64());
    let eps = F::EPSILON.to_f64();
    assert!(w.is_finite() && w >= 0.0, "weight {w:e}");
    assert!(
        w <= t.count() as f64 * (1.0 + 4.0 * eps * (1.0 + steps as f64)),
        "weight {w:e} above the count {}",
        t.count()
    );
    let lambda = retention.to_f64();
    if lambda < 1.0 {
        let series = 1.0 / (1.0 - lambda);
        let bound = streams * series;
        assert!(
            w <= bound * (1.0 + 4.0 * eps * bound),
            "weight {w:e} above {streams} × 1/(1 − λ) = {bound:e}"
        );
    }
    // W ≤ W²/W₂ (every weight at most 1, so W₂ ≤ W) ≤ count (Cauchy–Schwarz).
    // The squared weights decay twice as fast as the weights and reach the
    // subnormal range first, where rounding is absolute (up to a subnormal
    // step per operation, so after `T` steps up to `T` of them) and may
    // flush `W₂` to zero while `W` is still positive (`effective_samples` is
    // then 0): the bounds hold to rounding while `W₂ ≥ W²/count` is at least
    // `(1 + T)` times the smallest normal number.
    let n = t.count() as f64;
    let margin = 1.0 + 4.0 * eps * (1.0 + steps as f64);
    assert!(ess.is_finite() && ess >= 0.0, "effective {ess:e}");
    let smallest_normal = F::subnormal_step() / F::eps();
    if w * w >= n * smallest_normal * (1.0 + steps as f64) {
        assert!(
            ess * margin >= w && ess <= n * margin,
            "effective {ess:e}, weight {w:e}, count {n}"
        );
    }
    for (name, x) in [("balance mean", t.balance_mean()), ("own mean", t.own_mean())] {
        assert!(x.is_finite() && x.abs() <= F::MAX_ABS, "{name} {x:e}");
    }
    match t.moments() {
        None => {}
        Some(m) => {
            assert!(w > 0.0);
            moments_valid(&m);
        }
    }
}

/// Every invariant of an estimator's state: [`running`] for the plain mean,
/// [`super::control_variates`], [`super::precision_weighted`].
pub trait ValidEstimator<const N: usize, F: OracleFloat>: Estimator<N, F> {
    /// Panics with what fails.
    fn check_invariants(&self);
}

impl<const N: usize, F: OracleFloat> ValidEstimator<N, F> for RunningMoments<F> {
    fn check_invariants(&self) {
        running(self);
    }
}

impl<const N: usize, F: OracleFloat> ValidEstimator<N, F> for ControlVariates<N, F> {
    fn check_invariants(&self) {
        super::control_variates(self);
    }
}

impl<const N: usize, F: OracleFloat> ValidEstimator<N, F> for PrecisionWeighted<F> {
    fn check_invariants(&self) {
        super::precision_weighted::<N, F>(self);
    }
}

/// Every invariant of a [`SampleAllocator`] whatever its estimator and
/// memory: [`allocator_with`] or, for a state of unknown history (a decoded
/// checkpoint may hold the weights of any number of merged streams),
/// [`merged_forgetting_allocator`] with no bound on the streams; and the
/// estimator's ([`ValidEstimator`]).
pub trait ValidState {
    /// Panics with what fails.
    fn check_invariants(&self);
}

impl<const N: usize, F: OracleFloat, E: ValidEstimator<N, F>> ValidState for SampleAllocator<N, F, E> {
    fn check_invariants(&self) {
        allocator_with(self);
        self.estimator().check_invariants();
    }
}

impl<const N: usize, F: OracleFloat, E: ValidEstimator<N, F>> ValidState
    for SampleAllocator<N, F, E, Forgetting<N, F>>
{
    fn check_invariants(&self) {
        merged_forgetting_allocator(self, f64::INFINITY);
        self.estimator().check_invariants();
    }
}
