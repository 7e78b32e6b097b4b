//! Writes the hand-picked seeds of `misalloc_fuzz::seeds` to `seeds/<target>/<name>`.
//!
//! Run from `fuzz/`: `cargo run --example gen_seeds` (optionally with an output
//! directory, default `seeds`). The files are committed; `cargo test` checks
//! that they match.

use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let root = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "seeds".into()));
    for (target, name, bytes, _) in misalloc_fuzz::seeds::all() {
        let dir = root.join(target);
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join(name), &bytes)?;
        println!("{target}/{name}: {} bytes", bytes.len());
    }
    Ok(())
}
