//! The targets' own models, beside the invariants they share with the
//! property tests (`misalloc_support::oracle`): bit-exact snapshots of states,
//! the documented checks of a drawn sample, and the one-sample contribution.
//!
//! A failed assertion panics, which libFuzzer reports as a crash. Every check
//! is generic over the float type ([`FuzzFloat`]); tolerances are multiples of
//! that type's `ε` (and, below `MIN_POSITIVE`, of its subnormal spacing),
//! derived from the number of roundings of the computation they bound, which
//! is the same for both types.

use crate::float::FuzzFloat;
use misalloc::{
    Batch, BatchControls, Config, Error, Estimate, Estimator, Memory, Mixture, Rule, RunningEstimate, RunningMoments,
    SampleAllocator, TechniqueMoments, Update,
};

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
    pub fn float<F: FuzzFloat>(&mut self, x: F) -> &mut Self {
        self.word(x.to_bits64())
    }

    /// Adds an optional estimate.
    pub fn estimate<F: FuzzFloat>(&mut self, e: Option<Estimate<F>>) -> &mut Self {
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
pub fn allocator_bits<const N: usize, F: FuzzFloat, E: Estimator<N, F>>(s: &SampleAllocator<N, F, E>) -> u64 {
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
pub fn alpha_config_bits<const N: usize, F: FuzzFloat, E: Estimator<N, F>>(s: &SampleAllocator<N, F, E>) -> u64 {
    let mut h = Bits::new();
    for &a in s.alpha() {
        h.float(a);
    }
    h.word(config_bits(s));
    h.finish()
}

fn config_bits<const N: usize, F: FuzzFloat, E: Estimator<N, F>>(s: &SampleAllocator<N, F, E>) -> u64 {
    let config = s.config();
    let mut h = Bits::new();
    for &c in config.costs() {
        h.float(c);
    }
    h.float(config.floor())
        .word(u64::from(config.warmup().samples()))
        .word(
            misalloc::Strategy::ALL
                .iter()
                .position(|s| *s == config.strategy())
                .unwrap_or(0) as u64,
        )
        .word(u64::from(s.is_frozen()));
    h.finish()
}

/// Count, mean and sum of squared deviations as bits.
pub fn running_bits<F: FuzzFloat>(r: &RunningMoments<F>) -> [u64; 3] {
    [r.count(), r.mean().to_bits64(), r.sum_sq_dev().to_bits64()]
}

/// Every field as bits.
pub fn moments_bits<F: FuzzFloat>(m: &TechniqueMoments<F>) -> [u64; 6] {
    [
        m.mu_eq.to_bits64(),
        m.sigma_eq.to_bits64(),
        m.m_eq.to_bits64(),
        m.mu.to_bits64(),
        m.second_moment.to_bits64(),
        m.variance.to_bits64(),
    ]
}

/// The bits readable from a batch, hashed.
pub fn batch_bits<const N: usize, F: FuzzFloat, C: BatchControls<N, F>>(b: &Batch<N, F, C>) -> u64 {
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
pub fn running_estimate_bits<F: FuzzFloat>(r: &RunningEstimate<F>) -> u64 {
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
pub struct Snapshot<const N: usize, F: FuzzFloat, E: Estimator<N, F> = RunningMoments<F>> {
    state: SampleAllocator<N, F, E>,
    bits: u64,
    alpha_config: u64,
}

impl<const N: usize, F: FuzzFloat, E: Estimator<N, F>> Snapshot<N, F, E> {
    /// Takes the snapshot.
    pub fn of(s: &SampleAllocator<N, F, E>) -> Self {
        Snapshot {
            state: s.clone(),
            bits: allocator_bits(s),
            alpha_config: alpha_config_bits(s),
        }
    }

    /// The state at the time of the snapshot.
    pub fn state(&self) -> &SampleAllocator<N, F, E> {
        &self.state
    }

    /// Asserts that `s` is the snapshotted state, by `==` and bit for bit.
    pub fn assert_unchanged(&self, s: &SampleAllocator<N, F, E>, what: &str) {
        assert!(self.state == *s, "{what}: state changed (PartialEq)");
        assert_eq!(self.bits, allocator_bits(s), "{what}: state changed (bits)");
    }

    /// Asserts that α, the configuration and the frozen flag are unchanged bit
    /// for bit (what learning and merging must not touch).
    pub fn assert_alpha_config_unchanged(&self, s: &SampleAllocator<N, F, E>, what: &str) {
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
/// sample passes them. The ratios as they come: the checks of a batch and of
/// `one_sample_balance`, which have no unit.
pub fn sample_error<const N: usize, F: FuzzFloat>(technique: usize, f: F, pdfs: &[F; N]) -> Option<Error> {
    sample_error_in_unit(technique, f, pdfs, 0)
}

/// [`sample_error`] for a state whose unit, with this sample, is `2^unit`
/// ([`unit_after`]): the ratios are those of `f · 2^−unit`.
pub fn sample_error_in_unit<const N: usize, F: FuzzFloat>(
    technique: usize,
    f: F,
    pdfs: &[F; N],
    unit: i32,
) -> Option<Error> {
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
        if *p < F::ZERO {
            return Some(Error::NegativePdf { technique: k });
        }
    }
    let sum = pdf_sum(pdfs);
    if sum == F::ZERO {
        return Some(Error::AllPdfsZero);
    }
    if own == F::ZERO {
        return Some(Error::ZeroPdf { technique });
    }
    let f = in_unit(f, unit);
    let within = |x: F| x.abs() <= F::MAX_ABS;
    if !sum.is_finite() || !within(f / sum) || !within(f / own) {
        return Some(Error::Overflow);
    }
    None
}

/// The exponent of the unit `2^e` a state keeps its statistics in once it has
/// seen a sample of `f` with pdfs `pdfs`, as the crate documents it: the
/// state's own if it has one; else, for a finite `f ≠ 0` over a finite
/// positive pdf sum `S`, `d = ⌊log₂|f|⌋ − ⌊log₂ S⌋`, or 0 where `|d|` is at
/// most 64 (16 for `f32`), clamped to ±1022 (±126); else 0 (no unit yet:
/// every value is then 0, in any unit).
pub fn unit_after<const N: usize, F: FuzzFloat, E: Estimator<N, F>, M: misalloc::Memory<N, F>>(
    s: &SampleAllocator<N, F, E, M>,
    f: F,
    pdfs: &[F; N],
) -> i32 {
    if let Some(e) = s.scale_exponent() {
        return e;
    }
    let sum = pdf_sum(pdfs);
    if f == F::ZERO || !f.is_finite() || !(sum > F::ZERO && sum.is_finite()) {
        return 0;
    }
    let (free, max) = if F::NAME == "f64" { (64, 1022) } else { (16, 126) };
    let d = binary_exponent(f.to_f64()) - binary_exponent(sum.to_f64());
    if d.abs() <= free {
        0
    } else {
        d.clamp(-max, max)
    }
}

/// `⌊log₂|x|⌋` of a finite non-zero `f64`, subnormals included.
fn binary_exponent(x: f64) -> i32 {
    let bits = x.abs().to_bits();
    let biased = (bits >> 52) as i32;
    if biased == 0 {
        // Subnormal: the position of the leading mantissa bit.
        -1011 - (bits.leading_zeros() as i32)
    } else {
        biased - 1023
    }
}

/// `x · 2^−unit` as the state stores it (one multiplication by a normal
/// power of two).
pub fn in_unit<F: FuzzFloat>(x: F, unit: i32) -> F {
    if unit == 0 {
        x
    } else {
        x * F::pow2(-unit)
    }
}

/// The contribution a state kept, in its unit `2^unit`, of one it `reported`
/// in the user's units, checked against the model: the model's exact value
/// where it has one (and `reported` is that times `2^unit`, rounded once);
/// otherwise `reported · 2^−unit`, checked against the model where that is
/// exact (`reported` normal: a subnormal one lost bits the model's tolerance
/// does not cover). With whether the value returned is exact, and so checked.
#[allow(clippy::too_many_arguments)]
pub fn kept_contribution<const N: usize, F: FuzzFloat>(
    reported: F,
    unit: i32,
    model: &Contribution<F>,
    m: &Mixture<N, F>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
    what: &str,
) -> (F, bool) {
    let c = match *model {
        Contribution::Exact(Ok(x)) if unit != 0 => x,
        _ => in_unit(reported, unit),
    };
    let exact = unit == 0 || reported.is_normal() || matches!(model, Contribution::Exact(Ok(_)));
    if exact {
        model.assert_recorded(c, m, technique, f, pdfs, what);
        assert_eq!(
            reported_value(c, 1, unit).map(F::to_bits64),
            Some(reported.to_bits64()),
            "{what}: reported {reported:e} is not the kept {c:e} times 2^{unit}"
        );
    }
    (c, exact)
}

/// `x · 2^(degree·unit)`, what the state reports of a value of degree
/// `degree` it keeps in its unit: exact (computed in `f64`, rounded once to
/// `F`) for the results within `2^±1022`, which are all the harness compares.
pub fn reported_value<F: FuzzFloat>(x: F, degree: i32, unit: i32) -> Option<F> {
    let k = degree * unit;
    if unit == 0 {
        return Some(x);
    }
    (k.abs() <= 1022).then(|| F::from_f64(x.to_f64() * <f64 as FuzzFloat>::pow2(k)))
}

/// `S = Σ_k p_k`, summed in index order as the crate documents.
pub fn pdf_sum<const N: usize, F: FuzzFloat>(pdfs: &[F; N]) -> F {
    pdfs.iter().fold(F::ZERO, |s, &p| s + p)
}

/// The two ratios a technique learns from a checked sample: `f/S` and `f/p_i`.
pub fn ratios<const N: usize, F: FuzzFloat>(technique: usize, f: F, pdfs: &[F; N]) -> (F, F) {
    (f / pdf_sum(pdfs), f / pdfs[technique])
}

/// Whether learning a checked sample overflows the drawing technique's
/// accumulator (a running sum of squares beyond `MAX / 2`, or for `f32` a count
/// beyond `u32::MAX`): the one documented reason for `learn` to refuse it.
pub fn learning_overflows<const N: usize, F: FuzzFloat, E: Estimator<N, F>>(
    s: &SampleAllocator<N, F, E>,
    technique: usize,
    f: F,
    pdfs: &[F; N],
) -> bool {
    let (over_sum, over_own) = ratios(technique, f, pdfs);
    let t = s
        .technique(technique)
        .expect("a checked sample's technique is in range");
    match t.pushed(over_sum, over_own) {
        Ok(_) => false,
        Err(e) => {
            assert_eq!(e, Error::Overflow, "TechniqueAccumulator::pushed of a checked sample");
            true
        }
    }
}

/// What the one-sample contribution `f / q_α` of a checked sample may be.
///
/// `q_α = Σ α_k p_k` as the crate documents it (rounded, in index order) gives
/// the contribution bit for bit as long as it is a normal number. When every
/// `α_k p_k` is exactly zero the sample came from outside the mixture
/// (`ZeroMixtureDensity`). In between, where the rounded sum underflowed to a
/// subnormal or to zero although some `α_k p_k > 0`, the density is not zero
/// and the contribution is the real `f / q_α` within the rounding of a few
/// operations (it may still be `f / fl(q_α)` exactly, when that is not zero).
#[derive(Clone, Copy, Debug)]
pub enum Contribution<F> {
    /// Every `α_k p_k` is exactly zero.
    Zero,
    /// `q_α` as rounded is normal: `Ok(f / q_α)`, or `Overflow` beyond `MAX_ABS`.
    Exact(Result<F, Error>),
    /// `q_α` underflowed: the rounded `f / q_α` if `q_α` is not zero, and
    /// `reference`, the real `f / q_α` in `f64` (relative error below
    /// `8 · 2⁻⁵³`), with the tolerance `tolerance` on it.
    Underflow {
        rounded: Option<Result<F, Error>>,
        reference: f64,
        tolerance: f64,
    },
}

/// `f / q_α` rounded, or `Overflow` beyond `MAX_ABS` (`one_sample_balance`'s
/// last step).
fn bounded_ratio<F: FuzzFloat>(f: F, q: F) -> Result<F, Error> {
    let c = f / q;
    if c.abs() <= F::MAX_ABS {
        Ok(c)
    } else {
        Err(Error::Overflow)
    }
}

impl<F: FuzzFloat> Contribution<F> {
    /// The model for a checked sample under mixture `m`.
    pub fn of<const N: usize>(m: &Mixture<N, F>, f: F, pdfs: &[F; N]) -> Self {
        let alpha = m.as_array();
        if alpha.iter().zip(pdfs).all(|(&a, &p)| a == F::ZERO || p == F::ZERO) {
            return Contribution::Zero;
        }
        let q = m.density(pdfs);
        if q.is_normal() {
            return Contribution::Exact(bounded_ratio(f, q));
        }
        // The real q_α in f64, scaled by 2^1000: here every α_k p_k is below
        // about MIN_POSITIVE (the rounded sum is not normal), so with α_k ≤ 1 and
        // α_k ≥ the smallest subnormal, (α_k 2^600)(p_k 2^400) neither
        // overflows nor (but for both factors near the smallest subnormal of
        // f64) underflows; for f32 inputs every product is exact.
        let (hi, lo) = (<f64 as FuzzFloat>::pow2(600), <f64 as FuzzFloat>::pow2(400));
        let q_ref = alpha
            .iter()
            .zip(pdfs)
            .filter(|(&a, &p)| a != F::ZERO && p != F::ZERO)
            .fold(0.0, |s, (a, p)| s + (a.to_f64() * hi) * (p.to_f64() * lo));
        let reference = if f == F::ZERO {
            0.0
        } else {
            // f/q = (f 2^400) / (q 2^1000) · 2^600. q_ref = 0 only if the α_k p_k
            // are below 2^-2000: then |f/q| is beyond any MAX_ABS, and the
            // division says so (±∞).
            f.to_f64() * lo / q_ref * hi
        };
        // The crate's rounding of the real ratio, in a few operations of F
        // (the N products and sum, a rescaling, the division): (N + 4)u, doubled
        // for margin, plus one subnormal step for a result below MIN_POSITIVE.
        let tolerance = (N as f64 + 4.0) * F::eps() * reference.abs() + F::subnormal_step();
        Contribution::Underflow {
            rounded: (q != F::ZERO).then(|| bounded_ratio(f, q)),
            reference,
            tolerance,
        }
    }

    /// Whether a successful contribution `c` is one this model allows.
    pub fn allows_value(&self, c: F) -> bool {
        if !(c.is_finite() && c.abs() <= F::MAX_ABS) {
            return false;
        }
        match *self {
            Contribution::Zero => false,
            Contribution::Exact(r) => r.map(F::to_bits64) == Ok(c.to_bits64()),
            Contribution::Underflow {
                rounded,
                reference,
                tolerance,
            } => {
                rounded.map(|r| r.map(F::to_bits64)) == Some(Ok(c.to_bits64()))
                    || (c.to_f64() - reference).abs() <= tolerance
            }
        }
    }

    /// Asserts that `c`, the contribution `record` returned for the sample
    /// (`technique`, `f`, `pdfs`) drawn from `m`, is one this model allows
    /// and exactly `one_sample_balance` of it.
    pub fn assert_recorded<const N: usize>(
        &self,
        c: F,
        m: &Mixture<N, F>,
        technique: usize,
        f: F,
        pdfs: &[F; N],
        what: &str,
    ) {
        assert!(self.allows_value(c), "{what}: contribution {c:e}, expected {self:?}");
        let osb = misalloc::one_sample_balance(m, technique, f, pdfs);
        assert_eq!(
            osb.map(F::to_bits64),
            Ok(c.to_bits64()),
            "{what}: one_sample_balance differs"
        );
    }

    /// Whether the contribution may be refused as beyond `MAX_ABS`.
    pub fn allows_overflow(&self) -> bool {
        match *self {
            Contribution::Zero => false,
            Contribution::Exact(r) => r.is_err(),
            Contribution::Underflow {
                rounded,
                reference,
                tolerance,
            } => rounded.is_some_and(|r| r.is_err()) || reference.abs() + tolerance > F::MAX_ABS.to_f64(),
        }
    }

    /// Contributions the model allows, to try on an accumulator: the exact
    /// one, or the reference and its tolerance bounds.
    pub fn candidates(&self) -> Vec<F> {
        match *self {
            Contribution::Zero => vec![],
            Contribution::Exact(r) => r.into_iter().collect(),
            Contribution::Underflow {
                rounded,
                reference,
                tolerance,
            } => {
                let mut c: Vec<F> = [reference - tolerance, reference, reference + tolerance]
                    .iter()
                    .map(|&x| F::from_f64(x))
                    .filter(|x| x.is_finite() && x.abs() <= F::MAX_ABS)
                    .collect();
                c.extend(rounded.and_then(|r| r.ok()));
                c
            }
        }
    }
}

/// The largest absolute difference between two weight vectors (for
/// rounding-level comparisons of mixtures).
pub fn max_abs_diff<const N: usize, F: FuzzFloat>(a: &[F; N], b: &[F; N]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0, |m, (x, y)| m.max((x.to_f64() - y.to_f64()).abs()))
}

/// `freeze` or `unfreeze`, whichever changes the flag: the flag flips, and
/// flipping it back gives the state as it was, bit for bit.
pub fn toggle_checked<const N: usize, F: FuzzFloat, E: Estimator<N, F>, M: Memory<N, F>>(
    s: &mut SampleAllocator<N, F, E, M>,
) {
    let before = s.clone();
    let flip = |s: &mut SampleAllocator<N, F, E, M>| {
        if s.is_frozen() {
            s.unfreeze();
        } else {
            s.freeze();
        }
    };
    flip(s);
    assert_ne!(s.is_frozen(), before.is_frozen());
    let mut back = s.clone();
    flip(&mut back);
    misalloc_support::oracle::assert_same_state(&before, &back, "freeze changed more than the flag");
}

/// What `update` must have answered under `rule` on warm `moments`: `Updated`
/// with `alpha` exactly `allocate(rule, moments, costs, floor)`, or
/// `NoInformation` when `allocate` says so (no other error can occur on
/// accumulated moments). Returns whether it updated.
pub fn assert_rule_update<const N: usize, F: FuzzFloat>(
    result: Update,
    alpha: &[F; N],
    rule: Rule,
    moments: &[TechniqueMoments<F>; N],
    config: &Config<N, F>,
) -> bool {
    match misalloc::allocate(rule, moments, config.costs(), config.floor()) {
        Ok(m) => {
            assert_eq!(result, Update::Updated);
            assert_eq!(
                misalloc_support::oracle::bits(alpha),
                misalloc_support::oracle::bits(m.as_array()),
                "update α is not allocate(...)"
            );
            true
        }
        Err(Error::NoInformation) => {
            assert_eq!(result, Update::NoInformation);
            false
        }
        Err(e) => panic!("allocate on accumulated moments {moments:?} failed with {e:?}"),
    }
}
