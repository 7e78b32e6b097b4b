//! Beyond the paper: an integrand that changes (`misalloc::Forgetting`).
//! SPEC Example 1 whose techniques trade places after 10⁵ samples
//! (`misalloc_support::tracking`): the mean α over seeded runs against the
//! samples, with and without forgetting (half-life 10⁴ samples), beside the
//! exact α before and after the switch, as a chart (SVG and PNG) and a table;
//! and an `f32` state with forgetting against an `f64` one on the same
//! stream.

use super::plot::{register_font, FONT};
use misalloc::{Rule, Strategy};
use misalloc_support::spec::Example;
use misalloc_support::tracking::{self, PrecisionReport, Remembering, HALF_LIFE, SWITCH_AT};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The strategies shown, one panel each.
const STRATEGIES: [Strategy; 3] = [
    Strategy::Rule(Rule::MEq),
    Strategy::Rule(Rule::InverseVariance),
    Strategy::Optimal,
];
/// Samples between the chart's points.
const STEP: u64 = 2_000;
/// The last sample shown: the switch plus 5 half-lives.
const END: u64 = SWITCH_AT + 5 * HALF_LIFE;
/// The tolerance of the target: mean α within 0.02 of the new exact α at `END`.
const TOLERANCE: f64 = 0.02;

/// One strategy's mean α paths.
pub struct Panel {
    strategy: Strategy,
    before: [f64; 3],
    after: [f64; 3],
    /// Per memory (everything, forgetting): per checkpoint (mean, se).
    paths: [Vec<([f64; 3], [f64; 3])>; 2],
}

/// What the section measured.
pub struct Tracking {
    runs: u64,
    checkpoints: Vec<u64>,
    panels: Vec<Panel>,
    precision: PrecisionReport,
    /// The samples of the `f32`/`f64` comparison.
    precision_samples: u64,
}

/// Runs it: `runs` seeded runs per strategy and memory; the `f32`/`f64`
/// comparison over `precision_samples` samples.
pub fn measure(runs: u64, precision_samples: u64, tick: &(dyn Fn() + Sync)) -> Tracking {
    let checkpoints: Vec<u64> = (1..=END / STEP).map(|k| k * STEP).collect();
    let panels = STRATEGIES
        .iter()
        .map(|&strategy| {
            let paths = [Remembering::Everything, Remembering::HalfLife(HALF_LIFE)].map(|memory| {
                let path = tracking::mean_alpha_path(strategy, memory, 1, runs, &checkpoints);
                tick();
                path
            });
            Panel {
                strategy,
                before: tracking::exact_alpha(strategy, false),
                after: tracking::exact_alpha(strategy, true),
                paths,
            }
        })
        .collect();
    let precision = tracking::f32_against_f64(Rule::MEq, precision_samples, 1 << 20, 7);
    tick();
    Tracking {
        runs,
        checkpoints,
        panels,
        precision,
        precision_samples,
    }
}

fn label(strategy: Strategy) -> &'static str {
    match strategy {
        Strategy::Rule(Rule::MEq) => "MEq",
        Strategy::Rule(Rule::InverseVariance) => "1/v",
        _ => "Optimal",
    }
}

/// The section of the report, and whether every target was met.
pub fn render(t: &Tracking) -> (String, bool) {
    let mut out = String::new();
    let mut met = true;
    let _ = writeln!(
        out,
        "\n## Beyond the paper: an integrand that changes (Forgetting)\n\n\
         SPEC Example 1; after {SWITCH_AT} samples technique k draws from SPEC's technique {:?}[k] \
         (the integrand and μ stay). Mean α over {} seeded runs, {} samples after the switch (5 half-lives of \
         H = {HALF_LIFE}), against the rule's exact α after the switch; ± is 3 standard errors of the mean's \
         distance. Target: within {TOLERANCE} with forgetting.\n",
        tracking::PERMUTATION,
        t.runs,
        END - SWITCH_AT
    );
    let _ = writeln!(
        out,
        "| strategy | exact α after | memory | mean α at 5H | distance | verdict |"
    );
    let _ = writeln!(out, "|---|---|---|---|---:|---|");
    for p in &t.panels {
        for (m, name) in ["everything (Cumulative)", "Forgetting, H = 10⁴"].iter().enumerate() {
            let Some((mean, se)) = p.paths[m].last() else { continue };
            let d = tracking::distance(mean, &p.after);
            let band = 3.0 * se.iter().fold(0.0f64, |a, b| a.max(*b));
            let within = d + band <= TOLERANCE;
            let verdict = match (m, within) {
                (1, true) => "met",
                (1, false) => {
                    met = false;
                    "NOT MET"
                }
                (_, true) => "within (unexpected)",
                (_, false) => "not within",
            };
            let _ = writeln!(
                out,
                "| {} | {:.3?} | {name} | {:.3?} | {d:.4} ± {band:.4} | {verdict} |",
                label(p.strategy),
                p.after,
                mean
            );
        }
    }
    let r = &t.precision;
    let mu = Example::One.mu();
    let z = (f64::from(r.frame_f32.value) - mu) / f64::from(r.frame_f32.standard_error);
    let alpha_ok = r.max_alpha_difference <= 1e-3;
    met &= alpha_ok;
    let _ = writeln!(
        out,
        "\n`f32` against `f64`, both forgetting (H = {HALF_LIFE}), MEq, the same uniform numbers, {} samples: \
         max |α_f32 − α_f64| over the updates after the first frame {:.2e} (target ≤ 1e-3: {}), at the end \
         {:.2e}; {} samples where rounding made them select different techniques. The last frame's \
         (2^20 samples, `take_estimate`) `f32` estimate {:.5} ± {:.5}, μ = {mu:.5}: z = {z:.2} (a seeded draw; \
         |z| ≤ 1 for 68 % of seeds).",
        t.precision_samples,
        r.max_alpha_difference,
        if alpha_ok { "met" } else { "NOT MET" },
        r.final_alpha_difference,
        r.divergent_selections,
        r.frame_f32.value,
        r.frame_f32.standard_error,
    );
    (out, met)
}

/// Writes `tracking.svg` and `tracking.png` into `dir`.
pub fn chart(dir: &Path, t: &Tracking) -> Result<Vec<PathBuf>, Box<dyn Error>> {
    register_font()?;
    let svg = dir.join("tracking.svg");
    let png = dir.join("tracking.png");
    draw(SVGBackend::new(&svg, (1800, 640)).into_drawing_area(), t)?;
    draw(BitMapBackend::new(&png, (1800, 640)).into_drawing_area(), t)?;
    Ok(vec![svg, png])
}

const COLOURS: [RGBColor; 3] = [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44)];

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, t: &Tracking) -> Result<(), Box<dyn Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (title, grid) = root.split_vertically(50);
    title.draw_text(
        &format!(
            "Example 1, techniques permuted at {SWITCH_AT} samples: mean α over {} runs. Thick: Forgetting \
             (H = {HALF_LIFE}); thin: every sample kept; black: exact α before and after",
            t.runs
        ),
        &(FONT, 20).into_font().color(&BLACK),
        (20, 16),
    )?;
    let areas = grid.split_evenly((1, t.panels.len()));
    for (area, p) in areas.iter().zip(&t.panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(label(p.strategy), (FONT, 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..END as f64, 0f64..1f64)?;
        chart
            .configure_mesh()
            .x_desc("samples")
            .y_desc("α")
            .label_style((FONT, 15))
            .x_label_formatter(&|x| format!("{}k", (x / 1000.0).round()))
            .draw()?;
        for k in 0..3 {
            for (exact, from, to) in [
                (p.before[k], 0.0, SWITCH_AT as f64),
                (p.after[k], SWITCH_AT as f64, END as f64),
            ] {
                chart.draw_series(LineSeries::new([(from, exact), (to, exact)], BLACK.stroke_width(1)))?;
            }
            for (m, width) in [(0usize, 1u32), (1, 3)] {
                let colour = if m == 0 {
                    COLOURS[k].mix(0.6)
                } else {
                    COLOURS[k].mix(1.0)
                };
                let points = t
                    .checkpoints
                    .iter()
                    .zip(&p.paths[m])
                    .map(|(&x, (mean, _))| (x as f64, mean[k]));
                let series = chart.draw_series(LineSeries::new(points, colour.stroke_width(width)))?;
                if m == 1 {
                    series
                        .label(format!("α_{}", k + 1))
                        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], COLOURS[k].stroke_width(3)));
                }
            }
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}
