//! Shared test support.
#![allow(dead_code)]
pub mod adaptive_runs;
pub mod spec;
pub mod stats;
