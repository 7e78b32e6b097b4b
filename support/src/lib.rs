//! What misalloc's tests, examples, demos, fuzz targets and firmware share, in
//! one crate so that there is one copy of each, not a file included by path:
//! SPEC §6's examples ([`spec`]), the statistics ([`stats`]), the adaptive-run
//! harness ([`adaptive_runs`]), the paper's experiment ([`experiment`]), the
//! invariant oracle of the property tests and fuzz targets ([`oracle`]), the
//! firmware's scenario ([`scenario`]), and the interrupt-driven firmware's
//! sampling loop ([`realtime`]).
//!
//! Not published: the library's own package must build and test without it.
#![cfg_attr(not(feature = "std"), no_std)]

// `no_std`: the firmware builds it with `default-features = false`.
pub mod scenario;

// `no_std`: the interrupt-driven firmware's sampler and main-loop steps.
pub mod realtime;

#[cfg(feature = "std")]
pub mod adaptive_runs;
#[cfg(feature = "std")]
pub mod experiment;
#[cfg(feature = "std")]
pub mod oracle;
#[cfg(feature = "std")]
mod par;
#[cfg(feature = "std")]
pub mod resume;
#[cfg(feature = "std")]
pub mod spec;
#[cfg(feature = "std")]
pub mod stats;
#[cfg(feature = "std")]
pub mod tracking;
