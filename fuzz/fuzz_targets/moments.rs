#![no_main]
//! Target `moments`: see `misalloc_fuzz::moments` and FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::moments::MomentsInput;

fuzz_target!(|input: MomentsInput| misalloc_fuzz::moments::run(&input));
