//! A small direct-lighting renderer in which `misalloc` splits each tile's
//! samples among light, environment and BSDF sampling, beside what renderers
//! do today (the balance and power heuristics with one sample per technique)
//! and the best single global mixture `α`.
//!
//! `cargo run --release -p render` runs the comparison (about a minute on two
//! cores, plus the reference image on the first run) and writes its tables
//! and pictures to `target/render/`; `cargo test -p render` checks that every
//! method converges to the reference within its standard error.
//!
//! * [`scene`]: spheres, a ground plane, a rectangular area light, a camera.
//! * [`sky`]: the procedural environment map and its sampling distribution.
//! * [`render`]: the methods and the per-tile sampling loop.
//! * [`Image`], [`render_image`], [`rel_mse`]: whole images and their error.

#![deny(missing_docs)]

pub mod output;
pub mod render;
pub mod scene;
pub mod sky;

use glam::DVec3;
use rayon::prelude::*;
use render::{Frame, Method, Primary, TileResult};
use scene::Scene;

/// The `ε` of the relative squared error `(v − r)² / (r² + ε)`, per channel.
pub const REL_EPSILON: f64 = 1e-2;

/// A rendered image with what the run learned.
#[derive(Clone, Debug)]
pub struct Image {
    /// The frame.
    pub frame: Frame,
    /// Per snapshot, the pixel values in image order.
    pub snapshots: Vec<Vec<DVec3>>,
    /// Per pixel, the standard error of the final luminance.
    pub standard_error: Vec<f64>,
    /// Per tile, the final `α`.
    pub alpha: Vec<[f64; 3]>,
    /// Samples rejected for a zero own pdf (see [`TileResult::rejected`]).
    pub rejected: u64,
}

impl Image {
    /// The last snapshot.
    pub fn last(&self) -> &[DVec3] {
        self.snapshots.last().map(Vec::as_slice).unwrap_or(&[])
    }
}

/// Renders every tile of `frame` with `method` (in parallel on rayon's
/// current pool) and puts them together in tile order; `tick` is called
/// once per finished tile. The result is the same for any number of threads.
pub fn render_image(
    scene: &Scene,
    primary: &[Primary],
    frame: Frame,
    method: Method,
    seed: u64,
    snapshots: &[usize],
    tick: &(dyn Fn() + Sync),
) -> Image {
    let tiles: Vec<TileResult> = (0..frame.tiles())
        .into_par_iter()
        .map(|t| {
            let r = render::render_tile(scene, primary, frame, t, method, seed, snapshots);
            tick();
            r
        })
        .collect();
    let n = frame.width * frame.height;
    let mut image = Image {
        frame,
        snapshots: vec![vec![DVec3::ZERO; n]; snapshots.len()],
        standard_error: vec![0.0; n],
        alpha: tiles.iter().map(|t| t.alpha).collect(),
        rejected: tiles.iter().map(|t| t.rejected).sum(),
    };
    for (t, tile) in tiles.iter().enumerate() {
        for (k, p) in frame.tile_pixels(t).enumerate() {
            for (s, snap) in tile.snapshots.iter().enumerate() {
                image.snapshots[s][p] = snap[k];
            }
            image.standard_error[p] = tile.standard_error[k];
        }
    }
    image
}

/// The pixels whose value is estimated (a surface seen by the camera), in
/// image order, with their object's index.
pub fn surface_pixels(primary: &[Primary]) -> Vec<(usize, usize)> {
    primary
        .iter()
        .enumerate()
        .filter_map(|(p, pr)| match pr {
            Primary::Surface(_, object) => Some((p, *object)),
            Primary::Known(_) => None,
        })
        .collect()
}

/// The relative squared error of pixel value `v` against `r`, the mean of
/// `(v − r)² / (r² + ε)` over the three channels.
pub fn rel_sq_error(v: DVec3, r: DVec3) -> f64 {
    let d = v - r;
    let e = d * d / (r * r + DVec3::splat(REL_EPSILON));
    (e.x + e.y + e.z) / 3.0
}

/// The relative MSE of `image` against `reference` over `pixels`.
pub fn rel_mse(image: &[DVec3], reference: &[DVec3], pixels: &[usize]) -> f64 {
    pixels
        .iter()
        .map(|&p| rel_sq_error(image[p], reference[p]))
        .sum::<f64>()
        / pixels.len() as f64
}
