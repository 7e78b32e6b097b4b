//! The library's `defmt::Format` in firmware (`--features defmt`): records
//! samples into an `f32` state, logs a refused sample's `Error` and the state
//! with `defmt`, over semihosting (`defmt-semihosting`), then exits.
//!
//! `embedded/run.sh` builds it and runs it under QEMU, and checks that it
//! exits cleanly having written defmt frames. The frames are binary (defmt's
//! encoding, with the format strings in the ELF); `defmt-print -e
//! target/thumbv7em-none-eabihf/release/defmt_log` decodes them to text, a
//! host tool that run.sh does not install.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use defmt_semihosting as _;
use misalloc::{Config, Error, Rule, SampleAllocator};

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
    let mut mis = SampleAllocator::<3, f32>::new(Config::new(Rule::MEq))?;
    for k in 0..32u8 {
        let x = (f32::from(k) + 0.5) / 32.0;
        let i = mis.select(x);
        mis.record(i, x * x, &[1.0, 2.0 * x, 3.0 * x * x])?;
    }
    mis.update();
    // A refused sample: the Error, formatted by defmt.
    match mis.record(0, f32::NAN, &[1.0, 1.0, 1.0]) {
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
