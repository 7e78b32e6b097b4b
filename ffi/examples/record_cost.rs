//! The instructions of one `misalloc_state3_f64_record` call, for callgrind:
//!
//! ```text
//! cargo build --release -p misalloc-ffi --example record_cost
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/record_cost 0
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/record_cost 100000
//! ```
//!
//! The difference of the two totals over 100 000 is the cost of one call
//! (with its loop), every check of the C API included.

use std::mem::MaybeUninit;

use misalloc_ffi::*;

fn main() {
    let calls: u64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(100_000);
    let mut config = MaybeUninit::<misalloc_config3_f64>::uninit();
    let mut state = MaybeUninit::<misalloc_state3_f64>::zeroed();
    // SAFETY: our own memory.
    unsafe {
        assert_eq!(
            misalloc_config3_f64_default(MISALLOC_STRATEGY_MEQ, config.as_mut_ptr()),
            MISALLOC_OK
        );
        assert_eq!(
            misalloc_state3_f64_init(state.as_mut_ptr(), config.as_ptr()),
            MISALLOC_OK
        );
    }
    let mut sum = 0.0;
    for k in 0..calls {
        #[allow(clippy::cast_precision_loss)] // k < 2^53.
        let x = (k % 1024) as f64 / 1024.0;
        let pdfs = [1.0, 2.0 * x + 0.01, 0.5 + x];
        let mut c = 0.0;
        #[allow(clippy::cast_possible_truncation)] // k % 3 < 3.
        let technique = (k % 3) as u32;
        // SAFETY: a live state, our own arrays.
        let status = unsafe {
            misalloc_state3_f64_record(
                std::hint::black_box(state.as_mut_ptr()),
                technique,
                x * x,
                pdfs.as_ptr(),
                &mut c,
            )
        };
        assert_eq!(status, MISALLOC_OK);
        sum += c;
    }
    println!("{calls} calls, sum {sum}");
}
