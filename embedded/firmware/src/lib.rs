//! What the firmware binaries share: the calibrated instruction clock
//! ([`clock`]), the sample pool of the cost measurements ([`cost`]), the worst-case harness ([`worst`]), and the panic handler (a
//! panic prints its message over semihosting and exits with a failure code).
#![no_std]

use core::fmt::Write;
use cortex_m_semihosting::{debug, hio};

pub mod clock;
pub mod cost;
pub mod worst;

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    if let Ok(mut out) = hio::hstderr() {
        let _ = writeln!(out, "panic: {info}");
    }
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
