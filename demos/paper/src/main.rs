//! Redoes the experiments of Sbert, Havran, Szirmay-Kalos & Elvira (2018),
//! "Multiple importance sampling revisited: breaking the bounds", on SPEC §6's
//! three examples, through the public API of `misalloc` only.
//!
//! ```text
//! cargo run --release -p paper              # full run (about three minutes on 2 cores)
//! cargo run --release -p paper -- --quick   # a few seconds
//! cargo run --release -p paper -- --help    # every option
//! ```
//!
//! It prints, and writes to `target/paper/` (or `--out DIR`):
//! * the α table (shape of the paper's Table 6): exact α beside α learned from samples;
//! * the variance and inefficiency tables (shape of Tables 2–5): exact `V1` at the
//!   exact α beside the measured `N·Var` of the adaptive estimators, with flags;
//! * convergence charts (shape of Figs. 2–3), one per example, as SVG and PNG, with
//!   the one-sample loop's control-variate estimate (SPEC §7) on the same samples;
//! * the estimator target tables: `misalloc::Strategy::Optimal`, `MEq` and `Equal` at
//!   `N = 10⁴` from the same seeds, each row one of the crate's estimators (plain,
//!   `misalloc::PrecisionWeighted`, `misalloc::ControlVariates`): for the one-sample loop the
//!   exact expected figure along the realised α paths and the realised one, against the
//!   proven bounds and the targets; for the multi-sample loop the realised figure
//!   (`--target-runs`, default 300; 1000 in `support/examples/optimal.rs`);
//! * where the paper's printed tables disagree with the exact values (SPEC §8);
//! * beyond the paper, an integrand that changes: the mean α with and without
//!   `misalloc::Forgetting` after the techniques trade places, as a chart
//!   (`tracking.svg`, `tracking.png`) and a table, and an `f32` state with
//!   forgetting against an `f64` one over 10⁸ samples (4·10⁶ with `--quick`).
//!
//! The computation is `misalloc_support::experiment` (shared with the test
//! suite). A crate of its own so that plotters, indicatif and rayon stay out of
//! the library's dev-dependencies.

mod plot;
mod report;
mod tracking;

use misalloc_support::{adaptive_runs, experiment, spec};

use experiment::{CaseSummary, Plan, CASES};
use indicatif::{ProgressBar, ProgressStyle};
use spec::Example;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

const HELP: &str = "\
usage: cargo run --release -p paper -- [options]

  --quick       N up to 1000 and 100 runs, 20 runs per estimator target cell:
                a few seconds (for CI)
  --check       exit 1 unless every exact α and V1 agrees with SPEC §6
                and every tracking target (Forgetting) is met
  --runs R      runs per case and sampling loop (default 1000, quick 100)
  --target-runs R
                runs per cell of the estimator target tables, N = 10^4
                samples each (default 300; quick 20)
  --floor F     defensive floor of every technique (default 0, so the
                learned α targets the exact α of the tables)
  --seeds K     start the run seeds at K (default 0): repeats the whole
                experiment on fresh samples, to see whether a flag stays
  --out DIR     where to write report.md, the CSV files and the charts
                (default target/paper)
  --help        this text";

struct Options {
    plan: Plan,
    quick: bool,
    check: bool,
    out: PathBuf,
}

fn parse() -> Result<Option<Options>, String> {
    let mut args = std::env::args().skip(1);
    let (mut quick, mut check, mut runs, mut floor, mut out) = (false, false, None, None, None);
    let mut target_runs = None;
    let mut first_run = 0;
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name} needs a value"));
        match arg.as_str() {
            "--quick" => quick = true,
            "--check" => check = true,
            "--runs" => runs = Some(value("--runs")?.parse::<usize>().map_err(|e| format!("--runs: {e}"))?),
            "--target-runs" => {
                target_runs = Some(
                    value("--target-runs")?
                        .parse::<u64>()
                        .map_err(|e| format!("--target-runs: {e}"))?,
                )
            }
            "--floor" => floor = Some(value("--floor")?.parse::<f64>().map_err(|e| format!("--floor: {e}"))?),
            "--seeds" => first_run = value("--seeds")?.parse::<u64>().map_err(|e| format!("--seeds: {e}"))?,
            "--out" => out = Some(PathBuf::from(value("--out")?)),
            "--help" | "-h" => return Ok(None),
            other => return Err(format!("unknown argument {other:?}\n\n{HELP}")),
        }
    }
    let mut plan = if quick { Plan::quick() } else { Plan::full() };
    if let Some(r) = runs {
        if r < 2 {
            return Err("--runs must be at least 2".into());
        }
        plan.runs = r;
    }
    if let Some(r) = target_runs {
        if r < 2 {
            return Err("--target-runs must be at least 2".into());
        }
        plan.target_runs = r;
    }
    if let Some(f) = floor {
        plan.floor = f;
    }
    plan.first_run = first_run;
    let out = out.unwrap_or_else(|| {
        // The workspace's target directory: this crate is demos/paper.
        let workspace = Path::new(env!("CARGO_MANIFEST_DIR"))
            .ancestors()
            .nth(2)
            .unwrap_or(Path::new("."));
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| workspace.join("target"));
        target.join("paper")
    });
    Ok(Some(Options {
        plan,
        quick,
        check,
        out,
    }))
}

fn main() -> ExitCode {
    let options = match parse() {
        Ok(Some(o)) => o,
        Ok(None) => {
            println!("{HELP}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&options) {
        Ok(spec_ok) if spec_ok || !options.check => ExitCode::SUCCESS,
        Ok(_) => {
            eprintln!("--check: some exact value disagrees with SPEC §6 (marked ≠SPEC above) or a tracking target was not met");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Runs everything; `Ok(true)` when every exact value agrees with SPEC and
/// every tracking target is met.
fn run(options: &Options) -> Result<bool, Box<dyn std::error::Error>> {
    let plan = &options.plan;
    let start = Instant::now();
    let cells = experiment::target_cells().len() as u64;
    let tracking_runs: u64 = if options.quick { 20 } else { 100 };
    let precision_samples: u64 = if options.quick { 4_000_000 } else { 100_000_000 };
    let total = (Example::ALL.len() * CASES.len() * 2 * plan.runs) as u64 + cells * plan.target_runs + 7;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{wide_bar}] {pos}/{len} runs, {msg}, eta {eta}")?
            .progress_chars("=> "),
    );
    let mut summaries: Vec<CaseSummary> = Vec::new();
    for example in Example::ALL {
        let moments = experiment::exact_moments(example);
        for (case, c) in CASES.iter().enumerate() {
            bar.set_message(format!("example {} {}", example.number(), c.label));
            summaries.push(experiment::run_case(example, case, &moments, plan, &|| bar.inc(1))?);
        }
    }
    bar.set_message("estimator targets".to_string());
    let targets = experiment::measure_estimator_targets(plan, &|| bar.inc(plan.target_runs));
    bar.set_message("tracking (Forgetting)".to_string());
    let tracked = tracking::measure(tracking_runs, precision_samples, &|| bar.inc(1));
    bar.finish_and_clear();
    let sampling = start.elapsed();

    let mut text = report::render(plan, options.quick, &summaries, &targets);
    let (section, tracking_met) = tracking::render(&tracked);
    text.body.push_str(&section);
    print!("{}", text.body);

    std::fs::create_dir_all(&options.out)?;
    std::fs::write(options.out.join("report.md"), &text.body)?;
    std::fs::write(options.out.join("alpha.csv"), report::alpha_csv(&summaries))?;
    std::fs::write(options.out.join("variance.csv"), report::variance_csv(plan, &summaries))?;
    std::fs::write(
        options.out.join("convergence.csv"),
        report::convergence_csv(plan, &summaries),
    )?;
    std::fs::write(options.out.join("targets.csv"), report::targets_csv(plan, &targets))?;
    let mut charts = Vec::new();
    for example in Example::ALL {
        let cases: Vec<&CaseSummary> = summaries.iter().filter(|s| s.example == example).collect();
        charts.extend(plot::chart(&options.out, example, plan, &cases)?);
    }
    charts.extend(tracking::chart(&options.out, &tracked)?);
    println!(
        "\nWrote report.md, alpha.csv, variance.csv, convergence.csv, targets.csv and {} charts ({}) to {}",
        charts.len(),
        charts
            .iter()
            .filter_map(|p| p.file_name().and_then(|n| n.to_str()))
            .collect::<Vec<_>>()
            .join(", "),
        options.out.display()
    );
    println!(
        "Run time: {:.1} s ({:.1} s sampling, {} threads)",
        start.elapsed().as_secs_f64(),
        sampling.as_secs_f64(),
        rayon::current_num_threads()
    );
    if !tracking_met {
        eprintln!("a tracking target was not met (NOT MET above)");
    }
    Ok(text.spec_ok && tracking_met)
}
