#![no_main]
//! Target `checkpoint_f32`: the `checkpoint` harness (`misalloc_fuzz::checkpoint`) in `f32`; see FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::checkpoint::CheckpointInput;

fuzz_target!(|input: CheckpointInput<f32>| misalloc_fuzz::checkpoint::run(&input));
