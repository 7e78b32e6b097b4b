//! The invariants every target asserts, and bit-exact snapshots of states.
//!
//! A failed assertion panics, which libFuzzer reports as a crash.

use misalloc::{
    Batch, Error, Estimate, Mixture, RunningEstimate, RunningMoments, SampleAllocator, TechniqueAccumulator,
    TechniqueMoments, MAX_ABS,
};

/// The simplex tolerance: `|Σ α − 1| ≤ SUM_ULPS · N · ε`, with `Σ α` summed in
/// index order as a caller would.
///
/// Why 4·N·ε is enough (ε = 2u, u = 2⁻⁵³ the unit roundoff): `normalise`
/// divides by the maximum (exact up to u per weight, and a common factor that
/// cancels), sums N terms (relative error ≤ (N−1)u) and divides each by the sum
/// (u each), so its `Σ ŵ` is within about N·u of 1. The floor step
/// `α = f + (1 − N f) ŵ` adds ≤ 3u per weight relative to the result and 2u on
/// the spare mass. Summing the α again here costs another (N−1)u. In all
/// ≤ (2N + 4)u = (N + 2)ε ≤ 3Nε for N ≥ 1; 4Nε leaves margin for the
/// second-order terms. `Mixture::equal` (N roundings of 1/N) is within N·u.
pub const SUM_ULPS: f64 = 4.0;

/// Whether a floor is valid for `N` techniques as documented: `0 ≤ floor` and
/// `N · floor ≤ 1`, the latter checked as `floor ≤ 1/N` in `f64` (so the equal
/// weights `1/N` are never below the floor; see tests/fuzz_regressions.rs).
pub fn floor_valid(n: usize, floor: f64) -> bool {
    floor >= 0.0 && floor <= 1.0 / n as f64 && n as f64 * floor <= 1.0
}

/// `4 · N · ε`.
pub fn simplex_tolerance(n: usize) -> f64 {
    SUM_ULPS * n as f64 * f64::EPSILON
}

/// α is on the simplex and at least `floor`: every α_i finite, `α_i ≥ floor`,
/// `α_i ≥ 0`, `|Σ α − 1| ≤ 4 N ε`.
pub fn mixture<const N: usize>(m: &Mixture<N>, floor: f64) {
    let a = m.as_array();
    let mut sum = 0.0;
    for (i, &x) in a.iter().enumerate() {
        assert!(x.is_finite(), "α[{i}] = {x:e} not finite: {a:?}");
        assert!(x >= 0.0, "α[{i}] = {x:e} negative: {a:?}");
        assert!(x >= floor, "α[{i}] = {x:e} below the floor {floor:e}: {a:?}");
        assert!(x <= 1.0 + simplex_tolerance(N), "α[{i}] = {x:e} above 1: {a:?}");
        sum += x;
    }
    assert!(
        (sum - 1.0).abs() <= simplex_tolerance(N),
        "Σα − 1 = {:e} (bound {:e}): {a:?}",
        sum - 1.0,
        simplex_tolerance(N)
    );
    assert_eq!(m.get(N), None);
    for (i, &x) in a.iter().enumerate() {
        assert_eq!(m.get(i).map(f64::to_bits), Some(x.to_bits()));
    }
}

/// A valid [`RunningMoments`]: mean finite and at most `MAX_ABS`, sum of squared
/// deviations finite, non-negative and at most `MAX / 2`, and every derived
/// statistic defined exactly when documented and never NaN.
pub fn running(r: &RunningMoments) {
    let (n, mean, ssd) = (r.count(), r.mean(), r.sum_sq_dev());
    assert!(mean.is_finite() && mean.abs() <= MAX_ABS, "mean {mean:e}");
    assert!((0.0..=f64::MAX / 2.0).contains(&ssd), "ssd {ssd:e}");
    if n == 0 {
        assert_eq!(mean.to_bits(), 0, "empty mean {mean:e}");
        assert_eq!(ssd.to_bits(), 0, "empty ssd {ssd:e}");
    }
    match r.variance() {
        None => assert!(n < 2),
        Some(v) => {
            assert!(n >= 2);
            assert!(v.is_finite() && v >= 0.0, "variance {v:e}");
        }
    }
    match r.mean_square() {
        None => assert_eq!(n, 0),
        Some(m2) => assert!(n > 0 && m2.is_finite() && m2 >= 0.0, "mean square {m2:e}"),
    }
    match r.standard_error() {
        None => assert!(n < 2),
        Some(se) => assert!(n >= 2 && se.is_finite() && se >= 0.0, "standard error {se:e}"),
    }
}

/// Estimated moments of one technique: defined from two samples on, every field
/// finite, and the ones rules need to be non-negative are.
pub fn technique(t: &TechniqueAccumulator) {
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

/// What accumulated moments must satisfy to be fed to a rule: all finite, all
/// but the means non-negative.
pub fn moments_valid(m: &TechniqueMoments) {
    for (name, x) in [("mu_eq", m.mu_eq), ("mu", m.mu)] {
        assert!(x.is_finite(), "{name} = {x:e}");
    }
    for (name, x) in [
        ("sigma_eq", m.sigma_eq),
        ("m_eq", m.m_eq),
        ("second_moment", m.second_moment),
        ("variance", m.variance),
    ] {
        assert!(x.is_finite() && x >= 0.0, "{name} = {x:e}");
    }
}

/// An estimate a caller may use: value finite, at least one sample, standard
/// error (and variance) never NaN and never negative.
pub fn estimate(e: &Estimate) {
    assert!(e.value.is_finite(), "estimate value {:e}", e.value);
    assert!(!e.standard_error.is_nan(), "standard error NaN");
    assert!(e.standard_error >= 0.0, "standard error {:e}", e.standard_error);
    assert!(e.samples > 0);
    assert!(!e.variance().is_nan());
}

/// Every invariant of a [`SampleAllocator`].
pub fn allocator<const N: usize>(s: &SampleAllocator<N>) {
    let config = s.config();
    assert!(config.validate().is_ok(), "a live state holds an invalid config");
    mixture(s.mixture(), config.get_floor());
    assert_eq!(s.alpha(), s.mixture().as_array());
    let samples = s.samples();
    for (i, n) in samples.iter().enumerate() {
        let t = s.technique(i).expect("technique in range");
        assert_eq!(t.count(), *n);
        technique(t);
        assert_eq!(s.moments(i), t.moments());
    }
    assert!(s.technique(N).is_none());
    assert!(s.moments(N).is_none());
    if let Some(e) = s.estimate() {
        estimate(&e);
        assert!(e.value.abs() <= MAX_ABS, "one-sample mean {:e}", e.value);
        if e.samples >= 2 {
            assert!(
                e.standard_error.is_finite(),
                "se {:e} with {} samples",
                e.standard_error,
                e.samples
            );
        } else {
            assert_eq!(e.standard_error, f64::INFINITY);
        }
    }
}

/// A streaming 64-bit hash (FNV-1a over words, then a final mix) of the bits
/// read from a state: comparing two hashes is how "unchanged, bit for bit" is
/// checked without storing every word (a collision, 2⁻⁶⁴, would hide a change;
/// `PartialEq` is checked too). Kept branch-free because the coverage
/// instrumentation makes comparisons expensive.
#[derive(Clone, Copy, Debug)]
pub struct Bits(u64);

impl Bits {
    /// An empty hash.
    pub fn new() -> Self {
        Bits(0xcbf2_9ce4_8422_2325)
    }

    /// Adds a word.
    pub fn word(&mut self, x: u64) -> &mut Self {
        self.0 = (self.0 ^ x).wrapping_mul(0x0000_0100_0000_01b3).rotate_left(29);
        self
    }

    /// Adds a float's bits.
    pub fn float(&mut self, x: f64) -> &mut Self {
        self.word(x.to_bits())
    }

    /// Adds an optional estimate.
    pub fn estimate(&mut self, e: Option<Estimate>) -> &mut Self {
        match e {
            None => self.word(u64::MAX),
            Some(e) => self.float(e.value).float(e.standard_error).word(e.samples),
        }
    }

    /// The hash.
    pub fn finish(&self) -> u64 {
        let mut z = self.0;
        z = (z ^ (z >> 33)).wrapping_mul(0xff51_afd7_ed55_8ccd);
        z ^ (z >> 33)
    }
}

impl Default for Bits {
    fn default() -> Self {
        Self::new()
    }
}

/// The bits of every float (and every count) readable from a state, hashed, so
/// that "unchanged" can be checked bit for bit (`PartialEq` has `-0.0 == 0.0`).
pub fn allocator_bits<const N: usize>(s: &SampleAllocator<N>) -> u64 {
    let mut h = Bits::new();
    for &a in s.alpha() {
        h.float(a);
    }
    h.word(config_bits(s));
    h.estimate(s.estimate());
    for i in 0..N {
        if let Some(t) = s.technique(i) {
            for w in running_bits(&t.balance_stream())
                .into_iter()
                .chain(running_bits(&t.own_stream()))
            {
                h.word(w);
            }
            if let Some(m) = t.moments() {
                for w in moments_bits(&m) {
                    h.word(w);
                }
            }
        }
    }
    h.finish()
}

/// α, the configuration and the frozen flag, hashed.
pub fn alpha_config_bits<const N: usize>(s: &SampleAllocator<N>) -> u64 {
    let mut h = Bits::new();
    for &a in s.alpha() {
        h.float(a);
    }
    h.word(config_bits(s));
    h.finish()
}

fn config_bits<const N: usize>(s: &SampleAllocator<N>) -> u64 {
    let config = s.config();
    let mut h = Bits::new();
    for &c in config.get_costs() {
        h.float(c);
    }
    h.float(config.get_floor())
        .word(config.get_warmup())
        .word(config.get_rule() as u64)
        .word(u64::from(s.is_frozen()));
    h.finish()
}

/// Count, mean and sum of squared deviations as bits.
pub fn running_bits(r: &RunningMoments) -> [u64; 3] {
    [r.count(), r.mean().to_bits(), r.sum_sq_dev().to_bits()]
}

/// Every field as bits.
pub fn moments_bits(m: &TechniqueMoments) -> [u64; 6] {
    [
        m.mu_eq.to_bits(),
        m.sigma_eq.to_bits(),
        m.m_eq.to_bits(),
        m.mu.to_bits(),
        m.second_moment.to_bits(),
        m.variance.to_bits(),
    ]
}

/// The bits readable from a batch, hashed.
pub fn batch_bits<const N: usize>(b: &Batch<N>) -> u64 {
    let mut h = Bits::new();
    for (i, &n) in b.planned().iter().enumerate() {
        h.word(u64::from(n)).word(b.recorded(i));
    }
    h.word(u64::from(b.is_complete()));
    for e in [b.balance(), b.equal_weights()] {
        match e {
            Ok(e) => h.estimate(Some(e)),
            Err(err) => h.word(error_code(&err)),
        };
    }
    h.finish()
}

/// The bits readable from a running estimate, hashed.
pub fn running_estimate_bits(r: &RunningEstimate) -> u64 {
    let mut h = Bits::new();
    h.word(r.batches()).estimate(r.estimate());
    h.finish()
}

/// A stable number for an error value (for bit snapshots).
pub fn error_code(e: &Error) -> u64 {
    let mut h = Bits::new();
    // The Debug form names the variant and its fields; errors are rare enough
    // here for the formatting not to matter.
    for b in format!("{e:?}").bytes() {
        h.word(u64::from(b));
    }
    h.finish()
}

/// A state and its bits before an operation, to check "unchanged" after it.
pub struct Snapshot<const N: usize> {
    state: SampleAllocator<N>,
    bits: u64,
    alpha_config: u64,
}

impl<const N: usize> Snapshot<N> {
    /// Takes the snapshot.
    pub fn of(s: &SampleAllocator<N>) -> Self {
        Snapshot {
            state: *s,
            bits: allocator_bits(s),
            alpha_config: alpha_config_bits(s),
        }
    }

    /// The state at the time of the snapshot.
    pub fn state(&self) -> &SampleAllocator<N> {
        &self.state
    }

    /// Asserts that `s` is the snapshotted state, by `==` and bit for bit.
    pub fn assert_unchanged(&self, s: &SampleAllocator<N>, what: &str) {
        assert!(self.state == *s, "{what}: state changed (PartialEq)");
        assert_eq!(self.bits, allocator_bits(s), "{what}: state changed (bits)");
    }

    /// Asserts that α, the configuration and the frozen flag are unchanged bit
    /// for bit (what learning and merging must not touch).
    pub fn assert_alpha_config_unchanged(&self, s: &SampleAllocator<N>, what: &str) {
        assert_eq!(
            self.alpha_config,
            alpha_config_bits(s),
            "{what}: α, config or frozen flag changed"
        );
        assert!(self.state.config() == s.config());
        assert!(self.state.mixture() == s.mixture());
    }
}

/// The error the documented checks of a drawn sample give, in their documented
/// order (index, `f` finite, each pdf finite then non-negative, not all zero,
/// own pdf non-zero, ratios `f/S`, `f/p_i` at most `MAX_ABS`); `None` if the
/// sample passes them.
pub fn sample_error<const N: usize>(technique: usize, f: f64, pdfs: &[f64; N]) -> Option<Error> {
    let Some(&own) = pdfs.get(technique) else {
        return Some(Error::TechniqueOutOfRange { technique, count: N });
    };
    if !f.is_finite() {
        return Some(Error::NonFiniteValue);
    }
    for (k, p) in pdfs.iter().enumerate() {
        if !p.is_finite() {
            return Some(Error::NonFinitePdf { technique: k });
        }
        if *p < 0.0 {
            return Some(Error::NegativePdf { technique: k });
        }
    }
    let sum = pdfs.iter().fold(0.0, |s, p| s + p);
    if sum == 0.0 {
        return Some(Error::AllPdfsZero);
    }
    if own == 0.0 {
        return Some(Error::ZeroPdf { technique });
    }
    let within = |x: f64| x.abs() <= MAX_ABS;
    if !sum.is_finite() || !within(f / sum) || !within(f / own) {
        return Some(Error::Overflow);
    }
    None
}

/// The largest absolute difference between two weight vectors (for
/// rounding-level comparisons of mixtures).
pub fn max_abs_diff<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}
