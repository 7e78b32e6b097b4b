//! Every method converges to the reference: on a tiny image, each method's
//! mean luminance over each tile, and over the whole image, lies within 4
//! standard errors of a reference rendered on another seed; the relative MSE
//! falls with the samples; and the image's bits do not depend on the number
//! of threads.
//!
//! The standard error of a difference is `√(Σ_p se_p² + Σ_p se_ref,p²) / P`
//! over the `P` pixels compared, each pixel's `se_p` from the spread of its
//! independent contributions. Seeds are fixed (the test is deterministic);
//! 4 standard errors leave a false alarm rate of about 6·10⁻⁵ per
//! comparison for a normal mean (7 methods, each on every tile with a
//! surface and on the whole image: 49 comparisons at most).

use render::render::{primaries, Frame, Method, Primary};
use render::scene::{luminance, Scene};
use render::{rel_mse, render_image, surface_pixels, Image};

const FRAME: Frame = Frame {
    width: 48,
    height: 32,
    tile: 16,
};

const METHODS: [Method; 7] = [
    Method::Balance,
    Method::Power,
    Method::Global([0.2, 0.5, 0.3]),
    Method::TileOptimal,
    Method::TileMEq,
    Method::TileOptimalCv,
    Method::TileBatch,
];

/// The mean luminance of `pixels` and its standard error.
fn mean_and_se(image: &Image, pixels: &[usize]) -> (f64, f64) {
    let n = pixels.len() as f64;
    let mean = pixels.iter().map(|&p| luminance(image.last()[p])).sum::<f64>() / n;
    let var = pixels.iter().map(|&p| image.standard_error[p].powi(2)).sum::<f64>() / (n * n);
    (mean, var.sqrt())
}

#[test]
fn every_method_converges_to_the_reference() {
    let scene = Scene::demo(128);
    let primary = primaries(&scene, FRAME);
    let surface: Vec<usize> = surface_pixels(&primary).iter().map(|s| s.0).collect();
    let reference = render_image(&scene, &primary, FRAME, Method::Balance, 1_000_001, &[3 * 1024], &|| {});
    let mut regions: Vec<Vec<usize>> = (0..FRAME.tiles())
        .map(|t| {
            FRAME
                .tile_pixels(t)
                .filter(|&p| matches!(primary[p], Primary::Surface(..)))
                .collect()
        })
        .filter(|px: &Vec<usize>| !px.is_empty())
        .collect();
    regions.push(surface.clone());
    for method in METHODS {
        let image = render_image(&scene, &primary, FRAME, method, 7, &[12, 96], &|| {});
        for region in &regions {
            let (m, se) = mean_and_se(&image, region);
            let (r, se_r) = mean_and_se(&reference, region);
            let z = (m - r) / (se * se + se_r * se_r).sqrt();
            assert!(
                z.abs() < 4.0,
                "{}: mean {m} against the reference {r}: {z:.2} standard errors ({} pixels)",
                method.name(),
                region.len()
            );
        }
        let early = rel_mse(&image.snapshots[0], reference.last(), &surface);
        let late = rel_mse(&image.snapshots[1], reference.last(), &surface);
        assert!(
            late < early,
            "{}: relative MSE {early} at 12 spp, {late} at 96",
            method.name()
        );
        assert_eq!(image.rejected, 0, "{}", method.name());
    }
}

#[test]
fn the_image_is_the_same_for_any_thread_count() {
    let scene = Scene::demo(128);
    let primary = primaries(&scene, FRAME);
    for method in [Method::TileOptimal, Method::TileOptimalCv, Method::TileBatch] {
        let bits = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let image = pool.install(|| render_image(&scene, &primary, FRAME, method, 3, &[6, 12], &|| {}));
            let mut b: Vec<u64> = image
                .snapshots
                .iter()
                .flatten()
                .flat_map(|c| [c.x.to_bits(), c.y.to_bits(), c.z.to_bits()])
                .collect();
            b.extend(image.alpha.iter().flatten().map(|a| a.to_bits()));
            b
        };
        assert_eq!(bits(1), bits(2), "{}", method.name());
        assert_eq!(bits(1), bits(3), "{}", method.name());
    }
}
