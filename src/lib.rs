//! # misalloc
//!
//! Decides how a fixed budget of Monte Carlo samples is split among the
//! sampling techniques of a multiple importance sampling (MIS) estimator, and
//! keeps deciding while the samples come in.
//!
//! `no_std`, no `alloc`, no `unsafe`, no panics: the technique count `N` is a
//! const generic and all state is fixed-size, living wherever the caller puts it.
//! Every type computes in `f64` by default and in `f32` on request
//! (`SampleAllocator::<3, f32>`), for FPUs without double precision: see [`Float`].
//!
//! * [`SampleAllocator`] — the streaming state a sampling loop feeds one sample
//!   at a time: it learns each technique's moments ([`TechniqueAccumulator`]),
//!   recomputes the mixture `α` on [`SampleAllocator::update`], selects the
//!   next technique, and keeps the running one-sample estimate. Its memory
//!   is a type parameter: every sample ([`Cumulative`], the default) or
//!   exponentially forgotten ([`Forgetting`], with a [`HalfLife`]) for an
//!   integrand that changes while it is sampled.
//! * [`allocate`] — every allocation [`Rule`] as a pure function from
//!   [`TechniqueMoments`] and costs to a [`Mixture`].
//! * [`select`], [`select_rng`], [`TechniqueSequence`] — one-sample selection from
//!   a uniform number, from any [`rand_core::Rng`], or with no randomness at all.
//! * [`sample_budget`], [`cost_budget`] — integer counts for the multi-sample model.
//! * [`Batch`], [`RunningEstimate`], [`one_sample_balance`] — the estimators and
//!   their standard errors.
//! * [`Error`] — every failure as a value; a failed call changes nothing.
//!
//! The mathematics follows Sbert, Havran, Szirmay-Kalos & Elvira, "Multiple
//! importance sampling revisited: breaking the bounds", EURASIP J. Adv. Signal
//! Process. 2018:15. The formulas, what is proven and what is heuristic, and
//! where the paper's printed tables are wrong: [`mathematics`].
//!
//! ## Example
//!
//! Two techniques on `[0, 1]`, `p_1(x) = 1` and `p_2(x) = 2x`, for `∫ x² dx = 1/3`:
//!
//! ```
//! use misalloc::{Config, Rule, SampleAllocator};
//! use rand_core::Rng;
//! use rand_xorshift::XorShiftRng;
//! use rand_core::SeedableRng;
//!
//! let mut rng = XorShiftRng::seed_from_u64(7);
//! let mut mis = SampleAllocator::<2>::new(Config::new(Rule::MEq).with_floor(0.05))?;
//! for step in 1..=4096 {
//!     let i = mis.select_rng(&mut rng);
//!     let u = misalloc::unit_interval(rng.next_u64());
//!     let x = if i == 0 { u } else { libm::sqrt(u) };
//!     mis.record(i, x * x, &[1.0, 2.0 * x])?;
//!     if step % 256 == 0 {
//!         mis.update();
//!     }
//! }
//! let est = mis.estimate().unwrap();
//! assert!((est.value - 1.0 / 3.0).abs() < 4.0 * est.standard_error);
//! assert!(mis.alpha()[1] > mis.alpha()[0]); // p_2 is closer to the integrand
//! # Ok::<(), misalloc::Error>(())
//! ```
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::unreachable,
    clippy::todo,
    clippy::unimplemented,
    clippy::arithmetic_side_effects,
    clippy::missing_errors_doc,
    clippy::must_use_candidate,
    clippy::return_self_not_must_use
)]

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

mod accumulator;
mod adapter;
mod allocator;
mod budget;
#[cfg(feature = "serde")]
pub mod checkpoint;
mod config;
mod control;
mod density;
mod epochs;
mod error;
mod estimator;
mod estimators;
mod exact;
mod float;
mod forgetting;
#[cfg(feature = "defmt")]
mod format;
#[doc = include_str!("mathematics.md")]
pub mod mathematics {}
mod memory;
mod mixture;
mod moments;
mod multichannel;
mod optimal;
mod regression;
mod rules;
mod sample;
mod scale;
mod selection;
mod sequence;
mod strategy;

pub use accumulator::{RunningMoments, TechniqueAccumulator, MAX_ABS};
pub use adapter::Adapter;
pub use allocator::{SampleAllocator, Update};
pub use budget::{cost_budget, sample_budget, spent};
pub use config::{Config, Warmup, DEFAULT_FLOOR_MASS};
pub use control::ControlVariates;
pub use epochs::{PrecisionWeighted, FIRST_EPOCH};
pub use error::Error;
pub use estimator::Estimator;
pub use estimators::{one_sample_balance, Batch, BatchControls, Estimate, NoControlVariates, RunningEstimate};
pub use float::Float;
pub use forgetting::{DecayingAccumulator, Forgetting, HalfLife};
pub use memory::{Cumulative, Memory};
pub use mixture::Mixture;
pub use moments::TechniqueMoments;
pub use multichannel::multichannel_step;
pub use optimal::{optimal_step, OPTIMAL_RATIO_CLIP};
pub use regression::{fit_control_variates, CoMoments, ControlVariateFit};
pub use rules::{allocate, Rule, MEQ_EFFICIENT_ITERATIONS};
pub use selection::{select, select_rng, unit_interval};
pub use sequence::TechniqueSequence;
pub use strategy::Strategy;
