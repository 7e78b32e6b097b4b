//! Property tests of the core crate: invariants of the streaming state under
//! arbitrary (valid and invalid) sample streams, error atomicity, merge,
//! budgets, selection, the deterministic sequence, and symmetries of the rules.
//!
//! Tolerances are written in units of `ε`, the machine epsilon of the float
//! type the property runs in (`f64::EPSILON = 2^-52`; `f32::EPSILON = 2^-23`
//! for the `_f32` properties); the unit roundoff of one correctly rounded
//! operation is `u = ε/2`. The state properties (operation streams, error
//! atomicity, determinism, merge, selection) run in both float types; their
//! bounds count roundings, so the same derivation gives each type's tolerance.
//!
//! Cases follow `PROPTEST_CASES` (default 256). The RNG seed is fixed unless
//! `PROPTEST_RNG_SEED` is set, so a run is deterministic.
//!
//! One module per subject; each persists its failures in
//! `proptest-regressions/suite/properties/<module>.txt` of the support crate.

mod allocate;
mod atomicity;
mod budgets;
mod control_variates;
mod exact;
mod float;
mod forgetting;
mod merge;
mod scale;
mod selection;
mod sequence;
mod state_machine;
mod stream;
mod symmetries;
mod values;

use proptest::test_runner::{Config as ProptestConfig, FileFailurePersistence, RngSeed};

/// `ε` of `f64`, the unit of the `f64`-only tolerances.
const EPS: f64 = f64::EPSILON;

/// `ProptestConfig::default()` (which reads `PROPTEST_CASES` and the other
/// `PROPTEST_*` variables) with a fixed seed unless `PROPTEST_RNG_SEED` chose
/// one, and failures persisted in `file` (proptest's own default would look
/// for the `lib.rs` or `main.rs` above the source file) unless persistence was
/// disabled.
pub(crate) fn config_persisting_to(file: &'static str) -> ProptestConfig {
    let default = ProptestConfig::default();
    let rng_seed = match default.rng_seed {
        RngSeed::Random => RngSeed::Fixed(0x6d69_7361_6c6c_6f63),
        chosen => chosen,
    };
    let failure_persistence = default
        .failure_persistence
        .as_ref()
        .map(|_| Box::new(FileFailurePersistence::Direct(file)) as Box<dyn proptest::test_runner::FailurePersistence>);
    ProptestConfig {
        rng_seed,
        failure_persistence,
        ..default
    }
}
