//! Convergence charts (shape of the paper's Figs. 2–3): `N·Var` and
//! `cost·N·Var` of every adaptive estimator against `N`, one chart per example,
//! as SVG and PNG. Beside the one-sample balance estimator, the control-variate
//! estimate of the same samples along the same α path ("one-sample + CV",
//! SPEC §7).
//!
//! Text is drawn with plotters' `ab_glyph` feature and a font that a crate
//! ships (`epaint_default_fonts`), so no system font library is needed.

use super::experiment::{CaseSummary, Curve, Estimator, Plan, CASES};
use super::spec::Example;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::path::{Path, PathBuf};
use std::sync::Once;

const WIDTH: u32 = 2300;
const HEIGHT: u32 = 1100;
pub const FONT: &str = "sans-serif";

/// Twelve colours, one per case: Tableau 10, then black and magenta for
/// `misalloc::Strategy::Optimal` (drawn thicker too).
const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(80, 80, 80),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
    RGBColor(200, 0, 200),
];

/// Line width of a case's curve: `misalloc::Strategy::Optimal`'s stand out.
fn width(case: usize) -> u32 {
    if CASES[case].rule == misalloc::Strategy::Optimal {
        3
    } else {
        2
    }
}

/// Registers the bundled font under [`FONT`], once.
pub fn register_font() -> Result<(), Box<dyn Error>> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        if plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::HACK_REGULAR).is_err() {
            result = Err("the bundled font did not load");
        }
    });
    Ok(result?)
}

/// What a column of panels draws.
#[derive(Clone, Copy)]
enum Line {
    /// One of the three estimators of the paper.
    Paper(Estimator),
    /// The one-sample loop's control-variate estimate.
    OneSampleCv,
}

impl Line {
    /// The columns, left to right.
    const ALL: [Line; 4] = [
        Line::Paper(Estimator::OneSample),
        Line::OneSampleCv,
        Line::Paper(Estimator::MultiBalance),
        Line::Paper(Estimator::EqualWeights),
    ];

    fn label(self) -> &'static str {
        match self {
            Line::Paper(e) => e.label(),
            Line::OneSampleCv => "one-sample + CV (SPEC §7, same samples and α)",
        }
    }

    fn curve(self, s: &CaseSummary) -> &Curve {
        match self {
            Line::Paper(e) => &s.curves[e.index()],
            Line::OneSampleCv => &s.control_variates,
        }
    }

    /// The exact one-sample figure at the case's exact α (`N = 1`).
    fn exact(self, s: &CaseSummary) -> f64 {
        match self {
            Line::Paper(e) => s.exact.v1[e.index()],
            Line::OneSampleCv => s.exact.v_cv,
        }
    }
}

/// Writes `example{n}.svg` and `example{n}.png` into `dir`; returns their paths.
pub fn chart(
    dir: &Path,
    example: Example,
    plan: &Plan,
    cases: &[&CaseSummary],
) -> Result<Vec<PathBuf>, Box<dyn Error>> {
    register_font()?;
    let svg = dir.join(format!("example{}.svg", example.number()));
    let png = dir.join(format!("example{}.png", example.number()));
    draw(
        SVGBackend::new(&svg, (WIDTH, HEIGHT)).into_drawing_area(),
        example,
        plan,
        cases,
    )?;
    draw(
        BitMapBackend::new(&png, (WIDTH, HEIGHT)).into_drawing_area(),
        example,
        plan,
        cases,
    )?;
    Ok(vec![svg, png])
}

/// The y range of a panel on a log axis: every value given, widened a little.
fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (0.1, 10.0);
    }
    (lo / 1.15, hi * 1.15)
}

/// Tick marks for a log axis over `[lo, hi]`: the coarsest of the mantissa
/// sets 1; 1, 2, 5; 1, 2, 3, 5; 1, 1.5, 2, 3, 4, 5, 6, 8 that puts at least
/// four ticks in range, else evenly spaced round values; each a short decimal.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let sets: [&[f64]; 4] = [
        &[1.0],
        &[1.0, 2.0, 5.0],
        &[1.0, 2.0, 3.0, 5.0],
        &[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0],
    ];
    let mut ticks = Vec::new();
    for set in sets {
        ticks.clear();
        for k in (lo.log10().floor() as i32)..=(hi.log10().ceil() as i32) {
            for m in set {
                // Rounded through a decimal string so labels read "0.3", not "0.30000000000000004".
                let t: f64 = format!("{:.6e}", m * 10f64.powi(k)).parse().unwrap_or(0.0);
                if (lo..=hi).contains(&t) {
                    ticks.push(t);
                }
            }
        }
        if ticks.len() >= 4 {
            return ticks;
        }
    }
    // A narrow range (less than a factor of about 2.5): evenly spaced ticks at a
    // round step instead.
    let raw = (hi - lo) / 5.0;
    let magnitude = 10f64.powi(raw.log10().floor() as i32);
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(raw);
    let mut t = (lo / step).ceil() * step;
    ticks.clear();
    while t <= hi {
        ticks.push(format!("{t:.6e}").parse().unwrap_or(t));
        t += step;
    }
    ticks
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    example: Example,
    plan: &Plan,
    cases: &[&CaseSummary],
) -> Result<(), Box<dyn Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (title, rest) = root.split_vertically(56);
    let (grid, legend) = rest.split_vertically(HEIGHT - 56 - 64);
    title.draw_text(
        &format!(
            "Example {}: N·Var and cost·N·Var of the adaptive estimators against N (R = {} seeded runs; \
             dashed: exact value at the exact α, V_CV for + CV, where in range)",
            example.number(),
            plan.runs
        ),
        &(FONT, 22).into_font().color(&BLACK),
        (20, 18),
    )?;
    let first = f64::from(plan.checkpoints[0]);
    let last = f64::from(plan.samples());
    let series = |line: Line, cost: bool, s: &CaseSummary| -> Vec<(f64, f64)> {
        let c = line.curve(s);
        (0..plan.checkpoints.len())
            .map(|k| {
                let (v, _) = if cost {
                    c.inefficiency(plan, k)
                } else {
                    c.n_var(plan, k)
                };
                (f64::from(plan.checkpoints[k]), v)
            })
            .collect()
    };
    let exact = |line: Line, cost: bool, s: &CaseSummary| line.exact(s) * if cost { s.exact.unit_cost } else { 1.0 };
    // The curves set the range; an exact value joins it unless it is far
    // outside (Example 3 optimal's V1 ≈ 0, V_CV = 0 throughout Example 3, or
    // the equal-weight V1 at an optimum on the boundary), where its dashed
    // line is left out.
    let range = |line: Line, cost: bool| {
        let (c0, c1) = y_range(
            cases
                .iter()
                .flat_map(|s| series(line, cost, s).into_iter().map(|(_, v)| v)),
        );
        let near = |x: f64| x.is_finite() && x > c0 / 3.0 && x < c1 * 3.0;
        y_range(
            cases
                .iter()
                .flat_map(|s| series(line, cost, s).into_iter().map(|(_, v)| v))
                .chain(cases.iter().map(|s| exact(line, cost, s)).filter(|&x| near(x))),
        )
    };
    let panels = grid.split_evenly((2, Line::ALL.len()));
    for (p, panel) in panels.iter().enumerate() {
        let line = Line::ALL[p % Line::ALL.len()];
        let cost = p >= Line::ALL.len();
        // The one-sample panels with and without control variates share their
        // range, so the two read against each other, unless the control-variate
        // curves lie far below (Example 3, where V_CV = 0).
        let (y0, y1) = match line {
            Line::Paper(Estimator::OneSample) | Line::OneSampleCv => {
                let (a0, a1) = range(Line::Paper(Estimator::OneSample), cost);
                let (b0, b1) = range(Line::OneSampleCv, cost);
                if b0 >= a0 / 10.0 {
                    (a0.min(b0), a1.max(b1))
                } else if matches!(line, Line::OneSampleCv) {
                    (b0, b1)
                } else {
                    (a0, a1)
                }
            }
            _ => range(line, cost),
        };
        let x_ticks: Vec<f64> = [35.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0]
            .into_iter()
            .filter(|x| (first..=last).contains(x))
            .collect();
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("{}: {}", line.label(), if cost { "cost·N·Var" } else { "N·Var" }),
                (FONT, 19),
            )
            .margin(12)
            .margin_right(28)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(
                (first..last).log_scale().with_key_points(x_ticks),
                (y0..y1).log_scale().with_key_points(log_ticks(y0, y1)),
            )?;
        chart
            .configure_mesh()
            .x_desc("N (samples)")
            .y_desc(if cost { "cost·N·Var" } else { "N·Var" })
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| {
                if *y != 0.0 && y.abs() < 1e-3 {
                    format!("{y:.0e}")
                } else {
                    format!("{y}")
                }
            })
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for s in cases {
            let color = PALETTE[s.case % PALETTE.len()];
            chart.draw_series(LineSeries::new(
                series(line, cost, s),
                color.stroke_width(width(s.case)),
            ))?;
            let x = exact(line, cost, s);
            if x.is_finite() && (y0..=y1).contains(&x) {
                chart.draw_series(DashedLineSeries::new(
                    [(first, x), (last, x)],
                    8,
                    6,
                    color.stroke_width(1),
                ))?;
            }
        }
    }
    // One legend for all panels, in a strip of its own.
    let step = (WIDTH as i32 - 40) / cases.len().max(1) as i32;
    for (j, s) in cases.iter().enumerate() {
        let color = PALETTE[s.case % PALETTE.len()];
        let x = 20 + j as i32 * step;
        legend.draw(&PathElement::new(
            [(x, 30), (x + 36, 30)],
            color.stroke_width(width(s.case) + 1),
        ))?;
        legend.draw_text(CASES[s.case].label, &(FONT, 18).into_font().color(&BLACK), (x + 44, 20))?;
    }
    root.present()?;
    Ok(())
}
