#![no_main]
//! Target `estimate`: see `misalloc_fuzz::estimate` and FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::estimate::EstimateInput;

fuzz_target!(|input: EstimateInput| misalloc_fuzz::estimate::run(&input));
