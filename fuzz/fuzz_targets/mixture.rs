#![no_main]
//! Target `mixture`: see `misalloc_fuzz::mixture` and FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::mixture::MixtureInput;

fuzz_target!(|input: MixtureInput| misalloc_fuzz::mixture::run(&input));
