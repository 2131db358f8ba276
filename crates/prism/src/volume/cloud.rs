//! pbrt-v4's procedural "cloud" medium density (`media.h`, `CloudMedium`), built from
//! pbrt-v4's Perlin noise ([`crate::texture::noise`]).
//!
//! Scene parameters and pbrt-v4's defaults: `density` 1, `wispiness` 1, `frequency` 5,
//! `p0` (0,0,0) and `p1` (1,1,1) for the medium's bounds (plus the medium's own
//! `sigma_a`, `sigma_s`, `g`). The density is evaluated at medium-space points as given
//! (not relative to the bounds), thins out with height and is clamped to [0, 1], so
//! pbrt-v4 uses a single majorant of sigma_t over the whole box.

use glam::Vec3;

use super::DensityField;
use crate::geometry::Bounds3;
use crate::texture::noise::{dnoise, noise};

/// pbrt-v4's `cloud` density with its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudDensity {
    /// Overall density scale (`density`).
    pub density: f32,
    /// Strength of the domain warp that makes wisps (`wispiness`).
    pub wispiness: f32,
    /// Base noise frequency (`frequency`).
    pub frequency: f32,
    /// The medium's box (`p0`, `p1`).
    pub bounds: Bounds3,
}

impl Default for CloudDensity {
    fn default() -> Self {
        Self {
            density: 1.0,
            wispiness: 1.0,
            frequency: 5.0,
            bounds: Bounds3 {
                min: Vec3::ZERO,
                max: Vec3::ONE,
            },
        }
    }
}

impl CloudDensity {
    /// The density at medium-space `p`, in [0, 1].
    pub fn eval(&self, p: Vec3) -> f32 {
        let mut pp = self.frequency * p;
        if self.wispiness > 0.0 {
            // Warp the lookup point by the noise gradient for wisps.
            let (mut omega, mut lambda) = (0.05 * self.wispiness, 10.0f32);
            for _ in 0..2 {
                pp += omega * dnoise(lambda * pp);
                omega *= 0.5;
                lambda *= 1.99;
            }
        }
        // Five octaves of noise.
        let mut d = 0.0;
        let (mut omega, mut lambda) = (0.5f32, 1.0f32);
        for _ in 0..5 {
            d += omega * noise(lambda * pp);
            omega *= 0.5;
            lambda *= 1.99;
        }
        // Thinner with altitude; solid below y = 0.5 - 0.5.
        let d = ((1.0 - p.y) * 4.5 * self.density * d).clamp(0.0, 1.0);
        let d = d + 2.0 * (0.5 - p.y).max(0.0);
        let d = d.clamp(0.0, 1.0);
        if d.is_nan() {
            0.0
        } else {
            d
        }
    }
}

impl DensityField for CloudDensity {
    fn density(&self, p: Vec3) -> f32 {
        self.eval(p)
    }
    fn max_density(&self, _b: Bounds3) -> f32 {
        // The density is clamped to [0, 1]; pbrt-v4 uses this bound everywhere.
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize) -> impl Iterator<Item = Vec3> {
        let mut s = 12345u64;
        (0..n).map(move |_| {
            let mut u = || {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 40) as f32 / (1u64 << 24) as f32
            };
            Vec3::new(u() * 1.4 - 0.2, u() * 1.4 - 0.2, u() * 1.4 - 0.2)
        })
    }

    #[test]
    fn cloud_density_in_range_and_deterministic() {
        let c = CloudDensity::default();
        let mut sum = 0.0;
        let mut n = 0;
        for p in points(3000) {
            let d = c.density(p);
            assert!((0.0..=1.0).contains(&d));
            assert_eq!(d, c.density(p));
            assert!(d <= c.max_density(c.bounds));
            sum += d;
            n += 1;
        }
        let mean = sum / n as f32;
        assert!(mean > 0.05 && mean < 0.95, "{mean}");
        // Solid at and below y = 0, whatever the noise.
        for p in points(200) {
            assert_eq!(c.density(Vec3::new(p.x, -p.y.abs() - 1e-3, p.z)), 1.0);
        }
        // Zero density scale leaves only the ground layer.
        let thin = CloudDensity { density: 0.0, ..c };
        assert_eq!(thin.density(Vec3::new(0.3, 0.7, 0.2)), 0.0);
        assert!((thin.density(Vec3::new(0.3, 0.25, 0.2)) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn wispiness_changes_the_field() {
        let a = CloudDensity::default();
        let b = CloudDensity {
            wispiness: 0.0,
            ..a
        };
        let differ = points(500)
            .filter(|&p| p.y > 0.5 && (a.density(p) - b.density(p)).abs() > 1e-4)
            .count();
        assert!(differ > 20, "{differ}");
    }
}
