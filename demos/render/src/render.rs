//! The estimators of direct illumination, one tile at a time.
//!
//! Every pixel's primary ray goes through its centre, so a pixel's value is
//! one integral over directions at one shading point, `∫ f_r cos θ L_i dω`,
//! and all its noise is the direct-lighting estimator's. Three techniques
//! draw directions: the area light (uniform on its rectangle), the sky (its
//! 2-D piecewise-constant distribution) and the BSDF (cosine or Phong lobe).
//! Each evaluates `f` (one shadow ray) and all three pdfs.
//!
//! A *sample* below is one technique's draw: one direction, one shadow ray,
//! three pdfs. Every method spends the same number of samples per pixel.
//!
//! Each tile has its own generator, seeded from (seed, method, tile), and
//! (for the adaptive methods) its own `SampleAllocator`; tiles are rendered
//! independently and put together in tile order, so the image's bits do
//! not depend on the number of threads.

use crate::scene::{luminance, Hit, Scene, Shading, BSDF, ENV, LIGHT};
use glam::DVec3;
use misalloc::{Config, ControlVariates, Mixture, Rule, SampleAllocator, Strategy};
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

/// How the samples of a pixel are drawn and weighed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// One sample of each technique, balance-heuristic weights (Veach's
    /// multi-sample model with `n_i = 1`): what pbrt and Mitsuba do.
    Balance,
    /// One sample of each technique, power-heuristic weights (`β = 2`).
    Power,
    /// One-sample model with one fixed mixture `α` for the whole image.
    Global([f64; 3]),
    /// Per tile, a `SampleAllocator` under `Strategy::Optimal` picks each
    /// sample's technique (one-sample model, balance estimator `f/q_α`).
    TileOptimal,
    /// Per tile, a `SampleAllocator` under `Rule::MEq` (one-sample model).
    TileMEq,
    /// As [`Method::TileOptimal`] with the `ControlVariates` estimator (so
    /// that `α` minimises the control-variate estimator's variance), and each
    /// pixel corrected by the pdfs as control variates with the tile's
    /// coefficients per colour channel, fitted on the tile's earlier passes.
    TileOptimalCv,
    /// Multi-sample model: per pass, every pixel of a tile gets the integer
    /// counts `N_i` (6 samples, at least 1 each) that the tile's
    /// `SampleAllocator` under `Rule::MEq` plans, weighed by the multi-sample
    /// balance heuristic with those counts.
    TileBatch,
}

impl Method {
    /// A short name for tables and file names.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Balance => "balance",
            Method::Power => "power",
            Method::Global(_) => "global-alpha",
            Method::TileOptimal => "tile-optimal",
            Method::TileMEq => "tile-meq",
            Method::TileOptimalCv => "tile-optimal-cv",
            Method::TileBatch => "tile-batch-meq",
        }
    }

    /// What the method is, in a few words.
    pub fn label(&self) -> String {
        match self {
            Method::Balance => "balance heuristic, 1 sample per technique".into(),
            Method::Power => "power heuristic (β = 2), 1 per technique".into(),
            Method::Global(a) => format!("best global α = ({:.2}, {:.2}, {:.2})", a[0], a[1], a[2]),
            Method::TileOptimal => "misalloc per tile, Strategy::Optimal".into(),
            Method::TileMEq => "misalloc per tile, Rule::MEq".into(),
            Method::TileOptimalCv => "misalloc per tile, Optimal + control variates".into(),
            Method::TileBatch => "misalloc per tile, multi-sample counts (MEq)".into(),
        }
    }

    /// Samples per pixel in one pass.
    pub fn pass_samples(&self) -> usize {
        match self {
            Method::TileBatch => 6,
            _ => 3,
        }
    }

    /// Whether the method keeps a `SampleAllocator` per tile.
    pub fn is_adaptive(&self) -> bool {
        !matches!(self, Method::Balance | Method::Power | Method::Global(_))
    }

    fn id(&self) -> u64 {
        match self {
            Method::Balance => 1,
            Method::Power => 2,
            Method::Global(_) => 3,
            Method::TileOptimal => 4,
            Method::TileMEq => 5,
            Method::TileOptimalCv => 6,
            Method::TileBatch => 7,
        }
    }
}

/// An image's size and tiling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    /// Width in pixels (a multiple of `tile`).
    pub width: usize,
    /// Height in pixels (a multiple of `tile`).
    pub height: usize,
    /// Tile edge in pixels.
    pub tile: usize,
}

impl Frame {
    /// Tiles per row.
    pub fn tiles_x(&self) -> usize {
        self.width / self.tile
    }

    /// The number of tiles.
    pub fn tiles(&self) -> usize {
        self.tiles_x() * (self.height / self.tile)
    }

    /// The image indices of tile `t`'s pixels, row by row.
    pub fn tile_pixels(&self, t: usize) -> impl Iterator<Item = usize> + '_ {
        let (tx, ty) = (t % self.tiles_x(), t / self.tiles_x());
        (0..self.tile)
            .flat_map(move |y| (0..self.tile).map(move |x| (ty * self.tile + y) * self.width + tx * self.tile + x))
    }
}

/// What a pixel's primary ray found.
#[derive(Clone, Copy, Debug)]
pub enum Primary {
    /// Sky or light, seen directly: a known value, no estimation.
    Known(DVec3),
    /// A surface to shade, and the object's index.
    Surface(Shading, usize),
}

/// The primary hit of every pixel, in image order.
pub fn primaries(scene: &Scene, frame: Frame) -> Vec<Primary> {
    let mut out = Vec::with_capacity(frame.width * frame.height);
    for y in 0..frame.height {
        for x in 0..frame.width {
            let (origin, dir) = scene.camera_ray(x, y, frame.width, frame.height);
            out.push(match scene.trace(origin, dir) {
                Hit::Sky => Primary::Known(scene.sky.radiance(dir)),
                Hit::Light(front) => Primary::Known(if front { scene.light.radiance } else { DVec3::ZERO }),
                Hit::Surface {
                    point,
                    normal,
                    material,
                    object,
                } => Primary::Surface(Shading::new(point, normal, material, -dir), object),
            });
        }
    }
    out
}

/// One tile's output.
#[derive(Clone, Debug)]
pub struct TileResult {
    /// Per snapshot, the tile's pixel values (row by row).
    pub snapshots: Vec<Vec<DVec3>>,
    /// Per pixel at the end, the luminance estimate's standard error
    /// (from the spread of the pixel's independent contributions).
    pub standard_error: Vec<f64>,
    /// The tile's final `α` (the fixed one for non-adaptive methods; equal
    /// for the balance and power heuristics).
    pub alpha: [f64; 3],
    /// Samples whose own pdf came out zero (rounding at a lobe's or the
    /// light's edge), counted as contributing zero.
    pub rejected: u64,
}

/// SplitMix64, to derive independent seeds.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn uniform3(rng: &mut XorShiftRng) -> [f64; 3] {
    [
        misalloc::unit_interval(rng.next_u64()),
        misalloc::unit_interval(rng.next_u64()),
        misalloc::unit_interval(rng.next_u64()),
    ]
}

/// A pixel's running sums.
#[derive(Clone, Copy, Default)]
struct Pixel {
    sum: DVec3,
    lum_sq: f64,
    count: u64,
}

impl Pixel {
    fn add(&mut self, c: DVec3) {
        self.sum += c;
        let l = luminance(c);
        self.lum_sq += l * l;
        self.count += 1;
    }

    fn value(&self) -> DVec3 {
        if self.count == 0 {
            DVec3::ZERO
        } else {
            self.sum / self.count as f64
        }
    }

    fn standard_error(&self) -> f64 {
        if self.count < 2 {
            return f64::INFINITY;
        }
        let n = self.count as f64;
        let mean = luminance(self.sum) / n;
        ((self.lum_sq / n - mean * mean).max(0.0) * n / (n - 1.0) / n).sqrt()
    }
}

/// One technique's draw at a shading point: direction, `f` per channel, pdfs.
struct Draw {
    f: DVec3,
    pdfs: [f64; 3],
}

fn draw(scene: &Scene, s: &Shading, technique: usize, rng: &mut XorShiftRng) -> Draw {
    let dir = s.sample(scene, technique, uniform3(rng));
    Draw {
        f: s.integrand(scene, dir),
        pdfs: s.pdfs(scene, dir),
    }
}

/// The adaptive state of one tile.
enum Adaptive {
    None,
    Plain(Box<SampleAllocator<3>>),
    Cv(
        Box<SampleAllocator<3, f64, ControlVariates<3>>>,
        Box<[ControlVariates<3>; 3]>,
        [[f64; 3]; 3],
    ),
}

/// Updates of `α` per tile pass: after every quarter of the tile's pixels.
const UPDATES_PER_PASS: usize = 4;

/// The defensive floor of the adaptive methods: 0.1 of the mass spread over
/// the three techniques, the crate's default.
pub const FLOOR: f64 = misalloc::DEFAULT_FLOOR_MASS / 3.0;

/// Renders tile `t` with `method`: passes until `samples` per pixel, a
/// snapshot of the pixel values whenever the samples per pixel reach one of
/// `snapshots` (each a multiple of the method's pass).
pub fn render_tile(
    scene: &Scene,
    primary: &[Primary],
    frame: Frame,
    t: usize,
    method: Method,
    seed: u64,
    snapshots: &[usize],
) -> TileResult {
    let mut rng = XorShiftRng::seed_from_u64(mix(mix(seed) ^ mix(method.id() << 32 | t as u64)));
    let pixels: Vec<usize> = frame.tile_pixels(t).collect();
    let mut sums = vec![Pixel::default(); pixels.len()];
    let mut adaptive = match method {
        Method::TileOptimal => Adaptive::Plain(Box::new(allocator(Strategy::Optimal))),
        Method::TileMEq | Method::TileBatch => Adaptive::Plain(Box::new(allocator(Rule::MEq.into()))),
        Method::TileOptimalCv => Adaptive::Cv(
            Box::new(
                SampleAllocator::with_estimator(Config::new(Strategy::Optimal).with_floor(FLOOR))
                    .expect("a valid configuration"),
            ),
            Box::new([ControlVariates::new(), ControlVariates::new(), ControlVariates::new()]),
            [[0.0; 3]; 3],
        ),
        _ => Adaptive::None,
    };
    let fixed = match method {
        Method::Global(a) => Mixture::from_weights(a).expect("a valid mixture"),
        _ => Mixture::equal(),
    };
    let total = snapshots.last().copied().unwrap_or(0);
    let pass = method.pass_samples();
    let mut out = Vec::with_capacity(snapshots.len());
    let mut rejected = 0u64;
    let chunk = pixels.len().div_ceil(UPDATES_PER_PASS);
    // The multi-sample counts of every pixel, planned anew after each update.
    let plan = |a: &Adaptive| match a {
        Adaptive::Plain(mis) => mis.sample_budget(pass as u32, 1),
        _ => [0; 3],
    };
    let mut counts = plan(&adaptive);
    let mut done = 0;
    while done < total {
        for (block, range) in pixels.chunks(chunk).zip(sums.chunks_mut(chunk)) {
            for (&p, acc) in block.iter().zip(range.iter_mut()) {
                let Primary::Surface(s, _) = &primary[p] else {
                    if let Primary::Known(c) = primary[p] {
                        acc.add(c);
                    }
                    continue;
                };
                // What the tile's allocator learns from: the sample's
                // luminance relative to the pixel's estimate so far, so
                // that `α` minimises the tile's relative (not absolute)
                // variance, the figure of merit below; the pixel's value
                // itself is the unscaled f/q.
                let scale = relative_scale(luminance(acc.value()));
                match (&method, &mut adaptive) {
                    (Method::Balance | Method::Power, _) => {
                        let mut c = DVec3::ZERO;
                        for i in [LIGHT, ENV, BSDF] {
                            let d = draw(scene, s, i, &mut rng);
                            if d.pdfs[i] <= 0.0 {
                                rejected += 1;
                                continue;
                            }
                            let weight_over_pdf = if method == Method::Balance {
                                1.0 / d.pdfs.iter().sum::<f64>()
                            } else {
                                d.pdfs[i] / d.pdfs.iter().map(|p| p * p).sum::<f64>()
                            };
                            c += d.f * weight_over_pdf;
                        }
                        acc.add(c);
                    }
                    (Method::Global(_), _) => {
                        for _ in 0..pass {
                            let i = misalloc::select(&fixed, misalloc::unit_interval(rng.next_u64()));
                            let d = draw(scene, s, i, &mut rng);
                            if d.pdfs[i] <= 0.0 {
                                rejected += 1;
                                acc.add(DVec3::ZERO);
                                continue;
                            }
                            acc.add(d.f / fixed.density(&d.pdfs));
                        }
                    }
                    (Method::TileBatch, Adaptive::Plain(mis)) => {
                        let n = counts.map(f64::from);
                        let mut c = DVec3::ZERO;
                        for (i, &count) in counts.iter().enumerate() {
                            for _ in 0..count {
                                let d = draw(scene, s, i, &mut rng);
                                if mis.learn(i, scale * luminance(d.f), &d.pdfs).is_err() {
                                    rejected += 1;
                                    continue;
                                }
                                c += d.f / (n[0] * d.pdfs[0] + n[1] * d.pdfs[1] + n[2] * d.pdfs[2]);
                            }
                        }
                        acc.add(c);
                    }
                    (_, Adaptive::Plain(mis)) => {
                        for _ in 0..pass {
                            let i = mis.select_rng(&mut rng);
                            let d = draw(scene, s, i, &mut rng);
                            let q = mis.mixture().density(&d.pdfs);
                            // `learn`, not `record`: the pixel keeps its own
                            // estimate, the tile's pooled one is not needed.
                            if mis.learn(i, scale * luminance(d.f), &d.pdfs).is_err() {
                                rejected += 1;
                                acc.add(DVec3::ZERO);
                                continue;
                            }
                            acc.add(d.f / q);
                        }
                    }
                    (_, Adaptive::Cv(mis, channels, beta)) => {
                        for _ in 0..pass {
                            let i = mis.select_rng(&mut rng);
                            let d = draw(scene, s, i, &mut rng);
                            let alpha = *mis.alpha();
                            let q = mis.mixture().density(&d.pdfs);
                            if mis.record(i, scale * luminance(d.f), &d.pdfs).is_err() {
                                rejected += 1;
                                acc.add(DVec3::ZERO);
                                continue;
                            }
                            // Y − β·Z = (f − β·p)/q + Σβ, per channel.
                            let mut c = [0.0; 3];
                            for (k, ((value, cv), b)) in
                                c.iter_mut().zip(channels.iter_mut()).zip(beta.iter()).enumerate()
                            {
                                let f = d.f[k];
                                let _ = cv.push(f, &alpha, &d.pdfs);
                                let bp: f64 = b.iter().zip(&d.pdfs).map(|(b, p)| b * p).sum();
                                *value = (f - bp) / q + b.iter().sum::<f64>();
                            }
                            acc.add(DVec3::from(c));
                        }
                    }
                    _ => unreachable!("every method has its state"),
                }
            }
            match &mut adaptive {
                Adaptive::Plain(mis) => {
                    mis.update();
                    counts = plan(&adaptive);
                }
                Adaptive::Cv(mis, _, _) => {
                    mis.update();
                }
                Adaptive::None => {}
            }
        }
        done += pass;
        if let Adaptive::Cv(_, channels, beta) = &mut adaptive {
            // The next pass's coefficients, from every sample so far: fixed
            // before its samples are drawn, so each pixel stays unbiased.
            for (b, cv) in beta.iter_mut().zip(channels.iter()) {
                if let Some(fit) = cv.fit() {
                    if fit.coefficients.iter().all(|c| c.is_finite()) {
                        *b = fit.coefficients;
                    }
                }
            }
        }
        if snapshots.contains(&done) {
            out.push(sums.iter().map(Pixel::value).collect());
        }
    }
    let alpha = match &adaptive {
        Adaptive::Plain(mis) => *mis.alpha(),
        Adaptive::Cv(mis, _, _) => *mis.alpha(),
        Adaptive::None => *fixed.as_array(),
    };
    TileResult {
        snapshots: out,
        standard_error: sums.iter().map(Pixel::standard_error).collect(),
        alpha,
        rejected,
    }
}

/// The weight `1/√(m² + ε)` of a pixel whose luminance estimate so far is
/// `m`: a sample's squared error then counts as in the relative MSE.
pub fn relative_scale(m: f64) -> f64 {
    1.0 / (m * m + crate::REL_EPSILON).sqrt()
}

fn allocator(strategy: Strategy) -> SampleAllocator<3> {
    SampleAllocator::new(Config::new(strategy).with_floor(FLOOR)).expect("a valid configuration")
}
