//! The settings of a [`crate::SampleAllocator`], checked once when it is built.

use crate::error::Error;
use crate::float::Float;
use crate::mixture::spare_mass;
use crate::rules::check_costs;
use crate::strategy::Strategy;

/// The share of the mass that the default floor keeps spread over all
/// techniques: the default floor is `DEFAULT_FLOOR_MASS / N` per technique.
pub const DEFAULT_FLOOR_MASS: f64 = 0.1;

/// How many samples every technique needs before an update moves `α`: at
/// least 2 (a variance needs two samples) and at most 65 535.
///
/// ```
/// use misalloc::{Error, Warmup};
/// assert_eq!(Warmup::new(16)?.samples(), 16);
/// assert_eq!(Warmup::new(1), Err(Error::InvalidWarmup));
/// assert_eq!(Warmup::DEFAULT.samples(), 8);
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Warmup(u16);

impl Warmup {
    /// The default warm-up, 8 samples per technique.
    pub const DEFAULT: Warmup = Warmup(8);

    /// A warm-up of `samples` per technique.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidWarmup`] below 2.
    pub const fn new(samples: u16) -> Result<Warmup, Error> {
        if samples < 2 {
            Err(Error::InvalidWarmup)
        } else {
            Ok(Warmup(samples))
        }
    }

    /// The samples per technique.
    #[must_use]
    pub const fn samples(self) -> u16 {
        self.0
    }
}

impl Default for Warmup {
    fn default() -> Self {
        Warmup::DEFAULT
    }
}

impl TryFrom<u64> for Warmup {
    type Error = Error;

    /// [`Warmup::new`] for a count of any width: [`Error::InvalidWarmup`]
    /// below 2 or above 65 535.
    fn try_from(samples: u64) -> Result<Self, Error> {
        Warmup::new(u16::try_from(samples).map_err(|_| Error::InvalidWarmup)?)
    }
}

/// Strategy, costs, defensive floor and warm-up of a [`crate::SampleAllocator`].
///
/// Built with [`Config::new`] and the `with_` setters; costs and floor are
/// checked by [`crate::SampleAllocator::new`] (or [`Config::validate`]).
///
/// ```
/// use misalloc::{Config, Rule, Warmup};
/// let config = Config::<3>::new(Rule::MEq)
///     .with_costs([1.0, 6.24, 3.28])
///     .with_floor(0.01)
///     .with_warmup(Warmup::new(16)?);
/// assert!(config.validate().is_ok());
/// assert_eq!(config.floor(), 0.01);
/// assert!(Config::<3>::new(Rule::MEq).with_floor(0.5).validate().is_err());
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config<const N: usize, F: Float = f64> {
    pub(crate) strategy: Strategy,
    pub(crate) costs: [F; N],
    pub(crate) floor: F,
    pub(crate) warmup: Warmup,
}

impl<const N: usize, F: Float> Config<N, F> {
    /// `strategy` (a [`crate::Rule`] or [`Strategy::Optimal`]) with unit
    /// costs, floor [`DEFAULT_FLOOR_MASS`]` / N` and warm-up [`Warmup::DEFAULT`].
    ///
    /// Generic over the float type, which the context decides:
    /// `Config::<3>::new(..)` and a `Config` passed to
    /// `SampleAllocator::<3>::new` are `f64`, `Config::<3, f32>::new(..)` is `f32`.
    #[must_use]
    pub fn new(strategy: impl Into<Strategy>) -> Self {
        Config {
            strategy: strategy.into(),
            costs: [F::ONE; N],
            floor: F::from_f64(DEFAULT_FLOOR_MASS) / F::from_usize(N),
            warmup: Warmup::DEFAULT,
        }
    }

    /// The cost `c_i > 0` of one sample of each technique (any unit: only ratios matter).
    #[must_use]
    pub fn with_costs(mut self, costs: [F; N]) -> Self {
        self.costs = costs;
        self
    }

    /// The defensive floor `α_min` of every technique, `0 ≤ N·α_min ≤ 1`.
    /// A floor of 0 lets a technique starve, which biases the estimate if it
    /// alone covers part of the support of `f`.
    #[must_use]
    pub fn with_floor(mut self, floor: F) -> Self {
        self.floor = floor;
        self
    }

    /// The warm-up: updates keep the current `α` until every technique has
    /// at least this many samples.
    #[must_use]
    pub fn with_warmup(mut self, warmup: Warmup) -> Self {
        self.warmup = warmup;
        self
    }

    /// A different strategy, all else kept.
    #[must_use]
    pub fn with_strategy(mut self, strategy: impl Into<Strategy>) -> Self {
        self.strategy = strategy.into();
        self
    }

    /// The strategy.
    #[must_use]
    pub const fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// The costs.
    #[must_use]
    pub const fn costs(&self) -> &[F; N] {
        &self.costs
    }

    /// The floor.
    #[must_use]
    pub const fn floor(&self) -> F {
        self.floor
    }

    /// The warm-up.
    #[must_use]
    pub const fn warmup(&self) -> Warmup {
        self.warmup
    }

    /// Checks the settings that a type cannot: costs and floor.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidCost`] for a cost that is not finite and positive,
    /// [`Error::InvalidFloor`] for a floor out of range.
    pub fn validate(&self) -> Result<(), Error> {
        check_costs(&self.costs)?;
        spare_mass::<N, F>(self.floor)?;
        Ok(())
    }
}
