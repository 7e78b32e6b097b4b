//! What misalloc's tests, examples, demos, fuzz targets and firmware share, in
//! one crate so that there is one copy of each (none is included by `#[path]`).
//!
//! Not published: the library's own package must build and test without it.
#![cfg_attr(not(feature = "std"), no_std)]

/// `no_std`: the firmware builds it with `default-features = false`.
pub mod scenario;

#[cfg(feature = "std")]
pub mod adaptive_runs;
#[cfg(feature = "std")]
pub mod experiment;
#[cfg(feature = "std")]
mod par;
#[cfg(feature = "std")]
pub mod spec;
#[cfg(feature = "std")]
pub mod stats;
