//! Fuzz harness for `misalloc`: input formats, the targets' models and the body
//! of every target (the invariants they assert are the support crate's oracle,
//! `misalloc_support::oracle`, shared with the property tests), as a library so the targets stay one line each and the seeds
//! and regression inputs can be replayed by `cargo test` without libFuzzer.
//!
//! Every target body is generic over the float type ([`float::FuzzFloat`]):
//! each target runs in `f64` (`ops`, `rules`, ...) and in `f32` (`ops_f32`,
//! `rules_f32`, ...).
//!
//! See `FUZZING.md` at the repository root.

pub mod c_api;
pub mod check;
pub mod checkpoint;
pub mod control_variates;
pub mod estimate;
pub mod float;
pub mod forgetting;
pub mod input;
pub mod mixture;
pub mod moments;
pub mod ops;
pub mod rng;
pub mod rules;
pub mod seeds;
