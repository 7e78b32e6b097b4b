//! The invariant oracle: the one set of checks that the property tests and
//! the fuzz targets assert on what the library returns, so that both hold the
//! crate to the same laws with the same tolerances.
//!
//! * the state invariants: α on the simplex and at least the floor, every
//!   stored statistic finite and in its documented range, estimates
//!   consistent ([`allocator`], [`mixture`], [`running`], [`technique`],
//!   [`estimate`]);
//! * the laws of the functions that take a mixture: selection, the budgets,
//!   the deterministic sequence, `from_weights` and `with_floor`
//!   ([`select_checked`], [`sample_budget_checked`], [`cost_budget_checked`],
//!   [`sequence_checked`], ...);
//! * the control-variate estimators: a fit of any co-moments, the states of
//!   `ControlVariates` and `PrecisionWeighted` ([`fit_checked`],
//!   [`control_variates`], [`precision_weighted`]);
//! * unchanged, bit for bit ([`assert_same_state`], [`same_bits`], ...).
//!
//! A violated law panics with a message saying what and on which input:
//! proptest reports a panic as a failing case and shrinks it, libFuzzer as a
//! crash. Every check is generic over the float type ([`OracleFloat`]);
//! tolerances are multiples of that type's `ε` (and, below `MIN_POSITIVE`, of
//! its subnormal spacing), derived from the number of roundings of the
//! computation they bound, which is the same for both types.

mod control;
mod exact;
mod fed_rng;
mod float;
mod laws;
mod same;
mod state;

pub use control::{
    co_moments_bits, co_moments_valid, control_variates, control_variates_bits, fit_bits, fit_checked,
    plain_standard_error, precision_weighted, same_control_variates,
};
pub use exact::within_one;
pub use fed_rng::FedRng;
pub use float::{lit, OracleFloat};
pub use laws::{
    cost_budget_checked, from_weights_checked, sample_budget_checked, select_checked, select_rng_checked,
    sequence_checked, with_floor_checked,
};
pub use same::{assert_same, assert_same_state, bits, estimate_bits, same_bits};
pub use state::{
    allocator, allocator_with, decaying, estimate, floor_valid, forgetting_allocator, merged_decaying,
    merged_forgetting_allocator, mixture, moments_valid, running, simplex_tolerance, technique, ValidEstimator,
    ValidState, SUM_ULPS,
};
