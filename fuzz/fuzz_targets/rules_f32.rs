#![no_main]
//! Target `rules_f32`: the `rules` harness (`misalloc_fuzz::rules`) in `f32`; see FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::rules::RulesInput;

fuzz_target!(|input: RulesInput<f32>| misalloc_fuzz::rules::run(&input));
