//! The settings of a [`crate::SampleAllocator`], checked once when it is built.

use crate::error::Error;
use crate::float::Float;
use crate::mixture::spare_mass;
use crate::rules::{check_costs, Rule};

/// The share of the mass that the default floor keeps spread over all
/// techniques: the default floor is `DEFAULT_FLOOR_MASS / N` per technique.
pub const DEFAULT_FLOOR_MASS: f64 = 0.1;

/// The default warm-up: every technique needs this many samples before the
/// first update moves `α`.
pub const DEFAULT_WARMUP: u16 = 8;

/// Rule, costs, defensive floor and warm-up of a [`crate::SampleAllocator`].
///
/// Built with [`Config::new`] and the setters; nothing is checked until
/// [`crate::SampleAllocator::new`] (or [`Config::validate`]).
///
/// ```
/// use misalloc::{Config, Rule};
/// let config = Config::<3>::new(Rule::MEq).costs([1.0, 6.24, 3.28]).floor(0.01).warmup(16);
/// assert!(config.validate().is_ok());
/// assert!(Config::<3>::new(Rule::MEq).floor(0.5).validate().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config<const N: usize, F: Float = f64> {
    rule: Rule,
    costs: [F; N],
    floor: F,
    // u16 keeps the f32 state for N = 3 within 128 bytes.
    warmup: u16,
}

impl<const N: usize, F: Float> Config<N, F> {
    /// `rule` with unit costs, floor [`DEFAULT_FLOOR_MASS`]` / N` and warm-up
    /// [`DEFAULT_WARMUP`].
    ///
    /// Generic over the float type, which the context decides:
    /// `Config::<3>::new(..)` and a `Config` passed to
    /// `SampleAllocator::<3>::new` are `f64`, `Config::<3, f32>::new(..)` is `f32`.
    pub fn new(rule: Rule) -> Self {
        Config {
            rule,
            costs: [F::ONE; N],
            floor: F::from_f64(DEFAULT_FLOOR_MASS) / F::from_usize(N),
            warmup: DEFAULT_WARMUP,
        }
    }

    /// The cost `c_i > 0` of one sample of each technique (any unit: only ratios matter).
    pub fn costs(mut self, costs: [F; N]) -> Self {
        self.costs = costs;
        self
    }

    /// The defensive floor `α_min` of every technique, `0 ≤ N·α_min ≤ 1`.
    /// A floor of 0 lets a technique starve, which biases the estimate if it
    /// alone covers part of the support of `f`.
    pub fn floor(mut self, floor: F) -> Self {
        self.floor = floor;
        self
    }

    /// The warm-up `2 ≤ k ≤ 65 535`: updates keep the current `α` until every
    /// technique has at least `k` samples. A value out of that range is refused
    /// by [`Config::validate`] with [`Error::InvalidWarmup`].
    pub fn warmup(mut self, samples: u64) -> Self {
        // 0 marks a value too large to store; validate() refuses it like 0 and 1.
        self.warmup = u16::try_from(samples).unwrap_or(0);
        self
    }

    /// A different rule, all else kept.
    pub fn rule(mut self, rule: Rule) -> Self {
        self.rule = rule;
        self
    }

    /// The rule.
    pub const fn get_rule(&self) -> Rule {
        self.rule
    }

    /// The costs.
    pub const fn get_costs(&self) -> &[F; N] {
        &self.costs
    }

    /// The floor.
    pub const fn get_floor(&self) -> F {
        self.floor
    }

    /// The warm-up sample count.
    pub const fn get_warmup(&self) -> u64 {
        self.warmup as u64
    }

    /// [`Error::InvalidCost`], [`Error::InvalidFloor`] or [`Error::InvalidWarmup`]
    /// for a setting out of range.
    pub fn validate(&self) -> Result<(), Error> {
        check_costs(&self.costs)?;
        spare_mass::<N, F>(self.floor)?;
        if self.warmup < 2 {
            return Err(Error::InvalidWarmup);
        }
        Ok(())
    }
}
