#![no_main]
//! Target `rules`: see `misalloc_fuzz::rules` and FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::rules::RulesInput;

fuzz_target!(|input: RulesInput| misalloc_fuzz::rules::run(&input));
