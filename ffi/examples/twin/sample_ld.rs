//! The Rust twin of `ffi/examples/sample_ld.cpp`: the same direct-lighting
//! loop through the Rust API, the same arithmetic in the same order, the
//! same lines.

use misalloc::{Config, SampleAllocator, Strategy};

use super::SplitMix;

const PI: f32 = core::f32::consts::PI;
const INV_PI: f32 = core::f32::consts::FRAC_1_PI;

struct Sampler(SplitMix);

impl Sampler {
    fn get_1d(&mut self) -> f32 {
        misalloc_ffi::misalloc_unit_interval_f32(self.0.next_bits())
    }
    fn sample_disk(&mut self) -> (f32, f32) {
        loop {
            let a = 2.0 * self.get_1d() - 1.0;
            let b = 2.0 * self.get_1d() - 1.0;
            if a * a + b * b <= 1.0 {
                return (a, b);
            }
        }
    }
}

struct DiskLight {
    cx: f32,
    cy: f32,
    h: f32,
    radius: f32,
}

impl DiskLight {
    fn area(&self) -> f32 {
        PI * self.radius * self.radius
    }
    fn l(&self, px: f32) -> f32 {
        2.0 + px
    }
}

const ALBEDO: f32 = 0.8;

fn bsdf_f() -> f32 {
    ALBEDO * INV_PI
}

const LIGHT: usize = 0;
const BSDF: usize = 1;

fn sample_ld(light: &DiskLight, sampler: &mut Sampler, mis: &mut SampleAllocator<2, f32>) -> f32 {
    let technique = mis.select_rng(&mut sampler.0);
    let (a, b) = sampler.sample_disk();
    let mut f = 0.0;
    let mut pdfs = [0.0f32; 2];
    if technique == LIGHT {
        let (px, py, pz) = (light.cx + light.radius * a, light.cy + light.radius * b, light.h);
        let dist2 = px * px + py * py + pz * pz;
        let inv_dist = 1.0 / dist2.sqrt();
        // wi = p / |p|; only its z is needed (the cosines).
        let wz = pz * inv_dist;
        let cos_light = wz;
        pdfs[LIGHT] = dist2 / (cos_light * light.area());
        pdfs[BSDF] = wz * INV_PI;
        f = light.l(px) * bsdf_f() * wz;
    } else {
        let z2 = 1.0 - a * a - b * b;
        let (wx, wy, wz) = (a, b, if z2 > 0.0 { z2.sqrt() } else { 0.0 });
        pdfs[BSDF] = wz * INV_PI;
        if wz > 0.0 {
            let t = light.h / wz;
            let (px, py) = (t * wx, t * wy);
            let (dx, dy) = (px - light.cx, py - light.cy);
            if dx * dx + dy * dy <= light.radius * light.radius {
                pdfs[LIGHT] = (t * t) / (wz * light.area());
                f = light.l(px) * bsdf_f() * wz;
            }
        }
    }
    match mis.record(technique, f, &pdfs) {
        Ok(contribution) => contribution,
        Err(e) => {
            let name = misalloc_ffi::status_name(misalloc_ffi::status_of(e));
            println!("# sample rejected: {}", name.to_str().unwrap());
            0.0
        }
    }
}

pub fn run() {
    let light = DiskLight {
        cx: 0.3,
        cy: 0.0,
        h: 0.7,
        radius: 1.0,
    };
    let mut sampler = Sampler(SplitMix(2024));
    let mut mis = SampleAllocator::new(Config::<2, f32>::new(Strategy::Optimal)).unwrap();
    for i in 1..=16384 {
        sample_ld(&light, &mut sampler, &mut mis);
        if i % 256 == 0 {
            mis.update();
        }
        if i % 2048 == 0 {
            let alpha = mis.alpha();
            let e = mis.estimate().unwrap();
            println!(
                "sample_ld {i} alpha={:08x},{:08x} estimate={:08x} se={:08x} n={}",
                alpha[0].to_bits(),
                alpha[1].to_bits(),
                e.value.to_bits(),
                e.standard_error.to_bits(),
                e.samples
            );
        }
    }
    println!("# done");
}
