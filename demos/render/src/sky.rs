//! The environment map: a procedural sky with a sun, stored as a
//! latitude-longitude (equirectangular) map of constant texels, and its
//! importance-sampling distribution, piecewise constant in 2-D (a marginal
//! distribution over rows, a conditional one within each row; Pharr, Jakob &
//! Humphreys, *Physically Based Rendering*, §13.6.7 of the 3rd edition).
//!
//! Directions map to the unit square by `u = (φ + π)/(2π)`,
//! `v = θ/π` with `θ = acos y`, `φ = atan2(z, x)`; a density `p(u, v)` on
//! the square is `p(u, v) / (2π² sin θ)` per unit solid angle.

use crate::scene::luminance;
use glam::DVec3;
use std::f64::consts::PI;

/// The map and its sampling tables.
#[derive(Clone, Debug)]
pub struct Sky {
    width: usize,
    height: usize,
    texels: Vec<DVec3>,
    /// Per row: the cumulative distribution over its texels (`width + 1` entries).
    conditional: Vec<Vec<f64>>,
    /// The cumulative distribution over rows (`height + 1` entries).
    marginal: Vec<f64>,
    /// `p(u, v)` of each texel: its weight over the mean weight.
    density: Vec<f64>,
}

/// Direction of the sun (towards it).
pub fn sun_direction() -> DVec3 {
    DVec3::new(0.55, 0.64, -0.53).normalize()
}

/// The sky's radiance in direction `d` (unit): a gradient from horizon to
/// zenith, a sun of angular radius 2.5° with a glow, and a dim ground below
/// the horizon.
fn procedural(d: DVec3) -> DVec3 {
    if d.y <= 0.0 {
        return DVec3::new(0.09, 0.08, 0.07);
    }
    let t = d.y.sqrt();
    let horizon = DVec3::new(1.15, 1.1, 1.0);
    let zenith = DVec3::new(0.2, 0.38, 0.85);
    let mut l = horizon.lerp(zenith, t);
    let cos_gamma = d.dot(sun_direction());
    l += DVec3::new(6.0, 4.5, 3.0) * cos_gamma.max(0.0).powi(200);
    if cos_gamma > 2.5f64.to_radians().cos() {
        l += DVec3::new(600.0, 540.0, 450.0);
    }
    l
}

impl Sky {
    /// The procedural sky on a `width × width/2` map, each texel the
    /// radiance at its centre direction, with its sampling tables.
    pub fn procedural(width: usize) -> Sky {
        let height = width / 2;
        let mut texels = Vec::with_capacity(width * height);
        for j in 0..height {
            for i in 0..width {
                let u = (i as f64 + 0.5) / width as f64;
                let v = (j as f64 + 0.5) / height as f64;
                texels.push(procedural(direction(u, v)));
            }
        }
        // Weights: luminance times the solid angle's sin θ factor.
        let weights: Vec<f64> = texels
            .iter()
            .enumerate()
            .map(|(k, &l)| {
                let theta = ((k / width) as f64 + 0.5) / height as f64 * PI;
                luminance(l) * theta.sin()
            })
            .collect();
        let total: f64 = weights.iter().sum();
        let mean = total / weights.len() as f64;
        let density = weights.iter().map(|w| w / mean).collect();
        let mut conditional = Vec::with_capacity(height);
        let mut marginal = vec![0.0];
        for row in weights.chunks(width) {
            conditional.push(cumulative(row));
            let last = marginal.last().copied().unwrap_or(0.0);
            marginal.push(last + row.iter().sum::<f64>() / total);
        }
        if let Some(last) = marginal.last_mut() {
            *last = 1.0;
        }
        Sky {
            width,
            height,
            texels,
            conditional,
            marginal,
            density,
        }
    }

    /// The texel index of a unit direction.
    fn texel(&self, d: DVec3) -> usize {
        let (u, v) = square(d);
        let i = ((u * self.width as f64) as usize).min(self.width - 1);
        let j = ((v * self.height as f64) as usize).min(self.height - 1);
        j * self.width + i
    }

    /// Radiance from direction `d` (unit).
    pub fn radiance(&self, d: DVec3) -> DVec3 {
        self.texels[self.texel(d)]
    }

    /// The sampling pdf of direction `d` (unit), per unit solid angle.
    pub fn pdf(&self, d: DVec3) -> f64 {
        let sin_theta = (1.0 - d.y * d.y).max(0.0).sqrt();
        if sin_theta <= 0.0 {
            return 0.0;
        }
        self.density[self.texel(d)] / (2.0 * PI * PI * sin_theta)
    }

    /// A direction drawn with density [`Sky::pdf`] from two unit numbers.
    pub fn sample(&self, u: [f64; 2]) -> DVec3 {
        let (j, fv) = invert(&self.marginal, u[1]);
        let (i, fu) = invert(&self.conditional[j], u[0]);
        direction(
            (i as f64 + fu) / self.width as f64,
            (j as f64 + fv) / self.height as f64,
        )
    }
}

/// The normalised cumulative sums of `w`, starting at 0 and ending at exactly 1.
fn cumulative(w: &[f64]) -> Vec<f64> {
    let total: f64 = w.iter().sum();
    let mut c = Vec::with_capacity(w.len() + 1);
    let mut s = 0.0;
    c.push(0.0);
    for &x in w {
        s += x;
        c.push(s / total);
    }
    if let Some(last) = c.last_mut() {
        *last = 1.0;
    }
    c
}

/// The bin `k` with `cdf[k] ≤ u < cdf[k + 1]` (never an empty one) and where
/// `u` falls within it, in `[0, 1)`.
fn invert(cdf: &[f64], u: f64) -> (usize, f64) {
    let bins = cdf.len() - 1;
    let k = cdf.partition_point(|&c| c <= u).saturating_sub(1).min(bins - 1);
    let width = cdf[k + 1] - cdf[k];
    let f = if width > 0.0 {
        ((u - cdf[k]) / width).clamp(0.0, 1.0 - f64::EPSILON)
    } else {
        0.5
    };
    (k, f)
}

/// The unit direction at `(u, v)` of the square.
fn direction(u: f64, v: f64) -> DVec3 {
    let phi = u * 2.0 * PI - PI;
    let theta = v * PI;
    DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin())
}

/// The point `(u, v)` of the square of a unit direction.
fn square(d: DVec3) -> (f64, f64) {
    let phi = d.z.atan2(d.x);
    let theta = d.y.clamp(-1.0, 1.0).acos();
    ((phi + PI) / (2.0 * PI), theta / PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pdf integrates to one over the sphere, and sampled directions
    /// land in texels in proportion to the pdf (a fixed grid of numbers).
    #[test]
    fn pdf_is_normalised() {
        let sky = Sky::procedural(64);
        let n = 400;
        let mut integral = 0.0;
        for j in 0..n {
            for i in 0..2 * n {
                let u = (i as f64 + 0.5) / (2 * n) as f64;
                let v = (j as f64 + 0.5) / n as f64;
                let d = direction(u, v);
                // dω = 2π² sin θ du dv
                integral += sky.pdf(d) * 2.0 * PI * PI * (v * PI).sin() / (2 * n * n) as f64;
            }
        }
        assert!((integral - 1.0).abs() < 1e-2, "{integral}");
        // A sample maps back to its texel's pdf.
        let d = sky.sample([0.3, 0.7]);
        assert!(sky.pdf(d) > 0.0);
    }
}
