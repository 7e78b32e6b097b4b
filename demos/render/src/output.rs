//! Pictures: tone-mapped renders, false-colour error maps and maps of the
//! learned `α`, each as a grid of labelled panels (PNG), and the log-log
//! convergence chart. Text is drawn with plotters' `ab_glyph` feature and a
//! font that a crate ships (`epaint_default_fonts`).

use crate::render::Frame;
use crate::scene::luminance;
use glam::DVec3;
use plotters::prelude::*;
use std::error::Error;
use std::path::Path;
use std::sync::Once;

/// The font family the pictures use.
pub const FONT: &str = "sans-serif";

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

/// Tone mapping: `x/(1 + x)` per channel, then the sRGB transfer curve.
pub fn tonemap(c: DVec3) -> [u8; 3] {
    let f = |x: f64| {
        let x = (x.max(0.0) / (1.0 + x.max(0.0))).clamp(0.0, 1.0);
        let s = if x <= 0.003_130_8 {
            12.92 * x
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0 + 0.5) as u8
    };
    [f(c.x), f(c.y), f(c.z)]
}

/// The "inferno" colour map (Smith & van der Walt), by linear interpolation
/// between nine of its stops; `t` in `[0, 1]`.
pub fn inferno(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 9] = [
        [0.0, 0.0, 4.0],
        [31.0, 12.0, 72.0],
        [85.0, 15.0, 109.0],
        [136.0, 34.0, 106.0],
        [186.0, 54.0, 85.0],
        [227.0, 89.0, 51.0],
        [249.0, 140.0, 10.0],
        [249.0, 201.0, 50.0],
        [252.0, 255.0, 164.0],
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let k = (x as usize).min(STOPS.len() - 2);
    let w = x - k as f64;
    let c = |i: usize| (STOPS[k][i] * (1.0 - w) + STOPS[k + 1][i] * w + 0.5) as u8;
    [c(0), c(1), c(2)]
}

/// The decades of relative squared error an error map spans: `10^LOW` black
/// to `10^HIGH` white.
pub const ERROR_DECADES: (f64, f64) = (-5.0, 0.0);

/// False colour of a relative squared error, on a log scale over [`ERROR_DECADES`].
pub fn error_colour(e: f64) -> [u8; 3] {
    let (low, high) = ERROR_DECADES;
    inferno((e.max(1e-30).log10() - low) / (high - low))
}

/// A picture of a frame: its pixels' colours in image order.
pub struct Panel {
    /// The caption above the picture.
    pub caption: String,
    /// The colours.
    pub pixels: Vec<[u8; 3]>,
}

/// The `α` map of an image: each tile's colour is `(α_light, α_env,
/// α_BSDF)` as red, green and blue, with a thin dark grid between tiles.
pub fn alpha_panel(caption: String, frame: Frame, alpha: &[[f64; 3]]) -> Panel {
    let mut pixels = Vec::with_capacity(frame.width * frame.height);
    for y in 0..frame.height {
        for x in 0..frame.width {
            let t = (y / frame.tile) * frame.tiles_x() + x / frame.tile;
            let edge = x % frame.tile == 0 || y % frame.tile == 0;
            let a = alpha[t];
            let f = |v: f64| ((v * 255.0).clamp(0.0, 255.0) + 0.5) as u8;
            pixels.push(if edge {
                [30, 30, 30]
            } else {
                [f(a[0]), f(a[1]), f(a[2])]
            });
        }
    }
    Panel { caption, pixels }
}

/// A tone-mapped render.
pub fn render_panel(caption: String, image: &[DVec3]) -> Panel {
    Panel {
        caption,
        pixels: image.iter().map(|&c| tonemap(c)).collect(),
    }
}

/// The false-colour map of the relative squared error of `image` against
/// `reference`, per pixel (luminance-independent: the mean over channels);
/// pixels not estimated (`estimated[p]` false) are grey.
pub fn error_panel(caption: String, image: &[DVec3], reference: &[DVec3], estimated: &[bool]) -> Panel {
    Panel {
        caption,
        pixels: image
            .iter()
            .zip(reference)
            .zip(estimated)
            .map(|((&v, &r), &e)| {
                if e {
                    error_colour(crate::rel_sq_error(v, r))
                } else {
                    [90, 90, 90]
                }
            })
            .collect(),
    }
}

/// A panel at half the resolution (each 2×2 block of pixels averaged), and
/// the halved frame: for the small copies the README shows.
pub fn half(panel: &Panel, frame: Frame) -> (Panel, Frame) {
    let small = Frame {
        width: frame.width / 2,
        height: frame.height / 2,
        tile: (frame.tile / 2).max(1),
    };
    let mut pixels = Vec::with_capacity(small.width * small.height);
    for y in 0..small.height {
        for x in 0..small.width {
            let mut c = [0u32; 3];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let p = panel.pixels[(2 * y + dy) * frame.width + 2 * x + dx];
                for k in 0..3 {
                    c[k] += u32::from(p[k]);
                }
            }
            pixels.push(c.map(|v| ((v + 2) / 4) as u8));
        }
    }
    (
        Panel {
            caption: panel.caption.clone(),
            pixels,
        },
        small,
    )
}

/// Writes `panels` as a grid of `columns` panels, each `frame` scaled by
/// `scale` under a caption, to the PNG file `path`.
pub fn grid(path: &Path, frame: Frame, panels: &[Panel], columns: usize, scale: u32) -> Result<(), Box<dyn Error>> {
    register_font()?;
    let (w, h) = (frame.width as u32 * scale, frame.height as u32 * scale);
    // The caption's font: larger with the scale, but small enough for about
    // 30 characters across a panel.
    let font = (10 * scale + 1).min(w / 16);
    let caption = font + 6;
    let rows = panels.len().div_ceil(columns) as u32;
    let size = (columns as u32 * (w + 4) + 4, rows * (h + caption + 4) + 4);
    let mut buffer = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, size).into_drawing_area();
        root.fill(&RGBColor(245, 245, 245))?;
        let style = (FONT, f64::from(font)).into_font().color(&BLACK);
        for (k, panel) in panels.iter().enumerate() {
            let x0 = 4 + (k % columns) as u32 * (w + 4);
            let y0 = 4 + (k / columns) as u32 * (h + caption + 4);
            root.draw_text(&panel.caption, &style, (x0 as i32, y0 as i32 + 2))?;
            for (p, c) in panel.pixels.iter().enumerate() {
                let (px, py) = ((p % frame.width) as u32 * scale, (p / frame.width) as u32 * scale);
                for dy in 0..scale {
                    for dx in 0..scale {
                        root.draw_pixel(
                            ((x0 + px + dx) as i32, (y0 + caption + py + dy) as i32),
                            &RGBColor(c[0], c[1], c[2]),
                        )?;
                    }
                }
            }
        }
        root.present()?;
    }
    encode(path, size, &buffer)
}

/// Writes 8-bit RGB pixels as a PNG file, compressed hard (adaptive filter,
/// best compression), so that the pictures stay small.
pub fn encode(path: &Path, size: (u32, u32), rgb: &[u8]) -> Result<(), Box<dyn Error>> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = png::Encoder::new(file, size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Best);
    encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    Ok(())
}

/// Writes one image as a PNG file of its own (1:1, tone-mapped).
pub fn write_png(path: &Path, frame: Frame, image: &[DVec3]) -> Result<(), Box<dyn Error>> {
    let data: Vec<u8> = image.iter().flat_map(|&c| tonemap(c)).collect();
    encode(path, (frame.width as u32, frame.height as u32), &data)
}

/// One line of the convergence chart.
pub struct Series {
    /// Its legend.
    pub label: String,
    /// `(samples per pixel, relative MSE, its standard error)` points.
    pub points: Vec<(f64, f64, f64)>,
    /// Median time per sample in seconds, for the equal-time panel.
    pub seconds_per_sample: f64,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(0, 0, 0),
    RGBColor(227, 119, 194),
    RGBColor(140, 86, 75),
];

/// The log-log chart: relative MSE against samples per pixel (left) and
/// against render time per pixel (right, the equal-time view), mean over
/// seeds with ±1 standard error bars.
pub fn convergence_chart(path: &Path, series: &[Series], pixels: usize) -> Result<(), Box<dyn Error>> {
    register_font()?;
    let size = (1400u32, 600u32);
    let mut buffer = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, size).into_drawing_area();
        root.fill(&WHITE)?;
        let (left, right) = root.split_horizontally(700);
        let mut lo = f64::INFINITY;
        let mut hi: f64 = 0.0;
        for s in series {
            for &(_, m, e) in &s.points {
                lo = lo.min((m - e).max(m * 0.5));
                hi = hi.max(m + e);
            }
        }
        let panels: [(_, &str, bool); 2] = [
            (left, "samples per pixel", false),
            (right, "render time per pixel (µs, measured)", true),
        ];
        for (area, xlabel, timed) in panels {
            let x_of = |s: &Series, spp: f64| {
                if timed {
                    spp * s.seconds_per_sample * 1e6 / pixels as f64
                } else {
                    spp
                }
            };
            let xs: Vec<f64> = series
                .iter()
                .flat_map(|s| s.points.iter().map(move |p| x_of(s, p.0)))
                .collect();
            let x_lo = xs.iter().copied().fold(f64::INFINITY, f64::min) * 0.8;
            let x_hi = xs.iter().copied().fold(0.0, f64::max) * 1.25;
            let mut chart = ChartBuilder::on(&area)
                .caption(
                    if timed {
                        "equal time: relative MSE against time"
                    } else {
                        "equal samples: relative MSE against samples"
                    },
                    (FONT, 20),
                )
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d((x_lo..x_hi).log_scale(), (lo * 0.8..hi * 1.25).log_scale())?;
            chart
                .configure_mesh()
                .x_desc(xlabel)
                .y_desc("relative MSE")
                .x_labels(8)
                .x_label_formatter(&|v| format!("{v:.0}"))
                .label_style((FONT, 13))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()?;
            for (k, s) in series.iter().enumerate() {
                let colour = PALETTE[k % PALETTE.len()];
                let pts: Vec<(f64, f64)> = s.points.iter().map(|p| (x_of(s, p.0), p.1)).collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))?
                    .label(s.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
                chart.draw_series(s.points.iter().map(|p| {
                    let x = x_of(s, p.0);
                    PathElement::new(vec![(x, (p.1 - p.2).max(lo * 0.8)), (x, p.1 + p.2)], colour)
                }))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, 12))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        root.present()?;
    }
    encode(path, size, &buffer)
}

/// Mean luminance, for sanity lines in the report.
pub fn mean_luminance(image: &[DVec3], pixels: &[usize]) -> f64 {
    pixels.iter().map(|&p| luminance(image[p])).sum::<f64>() / pixels.len() as f64
}
