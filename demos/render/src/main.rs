//! The rendering comparison: `cargo run --release -p render` (about a minute
//! on two cores; the first run also computes the reference image and caches
//! it under `target/render/cache/`). `--quick` is the smoke version of a few
//! seconds (a small image), `--threads N` sets the worker count (the images
//! are the same bits for any), `--out DIR` the output folder (default
//! `target/render`, `target/render/quick` with `--quick`).
//!
//! What it does, in order:
//!
//! 1. the reference: the balance heuristic at 32 times the samples of the
//!    comparison (16 with `--quick`), a seed of its own, cached;
//! 2. the best global `α`: every mixture of a grid on the simplex rendered
//!    once on a seed of its own, the one of least relative MSE against the
//!    reference kept (an oracle no renderer has: it favours the baseline);
//! 3. every method on several seeds, the relative MSE at every snapshot;
//! 4. the time per sample of every method: the median of repeated timed
//!    renders, the methods interleaved, the allocator's cost included;
//! 5. tables (equal samples, equal time, per object), pictures and the
//!    convergence chart.

use glam::DVec3;
use indicatif::{ProgressBar, ProgressStyle};
use render::output::{self, Panel, Series};
use render::render::{primaries, Frame, Method, Primary};
use render::scene::{Scene, OBJECT_NAMES, TECHNIQUES};
use render::{rel_mse, render_image, surface_pixels, Image};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Sizes and budgets of a run.
#[derive(Clone, Copy, Debug)]
struct Plan {
    frame: Frame,
    sky_width: usize,
    /// Samples per pixel of the comparison: the last snapshot.
    samples: usize,
    /// Snapshots of the convergence chart, samples per pixel.
    snapshots: &'static [usize],
    seeds: u64,
    reference_samples: usize,
    search_samples: usize,
    /// The global-α grid's step is `1/search_steps`.
    search_steps: usize,
    timing_samples: usize,
    timing_repeats: usize,
}

const FULL: Plan = Plan {
    frame: Frame {
        width: 192,
        height: 128,
        tile: 16,
    },
    sky_width: 512,
    samples: 96,
    snapshots: &[6, 12, 24, 48, 96],
    seeds: 8,
    reference_samples: 3 * 1024,
    search_samples: 24,
    search_steps: 10,
    timing_samples: 12,
    timing_repeats: 15,
};

const QUICK: Plan = Plan {
    frame: Frame {
        width: 64,
        height: 48,
        tile: 16,
    },
    sky_width: 256,
    samples: 24,
    snapshots: &[6, 12, 24],
    seeds: 2,
    reference_samples: 3 * 128,
    search_samples: 12,
    search_steps: 4,
    timing_samples: 6,
    timing_repeats: 3,
};

/// Seeds apart from the comparison's `0..seeds`.
const REFERENCE_SEED: u64 = 0xFEED_0001;
const SEARCH_SEED: u64 = 0xFEED_0002;
const TIMING_SEED: u64 = 0xFEED_1000;

/// Bumped when the scene or the estimators change, so that a cached
/// reference of an older version is not used.
const REFERENCE_VERSION: u32 = 2;

struct Options {
    plan: Plan,
    quick: bool,
    threads: Option<usize>,
    out: PathBuf,
}

const USAGE: &str = "usage: render [--quick] [--threads N] [--out DIR]
  --quick       a small image and few samples: a smoke run of a few seconds
  --threads N   worker threads (default: all cores); the images do not depend on it
  --out DIR     where to write report.md, the CSV files and the pictures
                (default target/render, with --quick target/render/quick)";

fn parse() -> Result<Option<Options>, String> {
    let mut args = std::env::args().skip(1);
    let (mut quick, mut threads, mut out) = (false, None, None);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--threads" => {
                let v = args.next().ok_or("--threads needs a value")?;
                threads = Some(v.parse::<usize>().map_err(|e| format!("--threads {v}: {e}"))?);
            }
            "--out" => out = Some(PathBuf::from(args.next().ok_or("--out needs a value")?)),
            "-h" | "--help" => return Ok(None),
            other => return Err(format!("unknown argument {other}\n{USAGE}")),
        }
    }
    let out = out.unwrap_or_else(|| {
        // The workspace's target directory: this crate is demos/render.
        let workspace = Path::new(env!("CARGO_MANIFEST_DIR"))
            .ancestors()
            .nth(2)
            .unwrap_or(Path::new("."));
        std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| workspace.join("target"))
            .join(if quick { "render/quick" } else { "render" })
    });
    Ok(Some(Options {
        plan: if quick { QUICK } else { FULL },
        quick,
        threads,
        out,
    }))
}

fn main() -> ExitCode {
    let options = match parse() {
        Ok(Some(o)) => o,
        Ok(None) => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    if let Some(n) = options.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    }
    match run(&options) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The calling thread's CPU time in seconds (`CLOCK_THREAD_CPUTIME_ID`);
/// `None` where the clock is not available.
fn thread_cpu_seconds() -> Option<f64> {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid, writable timespec for the duration of the call.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    (rc == 0).then_some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

/// Mean and standard error of the mean.
fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    if x.len() < 2 {
        return (m, f64::NAN);
    }
    let v = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    (m, (v / n).sqrt())
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len();
    if n % 2 == 1 {
        x[n / 2]
    } else {
        0.5 * (x[n / 2 - 1] + x[n / 2])
    }
}

/// The reference: per pixel its value and its luminance's standard error,
/// and the seconds it took if it was computed in this run (not cached).
type Reference = (Vec<DVec3>, Vec<f64>, Option<f64>);

/// The cached reference: values and luminance standard errors per pixel.
fn reference(
    scene: &Scene,
    primary: &[Primary],
    plan: &Plan,
    cache: &Path,
    bar: &ProgressBar,
) -> Result<Reference, Box<dyn std::error::Error>> {
    let f = plan.frame;
    let path = cache.join(format!(
        "reference-v{REFERENCE_VERSION}-{}x{}-sky{}-{}spp.bin",
        f.width, f.height, plan.sky_width, plan.reference_samples
    ));
    let n = f.width * f.height;
    if let Ok(bytes) = std::fs::read(&path) {
        if bytes.len() == n * 4 * 8 {
            let v: Vec<f64> = bytes
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                .collect();
            let image = v[..3 * n]
                .chunks_exact(3)
                .map(|c| DVec3::new(c[0], c[1], c[2]))
                .collect();
            return Ok((image, v[3 * n..].to_vec(), None));
        }
    }
    bar.set_message("reference (computed once, then cached)");
    let start = Instant::now();
    let snapshots = [plan.reference_samples];
    let image = render_image(scene, primary, f, Method::Balance, REFERENCE_SEED, &snapshots, &|| {
        bar.inc(1)
    });
    let seconds = start.elapsed().as_secs_f64();
    let mut bytes = Vec::with_capacity(n * 32);
    for c in image.last() {
        for x in [c.x, c.y, c.z] {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    for s in &image.standard_error {
        bytes.extend_from_slice(&s.to_le_bytes());
    }
    std::fs::create_dir_all(cache)?;
    std::fs::write(&path, bytes)?;
    Ok((image.last().to_vec(), image.standard_error.clone(), Some(seconds)))
}

/// Every point of the grid `{k/steps}` on the 2-simplex whose environment
/// and BSDF weights are not both zero (light sampling alone misses the sky).
fn simplex_grid(steps: usize) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for a in 0..=steps {
        for b in 0..=steps - a {
            let c = steps - a - b;
            if b + c > 0 {
                let s = steps as f64;
                out.push([a as f64 / s, b as f64 / s, c as f64 / s]);
            }
        }
    }
    out
}

/// What every seed of one method gave.
struct MethodRuns {
    method: Method,
    /// Per snapshot, per seed, the relative MSE.
    rel_mse: Vec<Vec<f64>>,
    /// Per object, per seed, the relative MSE at the last snapshot.
    per_object: Vec<Vec<f64>>,
    /// Per tile, the relative MSE at the last snapshot, mean over seeds.
    per_tile: Vec<f64>,
    /// Seed 0's image.
    first: Image,
    rejected: u64,
    /// Timed renders, seconds per sample.
    timings: Vec<f64>,
}

fn run(options: &Options) -> Result<(), Box<dyn std::error::Error>> {
    let plan = options.plan;
    let frame = plan.frame;
    let start = Instant::now();
    let scene = Scene::demo(plan.sky_width);
    let primary = primaries(&scene, frame);
    let surface = surface_pixels(&primary);
    let pixels: Vec<usize> = surface.iter().map(|&(p, _)| p).collect();
    let tiles = frame.tiles() as u64;
    let grid = simplex_grid(plan.search_steps);
    let methods_before_search = 6u64;
    let total =
        tiles * (1 + grid.len() as u64 + (methods_before_search + 1) * (plan.seeds + plan.timing_repeats as u64));
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{wide_bar}] {percent}% {msg}, eta {eta}")?
            .progress_chars("=> "),
    );
    let cache = options.out.join("cache");
    let (reference, reference_se, reference_seconds) = reference(&scene, &primary, &plan, &cache, &bar)?;
    if reference_seconds.is_none() {
        bar.inc(tiles);
    }

    // The best global α, searched on the reference with a seed of its own.
    bar.set_message("best global α: grid search against the reference");
    let mut best = ([1.0 / 3.0; 3], f64::INFINITY);
    let mut search = Vec::new();
    for &alpha in &grid {
        let image = render_image(
            &scene,
            &primary,
            frame,
            Method::Global(alpha),
            SEARCH_SEED,
            &[plan.search_samples],
            &|| bar.inc(1),
        );
        let e = rel_mse(image.last(), &reference, &pixels);
        search.push((alpha, e));
        if e < best.1 {
            best = (alpha, e);
        }
    }

    let methods = [
        Method::Balance,
        Method::Power,
        Method::Global(best.0),
        Method::TileOptimal,
        Method::TileMEq,
        Method::TileOptimalCv,
        Method::TileBatch,
    ];
    let mut runs: Vec<MethodRuns> = Vec::new();
    for &method in &methods {
        bar.set_message(format!("{}: {} seeds", method.name(), plan.seeds));
        let mut rel = vec![Vec::new(); plan.snapshots.len()];
        let mut per_object = vec![Vec::new(); OBJECT_NAMES.len()];
        let mut per_tile = vec![0.0; frame.tiles()];
        let mut first = None;
        let mut rejected = 0;
        for seed in 0..plan.seeds {
            let image = render_image(&scene, &primary, frame, method, seed, plan.snapshots, &|| bar.inc(1));
            for (k, snap) in image.snapshots.iter().enumerate() {
                rel[k].push(rel_mse(snap, &reference, &pixels));
            }
            for (o, list) in per_object.iter_mut().enumerate() {
                let px: Vec<usize> = surface.iter().filter(|s| s.1 == o).map(|s| s.0).collect();
                list.push(rel_mse(image.last(), &reference, &px));
            }
            for (t, acc) in per_tile.iter_mut().enumerate() {
                let px: Vec<usize> = frame
                    .tile_pixels(t)
                    .filter(|&p| matches!(primary[p], Primary::Surface(..)))
                    .collect();
                if !px.is_empty() {
                    *acc += rel_mse(image.last(), &reference, &px) / plan.seeds as f64;
                }
            }
            rejected += image.rejected;
            if first.is_none() {
                first = Some(image);
            }
        }
        runs.push(MethodRuns {
            method,
            rel_mse: rel,
            per_object,
            per_tile,
            first: first.ok_or("no seeds")?,
            rejected,
            timings: Vec::new(),
        });
    }

    // Time per sample: repeated timed renders, the methods interleaved so
    // that a slow spell of the machine falls on all of them alike; each on
    // a pool of one thread, timed by that thread's CPU time (the machine is
    // shared: wall time would count the other processes' turns).
    let timer = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    for r in 0..plan.timing_repeats {
        let count = runs.len();
        for k in 0..count {
            let run = &mut runs[(k + r) % count];
            bar.set_message(format!(
                "timing {} ({}/{})",
                run.method.name(),
                r + 1,
                plan.timing_repeats
            ));
            let seconds = timer.install(|| {
                let (cpu0, wall0) = (thread_cpu_seconds(), Instant::now());
                let image = render_image(
                    &scene,
                    &primary,
                    frame,
                    run.method,
                    TIMING_SEED + r as u64,
                    &[plan.timing_samples],
                    &|| bar.inc(1),
                );
                std::hint::black_box(image.last().len());
                match (cpu0, thread_cpu_seconds()) {
                    (Some(a), Some(b)) => b - a,
                    _ => wall0.elapsed().as_secs_f64(),
                }
            });
            run.timings.push(seconds / (plan.timing_samples * pixels.len()) as f64);
        }
    }
    bar.finish_and_clear();
    let elapsed = start.elapsed().as_secs_f64();

    let report = report(
        options,
        &plan,
        &runs,
        &search,
        best,
        &reference,
        &reference_se,
        &pixels,
        reference_seconds,
        elapsed,
    );
    print!("{report}");
    std::fs::create_dir_all(&options.out)?;
    std::fs::write(options.out.join("report.md"), &report)?;
    write_csv(&options.out, &plan, &runs, &search)?;
    pictures(&options.out, &plan, &runs, &reference, &primary, options.quick)?;
    println!("\nwritten to {}", options.out.display());
    Ok(())
}

/// Per-method summary numbers.
struct Row {
    rel: (f64, f64),
    /// Median time per sample.
    seconds: f64,
    /// The time per sample over the balance heuristic's: the median over
    /// the repeats of the ratio within each repeat (paired, so that a slow
    /// spell of the machine cancels), and its quartiles.
    ratio: f64,
    ratio_quartiles: (f64, f64),
}

fn quantile(mut x: Vec<f64>, q: f64) -> f64 {
    x.sort_by(f64::total_cmp);
    let k = ((x.len() - 1) as f64 * q).round() as usize;
    x[k]
}

fn rows(runs: &[MethodRuns]) -> Vec<Row> {
    runs.iter()
        .map(|r| {
            let last = r.rel_mse.last().map(Vec::as_slice).unwrap_or(&[]);
            let ratios: Vec<f64> = r.timings.iter().zip(&runs[0].timings).map(|(t, b)| t / b).collect();
            Row {
                rel: mean_se(last),
                seconds: median(r.timings.clone()),
                ratio: median(ratios.clone()),
                ratio_quartiles: (quantile(ratios.clone(), 0.25), quantile(ratios, 0.75)),
            }
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn report(
    options: &Options,
    plan: &Plan,
    runs: &[MethodRuns],
    search: &[([f64; 3], f64)],
    best: ([f64; 3], f64),
    reference: &[DVec3],
    reference_se: &[f64],
    pixels: &[usize],
    reference_seconds: Option<f64>,
    elapsed: f64,
) -> String {
    let mut s = String::new();
    let f = plan.frame;
    let rows = rows(runs);
    let (balance, global) = (&rows[0], &rows[2]);
    let eq_time = |r: &Row| r.rel.0 * r.ratio;
    let _ = balance;
    let _ = writeln!(s, "# Direct lighting: misalloc per tile against fixed MIS heuristics\n");
    let _ = writeln!(
        s,
        "{}×{} pixels ({} estimated, {} tiles of {}×{}), {} samples per pixel, {} seeds per method{}.",
        f.width,
        f.height,
        pixels.len(),
        f.tiles(),
        f.tile,
        f.tile,
        plan.samples,
        plan.seeds,
        if options.quick { " (--quick)" } else { "" }
    );
    let _ = writeln!(
        s,
        "A sample is one technique's draw: one direction, one shadow ray, all three pdfs. \
         Relative MSE: the mean over estimated pixels and channels of (v − r)²/(r² + {}), \
         against a reference of {} samples per pixel (balance heuristic, a seed of its own); \
         mean ± standard error over the seeds.",
        render::REL_EPSILON,
        plan.reference_samples
    );
    let ref_noise = pixels
        .iter()
        .map(|&p| {
            let l = render::scene::luminance(reference[p]);
            reference_se[p] * reference_se[p] / (l * l + render::REL_EPSILON)
        })
        .sum::<f64>()
        / pixels.len() as f64;
    let _ = writeln!(
        s,
        "The reference's own noise adds about {ref_noise:.2e} (its estimated relative variance, luminance) to every figure{}.\n",
        match reference_seconds {
            Some(t) => format!("; it was computed in this run in {t:.0} s and cached"),
            None => " (cached from an earlier run)".into(),
        }
    );
    let _ = writeln!(
        s,
        "Time per sample: {} rounds of timed renders of the whole image at {} samples per pixel, every method once \
         per round in a rotating order, each on one thread and timed by that thread's CPU time (the machine is \
         shared, so wall time would count other processes), the allocator's work included. Time ratio: the \
         median over the rounds of the method's time over the balance heuristic's in the same round (a slow \
         spell of the machine cancels), with its quartiles. Equal-time relative MSE: the relative MSE at {} \
         samples times the time ratio, i.e. what the method reaches in the time the balance heuristic takes \
         for {} samples per pixel (relative MSE ∝ 1/time, as the convergence chart shows). Factors > 1: the \
         method's equal-time relative MSE is that many times smaller than the other's.\n",
        plan.timing_repeats, plan.timing_samples, plan.samples, plan.samples
    );
    let _ = writeln!(
        s,
        "| method | rel. MSE at {} spp | time per sample (ns, median) | time ratio [quartiles] | equal-time rel. MSE | × vs balance | × vs best global α |",
        plan.samples
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|");
    for (run, row) in runs.iter().zip(&rows) {
        let e = eq_time(row);
        // Standard error of the equal-time figure: the time ratio is taken
        // as exact (its quartiles are beside it); the seeds' spread scales
        // with the figure.
        let se = row.rel.1 * row.ratio;
        let _ = writeln!(
            s,
            "| {} | {:.4e} ± {:.1e} | {:.0} | {:.3} [{:.3}, {:.3}] | {:.4e} ± {:.1e} | {:.2} | {:.2} |",
            run.method.label(),
            row.rel.0,
            row.rel.1,
            row.seconds * 1e9,
            row.ratio,
            row.ratio_quartiles.0,
            row.ratio_quartiles.1,
            e,
            se,
            eq_time(balance) / e,
            eq_time(global) / e,
        );
    }
    let _ = writeln!(
        s,
        "\nBest global α = (light {:.2}, environment {:.2}, BSDF {:.2}), searched on a grid of step 1/{} ({} mixtures) \
         at {} samples per pixel on a seed of its own: relative MSE {:.4e} there.",
        best.0[0],
        best.0[1],
        best.0[2],
        plan.search_steps,
        search.len(),
        plan.search_samples,
        best.1
    );
    let equal = search
        .iter()
        .min_by(|a, b| {
            let d = |x: &[f64; 3]| x.iter().map(|v| (v - 1.0 / 3.0).abs()).sum::<f64>();
            d(&a.0).total_cmp(&d(&b.0))
        })
        .map(|x| x.1)
        .unwrap_or(f64::NAN);
    let _ = writeln!(s, "(The grid point nearest α = 1/3 each: {equal:.4e}.)");

    // Per object.
    let _ = writeln!(
        s,
        "\n## Per object: relative MSE at {} samples per pixel (mean over seeds; equal samples)\n",
        plan.samples
    );
    let mut header = String::from("| method |");
    let mut rule = String::from("|---|");
    for name in OBJECT_NAMES {
        let _ = write!(header, " {name} |");
        rule.push_str("---:|");
    }
    let _ = writeln!(s, "{header}\n{rule}");
    for run in runs {
        let _ = write!(s, "| {} |", run.method.name());
        for list in &run.per_object {
            let (m, e) = mean_se(list);
            let _ = write!(s, " {m:.3e} ± {e:.0e} |");
        }
        let _ = writeln!(s);
    }
    // Equal-time factors per object and the tiles won, of each per-tile
    // method against each baseline (2: the best global α, 0: balance).
    let mut wins_text = String::new();
    for (k, run) in runs.iter().enumerate().filter(|(_, r)| r.method.is_adaptive()) {
        for base in [0usize, 2] {
            let _ = write!(
                s,
                "| × {} vs {}, equal time |",
                run.method.name(),
                runs[base].method.name()
            );
            for (a, b) in runs[base].per_object.iter().zip(&run.per_object) {
                let ratio = mean_se(a).0 * rows[base].ratio / (mean_se(b).0 * rows[k].ratio);
                let _ = write!(s, " {ratio:.2} |");
            }
            let _ = writeln!(s);
            let with_surface: Vec<(f64, f64)> = runs[base]
                .per_tile
                .iter()
                .zip(&run.per_tile)
                .filter(|(a, _)| **a > 0.0)
                .map(|(a, b)| (*a * rows[base].ratio, *b * rows[k].ratio))
                .collect();
            let wins = with_surface.iter().filter(|(a, b)| b < a).count();
            let _ = writeln!(
                wins_text,
                "- {} has the smaller equal-time relative MSE than {} in {wins} of {} tiles with surfaces.",
                run.method.name(),
                runs[base].method.name(),
                with_surface.len()
            );
        }
    }
    let _ = writeln!(s, "\nPer tile (mean over seeds; `tiles.csv`):\n\n{wins_text}");

    // Mean α of the adaptive methods over tiles with surfaces.
    let _ = writeln!(s, "\n## Learned α (seed 0, mean and range over tiles with surfaces)\n");
    let _ = writeln!(
        s,
        "| method | {} | {} | {} |",
        TECHNIQUES[0], TECHNIQUES[1], TECHNIQUES[2]
    );
    let _ = writeln!(s, "|---|---:|---:|---:|");
    for run in runs.iter().filter(|r| r.method.is_adaptive()) {
        let active: Vec<&[f64; 3]> = run
            .first
            .alpha
            .iter()
            .zip(&runs[0].per_tile)
            .filter(|(_, e)| **e > 0.0)
            .map(|(a, _)| a)
            .collect();
        let _ = write!(s, "| {} |", run.method.name());
        for i in 0..3 {
            let v: Vec<f64> = active.iter().map(|a| a[i]).collect();
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(0.0, f64::max);
            let _ = write!(s, " {:.2} [{lo:.2}, {hi:.2}] |", v.iter().sum::<f64>() / v.len() as f64);
        }
        let _ = writeln!(s);
    }
    let rejected: u64 = runs.iter().map(|r| r.rejected).sum();
    let _ = writeln!(
        s,
        "\nSamples rejected for a zero own pdf (rounding at a lobe's or the light's edge, counted as zero): {rejected}."
    );
    let _ = writeln!(
        s,
        "Run time {elapsed:.0} s on {} threads.",
        rayon::current_num_threads()
    );
    s
}

fn write_csv(out: &Path, plan: &Plan, runs: &[MethodRuns], search: &[([f64; 3], f64)]) -> std::io::Result<()> {
    let mut c = String::from("method,samples_per_pixel,seed,rel_mse\n");
    for r in runs {
        for (k, list) in r.rel_mse.iter().enumerate() {
            for (seed, e) in list.iter().enumerate() {
                let _ = writeln!(c, "{},{},{seed},{e:e}", r.method.name(), plan.snapshots[k]);
            }
        }
    }
    std::fs::write(out.join("convergence.csv"), c)?;
    let mut t = String::from("method,seconds_per_sample\n");
    for r in runs {
        for x in &r.timings {
            let _ = writeln!(t, "{},{x:e}", r.method.name());
        }
    }
    std::fs::write(out.join("timings.csv"), t)?;
    let mut g = String::from("alpha_light,alpha_env,alpha_bsdf,rel_mse\n");
    for (a, e) in search {
        let _ = writeln!(g, "{},{},{},{e:e}", a[0], a[1], a[2]);
    }
    std::fs::write(out.join("global_alpha_search.csv"), g)?;
    let mut tiles = String::from("tile,method,rel_mse_mean_over_seeds,alpha_light,alpha_env,alpha_bsdf\n");
    for r in runs {
        for (k, (e, a)) in r.per_tile.iter().zip(&r.first.alpha).enumerate() {
            let _ = writeln!(tiles, "{k},{},{e:e},{},{},{}", r.method.name(), a[0], a[1], a[2]);
        }
    }
    std::fs::write(out.join("tiles.csv"), tiles)
}

fn pictures(
    out: &Path,
    plan: &Plan,
    runs: &[MethodRuns],
    reference: &[DVec3],
    primary: &[Primary],
    quick: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    let frame = plan.frame;
    let estimated: Vec<bool> = primary.iter().map(|p| matches!(p, Primary::Surface(..))).collect();
    output::write_png(&out.join("reference.png"), frame, reference)?;
    let mut renders = vec![output::render_panel(
        format!("reference ({} spp)", plan.reference_samples),
        reference,
    )];
    let mut errors = vec![];
    for r in runs {
        output::write_png(&out.join(format!("{}.png", r.method.name())), frame, r.first.last())?;
        renders.push(output::render_panel(r.method.name().into(), r.first.last()));
        let e = rel_mse(
            r.first.last(),
            reference,
            &render::surface_pixels(primary).iter().map(|x| x.0).collect::<Vec<_>>(),
        );
        errors.push(output::error_panel(
            format!("{} ({e:.2e})", r.method.name()),
            r.first.last(),
            reference,
            &estimated,
        ));
    }
    let mut alphas = vec![output::render_panel("reference".into(), reference)];
    for r in runs.iter().filter(|r| r.method.is_adaptive()) {
        alphas.push(output::alpha_panel(
            format!("α {}", r.method.name()),
            frame,
            &r.first.alpha,
        ));
    }
    // The colour key of the error maps: a strip of the scale.
    let mut key = Vec::with_capacity(frame.width * frame.height);
    for _y in 0..frame.height {
        for x in 0..frame.width {
            let (lo, hi) = output::ERROR_DECADES;
            let t = x as f64 / (frame.width - 1) as f64;
            key.push(output::error_colour(10f64.powf(lo + t * (hi - lo))));
        }
    }
    let (lo, hi) = output::ERROR_DECADES;
    errors.push(Panel {
        caption: format!("key: 1e{lo} .. 1e{hi}"),
        pixels: key,
    });
    let scale = if quick { 3 } else { 2 };
    output::grid(&out.join("renders.png"), frame, &renders, 4, scale)?;
    output::grid(&out.join("errors.png"), frame, &errors, 4, scale)?;
    output::grid(&out.join("alpha.png"), frame, &alphas, 5, scale)?;
    output::grid(&out.join("renders-small.png"), frame, &renders, 4, 1)?;
    output::grid(&out.join("errors-small.png"), frame, &errors, 4, 1)?;
    output::grid(&out.join("alpha-small.png"), frame, &alphas, 5, 1)?;
    // Small copies for the README (docs/render/): the reference, the two
    // baselines every renderer has and the per-tile methods, at half size.
    let pick = ["reference", "balance", "global-alpha", "tile-batch-meq"];
    let chosen = |panels: &[Panel]| -> Vec<Panel> {
        panels
            .iter()
            .filter(|p| {
                pick.iter()
                    .any(|n| p.caption.starts_with(n) || p.caption.starts_with("key"))
            })
            .map(|p| output::half(p, frame).0)
            .collect()
    };
    let small = output::half(&renders[0], frame).1;
    output::grid(&out.join("docs-renders.png"), small, &chosen(&renders), 4, 2)?;
    output::grid(&out.join("docs-errors.png"), small, &chosen(&errors), 4, 2)?;
    let rows = rows(runs);
    let series: Vec<Series> = runs
        .iter()
        .zip(&rows)
        .map(|(r, row)| Series {
            label: r.method.label(),
            points: plan
                .snapshots
                .iter()
                .zip(&r.rel_mse)
                .map(|(&spp, list)| {
                    let (m, e) = mean_se(list);
                    (spp as f64, m, if e.is_finite() { e } else { 0.0 })
                })
                .collect(),
            seconds_per_sample: row.ratio * rows[0].seconds,
        })
        .collect();
    output::convergence_chart(&out.join("convergence.png"), &series, 1)?;
    Ok(())
}
