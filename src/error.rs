//! The one error type of the crate.

use core::fmt;

/// Everything that can go wrong, as a value.
///
/// Every fallible operation of the crate returns `Result<_, Error>` and, on
/// `Err`, leaves the state it was called on exactly as it was (bit for bit).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Error {
    /// A technique index was not below the technique count `N`.
    TechniqueOutOfRange {
        /// The index that was passed.
        technique: usize,
        /// The technique count `N`.
        count: usize,
    },
    /// The integrand value `f(x)` was NaN or infinite.
    NonFiniteValue,
    /// A pdf value was NaN or infinite.
    NonFinitePdf {
        /// The technique whose pdf it was.
        technique: usize,
    },
    /// A pdf value was negative.
    NegativePdf {
        /// The technique whose pdf it was.
        technique: usize,
    },
    /// Every pdf was zero at the sample: no technique can have drawn it.
    AllPdfsZero,
    /// The pdf of the technique that drew the sample was zero there: the sample
    /// is impossible (or its pdf underflowed) and is rejected, not averaged in.
    ZeroPdf {
        /// The technique that reported the sample.
        technique: usize,
    },
    /// The mixture density `q_α(x) = Σ α_k p_k(x)` was zero: the sample came from
    /// a technique the current mixture gives no weight to, so the one-sample
    /// estimator is undefined for it (use [`crate::SampleAllocator::learn`]).
    ZeroMixtureDensity,
    /// A value derived from the input (a ratio `f/p`, its square, or a running
    /// sum of squares) would overflow the float type, or (for `f32`) a
    /// sample count would overflow its `u32`.
    Overflow,
    /// A cost was zero, negative, NaN or infinite.
    InvalidCost {
        /// The technique whose cost it was.
        technique: usize,
    },
    /// The defensive floor was negative, NaN, or `N · floor > 1` (for `f64`
    /// checked as `floor ≤ 1/N` and `N · floor ≤ 1` in rounded arithmetic; for
    /// `f32` exactly).
    InvalidFloor,
    /// The warm-up sample count was below 2 or above 65 535.
    InvalidWarmup,
    /// A moment given to a rule was NaN, or negative where it must not be.
    InvalidMoments {
        /// The technique whose moment it was.
        technique: usize,
    },
    /// Mixture weights were NaN, infinite, negative, or all zero.
    InvalidMixture,
    /// Every rule weight was zero (for example `f ≡ 0` so far): the rule has no
    /// information to move α.
    NoInformation,
    /// A budget was NaN, infinite or negative.
    InvalidBudget,
    /// A budget asks for more samples than a count (`u32`) can hold.
    BudgetTooLarge,
    /// A batch already holds every sample it planned for this technique.
    BatchFull {
        /// The technique whose quota is full.
        technique: usize,
    },
    /// A batch was evaluated before every planned sample was recorded.
    BatchIncomplete,
    /// The equal-weight estimator needs at least one sample of every technique.
    MissingTechnique {
        /// A technique with no sample.
        technique: usize,
    },
    /// An estimate to combine was NaN, infinite, or had no samples.
    InvalidEstimate,
    /// A half-life of zero samples ([`crate::HalfLife::new`]).
    InvalidHalfLife,
    /// A checkpoint (the `serde` feature) holds a state that no run of the
    /// crate can reach: a NaN or infinite moment, a negative count or sum of
    /// squares, `α` off the simplex or below the floor, counts that disagree,
    /// an invalid configuration, or a checkpoint of another state type or
    /// float type. `what` names the field or check.
    InvalidCheckpoint {
        /// The field or check that failed, e.g. `"alpha"`, `"sum_sq_dev"`.
        what: &'static str,
    },
    /// A checkpoint of a format version this build of the crate does not read.
    UnsupportedVersion {
        /// The version the checkpoint declares.
        found: u32,
    },
    /// A checkpoint of a state with another technique count `N`.
    TechniqueCountMismatch {
        /// The `N` the checkpoint declares.
        found: u32,
        /// The `N` of the type it was decoded as.
        expected: u32,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::TechniqueOutOfRange { technique, count } => {
                write!(f, "technique {technique} out of range (count {count})")
            }
            Error::NonFiniteValue => f.write_str("integrand value is NaN or infinite"),
            Error::NonFinitePdf { technique } => {
                write!(f, "pdf of technique {technique} is NaN or infinite")
            }
            Error::NegativePdf { technique } => write!(f, "pdf of technique {technique} is negative"),
            Error::AllPdfsZero => f.write_str("every pdf is zero at the sample"),
            Error::ZeroPdf { technique } => {
                write!(f, "pdf of the drawing technique {technique} is zero at its own sample")
            }
            Error::ZeroMixtureDensity => f.write_str("mixture density is zero at the sample"),
            Error::Overflow => f.write_str("a derived value would overflow"),
            Error::InvalidCost { technique } => {
                write!(f, "cost of technique {technique} is not finite and positive")
            }
            Error::InvalidFloor => f.write_str("floor is negative, NaN, or N * floor > 1"),
            Error::InvalidWarmup => f.write_str("warm-up count is not in 2..=65535"),
            Error::InvalidMoments { technique } => {
                write!(f, "moments of technique {technique} are NaN or negative")
            }
            Error::InvalidMixture => f.write_str("mixture weights are not finite, non-negative and non-zero"),
            Error::NoInformation => f.write_str("every rule weight is zero"),
            Error::InvalidBudget => f.write_str("budget is NaN, infinite or negative"),
            Error::BudgetTooLarge => f.write_str("budget needs more samples than a u32 count holds"),
            Error::BatchFull { technique } => write!(f, "batch quota of technique {technique} is full"),
            Error::BatchIncomplete => f.write_str("batch evaluated before all planned samples were recorded"),
            Error::MissingTechnique { technique } => {
                write!(f, "technique {technique} has no sample in the batch")
            }
            Error::InvalidEstimate => f.write_str("estimate is not finite or has no samples"),
            Error::InvalidHalfLife => f.write_str("half-life is zero samples"),
            Error::InvalidCheckpoint { what } => write!(f, "checkpoint holds an invalid state ({what})"),
            Error::UnsupportedVersion { found } => write!(f, "checkpoint format version {found} is not supported"),
            Error::TechniqueCountMismatch { found, expected } => {
                write!(f, "checkpoint of {found} techniques decoded as a state of {expected}")
            }
        }
    }
}

impl core::error::Error for Error {}
