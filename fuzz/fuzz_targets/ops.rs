#![no_main]
//! Target `ops`: see `misalloc_fuzz::ops` and FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::ops::OpsInput;

fuzz_target!(|input: OpsInput| misalloc_fuzz::ops::run(&input));
