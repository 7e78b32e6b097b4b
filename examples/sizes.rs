//! Prints the size in bytes of the crate's state types for a few technique counts.
//!
//! `cargo run --example sizes`

use core::mem::size_of;
use misalloc::{Batch, Config, SampleAllocator, TechniqueAccumulator, TechniqueSequence};

fn row<const N: usize>() {
    println!(
        "| {N:>2} | {:>4} | {:>4} | {:>4} | {:>4} |",
        size_of::<SampleAllocator<N>>(),
        size_of::<Config<N>>(),
        size_of::<Batch<N>>(),
        size_of::<TechniqueSequence<N>>(),
    );
}

fn main() {
    println!(
        "TechniqueAccumulator: {} bytes per technique",
        size_of::<TechniqueAccumulator>()
    );
    println!("|  N | SampleAllocator | Config | Batch | TechniqueSequence |");
    println!("|---:|---:|---:|---:|---:|");
    row::<1>();
    row::<2>();
    row::<3>();
    row::<8>();
    row::<16>();
}
