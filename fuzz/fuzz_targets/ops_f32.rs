#![no_main]
//! Target `ops_f32`: the `ops` harness (`misalloc_fuzz::ops`) in `f32`; see FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::ops::OpsInput;

fuzz_target!(|input: OpsInput<f32>| misalloc_fuzz::ops::run(&input));
