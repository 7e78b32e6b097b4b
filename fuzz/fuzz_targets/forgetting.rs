#![no_main]
//! Target `forgetting`: see `misalloc_fuzz::forgetting` and FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::forgetting::ForgettingInput;

fuzz_target!(|input: ForgettingInput| misalloc_fuzz::forgetting::run(&input));
