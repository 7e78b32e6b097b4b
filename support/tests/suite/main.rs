//! misalloc's test suite: one test binary, one module per subject.
//!
//! It lives in the support crate, not in the library's tests/, because it needs
//! the support crate (SPEC's examples, the statistics, the invariant oracle),
//! which the published library cannot name as a dependency.
//!
//! `cargo test` at the workspace root runs it; `cargo test --test suite NAME`
//! runs the tests whose path contains `NAME` (`properties::`, `bad_input::`, ...).

#[macro_use]
mod macros;

mod bad_input;
mod budget_exact;
mod checkpoint;
mod cross_target;
mod float_range;
mod float_types;
mod fuzz_regressions;
mod optimal;
mod paper;
mod properties;
mod realtime_replay;
mod statistics;
