//! Shared test support.
#![allow(dead_code)]
pub mod spec;
pub mod stats;
