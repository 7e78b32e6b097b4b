#![no_main]
//! Target `forgetting_f32`: the `forgetting` harness
//! (`misalloc_fuzz::forgetting`) in `f32`; see FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::forgetting::ForgettingInput;

fuzz_target!(|input: ForgettingInput<f32>| misalloc_fuzz::forgetting::run(&input));
