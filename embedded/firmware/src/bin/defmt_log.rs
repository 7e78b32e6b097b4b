//! The library's `defmt::Format` in firmware (`--features defmt`): records
//! samples into an `f32` state, logs a refused sample's `Error` and the state
//! with `defmt`, over semihosting (`defmt-semihosting`), then exits.
//!
//! `embedded/run.sh` builds it and runs it under QEMU, decodes the frames it
//! wrote (defmt's binary encoding, the format strings in the ELF) with
//! `defmt-print -e target/thumbv7em-none-eabihf/release/defmt_log`, and
//! checks the text against the host's run of the same scenario
//! (`misalloc_support::scenario::defmt_log_state`; the support crate's
//! `defmt_check` example), every number bit for bit.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use defmt_semihosting as _;
use misalloc::Error;
use misalloc_support::scenario::{defmt_log_state, DEFMT_LOG_REFUSED};

#[entry]
fn main() -> ! {
    let code = match run() {
        Ok(()) => debug::EXIT_SUCCESS,
        Err(e) => {
            defmt::error!("unexpected: {}", e);
            debug::EXIT_FAILURE
        }
    };
    debug::exit(code);
    loop {}
}

fn run() -> Result<(), Error> {
    // The scenario the host check recomputes (misalloc_support::scenario).
    let mut mis = defmt_log_state()?;
    // A refused sample: the Error, formatted by defmt.
    let (i, f, pdfs) = DEFMT_LOG_REFUSED;
    match mis.record(i, f, &pdfs) {
        Err(e) => defmt::info!("refused: {}", e),
        Ok(_) => return Err(Error::NonFiniteValue),
    }
    defmt::info!("alpha {} estimate {}", mis.mixture(), mis.estimate());
    defmt::info!("state {}", mis);
    Ok(())
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}
