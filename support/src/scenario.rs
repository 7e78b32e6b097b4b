//! A fixed, seeded adaptive sampling loop on SPEC Example 1, for every rule of
//! `misalloc::Strategy::ALL`, one-sample and multi-sample, and one-sample with
//! `misalloc::ControlVariates` as the estimator under the strategies of
//! `CONTROLLED`, in `f64` and `f32`, printing `α`, the estimates and the
//! control-variate coefficients as raw bit patterns (hex).
//!
//! The firmware (`embedded/firmware`) and the host test (the suite's
//! `cross_target`) both run this one module, so their outputs must be equal
//! bit for bit. No `std`: the samplers use `libm` for `sqrt`, `acos`,
//! `sin` and `cos`, on both sides, so both compute the same bits. Only
//! `+ − × ÷` otherwise; Rust never fuses a multiply and an add unless asked.

use core::fmt::{self, Write};

use misalloc::{
    Config, ControlVariates, Estimator, Float, Rule, RunningEstimate, RunningMoments, SampleAllocator, Strategy,
    TechniqueSequence,
};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// What the samplers need beyond [`misalloc::Float`], from `libm`.
pub trait Real: Float {
    /// `"f64"` or `"f32"`.
    const NAME: &'static str;
    /// The machine epsilon.
    const EPSILON: Self;
    /// π.
    const PI: Self;
    /// `libm::sin` / `libm::sinf`.
    fn sin(self) -> Self;
    /// `libm::cos` / `libm::cosf`.
    fn cos(self) -> Self;
    /// `libm::acos` / `libm::acosf`.
    fn acos(self) -> Self;
    /// The raw bits, widened to `u64`.
    fn bits(self) -> u64;
    /// Hex digits of [`Real::bits`].
    const HEX_WIDTH: usize;
}

impl Real for f64 {
    const NAME: &'static str = "f64";
    const EPSILON: Self = f64::EPSILON;
    const PI: Self = core::f64::consts::PI;
    const HEX_WIDTH: usize = 16;
    fn sin(self) -> Self {
        libm::sin(self)
    }
    fn cos(self) -> Self {
        libm::cos(self)
    }
    fn acos(self) -> Self {
        libm::acos(self)
    }
    fn bits(self) -> u64 {
        self.to_bits()
    }
}

impl Real for f32 {
    const NAME: &'static str = "f32";
    const EPSILON: Self = f32::EPSILON;
    const PI: Self = core::f32::consts::PI;
    const HEX_WIDTH: usize = 8;
    fn sin(self) -> Self {
        libm::sinf(self)
    }
    fn cos(self) -> Self {
        libm::cosf(self)
    }
    fn acos(self) -> Self {
        libm::acosf(self)
    }
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }
}

/// SPEC §6 Example 1 in the float type `F`: domain `[3/(2π), π]`, techniques
/// `p_1 ∝ x`, `p_2 ∝ x² − x/π`, `p_3 ∝ sin x`, integrand `f = x (x² − x/π) sin x`.
#[derive(Clone, Copy, Debug)]
pub struct Example1<F> {
    a: F,
    b: F,
    z: [F; 3],
    cos_a: F,
    cos_b: F,
}

/// SPEC's per-sample costs of the three techniques.
pub const COSTS: [f64; 3] = [1.0, 6.24, 3.28];

impl<F: Real> Example1<F> {
    /// The constants, computed in `F`.
    pub fn new() -> Self {
        let (two, three) = (F::from_f64(2.0), F::from_f64(3.0));
        let a = three / (two * F::PI);
        let b = F::PI;
        let z1 = (b * b - a * a) / two;
        let z2 = (b * b * b - a * a * a) / three - (b * b - a * a) / (two * F::PI);
        let (cos_a, cos_b) = (a.cos(), b.cos());
        Example1 {
            a,
            b,
            z: [z1, z2, cos_a - cos_b],
            cos_a,
            cos_b,
        }
    }

    fn inside(&self, x: F) -> bool {
        x >= self.a && x <= self.b
    }

    /// `[p_1(x), p_2(x), p_3(x)]`, zero outside the domain.
    pub fn pdfs(&self, x: F) -> [F; 3] {
        if !self.inside(x) {
            return [F::ZERO; 3];
        }
        let [z1, z2, z3] = self.z;
        [x / z1, (x * x - x / F::PI) / z2, x.sin().max(F::ZERO) / z3]
    }

    /// The integrand.
    pub fn f(&self, x: F) -> F {
        if !self.inside(x) {
            return F::ZERO;
        }
        x * (x * x - x / F::PI) * x.sin()
    }

    /// A sample of technique `k` from `u ∈ [0, 1)`, by inverse CDF.
    pub fn sample(&self, k: usize, u: F) -> F {
        let (a, b) = (self.a, self.b);
        match k {
            0 => (a * a + u * (b * b - a * a)).sqrt(),
            1 => self.invert_cdf2(u),
            _ => (self.cos_a - u * (self.cos_a - self.cos_b)).acos(),
        }
    }

    fn cdf2(&self, x: F) -> F {
        let (a, two, three) = (self.a, F::from_f64(2.0), F::from_f64(3.0));
        ((x * x * x - a * a * a) / three - (x * x - a * a) / (two * F::PI)) / self.z[1]
    }

    /// Newton steps on the cubic CDF of `p_2`, kept inside a bisection bracket,
    /// until a step is within a few ulps (at most 64 steps).
    fn invert_cdf2(&self, u: F) -> F {
        let (mut lo, mut hi) = (self.a, self.b);
        let mut x = self.a + u * (self.b - self.a);
        let tolerance = F::from_f64(4.0) * F::EPSILON;
        for _ in 0..64 {
            let g = self.cdf2(x) - u;
            if g > F::ZERO {
                hi = x;
            } else {
                lo = x;
            }
            let density = (x * x - x / F::PI) / self.z[1];
            let mut next = x - g / density;
            if !(next > lo && next < hi) {
                next = (lo + hi) / F::from_f64(2.0);
            }
            if (next - x).abs() <= tolerance * x {
                return next;
            }
            x = next;
        }
        x
    }
}

impl<F: Real> Default for Example1<F> {
    fn default() -> Self {
        Self::new()
    }
}

/// One-sample draws per rule.
pub const ONE_SAMPLE_DRAWS: u32 = 4096;
/// `update` every this many one-sample draws.
pub const UPDATE_EVERY: u32 = 256;
/// Multi-sample batches per rule.
pub const BATCHES: u32 = 8;
/// Samples per batch.
pub const BATCH_BUDGET: u32 = 512;
/// The seed of the xorshift generator (`XorShiftRng::seed_from_u64`).
pub const SEED: u64 = 0x5EED_0FE1;
/// The strategies of the one-sample run with `ControlVariates` as the
/// estimator (under `Strategy::Optimal` the mixture then follows the
/// control-variate estimator's variance).
pub const CONTROLLED: [Strategy; 2] = [Strategy::Rule(Rule::MEq), Strategy::Optimal];
/// Added to [`SEED`] for the control-variate runs.
pub const CONTROLLED_SEED_OFFSET: u64 = 0xC0;

/// A float's raw bits in hex ([`Real::bits`], [`Real::HEX_WIDTH`] digits).
pub(crate) struct Hex<F>(pub(crate) F);

impl<F: Real> fmt::Display for Hex<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:0width$x}", self.0.bits(), width = F::HEX_WIDTH)
    }
}

pub(crate) fn write_alpha<W: Write, F: Real>(out: &mut W, alpha: &[F; 3]) -> fmt::Result {
    out.write_str(" alpha=")?;
    for (i, a) in alpha.iter().enumerate() {
        if i > 0 {
            out.write_char(',')?;
        }
        write!(out, "{}", Hex(*a))?;
    }
    Ok(())
}

/// The one-sample loop both the plain and the control-variate runs use:
/// select by `α`, record, update every [`UPDATE_EVERY`] draws; the state and
/// the number of samples it refused.
fn one_sample<F: Real, E: Estimator<3, F>>(
    example: &Example1<F>,
    config: Config<3, F>,
    seed: u64,
) -> Result<(SampleAllocator<3, F, E>, u32), misalloc::Error> {
    let mut rng = XorShiftRng::seed_from_u64(seed);
    let mut mis = SampleAllocator::<3, F, E>::with_estimator(config)?;
    let mut rejected = 0u32;
    for step in 1..=ONE_SAMPLE_DRAWS {
        let i = mis.select_rng(&mut rng);
        let x = example.sample(i, F::unit_interval(rng.next_u64()));
        if mis.record(i, example.f(x), &example.pdfs(x)).is_err() {
            rejected += 1;
        }
        if step % UPDATE_EVERY == 0 {
            mis.update();
        }
    }
    Ok((mis, rejected))
}

/// ` estimate=… se=…` (hex bits), or ` estimate=none`.
pub(crate) fn write_estimate<W: Write, F: Real, E: Estimator<3, F>>(
    out: &mut W,
    mis: &SampleAllocator<3, F, E>,
) -> fmt::Result {
    match mis.estimate() {
        Some(e) => write!(out, " estimate={} se={}", Hex(e.value), Hex(e.standard_error)),
        None => out.write_str(" estimate=none"),
    }
}

/// Runs the whole scenario for `F`, one line per rule and model.
pub fn run_type<W: Write, F: Real>(out: &mut W) -> fmt::Result {
    let example = Example1::<F>::new();
    let costs = COSTS.map(F::from_f64);
    for (r, rule) in misalloc::Strategy::ALL.into_iter().enumerate() {
        let config = Config::new(rule)
            .with_costs(costs)
            .with_floor(F::from_f64(0.01))
            .with_warmup(misalloc::Warmup::DEFAULT);
        let seed = SEED.wrapping_add(r as u64);

        // One-sample model: select by α, record, update every UPDATE_EVERY draws.
        let Ok((mis, rejected)) = one_sample::<F, RunningMoments<F>>(&example, config, seed) else {
            return out.write_str("config error\n");
        };
        write!(out, "{} one {:?}", F::NAME, rule)?;
        write_alpha(out, mis.alpha())?;
        write_estimate(out, &mis)?;
        writeln!(out, " rejected={rejected}")?;

        // Multi-sample model: plan a batch from α, fill it technique by
        // technique, combine the balance-heuristic estimates, update.
        let mut rng = XorShiftRng::seed_from_u64(seed ^ 0xB47C);
        let mut mis = match SampleAllocator::<3, F>::new(config) {
            Ok(mis) => mis,
            Err(_) => return out.write_str("config error\n"),
        };
        let mut run = RunningEstimate::<F>::new();
        let mut equal_weights = F::ZERO;
        let mut rejected = 0u32;
        for _ in 0..BATCHES {
            let mut batch = mis.plan_batch(BATCH_BUDGET, 8);
            let planned = *batch.planned();
            for (t, &count) in planned.iter().enumerate() {
                for _ in 0..count {
                    let x = example.sample(t, F::unit_interval(rng.next_u64()));
                    if mis.record_batch(&mut batch, t, example.f(x), &example.pdfs(x)).is_err() {
                        rejected += 1;
                    }
                }
            }
            if let Ok(e) = batch.balance() {
                if run.add(&e).is_err() {
                    rejected += 1;
                }
            }
            if let Ok(e) = batch.equal_weights() {
                equal_weights = e.value;
            }
            mis.update();
        }
        write!(out, "{} multi {:?}", F::NAME, rule)?;
        write_alpha(out, mis.alpha())?;
        match run.estimate() {
            Some(e) => write!(out, " estimate={} se={}", Hex(e.value), Hex(e.standard_error))?,
            None => out.write_str(" estimate=none")?,
        }
        write!(out, " equal_weights={}", Hex(equal_weights))?;
        match mis.cost_budget(F::from_f64(1000.0)) {
            Ok(c) => write!(out, " cost_budget={},{},{}", c[0], c[1], c[2])?,
            Err(_) => out.write_str(" cost_budget=error")?,
        }
        out.write_str(" sequence=")?;
        let mut sequence = TechniqueSequence::new(*mis.mixture());
        for _ in 0..24 {
            write!(out, "{}", sequence.next_technique())?;
        }
        writeln!(out, " rejected={rejected}")?;
    }
    for (r, strategy) in CONTROLLED.into_iter().enumerate() {
        run_controlled::<W, F>(out, strategy, SEED.wrapping_add(CONTROLLED_SEED_OFFSET + r as u64))?;
    }
    Ok(())
}

/// The one-sample loop of [`run_type`] with `ControlVariates` as the
/// estimator: `α`, the control-variate estimate and its standard error, the
/// plain mean of the same contributions, the fitted `β` and how many
/// directions the fit kept.
fn run_controlled<W: Write, F: Real>(out: &mut W, strategy: Strategy, seed: u64) -> fmt::Result {
    let example = Example1::<F>::new();
    let config = Config::new(strategy)
        .with_costs(COSTS.map(F::from_f64))
        .with_floor(F::from_f64(0.01))
        .with_warmup(misalloc::Warmup::DEFAULT);
    let Ok((mis, rejected)) = one_sample::<F, ControlVariates<3, F>>(&example, config, seed) else {
        return out.write_str("config error\n");
    };
    write!(out, "{} cv {:?}", F::NAME, strategy)?;
    write_alpha(out, mis.alpha())?;
    write_estimate(out, &mis)?;
    write!(out, " plain={}", Hex(mis.estimator().ratio_stream().mean()))?;
    match mis.estimator().fit() {
        Some(fit) => {
            out.write_str(" beta=")?;
            for (k, b) in fit.coefficients.iter().enumerate() {
                if k > 0 {
                    out.write_char(',')?;
                }
                write!(out, "{}", Hex(*b))?;
            }
            write!(out, " retained={}", fit.retained)?;
        }
        None => out.write_str(" beta=none")?,
    }
    writeln!(out, " rejected={rejected}")
}

/// The whole scenario: `f64`, then `f32`.
pub fn run<W: Write>(out: &mut W) -> fmt::Result {
    run_type::<W, f64>(out)?;
    run_type::<W, f32>(out)
}

/// The state the `defmt_log` firmware logs with `defmt` (and the host check
/// `examples/defmt_check.rs` recomputes, bit for bit): 32 samples of
/// `f = x²` at `x = (k + ½)/32` with `p = (1, 2x, 3x²)`, each recorded under
/// the technique `select(x)` picks, in `f32` under `Rule::MEq`, then one
/// update.
///
/// # Errors
///
/// None for these inputs; any `misalloc::Error` is passed on.
pub fn defmt_log_state() -> Result<SampleAllocator<3, f32>, misalloc::Error> {
    let mut mis = SampleAllocator::<3, f32>::new(Config::new(Rule::MEq))?;
    for k in 0..32u8 {
        let x = (f32::from(k) + 0.5) / 32.0;
        let i = mis.select(x);
        mis.record(i, x * x, &[1.0, 2.0 * x, 3.0 * x * x])?;
    }
    mis.update();
    Ok(mis)
}

/// The sample the `defmt_log` firmware has refused, with its `Error`:
/// `(technique, f, pdfs)`, a non-finite `f`.
pub const DEFMT_LOG_REFUSED: (usize, f32, [f32; 3]) = (0, f32::NAN, [1.0, 1.0, 1.0]);
