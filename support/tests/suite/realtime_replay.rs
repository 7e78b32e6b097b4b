//! The interrupt-driven firmware (`embedded/realtime`) against the host's
//! replay of the same sample stream (`misalloc_support::realtime`), the twin
//! of `cross_target`. `embedded/run.sh` runs the firmware under QEMU and then
//! this test with `MISALLOC_REALTIME_OUTPUT` naming its output: every result
//! line must equal the host's, bit for bit, and the figures must show no lost
//! sample. Without the variable the host-side tests run alone: the replay is
//! sane, and the stream does not depend on how the interrupt and the main loop
//! interleave (simulated with a queue of the firmware's capacity), while
//! without the epoch quota it would.

use std::collections::VecDeque;

use misalloc_support::realtime::{self, After, Published, Recorder, Sampler, Tick, EPOCH, RUNS, SAMPLES, SEED};
use misalloc_support::scenario::Real;
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// The firmware's queue holds this many samples (16 slots).
const CAPACITY: usize = 15;

fn replay_line<F: Real>(run: &str) -> String {
    let mut out = String::new();
    realtime::replay::<F>()
        .expect("the configuration is valid")
        .write_line(&mut out, run)
        .expect("formatting into a String cannot fail");
    out
}

fn field<'a>(line: &'a str, key: &str) -> &'a str {
    line.split(' ')
        .find_map(|w| w.strip_prefix(key))
        .unwrap_or_else(|| panic!("no {key} in {line}"))
}

fn float(line: &str, hex: &str) -> f64 {
    let bits = u64::from_str_radix(hex, 16).unwrap();
    if line.starts_with("f64") {
        f64::from_bits(bits)
    } else {
        f64::from(f32::from_bits(bits as u32))
    }
}

#[test]
fn replay_is_sane() {
    for line in [replay_line::<f32>("host"), replay_line::<f64>("host")] {
        let line = line.trim_end();
        assert_eq!(field(line, "samples="), SAMPLES.to_string(), "{line}");
        assert_eq!(field(line, "epochs="), (SAMPLES / EPOCH).to_string(), "{line}");
        assert_eq!(field(line, "stale="), "0", "{line}");
        assert_eq!(field(line, "rejected="), "0", "{line}");
        let alpha: Vec<f64> = field(line, "alpha=").split(',').map(|h| float(line, h)).collect();
        assert_eq!(alpha.len(), 3);
        assert!(alpha.iter().all(|a| *a >= 0.01 * (1.0 - 1e-6)), "{line}");
        assert!((alpha.iter().sum::<f64>() - 1.0).abs() < 1e-6, "{line}");
        // Adapted: MEq moves α away from equal on Example 1.
        assert!(alpha.iter().any(|a| (a - 1.0 / 3.0).abs() > 0.05), "{line}");
        // SPEC Example 1: μ = 10.28757.
        let estimate = float(line, field(line, "estimate="));
        assert!((estimate - 10.28757).abs() < 0.5, "{line}");
    }
}

/// What a simulated run saw.
struct Simulated {
    line: String,
    full: u32,
    deepest: usize,
}

/// The firmware's protocol on the host, with the interrupt and the main loop
/// interleaved at random: at each step the interrupt fires with probability
/// `irq_share` (the sampler ticks, and pushes into a queue of [`CAPACITY`]),
/// otherwise the main loop records one queued sample, if any. `quota` is what
/// the main loop publishes as each epoch's quota: [`EPOCH`] as the firmware
/// does, or more to model a handler that does not wait for the next `α`.
fn simulate<F: Real>(schedule_seed: u64, irq_share: f64, quota: u32) -> Simulated {
    let mut schedule = XorShiftRng::seed_from_u64(schedule_seed);
    let mut sampler = Sampler::<F>::new(SEED);
    let mut recorder = Recorder::<F>::new().unwrap();
    let with_quota = |p: Published<F>| Published { quota, ..p };
    let mut mailbox = Some(with_quota(recorder.first()));
    let mut queue = VecDeque::with_capacity(CAPACITY);
    let (mut full, mut deepest) = (0, 0);
    for _ in 0..100 * SAMPLES {
        if realtime_unit(&mut schedule) < irq_share {
            match sampler.tick(mailbox, queue.len() < CAPACITY) {
                Tick::Drawn(s) => queue.push_back(s),
                Tick::Full => full += 1,
                Tick::Waiting => {}
            }
            deepest = deepest.max(queue.len());
        } else if let Some(s) = queue.pop_front() {
            match recorder.record(&s) {
                After::Continue => {}
                After::Publish(p) => mailbox = Some(with_quota(p)),
                After::Done => break,
            }
        }
    }
    let mut line = String::new();
    recorder.write_line(&mut line, "host").unwrap();
    Simulated { line, full, deepest }
}

fn realtime_unit(rng: &mut XorShiftRng) -> f64 {
    misalloc::unit_interval(rng.next_u64())
}

#[test]
fn stream_does_not_depend_on_the_interleaving() {
    fn check<F: Real>() {
        let expected = replay_line::<F>("host");
        let mut filled = false;
        for (seed, share) in [(1, 0.5), (2, 0.8), (3, 0.95), (4, 0.2)] {
            let run = simulate::<F>(seed, share, EPOCH);
            assert_eq!(run.line, expected, "{} schedule {seed} ({share})", F::NAME);
            filled |= run.full > 0 && run.deepest == CAPACITY;
        }
        // The interrupt-heavy schedules fill the queue: the Full path is covered.
        assert!(filled, "{}: no schedule filled the queue", F::NAME);
    }
    check::<f32>();
    check::<f64>();
}

#[test]
fn without_the_quota_samples_meet_a_newer_alpha() {
    // The handler draws on with the old α while the main loop updates: samples
    // of the old epoch are still queued when α changes. The recorder refuses
    // them (stale), and the stream differs from the replay.
    let run = simulate::<f32>(3, 0.95, u32::MAX);
    let stale: u32 = field(run.line.trim_end(), "stale=").parse().unwrap();
    assert!(stale > 0, "{}", run.line);
    assert_ne!(run.line, replay_line::<f32>("host"));
}

#[test]
fn firmware_output_is_bit_identical() {
    let Some(path) = std::env::var_os("MISALLOC_REALTIME_OUTPUT") else {
        eprintln!("MISALLOC_REALTIME_OUTPUT not set: embedded/run.sh sets it; nothing to compare");
        return;
    };
    let firmware = std::fs::read_to_string(&path).expect("read the firmware output");
    assert!(firmware.lines().any(|l| l == "# done"), "the firmware did not finish");
    let mut host = String::new();
    realtime::replay_lines(&mut host).unwrap();
    let fw: Vec<&str> = firmware
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .collect();
    let ho: Vec<&str> = host.lines().collect();
    let mut differences = 0;
    for (i, (f, h)) in fw.iter().zip(&ho).enumerate() {
        if f != h {
            differences += 1;
            eprintln!("line {}:\n  firmware: {f}\n  host:     {h}", i + 1);
        }
    }
    assert_eq!(
        fw.len(),
        ho.len(),
        "firmware printed {} lines, host {}",
        fw.len(),
        ho.len()
    );
    assert_eq!(differences, 0, "{differences} lines differ");
    // The figures: no sample lost in any run; the nominal runs never find the
    // queue full, the stress run does (so the count is live).
    for run in RUNS {
        let prefix = format!("# {} {}: ", run.float, run.name);
        let figures = firmware
            .lines()
            .find_map(|l| l.strip_prefix(&prefix))
            .unwrap_or_else(|| panic!("no figures for {} {}", run.float, run.name));
        let count = |key: &str| -> u32 {
            let at = figures
                .find(&format!(" {key} "))
                .unwrap_or_else(|| panic!("no {key}: {figures}"));
            figures[at + key.len() + 2..]
                .split(|c: char| !c.is_ascii_digit())
                .next()
                .unwrap()
                .parse()
                .unwrap()
        };
        assert_eq!(count("drawn"), SAMPLES, "{figures}");
        assert_eq!(count("dropped"), 0, "{figures}");
        assert_eq!(count("left"), 0, "{figures}");
        if run.name == "stress" {
            assert!(count("full") > 0, "the stress run never filled the queue: {figures}");
        } else {
            assert_eq!(count("full"), 0, "{figures}");
        }
    }
    eprintln!("{} realtime lines, all bit-identical; no sample lost", ho.len());
}
