//! Runs the shared scenario (`misalloc_support::scenario`) on a Cortex-M4F and prints
//! its lines over semihosting; `run.sh` compares them with the host's.
//!
//! No global allocator and no `alloc` crate: that this links is the heap-free
//! proof. A panic prints its message and exits with a failure code.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::mem::size_of;

use cortex_m_rt::entry;
// The panic handler (print the message, exit with a failure code).
use cortex_m_semihosting::{debug, hio};
use firmware as _;
use misalloc::{ControlVariates, PrecisionWeighted, SampleAllocator};
use misalloc_support::scenario;

// The RAM budgets (EMBEDDED.md, run.sh), checked on the target itself.
const _: () = assert!(size_of::<SampleAllocator<3, f32>>() <= 128);
const _: () = assert!(size_of::<SampleAllocator<3, f64>>() <= 256);
const _: () = assert!(size_of::<SampleAllocator<3, f32, ControlVariates<3, f32>>>() <= 192);

/// Semihosting stdout, one host call per line.
struct Host {
    stream: hio::HostStream,
    line: [u8; 256],
    len: usize,
}

impl Write for Host {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for &b in s.as_bytes() {
            if let Some(slot) = self.line.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
            if b == b'\n' || self.len == self.line.len() {
                let line = self.line.get(..self.len).unwrap_or_default();
                self.stream.write_all(line).map_err(|_| core::fmt::Error)?;
                self.len = 0;
            }
        }
        Ok(())
    }
}

fn sizes<W: Write>(out: &mut W) -> core::fmt::Result {
    writeln!(
        out,
        "# size_of SampleAllocator N=2,3,8: f32 {} {} {}, f64 {} {} {}",
        size_of::<SampleAllocator<2, f32>>(),
        size_of::<SampleAllocator<3, f32>>(),
        size_of::<SampleAllocator<8, f32>>(),
        size_of::<SampleAllocator<2, f64>>(),
        size_of::<SampleAllocator<3, f64>>(),
        size_of::<SampleAllocator<8, f64>>(),
    )?;
    writeln!(
        out,
        "# size_of SampleAllocator N=3 with ControlVariates: f32 {}, f64 {}; with PrecisionWeighted: f32 {}, f64 {}",
        size_of::<SampleAllocator<3, f32, ControlVariates<3, f32>>>(),
        size_of::<SampleAllocator<3, f64, ControlVariates<3, f64>>>(),
        size_of::<SampleAllocator<3, f32, PrecisionWeighted<f32>>>(),
        size_of::<SampleAllocator<3, f64, PrecisionWeighted<f64>>>(),
    )
}

#[entry]
fn main() -> ! {
    let ok = match hio::hstdout() {
        Ok(stream) => {
            let mut host = Host {
                stream,
                line: [0; 256],
                len: 0,
            };
            sizes(&mut host).is_ok() && scenario::run(&mut host).is_ok() && writeln!(host, "# done").is_ok()
        }
        Err(()) => false,
    };
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    loop {
        cortex_m::asm::wfi();
    }
}
