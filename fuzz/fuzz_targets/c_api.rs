#![no_main]
//! Target `c_api`: see `misalloc_fuzz::c_api` and FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::c_api::CApiInput;

fuzz_target!(|input: CApiInput| misalloc_fuzz::c_api::run(&input));
