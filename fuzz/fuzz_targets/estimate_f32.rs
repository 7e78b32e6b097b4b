#![no_main]
//! Target `estimate_f32`: the `estimate` harness (`misalloc_fuzz::estimate`) in `f32`; see FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::estimate::EstimateInput;

fuzz_target!(|input: EstimateInput<f32>| misalloc_fuzz::estimate::run(&input));
