//! The Rust twin of the C demonstration (`ffi/examples/demo.c`): the same
//! loops through the Rust API, printing the same lines. `ffi/run.sh` diffs
//! this output with the C example's, the firmware's and (for the `sample_ld`
//! argument) the C++ example's; they must agree to the bit.
//!
//! `cargo run -p misalloc-ffi --example twin [sample_ld]`
//!
//! `sample_ld.rs` beside this file is the twin of the C++ example.
//!
//! The bad-input lines of the C-only cases (null pointers, misaligned,
//! zeroed, wrong-type and released blocks, an unknown strategy code) call the
//! C API from Rust; the others use the Rust API and name its `Error` with the
//! code the C API maps it to.

use misalloc::{Config, ControlVariates, Error, Rule, SampleAllocator, Strategy, Warmup};
use misalloc_ffi as ffi;

/// splitmix64, as `next_bits` in demo.c.
struct SplitMix(u64);

impl SplitMix {
    fn next_bits(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

impl rand_core::TryRng for SplitMix {
    type Error = core::convert::Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        Ok((self.next_bits() >> 32) as u32)
    }
    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        Ok(self.next_bits())
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        for chunk in dst.chunks_mut(8) {
            let bytes = self.next_bits().to_le_bytes();
            chunk.copy_from_slice(&bytes[..chunk.len()]);
        }
        Ok(())
    }
}

fn name(status: ffi::misalloc_status) -> &'static str {
    ffi::status_name(status).to_str().unwrap()
}

fn err(result: Result<impl Sized, Error>) -> &'static str {
    match result {
        Ok(_) => name(ffi::MISALLOC_OK),
        Err(e) => name(ffi::status_of(e)),
    }
}

fn hex64(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

fn hex32(x: f32) -> String {
    format!("{:08x}", x.to_bits())
}

fn join<T>(values: &[T], f: impl Fn(&T) -> String) -> String {
    values.iter().map(f).collect::<Vec<_>>().join(",")
}

fn estimate64(e: &misalloc::Estimate<f64>) -> String {
    format!(
        " estimate={} se={} n={}",
        hex64(e.value),
        hex64(e.standard_error),
        e.samples
    )
}

fn draw3(i: usize, u: f64) -> f64 {
    match i {
        0 => u,
        1 => u.sqrt(),
        _ => 1.0 - (1.0 - u).sqrt(),
    }
}

fn report3(name: &str, s: &SampleAllocator<3>) {
    println!(
        "{name} alpha={} samples={}{}",
        join(s.alpha(), |a| hex64(*a)),
        join(&s.samples(), |n| n.to_string()),
        estimate64(&s.estimate().unwrap())
    );
}

fn loop3(s: &mut SampleAllocator<3>, rng: &mut SplitMix, samples: u32) {
    for step in 1..=samples {
        let i = s.select_rng(rng);
        let x = draw3(i, misalloc::unit_interval(rng.next_bits()));
        s.record(i, x * x, &[1.0, 2.0 * x, 2.0 * (1.0 - x)]).unwrap();
        if step % 256 == 0 {
            s.update();
        }
    }
}

fn scenario_f64() {
    let strategies = [
        ("f64 MEq", Strategy::Rule(Rule::MEq)),
        ("f64 SigmaEq", Strategy::Rule(Rule::SigmaEq)),
        ("f64 MEqEfficient", Strategy::Rule(Rule::MEqEfficient)),
        ("f64 Optimal", Strategy::Optimal),
        ("f64 KleissPittau", Strategy::KleissPittau),
    ];
    for (k, (label, strategy)) in (0u64..).zip(strategies) {
        let config = Config::<3>::new(strategy).with_costs([1.0, 1.0, 2.0]).with_floor(0.02);
        let mut s = SampleAllocator::new(config).unwrap();
        let mut rng = SplitMix(7 + k);
        loop3(&mut s, &mut rng, 4096);
        report3(label, &s);
    }
}

fn scenario_parallel() {
    let config = Config::<3>::new(Rule::MEq).with_costs([1.0, 3.0, 0.5]);
    let mut main = SampleAllocator::new(config).unwrap();
    loop3(&mut main, &mut SplitMix(99), 1024);
    let mut worker = main.fork();
    loop3(&mut worker, &mut SplitMix(100), 1024);
    main.merge(&worker).unwrap();
    main.update();
    report3("merged", &main);
    println!(
        "budgets sample={} cost={}",
        join(&main.sample_budget(1000, 2), |c| c.to_string()),
        join(&main.cost_budget(1000.0).unwrap(), |c| c.to_string())
    );
    let taken = main.take_estimate().unwrap();
    let again = match main.take_estimate() {
        Some(_) => name(ffi::MISALLOC_OK),
        None => name(ffi::MISALLOC_ERROR_NO_ESTIMATE),
    };
    println!("take{} again={again}", estimate64(&taken));
}

fn scenario_f32() {
    let mut s = SampleAllocator::new(Config::<2, f32>::new(Strategy::Optimal)).unwrap();
    let mut rng = SplitMix(3);
    for step in 1..=8192 {
        let u = (rng.next_bits() >> 40) as f32 * (1.0f32 / 16_777_216.0);
        let v = ffi::misalloc_unit_interval_f32(rng.next_bits());
        let i = s.select(u);
        let x = if i == 0 { v } else { v.sqrt() };
        s.record(i, x * x * x, &[1.0, 2.0 * x]).unwrap();
        if step % 512 == 0 {
            s.update();
        }
    }
    let e = s.estimate().unwrap();
    println!(
        "f32 Optimal alpha={} estimate={} se={} n={}",
        join(s.alpha(), |a| hex32(*a)),
        hex32(e.value),
        hex32(e.standard_error),
        e.samples
    );
}

fn scenario_cv() {
    let mut s = SampleAllocator::<2, f64, ControlVariates<2>>::with_estimator(Config::new(Strategy::Optimal)).unwrap();
    let mut rng = SplitMix(1);
    for step in 1..=2048 {
        let i = s.select_rng(&mut rng);
        let u = misalloc::unit_interval(rng.next_bits());
        let x = if i == 0 { u } else { u.sqrt() };
        s.record(i, 1.0 + x, &[1.0, 2.0 * x]).unwrap();
        if step % 256 == 0 {
            s.update();
        }
    }
    println!(
        "cv Optimal alpha={}{}",
        join(s.alpha(), |a| hex64(*a)),
        estimate64(&s.estimate().unwrap())
    );
}

fn scenario_errors() {
    let config = Config::<2>::new(Rule::MEq);
    let mut s = SampleAllocator::new(config).unwrap();
    s.record(0, 1.0, &[1.0, 0.5]).unwrap();
    let before = s.clone();
    let p = [1.0, 0.5];
    let nan = f64::NAN;
    // Null pointers exist only on the C side: through the C API.
    let mut block = std::mem::MaybeUninit::<ffi::misalloc_state2_f64>::uninit();
    let mut c_config = std::mem::MaybeUninit::<ffi::misalloc_config2_f64>::uninit();
    // SAFETY: valid pointers to our own memory.
    unsafe {
        assert_eq!(
            ffi::misalloc_config2_f64_default(ffi::MISALLOC_STRATEGY_MEQ, c_config.as_mut_ptr()),
            0
        );
        assert_eq!(ffi::misalloc_state2_f64_init(block.as_mut_ptr(), c_config.as_ptr()), 0);
    }
    // SAFETY: a live block; a null `pdfs` is what is tested.
    let null_pdfs =
        unsafe { ffi::misalloc_state2_f64_record(block.as_mut_ptr(), 0, 1.0, std::ptr::null(), std::ptr::null_mut()) };
    // SAFETY: a null state is what is tested.
    let null_state =
        unsafe { ffi::misalloc_state2_f64_record(std::ptr::null_mut(), 0, 1.0, p.as_ptr(), std::ptr::null_mut()) };
    println!(
        "errors nan_f={} nan_pdf={} technique={} null_pdfs={} null_state={} nan_budget={} same={}",
        err(s.record(0, nan, &p)),
        err(s.record(0, 1.0, &[nan, 0.5])),
        err(s.record(2, 1.0, &p)),
        name(null_pdfs),
        name(null_state),
        err(s.cost_budget(nan)),
        name(if s == before {
            ffi::MISALLOC_OK
        } else {
            ffi::MISALLOC_ERROR_UNKNOWN
        }),
    );

    #[repr(C, align(8))]
    struct Raw([u8; ffi::MISALLOC_STATE2_F64_SIZE + ffi::MISALLOC_STATE_ALIGN]);
    let raw = Raw([0; ffi::MISALLOC_STATE2_F64_SIZE + ffi::MISALLOC_STATE_ALIGN]);
    let mut i = 0u32;
    let select = |p: *const u8, i: &mut u32| {
        // SAFETY: `p` points into `raw` or a live block, with enough bytes after it.
        unsafe { ffi::misalloc_state2_f64_select(p.cast(), 0.5, i) }
    };
    let zeroed = select(raw.0.as_ptr(), &mut i);
    let misaligned = select(raw.0.as_ptr().wrapping_add(1), &mut i);
    let mut other = std::mem::MaybeUninit::<ffi::misalloc_state3_f64>::uninit();
    let mut c3 = std::mem::MaybeUninit::<ffi::misalloc_config3_f64>::uninit();
    // SAFETY: valid pointers to our own memory.
    unsafe {
        assert_eq!(
            ffi::misalloc_config3_f64_default(ffi::MISALLOC_STRATEGY_MEQ, c3.as_mut_ptr()),
            0
        );
        assert_eq!(ffi::misalloc_state3_f64_init(other.as_mut_ptr(), c3.as_ptr()), 0);
    }
    let wrong_n = select(other.as_ptr().cast(), &mut i);
    let bad = ffi::misalloc_config2_f64 {
        strategy: 42,
        warmup: 8,
        floor: 0.0,
        costs: [1.0, 1.0],
        // SAFETY: written by `misalloc_config2_f64_default` above.
        ..unsafe { c_config.assume_init() }
    };
    // SAFETY: valid pointers.
    let strategy = unsafe { ffi::misalloc_state2_f64_init(block.as_mut_ptr(), &bad) };
    // SAFETY: a live block.
    unsafe { assert_eq!(ffi::misalloc_state2_f64_release(block.as_mut_ptr()), 0) };
    let released = select(block.as_ptr().cast(), &mut i);
    println!(
        "blocks zeroed={} misaligned={} wrong_n={} nan_floor={} warmup={} strategy={} released={}",
        name(zeroed),
        name(misaligned),
        name(wrong_n),
        err(SampleAllocator::new(config.with_floor(nan))),
        err(Warmup::new(1)),
        name(strategy),
        name(released),
    );
}

mod sample_ld;

fn main() {
    if std::env::args().nth(1).as_deref() == Some("sample_ld") {
        sample_ld::run();
        return;
    }
    scenario_f64();
    scenario_parallel();
    scenario_f32();
    scenario_cv();
    scenario_errors();
    println!("# done");
}
