#![no_main]
//! Target `moments_f32`: the `moments` harness (`misalloc_fuzz::moments`) in `f32`; see FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::moments::MomentsInput;

fuzz_target!(|input: MomentsInput<f32>| misalloc_fuzz::moments::run(&input));
