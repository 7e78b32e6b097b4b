#![no_main]
//! Target `mixture_f32`: the `mixture` harness (`misalloc_fuzz::mixture`) in `f32`; see FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::mixture::MixtureInput;

fuzz_target!(|input: MixtureInput<f32>| misalloc_fuzz::mixture::run(&input));
