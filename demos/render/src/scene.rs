//! The scene: analytic spheres on a ground plane, a small bright rectangular
//! area light and a procedural sky (`crate::sky`), seen by a pinhole camera.
//! Materials are energy-normalised modified Phong (Lafortune & Willems 1994):
//! `f_r = k_d/π + k_s (n+2)/(2π) cos^n θ_r`, `θ_r` the angle between the
//! incoming direction and the mirror direction of the outgoing one.

use crate::sky::Sky;
use glam::DVec3;
use std::f64::consts::PI;

/// Offset of a secondary ray's origin along the normal, against self-hits.
const EPSILON: f64 = 1e-6;

/// A modified-Phong material.
#[derive(Clone, Copy, Debug)]
pub struct Material {
    /// Diffuse albedo per channel.
    pub kd: DVec3,
    /// Specular albedo per channel.
    pub ks: DVec3,
    /// Phong exponent `n`: large is shiny, small is rough.
    pub exponent: f64,
}

impl Material {
    /// The probability that BSDF sampling draws the diffuse (cosine) lobe
    /// rather than the specular one: the lobes' luminance shares.
    pub fn diffuse_share(&self) -> f64 {
        let d = luminance(self.kd);
        let s = luminance(self.ks);
        d / (d + s)
    }
}

/// A sphere.
#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    /// Centre.
    pub centre: DVec3,
    /// Radius.
    pub radius: f64,
    /// Its material.
    pub material: Material,
}

/// The axis-aligned rectangular area light `[x0, x1] × {y} × [z0, z1]`,
/// emitting downwards (one-sided) with constant radiance.
#[derive(Clone, Copy, Debug)]
pub struct AreaLight {
    /// Lower corner in x and z.
    pub min: [f64; 2],
    /// Upper corner in x and z.
    pub max: [f64; 2],
    /// Height of the light's plane.
    pub height: f64,
    /// Emitted radiance per channel.
    pub radiance: DVec3,
}

impl AreaLight {
    /// The light's area.
    pub fn area(&self) -> f64 {
        (self.max[0] - self.min[0]) * (self.max[1] - self.min[1])
    }

    /// Distance along the ray to the light's rectangle (either side), if any.
    pub fn hit(&self, origin: DVec3, dir: DVec3) -> Option<f64> {
        if dir.y.abs() < 1e-12 {
            return None;
        }
        let t = (self.height - origin.y) / dir.y;
        if t <= 0.0 {
            return None;
        }
        let p = origin + t * dir;
        (p.x >= self.min[0] && p.x <= self.max[0] && p.z >= self.min[1] && p.z <= self.max[1]).then_some(t)
    }
}

/// What a ray hits first.
#[derive(Clone, Copy, Debug)]
pub enum Hit {
    /// A surface: point, unit normal, material and the index of the object
    /// (0 the ground, 1.. the spheres).
    Surface {
        /// The hit point.
        point: DVec3,
        /// The unit normal, facing the ray's origin.
        normal: DVec3,
        /// The surface's material.
        material: Material,
        /// 0 for the ground plane, `1 + k` for sphere `k`.
        object: usize,
    },
    /// The area light, from its emitting side (`true`) or from behind.
    Light(bool),
    /// Nothing: the ray escapes to the sky.
    Sky,
}

/// The whole scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The spheres.
    pub spheres: Vec<Sphere>,
    /// The ground plane `y = 0`'s material.
    pub ground: Material,
    /// The area light.
    pub light: AreaLight,
    /// The environment map and its sampling distribution.
    pub sky: Sky,
    /// Camera position.
    pub eye: DVec3,
    /// Camera target.
    pub target: DVec3,
    /// Vertical field of view, degrees.
    pub fov: f64,
}

/// Rec. 709 luminance.
pub fn luminance(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Names of the objects for the per-region tables: index 0 is the ground.
pub const OBJECT_NAMES: [&str; 5] = [
    "ground (rough, under the sky)",
    "mirror-like sphere (n = 2000)",
    "glossy sphere (n = 150)",
    "rough sphere (n = 8)",
    "glossy sphere under the sun (n = 60)",
];

impl Scene {
    /// The demonstration scene. Left: shiny spheres under a small, bright
    /// area light (light sampling for the diffuse part, BSDF sampling for
    /// the highlights); right and the ground: rough surfaces under a sky
    /// with a sun (environment sampling). `sky_width` is the environment
    /// map's width in texels (its height is half that).
    pub fn demo(sky_width: usize) -> Scene {
        let m = |kd: [f64; 3], ks: f64, exponent: f64| Material {
            kd: DVec3::from(kd),
            ks: DVec3::splat(ks),
            exponent,
        };
        Scene {
            spheres: vec![
                Sphere {
                    centre: DVec3::new(-1.35, 0.5, 0.0),
                    radius: 0.5,
                    material: m([0.03, 0.03, 0.03], 0.9, 2000.0),
                },
                Sphere {
                    centre: DVec3::new(-0.25, 0.42, 0.75),
                    radius: 0.42,
                    material: m([0.35, 0.06, 0.05], 0.5, 150.0),
                },
                Sphere {
                    centre: DVec3::new(1.35, 0.6, -0.1),
                    radius: 0.6,
                    material: m([0.15, 0.35, 0.7], 0.08, 8.0),
                },
                Sphere {
                    centre: DVec3::new(0.55, 0.3, 1.2),
                    radius: 0.3,
                    material: m([0.6, 0.5, 0.1], 0.35, 60.0),
                },
            ],
            ground: m([0.45, 0.45, 0.42], 0.1, 12.0),
            light: AreaLight {
                min: [-1.45, -0.05],
                max: [-1.05, 0.35],
                height: 1.9,
                radiance: DVec3::new(200.0, 170.0, 120.0),
            },
            sky: Sky::procedural(sky_width),
            eye: DVec3::new(0.0, 1.55, 5.2),
            target: DVec3::new(0.0, 0.55, 0.0),
            fov: 38.0,
        }
    }

    /// The first thing the ray `origin + t·dir`, `t > 0`, hits.
    pub fn trace(&self, origin: DVec3, dir: DVec3) -> Hit {
        let mut best = f64::INFINITY;
        let mut hit = Hit::Sky;
        if dir.y < 0.0 {
            let t = -origin.y / dir.y;
            if t > 0.0 && t < best {
                best = t;
                hit = Hit::Surface {
                    point: origin + t * dir,
                    normal: DVec3::Y,
                    material: self.ground,
                    object: 0,
                };
            }
        }
        for (k, s) in self.spheres.iter().enumerate() {
            let oc = origin - s.centre;
            let b = oc.dot(dir);
            let c = oc.length_squared() - s.radius * s.radius;
            let disc = b * b - c;
            if disc <= 0.0 {
                continue;
            }
            let root = disc.sqrt();
            let mut t = -b - root;
            if t <= 0.0 {
                t = -b + root;
            }
            if t > 0.0 && t < best {
                best = t;
                let point = origin + t * dir;
                let mut normal = (point - s.centre) / s.radius;
                if normal.dot(dir) > 0.0 {
                    normal = -normal;
                }
                hit = Hit::Surface {
                    point,
                    normal,
                    material: s.material,
                    object: 1 + k,
                };
            }
        }
        if let Some(t) = self.light.hit(origin, dir) {
            if t < best {
                hit = Hit::Light(dir.y > 0.0);
            }
        }
        hit
    }

    /// Radiance arriving at `point` from direction `dir`: the light's if it
    /// is seen from its emitting side, the sky's if nothing is in the way,
    /// zero otherwise (direct illumination only).
    pub fn incoming(&self, point: DVec3, normal: DVec3, dir: DVec3) -> DVec3 {
        match self.trace(point + EPSILON * normal, dir) {
            Hit::Light(true) => self.light.radiance,
            Hit::Sky => self.sky.radiance(dir),
            _ => DVec3::ZERO,
        }
    }

    /// The primary ray through pixel `(x, y)`'s centre of a `width × height` image.
    pub fn camera_ray(&self, x: usize, y: usize, width: usize, height: usize) -> (DVec3, DVec3) {
        let forward = (self.target - self.eye).normalize();
        let right = forward.cross(DVec3::Y).normalize();
        let up = right.cross(forward);
        let half = (self.fov.to_radians() * 0.5).tan();
        let aspect = width as f64 / height as f64;
        let sx = ((x as f64 + 0.5) / width as f64 * 2.0 - 1.0) * half * aspect;
        let sy = (1.0 - (y as f64 + 0.5) / height as f64 * 2.0) * half;
        (self.eye, (forward + sx * right + sy * up).normalize())
    }
}

/// A shading point: what the three techniques sample from.
#[derive(Clone, Copy, Debug)]
pub struct Shading {
    /// The point.
    pub point: DVec3,
    /// Its unit normal (facing the viewer).
    pub normal: DVec3,
    /// The mirror direction of the direction towards the viewer.
    pub mirror: DVec3,
    /// Its material.
    pub material: Material,
}

/// The technique indices: the order of `α` and of every pdf array.
pub const LIGHT: usize = 0;
/// Environment-map sampling.
pub const ENV: usize = 1;
/// BSDF sampling.
pub const BSDF: usize = 2;
/// The techniques' names, in index order.
pub const TECHNIQUES: [&str; 3] = ["light", "environment", "BSDF"];

/// An orthonormal basis `(t, b)` around the unit vector `n` (Duff et al. 2017).
fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// The direction at polar `cos θ` and azimuth `φ` around `axis`.
fn around(axis: DVec3, cos_theta: f64, phi: f64) -> DVec3 {
    let (t, b) = basis(axis);
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    (t * phi.cos() + b * phi.sin()) * sin_theta + axis * cos_theta
}

impl Shading {
    /// From the point's surface data and the direction `view` towards the viewer.
    pub fn new(point: DVec3, normal: DVec3, material: Material, view: DVec3) -> Shading {
        let mirror = 2.0 * normal.dot(view) * normal - view;
        Shading {
            point,
            normal,
            mirror,
            material,
        }
    }

    /// `f_r(ω) · max(cos θ, 0)` per channel.
    pub fn brdf_cos(&self, dir: DVec3) -> DVec3 {
        let cos = self.normal.dot(dir);
        if cos <= 0.0 {
            return DVec3::ZERO;
        }
        let m = &self.material;
        let lobe = self.mirror.dot(dir).max(0.0).powf(m.exponent) * (m.exponent + 2.0) / (2.0 * PI);
        (m.kd / PI + m.ks * lobe) * cos
    }

    /// The integrand `f(ω) = f_r · cos θ · L_i(ω)` per channel.
    pub fn integrand(&self, scene: &Scene, dir: DVec3) -> DVec3 {
        let weight = self.brdf_cos(dir);
        if weight == DVec3::ZERO {
            return DVec3::ZERO;
        }
        weight * scene.incoming(self.point, self.normal, dir)
    }

    /// A direction drawn by technique `technique` from the unit numbers `u`.
    pub fn sample(&self, scene: &Scene, technique: usize, u: [f64; 3]) -> DVec3 {
        match technique {
            LIGHT => {
                let l = &scene.light;
                let x = l.min[0] + u[0] * (l.max[0] - l.min[0]);
                let z = l.min[1] + u[1] * (l.max[1] - l.min[1]);
                (DVec3::new(x, l.height, z) - self.point).normalize()
            }
            ENV => scene.sky.sample([u[0], u[1]]),
            _ => {
                let phi = 2.0 * PI * u[1];
                if u[2] < self.material.diffuse_share() {
                    around(self.normal, u[0].sqrt(), phi)
                } else {
                    around(self.mirror, u[0].powf(1.0 / (self.material.exponent + 1.0)), phi)
                }
            }
        }
    }

    /// Every technique's pdf of `dir`, per unit solid angle, in technique order.
    pub fn pdfs(&self, scene: &Scene, dir: DVec3) -> [f64; 3] {
        let light = match scene.light.hit(self.point, dir) {
            Some(t) => t * t / (scene.light.area() * dir.y.abs()),
            None => 0.0,
        };
        let m = &self.material;
        let share = m.diffuse_share();
        let diffuse = self.normal.dot(dir).max(0.0) / PI;
        let lobe = self.mirror.dot(dir).max(0.0).powf(m.exponent) * (m.exponent + 1.0) / (2.0 * PI);
        [light, scene.sky.pdf(dir), share * diffuse + (1.0 - share) * lobe]
    }
}
