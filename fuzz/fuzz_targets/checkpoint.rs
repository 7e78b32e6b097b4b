#![no_main]
//! Target `checkpoint`: see `misalloc_fuzz::checkpoint` and FUZZING.md.

use libfuzzer_sys::fuzz_target;
use misalloc_fuzz::checkpoint::CheckpointInput;

fuzz_target!(|input: CheckpointInput| misalloc_fuzz::checkpoint::run(&input));
