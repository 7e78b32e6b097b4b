//! The shared scenario as a crate, for the firmware. The host test includes
//! the same file, `scenario.rs`, with `#[path]`.
#![no_std]

#[path = "scenario.rs"]
mod scenario;
pub use scenario::*;
